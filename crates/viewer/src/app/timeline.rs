//! The timeline under the view: play, pause, rewind, speed and the time
//! slider over the shown plan's clock; what the plan is; the state and
//! actuators at the clock's time. It keeps no state of its own (the clock
//! is shared: the views and plots read it too).

use super::Action;
use super::shared::ShownState;
use crate::playback::{Playback, ShownPlan};
use crate::table::value_columns;
use eframe::egui;
use quadplan_core::Problem;

/// Draws the timeline of `shown`'s plan (a hint when there is none).
pub fn ui(ui: &mut egui::Ui, shown: &mut ShownState, problem: &Problem, actions: &mut Vec<Action>) {
    let Some(plan) = &shown.plan else {
        ui.label("No plan yet: press Start, or open a plan.");
        return;
    };
    let duration = plan.duration_secs();
    let playback = &mut shown.playback;
    if controls_row(ui, playback, duration) {
        actions.push(Action::OpenTable(plan.label.clone(), plan.samples.clone()));
    }
    ui.horizontal(|ui| {
        let mut t = playback.time_secs;
        let name = ui.label("time");
        ui.spacing_mut().slider_width = (ui.available_width() - 12.0).max(120.0);
        let slider = ui
            .add(egui::Slider::new(&mut t, 0.0..=duration.max(1e-9)).show_value(false))
            .labelled_by(name.id)
            .on_hover_text("Drag to scrub through the plan");
        if slider.changed() {
            playback.seek(t, duration);
        }
    });
    let mut facts = vec![
        format!("showing {}", plan.label),
        format!("{} segments", plan.plan.segments.len()),
        format!("{duration:.3} s"),
    ];
    if !plan.segment_ends.is_empty() {
        let v = quadplan_core::check::violations(problem, &plan.plan, &plan.segment_ends);
        facts.push(format!("max gap {:.2e}", v.max()));
    }
    if let Some(e) = &plan.error {
        facts.push(e.clone());
    }
    ui.label(egui::RichText::new(facts.join(" · ")).small());
    now_grid(ui, plan, playback.time_secs);
}

/// Play/Pause, Rewind, the times, the speed, Table; whether Table was
/// clicked.
fn controls_row(ui: &mut egui::Ui, playback: &mut Playback, duration: f64) -> bool {
    let mut open_table = false;
    ui.horizontal(|ui| {
        let label = if playback.playing {
            "Pause"
        } else {
            "Play plan"
        };
        if ui.button(label).clicked() {
            if playback.playing {
                playback.playing = false;
            } else if playback.time_secs >= duration {
                playback.play_from_start();
            } else {
                playback.playing = true;
            }
        }
        if ui
            .button("Rewind")
            .on_hover_text("Back to the start")
            .clicked()
        {
            playback.seek(0.0, duration);
        }
        ui.label(
            egui::RichText::new(format!(
                "elapsed {:.2} s · remaining {:.2} s",
                playback.time_secs,
                (duration - playback.time_secs).max(0.0)
            ))
            .monospace(),
        );
        let speed = ui.label("speed");
        egui::ComboBox::from_id_salt("speed")
            .width(60.0)
            .selected_text(format!("{}×", playback.speed))
            .show_ui(ui, |ui| {
                for s in [0.1, 0.25, 0.5, 1.0, 2.0, 4.0] {
                    ui.selectable_value(&mut playback.speed, s, format!("{s}×"));
                }
            })
            .response
            .labelled_by(speed.id);
        if ui
            .button("Table")
            .on_hover_text("Open this plan as a table")
            .clicked()
        {
            open_table = true;
        }
    });
    open_table
}

/// The state and actuators at `time_secs`, one labelled column each.
fn now_grid(ui: &mut egui::Ui, plan: &ShownPlan, time_secs: f64) {
    let Some(s) = plan.sample_at(time_secs) else {
        return;
    };
    let values: Vec<f64> = s
        .state
        .to_array()
        .iter()
        .chain(&s.actuators.0)
        .copied()
        .collect();
    egui::Grid::new("now")
        .num_columns(16)
        .spacing([10.0, 2.0])
        .show(ui, |ui| {
            ui.label(egui::RichText::new(format!("segment {}", s.segment + 1)).small());
            for name in value_columns() {
                ui.label(egui::RichText::new(name).small().strong());
            }
            ui.end_row();
            ui.label("");
            for v in values {
                ui.label(egui::RichText::new(format!("{v:+.3}")).monospace().small());
            }
            ui.end_row();
        });
}
