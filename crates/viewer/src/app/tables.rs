//! Plan tables: each a window of a plan's samples, grouped by segment, one
//! row every chosen interval, exportable as CSV. [`TablesPanel`] owns the
//! open windows.

use super::Action;
use crate::files::FileRequest;
use crate::table::{SegmentRows, plan_rows, to_csv, value_columns};
use eframe::egui;
use quadplan_core::PlanSample;
use std::path::Path;

/// A plan open as a table.
pub struct TableWindow {
    id: u64,
    title: String,
    samples: Vec<PlanSample>,
    step_secs: f64,
    groups: Vec<SegmentRows>,
    open: bool,
    message: Option<String>,
}

impl TableWindow {
    fn new(id: u64, title: String, samples: Vec<PlanSample>) -> Self {
        let step_secs = 0.05;
        let groups = plan_rows(&samples, step_secs);
        Self {
            id,
            title,
            samples,
            step_secs,
            groups,
            open: true,
            message: None,
        }
    }

    /// The rows, grouped by segment.
    pub fn groups(&self) -> &[SegmentRows] {
        &self.groups
    }

    /// The window's title.
    pub fn title(&self) -> &str {
        &self.title
    }
}

/// The open tables. Ids are unique for the app's life (window ids and
/// the CSV export's target are keyed by them); closed tables are dropped.
pub(crate) struct TablesPanel {
    tables: Vec<TableWindow>,
    next_id: u64,
    /// The table a CSV export was asked for.
    export_target: Option<u64>,
}

impl TablesPanel {
    /// No table.
    pub fn new() -> Self {
        Self {
            tables: Vec::new(),
            next_id: 1,
            export_target: None,
        }
    }

    /// The open tables.
    pub fn open_tables(&self) -> impl Iterator<Item = &TableWindow> {
        self.tables.iter().filter(|t| t.open)
    }

    /// Opens a table of `samples`.
    pub fn open(&mut self, title: String, samples: Vec<PlanSample>) {
        let id = self.next_id;
        self.next_id += 1;
        self.tables.push(TableWindow::new(id, title, samples));
    }

    /// Writes the table an export was asked for to `path`; its message
    /// says how that went.
    pub fn export_to(&mut self, path: &Path) {
        let target = self.export_target.take();
        if let Some(t) = self.tables.iter_mut().find(|t| Some(t.id) == target) {
            t.message = Some(match std::fs::write(path, to_csv(&t.groups)) {
                Ok(()) => format!("Exported {}", path.display()),
                Err(e) => format!("{}: cannot write: {e}", path.display()),
            });
        }
    }

    /// The windows; Escape closes the one opened last unless `keys_taken`
    /// (a modal has the keyboard).
    pub fn windows_ui(&mut self, ctx: &egui::Context, keys_taken: bool, actions: &mut Vec<Action>) {
        let mut export = None;
        if !keys_taken
            && ctx.input(|i| i.key_pressed(egui::Key::Escape))
            && let Some(t) = self.tables.iter_mut().rev().find(|t| t.open)
        {
            t.open = false;
        }
        for t in &mut self.tables {
            if !t.open {
                continue;
            }
            let mut open = true;
            egui::Window::new(format!("Plan table: {}", t.title))
                .id(egui::Id::unique(("table", t.id)))
                .default_pos([
                    450.0 + 20.0 * (t.id % 5) as f32,
                    60.0 + 20.0 * (t.id % 5) as f32,
                ])
                .open(&mut open)
                .default_size([900.0, 420.0])
                .show(ctx, |ui| table_ui(ui, t, &mut export));
            t.open = open;
        }
        self.tables.retain(|t| t.open);
        if let Some(id) = export {
            self.export_target = Some(id);
            actions.push(Action::Dialog(FileRequest::ExportCsv));
        }
    }
}

fn table_ui(ui: &mut egui::Ui, t: &mut TableWindow, export: &mut Option<u64>) {
    ui.horizontal(|ui| {
        ui.label("One row every");
        if ui
            .add(
                egui::DragValue::new(&mut t.step_secs)
                    .range(0.0..=10.0)
                    .speed(0.005)
                    .suffix(" s"),
            )
            .changed()
        {
            t.groups = plan_rows(&t.samples, t.step_secs);
        }
        let rows: usize = t.groups.iter().map(|g| g.rows.len()).sum();
        ui.label(format!("{rows} rows in {} segments", t.groups.len()));
        if ui.button("Export CSV…").clicked() {
            *export = Some(t.id);
        }
        if let Some(m) = &t.message {
            ui.label(m);
        }
    });
    let columns = value_columns();
    egui::ScrollArea::both()
        .auto_shrink([false, false])
        .show(ui, |ui| {
            for g in &t.groups {
                let (t0, t1) = (
                    g.rows.first().map_or(0.0, |s| s.time_secs),
                    g.rows.last().map_or(0.0, |s| s.time_secs),
                );
                let d = g.rows.first().map(|s| s.actuators.0).unwrap_or_default();
                egui::CollapsingHeader::new(format!(
                    "Segment {}: {t0:.3} to {t1:.3} s, d = [{:.4}, {:.4}, {:.4}, {:.4}]",
                    g.segment + 1,
                    d[0],
                    d[1],
                    d[2],
                    d[3]
                ))
                .id_salt(("segment", g.segment))
                .default_open(true)
                .show(ui, |ui| {
                    egui::Grid::new(("rows", t.id, g.segment))
                        .striped(true)
                        .show(ui, |ui| {
                            ui.label(egui::RichText::new("t (s)").strong());
                            for c in &columns {
                                ui.label(egui::RichText::new(*c).strong());
                            }
                            ui.end_row();
                            for s in &g.rows {
                                ui.label(
                                    egui::RichText::new(format!("{:.3}", s.time_secs)).monospace(),
                                );
                                for v in s.state.to_array().iter().chain(&s.actuators.0) {
                                    ui.label(egui::RichText::new(format!("{v:+.4}")).monospace());
                                }
                                ui.end_row();
                            }
                        });
                });
            }
        });
}
