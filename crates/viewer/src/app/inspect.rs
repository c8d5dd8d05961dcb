//! What tests and scripts look at and set on [`QuadplanApp`]: each a
//! plain read of (or a one-line change to) the panel or shared state that
//! holds it.

use super::{Discarding, PlotTab, QuadplanApp, StepSequence, Tab, TableWindow};
use crate::params_ui::ParamEditor;
use crate::playback::{Playback, ShownPlan};
use crate::view3d::Scene3dState;
use quadplan_core::{Problem, StepEvent, ViewStyle};
use std::path::Path;

impl QuadplanApp {
    /// The problem being edited.
    pub fn problem(&self) -> &Problem {
        &self.shared.doc.problem
    }

    /// The problem file, if the problem came from one.
    pub fn problem_path(&self) -> Option<&Path> {
        self.shared.doc.path.as_deref()
    }

    /// Whether the problem has unsaved edits.
    pub fn is_dirty(&self) -> bool {
        self.shared.doc.dirty
    }

    /// The steps the planner reported so far.
    pub fn steps(&self) -> &[StepEvent] {
        &self.shared.run.steps
    }

    /// Whether the planner is running.
    pub fn is_running(&self) -> bool {
        self.shared.run.worker.is_some()
    }

    /// How the last run ended, if one did.
    pub fn run_status(&self) -> Option<&str> {
        self.shared.run.status.as_deref()
    }

    /// The plan shown in the view, if any.
    pub fn shown(&self) -> Option<&ShownPlan> {
        self.shared.shown.plan.as_ref()
    }

    /// The playback clock.
    pub fn playback(&self) -> &Playback {
        &self.shared.shown.playback
    }

    /// The open plan tables.
    pub fn tables(&self) -> impl Iterator<Item = &TableWindow> {
        self.tables.open_tables()
    }

    /// The message shown under the file buttons (text, is an error).
    pub fn message(&self) -> Option<(&str, bool)> {
        self.shared.message.as_ref().map(|(m, e)| (m.as_str(), *e))
    }

    /// The unsaved-edits question waiting for an answer, if any.
    pub fn confirming(&self) -> Option<&Discarding> {
        self.files.confirm.as_ref()
    }

    /// The time limit the next run is handed, s.
    pub fn time_limit_secs(&self) -> f64 {
        self.shared.run.time_limit_secs
    }

    /// Sets the time limit the next run is handed, s (as the run row's
    /// field does).
    pub fn set_time_limit_secs(&mut self, secs: f64) {
        self.shared.run.time_limit_secs = secs;
    }

    /// The parameter editor of the selected planner.
    pub fn planner_params_mut(&mut self) -> &mut ParamEditor {
        self.modules.planner_params_mut()
    }

    /// The 3D view's camera state.
    pub fn scene3d(&self) -> &Scene3dState {
        &self.view.scene3d
    }

    /// Selects a view by registry name; `false` if there is none.
    pub fn select_view(&mut self, name: &str) -> bool {
        let found = self.modules.select_view(&self.shared.registry, name);
        if found {
            self.view.cache.invalidate();
        }
        found
    }

    /// Selects a tab.
    pub fn select_tab(&mut self, tab: Tab) {
        self.tab = tab;
    }

    /// The tab shown in the left panel.
    pub fn tab(&self) -> Tab {
        self.tab
    }

    /// How the 3D view draws the quadcopter and the trajectory.
    pub fn style(&self) -> &ViewStyle {
        &self.view.style
    }

    /// Changes how the 3D view draws the quadcopter and the trajectory.
    pub fn set_style(&mut self, style: ViewStyle) {
        self.view.set_style(style);
    }

    /// Whether the 3D view shows what the planner explored.
    pub fn shows_exploration(&self) -> bool {
        self.view.show_exploration
    }

    /// The explored lines the 3D view holds now (what the GPU buffer was
    /// last written with), in lines; 0 while the toggle is off.
    pub fn exploration_line_count(&self) -> usize {
        self.view.cache.extra_lines.len()
    }

    /// The step whose plan is shown (or, in a sequence, the step shown),
    /// if the plan came from a step.
    pub fn shown_step(&self) -> Option<usize> {
        self.steps.sequence_step().or(self.shared.shown.step)
    }

    /// The step sequence playing, if any.
    pub fn sequence(&self) -> Option<&StepSequence> {
        self.steps.sequence.as_ref()
    }

    /// Whether the follow checkbox is ticked.
    pub fn follows_latest(&self) -> bool {
        self.steps.follow_latest
    }

    /// What the plot view shows.
    pub fn plot_tab(&self) -> PlotTab {
        self.view.plot.tab
    }

    /// What the view drew in the last frame, by layer: the 3D geometry
    /// (the moving obstacles where they were then among the moment
    /// layer's triangles) and the plots' series.
    pub fn drawn_layers(&self) -> &crate::canvas3d::LayerCache {
        &self.view.cache
    }

    /// Where the last frame drew each state plot (its data area, legend
    /// entries and y ticks; a hidden plot has no area).
    pub fn drawn_plots(&self) -> &[crate::series_plots::DrawnPlot] {
        &self.view.plot.series.drawn
    }
}
