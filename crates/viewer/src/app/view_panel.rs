//! The view area: the selected view module draws into the layer cache,
//! then the 3D view (with its display choices: exploration, quadcopter
//! scale, collision body, speed colours) and the plot view show what it
//! emitted. [`ViewPanel`] owns the cache, the camera, the style and the
//! exploration lines.

use super::plot_panel::PlotPanel;
use super::shared::Shared;
use crate::canvas3d::LayerCache;
use crate::exploration::ExplorationLines;
use crate::view3d::Scene3dState;
use eframe::egui;
use quadplan_core::view::ViewInput;
use quadplan_core::{View, ViewStyle};
use std::sync::Arc;

/// Label of the exploration toggle of the 3D view.
pub const SHOW_EXPLORATION: &str = "Show exploration";
/// Quadcopter drawing scales offered (1 = true size).
pub const QUAD_SCALES: [f64; 4] = [1.0, 3.0, 5.0, 10.0];

/// What the view area keeps between frames. The GPU's exploration buffer
/// (`cache.extra_lines`) is written only when the steps it shows, their
/// epoch or the toggle change (`extra_key`); `explored` holds the lines of
/// the first `explored_upto.0` steps of epoch `explored_upto.1`.
pub(crate) struct ViewPanel {
    /// What the view emitted, by layer.
    pub cache: LayerCache,
    /// The 3D view's camera.
    pub scene3d: Scene3dState,
    /// Whether the 3D view's GPU resources are installed.
    wgpu: bool,
    /// How the quadcopter and the trajectory are drawn.
    pub style: ViewStyle,
    /// The exploration toggle.
    pub show_exploration: bool,
    explored: ExplorationLines,
    /// Steps applied to `explored`, and the steps' epoch they came from.
    explored_upto: (usize, u64),
    /// What the GPU's exploration buffer holds: (steps applied, epoch, shown).
    extra_key: Option<(usize, u64, bool)>,
    extra_version: u64,
    /// The plot view.
    pub plot: PlotPanel,
    /// Lines drawn over the 3D view this frame (the editor's selection).
    pub overlay: Vec<crate::canvas3d::LineInstance>,
    /// The ray under the last click in the 3D view, until taken.
    pub clicked: Option<(quadplan_core::math::Vec3, quadplan_core::math::Vec3)>,
}

impl ViewPanel {
    /// The camera framing `shared`'s problem; the quadcopter drawn ×3.
    pub fn new(shared: &Shared, wgpu: bool) -> Self {
        Self {
            cache: LayerCache::default(),
            scene3d: Scene3dState::framing(&shared.doc.problem.bounds),
            wgpu,
            style: ViewStyle {
                quad_scale: 3.0,
                ..ViewStyle::default()
            },
            show_exploration: false,
            explored: ExplorationLines::default(),
            explored_upto: (0, 0),
            extra_key: None,
            extra_version: 0,
            plot: PlotPanel::new(),
            overlay: Vec::new(),
            clicked: None,
        }
    }

    /// Changes how the 3D view draws the quadcopter and the trajectory.
    pub fn set_style(&mut self, style: ViewStyle) {
        if style != self.style {
            self.style = style;
            self.cache.invalidate();
        }
    }

    /// Draws view `view_idx` of the registry over the shown plan; the
    /// exploration shows the steps up to `sequence_step` (all without one).
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        shared: &mut Shared,
        view_idx: usize,
        sequence_step: Option<usize>,
    ) {
        let Some(view) = shared.registry.views().get(view_idx).cloned() else {
            return;
        };
        self.draw(view.as_ref(), shared, view_idx);
        self.update_exploration(shared, sequence_step);
        let has_series = self.cache.series().next().is_some();
        let has_3d = self.cache.has_3d();
        if has_3d {
            self.display_ui(ui, shared);
        }
        if has_3d && has_series {
            let h = ui.available_height() * 0.5;
            ui.allocate_ui(egui::vec2(ui.available_width(), h), |ui| {
                let click = self.scene3d.ui(ui, &self.cache, self.wgpu, &self.overlay);
                self.clicked = click.or(self.clicked);
            });
            self.plot.ui(ui, &self.cache, shared);
        } else if has_series {
            self.plot.ui(ui, &self.cache, shared);
        } else {
            let click = self.scene3d.ui(ui, &self.cache, self.wgpu, &self.overlay);
            self.clicked = click.or(self.clicked);
        }
    }

    /// Lets `view` draw the problem and the shown plan into the cache.
    fn draw(&mut self, view: &dyn View, shared: &Shared, view_idx: usize) {
        let (samples, ends, plan) = match &shared.shown.plan {
            Some(s) => (
                s.samples.as_slice(),
                s.segment_ends.as_slice(),
                Some(&s.plan),
            ),
            None => (&[][..], &[][..], None),
        };
        let input = ViewInput {
            problem: &shared.doc.problem,
            plan,
            samples,
            segment_ends: ends,
            time_secs: shared.shown.playback.time_secs,
            style: self.style,
        };
        let keys = [
            (shared.doc.rev, view_idx as u64),
            (shared.doc.rev, shared.shown.rev),
        ];
        view.draw(&input, &mut self.cache.begin(keys));
    }

    /// Keeps the GPU's exploration lines in step with the steps shown: all
    /// of them, or those up to the step a sequence shows. Written only
    /// when that changes.
    fn update_exploration(&mut self, shared: &Shared, sequence_step: Option<usize>) {
        let steps = &shared.run.steps;
        let epoch = shared.run.epoch;
        let upto = match sequence_step {
            Some(i) => i + 1,
            None => steps.len(),
        }
        .min(steps.len());
        let key = (upto, epoch, self.show_exploration);
        if self.extra_key == Some(key) {
            return;
        }
        self.extra_key = Some(key);
        self.extra_version += 1;
        if !self.show_exploration {
            self.cache
                .set_extra_lines(Arc::new(Vec::new()), self.extra_version);
            return;
        }
        let (done, explored_epoch) = self.explored_upto;
        if explored_epoch != epoch || upto < done {
            self.explored = ExplorationLines::from_steps(&steps[..upto]);
        } else {
            for e in &steps[done..upto] {
                if let Some(x) = &e.exploration {
                    self.explored.apply(x);
                }
            }
        }
        self.explored_upto = (upto, epoch);
        self.cache
            .set_extra_lines(self.explored.instances(), self.extra_version);
    }

    /// What the 3D view draws, in words: the quadcopter's scale and the
    /// meaning of the colours.
    fn display_notes(&self, shared: &Shared) -> String {
        let mut notes = vec![if self.style.quad_scale == 1.0 {
            "quadcopter at true size".to_string()
        } else {
            format!(
                "quadcopter drawn ×{} (true size: arm {:.2} m)",
                self.style.quad_scale, shared.doc.problem.quadrotor.arm_length
            )
        }];
        notes.push("rotors white at hover, blue below, red above".into());
        if !shared.doc.problem.scene.moving().is_empty() {
            notes.push(
                "moving obstacles (purple) where they are at the timeline's time, their paths faint"
                    .into(),
            );
        }
        if self.style.collision_body {
            notes.push("collision body (yellow) at true size".into());
        }
        if self.style.speed_colours {
            notes.push("trajectory blue (slow) to red (fast)".into());
        }
        if self.show_exploration {
            notes.push(format!(
                "exploration: {} lines (pool grey, path yellow, trees teal)",
                self.cache.extra_lines.len()
            ));
        }
        notes.join(" · ")
    }

    /// The 3D view's display choices: exploration, quadcopter scale,
    /// collision body, speed colours, obstacle opacity.
    fn display_ui(&mut self, ui: &mut egui::Ui, shared: &Shared) {
        let mut style = self.style;
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.show_exploration, SHOW_EXPLORATION)
                .on_hover_text(
                    "Draw the generated segments (faint), the graph's chosen path (yellow) and the trees of rrt, sst and rrt+sqp (teal), growing as the planner runs",
                );
            let label = ui.label("Quadcopter");
            egui::ComboBox::from_id_salt("quad-scale")
                .width(90.0)
                .selected_text(scale_name(style.quad_scale))
                .show_ui(ui, |ui| {
                    for k in QUAD_SCALES {
                        ui.selectable_value(&mut style.quad_scale, k, scale_name(k));
                    }
                })
                .response
                .labelled_by(label.id);
            ui.checkbox(&mut style.collision_body, "Collision body");
            ui.checkbox(&mut style.speed_colours, "Colour by speed");
            let label = ui.label("Obstacle opacity");
            ui.add(egui::Slider::new(&mut style.obstacle_opacity, 0.1..=1.0).fixed_decimals(1))
                .labelled_by(label.id)
                .on_hover_text("Opacity of the obstacles: below 1 they are translucent and a plan inside or behind them shows");
        });
        ui.label(
            egui::RichText::new(self.display_notes(shared))
                .small()
                .weak(),
        );
        self.set_style(style);
    }
}

fn scale_name(k: f64) -> String {
    if k == 1.0 {
        "true size".to_string()
    } else {
        format!("×{k}")
    }
}
