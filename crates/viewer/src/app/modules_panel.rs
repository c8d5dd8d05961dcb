//! Modules and parameters: the planner, simulator and view drop-downs,
//! each with its help ("?") and parameters (gear) buttons, and the help and
//! parameter windows they open. [`ModulesPanel`] owns the choices and every
//! module's parameter editor.

use super::Action;
use crate::params_ui::ParamEditor;
use eframe::egui;
use quadplan_core::{ParamValues, Registry, Simulator};

/// Label of the "?" help buttons.
pub const HELP: &str = "?";
/// Accessible label of the gear (parameters) buttons; the button shows
/// a painted gear.
pub const GEAR: &str = "Parameters";

/// What kind of module a help or parameter window is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModuleKind {
    /// The planner.
    Planner,
    /// The simulator.
    Simulator,
    /// The view.
    View,
}

/// The module choices. Each index is valid in the registry the panel was
/// made from, and each module has its own editor (kept when another is
/// chosen and back).
pub(crate) struct ModulesPanel {
    /// The selected planner.
    pub planner_idx: usize,
    /// The selected simulator.
    pub simulator_idx: usize,
    /// The selected view.
    pub view_idx: usize,
    planner_params: Vec<ParamEditor>,
    simulator_params: Vec<ParamEditor>,
    view_params: Vec<ParamEditor>,
    params_open: Option<ModuleKind>,
    help_open: Option<ModuleKind>,
}

impl ModulesPanel {
    /// Every module at its defaults; the planner "global-local" if there is
    /// one, else the first; the first simulator and view.
    pub fn new(registry: &Registry) -> Self {
        let planner_params = registry
            .planners()
            .iter()
            .map(|p| ParamEditor::new(p.parameters()))
            .collect();
        let simulator_params = registry
            .simulators()
            .iter()
            .map(|s| ParamEditor::new(s.parameters.clone()))
            .collect();
        let view_params = registry
            .views()
            .iter()
            .map(|v| ParamEditor::new(v.parameters()))
            .collect();
        let planner_idx = registry
            .planners()
            .iter()
            .position(|p| p.name() == "global-local")
            .unwrap_or(0);
        Self {
            planner_idx,
            simulator_idx: 0,
            view_idx: 0,
            planner_params,
            simulator_params,
            view_params,
            params_open: None,
            help_open: None,
        }
    }

    /// The selected planner's parameter editor.
    pub fn planner_params_mut(&mut self) -> &mut ParamEditor {
        &mut self.planner_params[self.planner_idx]
    }

    /// The selected planner's parameter values, or each field's error.
    pub fn planner_values(&self) -> Result<ParamValues, Vec<String>> {
        self.planner_params[self.planner_idx]
            .values()
            .map_err(|e| e.into_iter().map(|e| e.message).collect())
    }

    /// The selected simulator with its parameters.
    pub fn simulator(&self, registry: &Registry) -> Result<Box<dyn Simulator>, Vec<String>> {
        let info = registry.simulators()[self.simulator_idx];
        let values = self.simulator_params[self.simulator_idx]
            .values()
            .map_err(|e| e.into_iter().map(|e| e.message).collect::<Vec<_>>())?;
        registry
            .simulator(&info.name, &values)
            .map_err(|e| e.into_iter().map(|e| e.message).collect())
    }

    /// Selects a view by name; `false` if there is none.
    pub fn select_view(&mut self, registry: &Registry, name: &str) -> bool {
        match registry.views().iter().position(|v| v.name() == name) {
            Some(i) => {
                self.view_idx = i;
                true
            }
            None => false,
        }
    }

    /// The three drop-downs with their buttons.
    pub fn ui(&mut self, ui: &mut egui::Ui, registry: &Registry, actions: &mut Vec<Action>) {
        egui::Grid::new("modules").num_columns(4).show(ui, |ui| {
            let planners: Vec<String> = registry
                .planners()
                .iter()
                .map(|p| p.name().to_string())
                .collect();
            let label = ui.label("Planner");
            let changed = combo(ui, label.id, "planner", &planners, &mut self.planner_idx);
            if changed {
                self.params_open = self.params_open.filter(|k| *k != ModuleKind::Planner);
            }
            self.module_buttons(ui, ModuleKind::Planner);
            ui.end_row();

            let sims: Vec<String> = registry
                .simulators()
                .iter()
                .map(|s| s.name.clone())
                .collect();
            let label = ui.label("Simulator");
            if combo(ui, label.id, "simulator", &sims, &mut self.simulator_idx) {
                actions.push(Action::SimulatorChanged);
            }
            self.module_buttons(ui, ModuleKind::Simulator);
            ui.end_row();

            let views: Vec<String> = registry
                .views()
                .iter()
                .map(|v| v.name().to_string())
                .collect();
            let label = ui.label("View");
            if combo(ui, label.id, "view", &views, &mut self.view_idx) {
                actions.push(Action::ViewChanged);
            }
            self.module_buttons(ui, ModuleKind::View);
            ui.end_row();
        });
    }

    fn module_buttons(&mut self, ui: &mut egui::Ui, kind: ModuleKind) {
        if ui
            .small_button(HELP)
            .on_hover_text("What this module does")
            .clicked()
        {
            self.help_open = if self.help_open == Some(kind) {
                None
            } else {
                Some(kind)
            };
        }
        if gear_button(ui).on_hover_text("Parameters").clicked() {
            self.params_open = if self.params_open == Some(kind) {
                None
            } else {
                Some(kind)
            };
        }
    }

    fn name_and_description(&self, registry: &Registry, kind: ModuleKind) -> (String, String) {
        match kind {
            ModuleKind::Planner => {
                let p = &registry.planners()[self.planner_idx];
                (p.name().to_string(), p.description().to_string())
            }
            ModuleKind::Simulator => {
                let s = registry.simulators()[self.simulator_idx];
                (s.name.clone(), s.description.clone())
            }
            ModuleKind::View => {
                let v = &registry.views()[self.view_idx];
                (v.name().to_string(), v.description().to_string())
            }
        }
    }

    /// The help and parameter windows, when open.
    pub fn windows_ui(
        &mut self,
        ctx: &egui::Context,
        registry: &Registry,
        actions: &mut Vec<Action>,
    ) {
        if let Some(kind) = self.help_open {
            let (name, description) = self.name_and_description(registry, kind);
            let mut open = true;
            egui::Window::new(format!("{name}: help"))
                .id(egui::Id::unique(("help", kind as u8)))
                .open(&mut open)
                .default_width(360.0)
                .show(ctx, |ui| {
                    ui.add(egui::Label::new(description).wrap());
                });
            if !open {
                self.help_open = None;
            }
        }
        if let Some(kind) = self.params_open {
            let (name, _) = self.name_and_description(registry, kind);
            let editor = match kind {
                ModuleKind::Planner => &mut self.planner_params[self.planner_idx],
                ModuleKind::Simulator => &mut self.simulator_params[self.simulator_idx],
                ModuleKind::View => &mut self.view_params[self.view_idx],
            };
            let mut open = true;
            let mut edited = false;
            egui::Window::new(format!("{name}: parameters"))
                .id(egui::Id::unique(("params", kind as u8)))
                .open(&mut open)
                .auto_sized()
                .show(ctx, |ui| {
                    let before = editor.texts.clone();
                    editor.ui(ui);
                    edited = editor.texts != before;
                    let n = editor.field_errors().iter().flatten().count();
                    if n > 0 {
                        ui.colored_label(
                            ui.visuals().error_fg_color,
                            format!("{n} invalid: Start is refused until fixed"),
                        );
                    }
                });
            if !open {
                self.params_open = None;
            }
            if edited && kind == ModuleKind::Simulator {
                actions.push(Action::SimulatorChanged);
            }
        }
    }
}

/// A small button with a painted gear (no font has to hold the glyph).
fn gear_button(ui: &mut egui::Ui) -> egui::Response {
    let h = ui.spacing().interact_size.y.min(18.0);
    let (rect, response) = ui.allocate_exact_size(egui::vec2(h + 4.0, h), egui::Sense::click());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, ui.is_enabled(), GEAR));
    if ui.is_rect_visible(rect) {
        let visuals = ui.style().interact(&response);
        ui.painter().rect(
            rect,
            visuals.corner_radius,
            visuals.weak_bg_fill,
            visuals.bg_stroke,
            egui::StrokeKind::Inside,
        );
        let c = rect.center();
        let r = h * 0.26;
        let stroke = egui::Stroke::new(2.0, visuals.fg_stroke.color);
        for k in 0..8 {
            let a = k as f32 * std::f32::consts::TAU / 8.0;
            let d = egui::vec2(a.cos(), a.sin());
            ui.painter()
                .line_segment([c + d * r, c + d * (r * 1.65)], stroke);
        }
        ui.painter().circle_stroke(c, r, stroke);
        ui.painter()
            .circle_filled(c, r * 0.35, visuals.fg_stroke.color);
    }
    response
}

fn combo(ui: &mut egui::Ui, label: egui::Id, id: &str, names: &[String], idx: &mut usize) -> bool {
    let before = *idx;
    egui::ComboBox::from_id_salt(id)
        .width(150.0)
        .selected_text(names.get(*idx).cloned().unwrap_or_default())
        .show_ui(ui, |ui| {
            for (i, n) in names.iter().enumerate() {
                ui.selectable_value(idx, i, n);
            }
        })
        .response
        .labelled_by(label);
    *idx != before
}
