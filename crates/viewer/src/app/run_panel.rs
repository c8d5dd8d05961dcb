//! The run row: Start (refused, with every reason, while the problem or a
//! parameter is invalid), Stop, the time limit the next run is handed, and
//! how the run goes or went. It keeps no state of its own: the run is
//! shared ([`super::shared::RunState`]).

use super::Action;
use super::shared::RunState;
use crate::worker::PlannerRun;
use eframe::egui;

/// Label of the Start button.
pub const START: &str = "Start";
/// Label of the Stop button.
pub const STOP: &str = "Stop";
/// Label of the time limit.
pub const TIME_LIMIT: &str = "time limit";

/// Draws the row; `blockers` are the reasons Start is refused now.
pub fn ui(ui: &mut egui::Ui, run: &mut RunState, blockers: &[String], actions: &mut Vec<Action>) {
    ui.horizontal(|ui| {
        let running = run.worker.is_some();
        let label = ui.label(TIME_LIMIT);
        ui.add_enabled(
            !running,
            egui::DragValue::new(&mut run.time_limit_secs)
                .range(0.001..=1e6)
                .speed(0.1)
                .suffix(" s"),
        )
        .labelled_by(label.id)
        .on_hover_text("Wall-clock limit of the next run; Stop ends it sooner.");
        let start = ui.add_enabled(!running && blockers.is_empty(), egui::Button::new(START));
        let start = if blockers.is_empty() {
            start
        } else {
            start.on_disabled_hover_text(blockers.join("\n"))
        };
        if start.clicked() {
            actions.push(Action::Start);
        }
        let cancelling = run.worker.as_ref().is_some_and(PlannerRun::is_cancelling);
        if ui
            .add_enabled(running && !cancelling, egui::Button::new(STOP))
            .clicked()
        {
            actions.push(Action::Stop);
        }
        if let Some(worker) = &run.worker {
            ui.spinner();
            let what = if cancelling { "stopping" } else { "planning" };
            ui.label(format!("{what}… {:.1} s", worker.elapsed_secs()));
        } else if let Some(s) = &run.status {
            ui.label(s);
        }
    });
    if !blockers.is_empty() {
        ui.colored_label(
            ui.visuals().error_fg_color,
            format!("Start refused: {}", blockers.join("; ")),
        );
    }
}
