//! The start-and-goal tab: both states as rows of drag values, and what
//! is wrong with the problem. It keeps no state of its own.

use super::shared::ProblemDoc;
use eframe::egui;
use quadplan_core::State;

/// Draws the tab; whether the start or goal changed.
pub fn ui(ui: &mut egui::Ui, doc: &mut ProblemDoc) -> bool {
    let mut changed = false;
    egui::ScrollArea::vertical().show(ui, |ui| {
        for (title, which) in [("Start state", 0), ("Goal state", 1)] {
            ui.label(egui::RichText::new(title).strong());
            let state = if which == 0 {
                &mut doc.problem.start
            } else {
                &mut doc.problem.goal
            };
            changed |= state_editor(ui, title, state);
            ui.add_space(6.0);
        }
        for e in &doc.errors {
            ui.colored_label(ui.visuals().error_fg_color, e.to_string());
        }
    });
    changed
}

/// Rows of a state: position, attitude (shown in degrees), body velocity,
/// body rates. Returns whether a value changed.
fn state_editor(ui: &mut egui::Ui, id: &str, s: &mut State) -> bool {
    let mut changed = false;
    egui::Grid::new(("state", id))
        .num_columns(4)
        .show(ui, |ui| {
            let rows: [(&str, &str, [&str; 3]); 4] = [
                ("position", "m", ["x", "y", "z"]),
                ("attitude", "°", ["roll", "pitch", "yaw"]),
                ("velocity (body)", "m/s", ["u", "v", "w"]),
                ("rates (body)", "rad/s", ["p", "q", "r"]),
            ];
            for (row, (name, unit, parts)) in rows.iter().enumerate() {
                ui.label(*name);
                let v = match row {
                    0 => &mut s.pos_in_world,
                    1 => &mut s.rotation,
                    2 => &mut s.vel_in_body,
                    _ => &mut s.ang_vel_in_body,
                };
                for k in 0..3 {
                    if row == 1 {
                        let mut deg = v[k].to_degrees();
                        let r = ui.add(
                            egui::DragValue::new(&mut deg)
                                .speed(0.5)
                                .max_decimals(3)
                                .prefix(format!("{} ", parts[k]))
                                .suffix(*unit),
                        );
                        if r.changed() {
                            v[k] = deg.to_radians();
                            changed = true;
                        }
                    } else {
                        changed |= ui
                            .add(
                                egui::DragValue::new(&mut v[k])
                                    .speed(0.01)
                                    .max_decimals(4)
                                    .prefix(format!("{} ", parts[k]))
                                    .suffix(format!(" {unit}")),
                            )
                            .changed();
                    }
                }
                ui.end_row();
            }
        });
    changed
}
