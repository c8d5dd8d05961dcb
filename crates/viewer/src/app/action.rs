//! [`Action`]: what a panel asks of the app beyond its own state, and
//! [`QuadplanApp::route`], where each one goes. A panel pushes actions while
//! it draws; the app routes them right after that panel, before the next
//! one draws, so a click acts within the frame it happened in.

use super::{Discarding, QuadplanApp};
use crate::files::FileRequest;
use crate::sampling::OnArrival;
use eframe::egui;
use quadplan_core::PlanSample;
use std::path::PathBuf;

/// What a panel asks of the app: whatever reaches beyond the panel's own
/// state. Routed by [`QuadplanApp::route`] right after the panel draws.
pub(crate) enum Action {
    /// Do this, asking first if it would throw unsaved edits away.
    Discard(Discarding),
    /// Open a file dialog.
    Dialog(FileRequest),
    /// A file was chosen (typed, or the problem's own for Save).
    FileChosen(FileRequest, PathBuf),
    /// No scene file.
    ClearScene,
    /// The answer to the unsaved-edits question (discard?).
    AnswerConfirm(bool),
    /// The simulator or its parameters changed: re-simulate the shown plan.
    SimulatorChanged,
    /// Another view was chosen.
    ViewChanged,
    /// The problem was edited in a tab.
    ProblemEdited,
    /// Start the planner.
    Start,
    /// Stop the planner.
    Stop,
    /// Play every step in turn.
    PlayAllSteps,
    /// Stop the step sequence.
    StopSequence,
    /// Play step `i` (a local search: its iterations).
    PlayStep(usize),
    /// Open step `i`'s plan as a table.
    TableOfStep(usize),
    /// Show SQP iterate `i`, paused.
    ShowIterate(usize),
    /// Open these samples as a table.
    OpenTable(String, Vec<PlanSample>),
}

impl QuadplanApp {
    /// Carries out what the panels asked, in order.
    pub(super) fn route(&mut self, ctx: &egui::Context, actions: &mut Vec<Action>) {
        for action in std::mem::take(actions) {
            match action {
                Action::Discard(d) => self.discard_then(d),
                Action::Dialog(r) => self.files.open_dialog(r, &self.shared.doc),
                Action::FileChosen(r, path) => self.file_chosen(r, &path),
                Action::ClearScene => self.set_scene_file(None),
                Action::AnswerConfirm(discard) => self.answer_confirm(discard, ctx),
                Action::SimulatorChanged => self.problem_edited_quietly(),
                Action::ViewChanged => self.view.cache.invalidate(),
                Action::ProblemEdited => self.problem_edited(),
                Action::Start => {
                    if let Err(e) = self.start(ctx) {
                        self.shared.error(e.join("\n"));
                    }
                }
                Action::Stop => self.stop(),
                Action::PlayAllSteps => self.play_all_steps(),
                Action::StopSequence => self.steps.reset(),
                Action::PlayStep(i) => self.play_step(i),
                Action::TableOfStep(i) => self.show_step(i),
                Action::ShowIterate(i) => self.show_step_plan(i, OnArrival::PauseAt(0.0)),
                Action::OpenTable(title, samples) => self.tables.open(title, samples),
            }
        }
    }
}
