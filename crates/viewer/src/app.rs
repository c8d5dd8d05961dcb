//! [`QuadplanApp`]: one window; the left side holds the problem and the
//! controls, the right side belongs to the selected view module.

use crate::canvas3d::LayerCache;
use crate::demo::{DEMO_FILE_NAME, demo_problem};
use crate::exploration::ExplorationLines;
use crate::files::{Dialog, DialogResult, FileRequest};
use crate::params_ui::ParamEditor;
use crate::playback::{Playback, ShownPlan};
use crate::sampling::{OnArrival, PlanSampler, Purpose, Sampled};
use crate::table::{SegmentRows, plan_rows, to_csv, value_columns};
use crate::view3d::Scene3dState;
use crate::worker::{PlannerRun, WorkerMessage};
use eframe::egui;
use quadplan_core::problem::DEFAULT_BOUNDS_PADDING;
use quadplan_core::view::ViewInput;
use quadplan_core::{
    Bounds, Plan, PlanSample, Problem, Quadrotor, Registry, Simulator, State, StepEvent, StepKind,
    ViewStyle, load_problem,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Label of the Start button.
pub const START: &str = "Start";
/// Label of the Stop button.
pub const STOP: &str = "Stop";
/// Label of a step's Play button.
pub const PLAY: &str = "Play";
/// Label of a step's Show button.
pub const SHOW: &str = "Show";
/// Label of the "?" help buttons.
pub const HELP: &str = "?";
/// Accessible label of the gear (parameters) buttons; the button shows
/// a painted gear.
pub const GEAR: &str = "Parameters";
/// Label of the button that plays the whole search step by step.
pub const PLAY_ALL: &str = "Play all steps";
/// Label of the exploration toggle of the 3D view.
pub const SHOW_EXPLORATION: &str = "Show exploration";
/// Label of the "follow" checkbox of the steps tab.
pub const FOLLOW_LATEST: &str = "Show each new candidate as it arrives";
/// Label of the plot view's convergence tab.
pub const CONVERGENCE: &str = "Convergence";
/// Label of the plot view's state-and-actuators tab.
pub const STATE_PLOTS: &str = "State and actuators";
/// Quadcopter drawing scales offered (1 = true size).
pub const QUAD_SCALES: [f64; 4] = [1.0, 3.0, 5.0, 10.0];

/// How long "Play" shows each step of a sequence, s: an SQP iterate, any
/// other step.
pub const ITERATION_DWELL_SECS: f64 = 0.35;
/// See [`ITERATION_DWELL_SECS`].
pub const STEP_DWELL_SECS: f64 = 0.6;

/// Steps shown one after another ("Play" on a local search: its
/// iterations; "Play all steps": every step).
#[derive(Clone, Debug, PartialEq)]
pub struct StepSequence {
    /// Step indices, in order.
    pub steps: Vec<usize>,
    /// The one shown now.
    pub pos: usize,
    /// Time it has been shown, s.
    pub shown_secs: f64,
}

impl StepSequence {
    /// The step shown now.
    pub fn current(&self) -> Option<usize> {
        self.steps.get(self.pos).copied()
    }
}

/// What the plot view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotTab {
    /// The view's series: state variables and actuators against time.
    State,
    /// The run's convergence against the SQP iteration.
    Convergence,
}

/// A row of the steps tab: one step, or a local search with its SQP
/// iterations.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StepRow {
    /// A step that is not an SQP iteration.
    Step(usize),
    /// SQP iterations and the local search they belong to (`None` while it
    /// runs).
    LocalSearch {
        /// The `sqp_iteration` steps.
        iterations: Vec<usize>,
        /// The `local_search` step.
        local: Option<usize>,
    },
}

/// Groups `steps` into rows: each run of SQP iterations under the local
/// search event that follows it.
pub fn step_rows(steps: &[StepEvent]) -> Vec<StepRow> {
    let mut rows = Vec::new();
    let mut pending: Vec<usize> = Vec::new();
    for (i, e) in steps.iter().enumerate() {
        match e.kind {
            StepKind::SqpIteration => pending.push(i),
            StepKind::LocalSearch => rows.push(StepRow::LocalSearch {
                iterations: std::mem::take(&mut pending),
                local: Some(i),
            }),
            _ => {
                if !pending.is_empty() {
                    rows.push(StepRow::LocalSearch {
                        iterations: std::mem::take(&mut pending),
                        local: None,
                    });
                }
                rows.push(StepRow::Step(i));
            }
        }
    }
    if !pending.is_empty() {
        rows.push(StepRow::LocalSearch {
            iterations: pending,
            local: None,
        });
    }
    rows
}

/// The tabs of the left panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tab {
    /// Start and goal state.
    States,
    /// Physical properties of the quadrotor.
    Quadrotor,
    /// The planner's steps.
    Steps,
}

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

/// An action that would throw unsaved edits away, waiting for the user's
/// answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Discarding {
    /// Open this problem file.
    Open(PathBuf),
    /// Choose a problem file to open.
    OpenDialog,
    /// Go back to the demo problem.
    Demo,
    /// Close the app.
    Quit,
}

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

/// The desktop app.
pub struct QuadplanApp {
    registry: Registry,
    problem: Problem,
    problem_path: Option<PathBuf>,
    problem_rev: u64,
    dirty: bool,
    problem_errors: Vec<String>,
    planner_idx: usize,
    simulator_idx: usize,
    view_idx: usize,
    planner_params: Vec<ParamEditor>,
    simulator_params: Vec<ParamEditor>,
    view_params: Vec<ParamEditor>,
    params_open: Option<ModuleKind>,
    help_open: Option<ModuleKind>,
    tab: Tab,
    run: Option<PlannerRun>,
    steps: Vec<StepEvent>,
    run_status: Option<String>,
    follow_latest: bool,
    shown: Option<ShownPlan>,
    shown_rev: u64,
    shown_step: Option<usize>,
    /// Samples plans for display off the UI thread (`None`: the thread
    /// could not start; plans are then sampled in place).
    sampler: Option<PlanSampler>,
    /// The newest plan asked to be shown, still being sampled.
    pending_show: Option<u64>,
    /// Table windows whose samples are still being made.
    pending_tables: usize,
    /// How long a frame may wait for pending samples (zero: never).
    sample_wait: std::time::Duration,
    /// The problem as the sampler sees it, with the revision it was taken at.
    problem_snapshot: Option<(u64, Arc<Problem>)>,
    sampler_woken: bool,
    playback: Playback,
    tables: Vec<TableWindow>,
    next_table_id: u64,
    message: Option<(String, bool)>,
    cache: LayerCache,
    scene3d: Scene3dState,
    wgpu: bool,
    dialog: Option<Dialog>,
    csv_target: Option<u64>,
    typed_path: Option<(FileRequest, String)>,
    confirm: Option<Discarding>,
    allow_close: bool,
    show_result_at: Option<f64>,
    bench: Option<FrameBench>,
    style: ViewStyle,
    show_exploration: bool,
    explored: ExplorationLines,
    /// Steps applied to `explored`, and the steps' epoch they came from.
    explored_upto: (usize, u64),
    /// What the GPU's exploration buffer holds: (steps applied, epoch, shown).
    extra_key: Option<(usize, u64, bool)>,
    extra_version: u64,
    steps_epoch: u64,
    sequence: Option<StepSequence>,
    /// A step the user chose is playing: new candidates wait until it ends.
    follow_held: bool,
    plot_tab: PlotTab,
}

/// Frame-time measurement (`--bench-frames`): the camera orbits every
/// frame and the time between frames is recorded.
struct FrameBench {
    frames: usize,
    last: Option<std::time::Instant>,
    times_secs: Vec<f64>,
}

impl FrameBench {
    fn frame(&mut self) -> bool {
        let now = std::time::Instant::now();
        if let Some(last) = self.last {
            self.times_secs.push((now - last).as_secs_f64());
        }
        self.last = Some(now);
        self.times_secs.len() >= self.frames
    }

    fn report(&self, triangles: usize, lines: usize, size: egui::Vec2) -> String {
        let mut t = self.times_secs.clone();
        t.sort_by(f64::total_cmp);
        let mean = t.iter().sum::<f64>() / t.len().max(1) as f64;
        let median = t.get(t.len() / 2).copied().unwrap_or(0.0);
        format!(
            "frames {}, {triangles} triangles, {lines} exploration lines, {:.0}x{:.0} points: mean {:.1} ms, median {:.1} ms, max {:.1} ms",
            t.len(),
            size.x,
            size.y,
            mean * 1e3,
            median * 1e3,
            t.last().copied().unwrap_or(0.0) * 1e3
        )
    }
}

impl QuadplanApp {
    /// The app on the demo problem; installs the 3D view's GPU resources
    /// when eframe runs on wgpu.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let wgpu = match &cc.wgpu_render_state {
            Some(rs) => {
                crate::render3d::install(rs);
                true
            }
            None => false,
        };
        Self::with_problem(demo_problem(), wgpu)
    }

    /// The app on `problem`; `wgpu` says whether the 3D view's GPU
    /// resources were installed.
    pub fn with_problem(problem: Problem, wgpu: bool) -> Self {
        Self::with_registry(quadplan_builtin::builtin_registry(), problem, wgpu)
    }

    /// The app over `registry`'s modules: a third-party planner, simulator
    /// or view is added to the registry and appears in the drop-downs.
    /// Call [`crate::render3d::install`] first when `wgpu` is true.
    ///
    /// # Panics
    /// If `registry` lacks a planner, a simulator or a view.
    pub fn with_registry(registry: Registry, problem: Problem, wgpu: bool) -> Self {
        assert!(
            !registry.planners().is_empty()
                && !registry.simulators().is_empty()
                && !registry.views().is_empty(),
            "the app needs at least one planner, simulator and view"
        );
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
        let problem_errors = problem.validate();
        let scene3d = Scene3dState::framing(&problem.bounds);
        Self {
            registry,
            problem,
            problem_path: None,
            problem_rev: 1,
            dirty: false,
            problem_errors,
            planner_idx,
            simulator_idx: 0,
            view_idx: 0,
            planner_params,
            simulator_params,
            view_params,
            params_open: None,
            help_open: None,
            tab: Tab::States,
            run: None,
            steps: Vec::new(),
            run_status: None,
            follow_latest: true,
            shown: None,
            shown_rev: 1,
            shown_step: None,
            sampler: PlanSampler::new().ok(),
            pending_show: None,
            pending_tables: 0,
            sample_wait: std::time::Duration::ZERO,
            problem_snapshot: None,
            sampler_woken: false,
            playback: Playback::default(),
            tables: Vec::new(),
            next_table_id: 1,
            message: None,
            cache: LayerCache::default(),
            scene3d,
            wgpu,
            dialog: None,
            csv_target: None,
            typed_path: None,
            confirm: None,
            allow_close: false,
            show_result_at: None,
            bench: None,
            style: ViewStyle {
                quad_scale: 3.0,
                ..ViewStyle::default()
            },
            show_exploration: false,
            explored: ExplorationLines::default(),
            explored_upto: (0, 0),
            extra_key: None,
            extra_version: 0,
            steps_epoch: 0,
            sequence: None,
            follow_held: false,
            plot_tab: PlotTab::State,
        }
    }

    /// The app as the binary starts it.
    pub fn launch(cc: &eframe::CreationContext<'_>, options: &crate::LaunchOptions) -> Self {
        let mut app = Self::new(cc);
        if let Some(p) = &options.problem {
            app.load_problem_file(p);
        }
        app.show_result_at = options.show_result_at_secs;
        app.show_exploration = options.exploration;
        if let Some(path) = &options.steps {
            app.load_step_log(path);
        }
        if let Some(view) = &options.view
            && !app.select_view(view)
        {
            app.message = Some((format!("--view: no view named {view:?}"), true));
        }
        if options.convergence {
            app.select_view("plot");
            app.plot_tab = PlotTab::Convergence;
        }
        app.bench = options.bench_frames.map(|frames| FrameBench {
            frames,
            last: None,
            times_secs: Vec::with_capacity(frames),
        });
        if options.start
            && let Err(e) = app.start(&cc.egui_ctx)
        {
            app.message = Some((e.join("\n"), true));
        }
        app
    }

    // ---- what tests and scripts look at ----

    /// The problem being edited.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The problem file, if the problem came from one.
    pub fn problem_path(&self) -> Option<&Path> {
        self.problem_path.as_deref()
    }

    /// Whether the problem has unsaved edits.
    pub fn is_dirty(&self) -> bool {
        self.dirty
    }

    /// The steps the planner reported so far.
    pub fn steps(&self) -> &[StepEvent] {
        &self.steps
    }

    /// Whether the planner is running.
    pub fn is_running(&self) -> bool {
        self.run.is_some()
    }

    /// How the last run ended, if one did.
    pub fn run_status(&self) -> Option<&str> {
        self.run_status.as_deref()
    }

    /// The plan shown in the view, if any.
    pub fn shown(&self) -> Option<&ShownPlan> {
        self.shown.as_ref()
    }

    /// The playback clock.
    pub fn playback(&self) -> &Playback {
        &self.playback
    }

    /// The open plan tables.
    pub fn tables(&self) -> impl Iterator<Item = &TableWindow> {
        self.tables.iter().filter(|t| t.open)
    }

    /// The message shown under the file buttons (text, is an error).
    pub fn message(&self) -> Option<(&str, bool)> {
        self.message.as_ref().map(|(m, e)| (m.as_str(), *e))
    }

    /// The unsaved-edits question waiting for an answer, if any.
    pub fn confirming(&self) -> Option<&Discarding> {
        self.confirm.as_ref()
    }

    /// The parameter editor of the selected planner.
    pub fn planner_params_mut(&mut self) -> &mut ParamEditor {
        &mut self.planner_params[self.planner_idx]
    }

    /// The 3D view's camera state.
    pub fn scene3d(&self) -> &Scene3dState {
        &self.scene3d
    }

    /// Selects a view by registry name; `false` if there is none.
    pub fn select_view(&mut self, name: &str) -> bool {
        match self.registry.views().iter().position(|v| v.name() == name) {
            Some(i) => {
                self.view_idx = i;
                self.cache.invalidate();
                true
            }
            None => false,
        }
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
        &self.style
    }

    /// Changes how the 3D view draws the quadcopter and the trajectory.
    pub fn set_style(&mut self, style: ViewStyle) {
        if style != self.style {
            self.style = style;
            self.cache.invalidate();
        }
    }

    /// Whether the 3D view shows what the planner explored.
    pub fn shows_exploration(&self) -> bool {
        self.show_exploration
    }

    /// The explored lines the 3D view holds now (what the GPU buffer was
    /// last written with), in lines; 0 while the toggle is off.
    pub fn exploration_line_count(&self) -> usize {
        self.cache.extra_lines.len()
    }

    /// The step whose plan is shown (or, in a sequence, the step shown),
    /// if the plan came from a step.
    pub fn shown_step(&self) -> Option<usize> {
        self.sequence
            .as_ref()
            .and_then(StepSequence::current)
            .or(self.shown_step)
    }

    /// The step sequence playing, if any.
    pub fn sequence(&self) -> Option<&StepSequence> {
        self.sequence.as_ref()
    }

    /// Whether the follow checkbox is ticked.
    pub fn follows_latest(&self) -> bool {
        self.follow_latest
    }

    /// What the plot view shows.
    pub fn plot_tab(&self) -> PlotTab {
        self.plot_tab
    }

    /// Replaces the steps with those of a step log (`quadplan-cli plan
    /// --log`), as if the run had just happened; shows its last plan.
    pub fn load_step_log(&mut self, path: &Path) {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => {
                self.message = Some((format!("{}: cannot read: {e}", path.display()), true));
                return;
            }
        };
        let mut steps = Vec::new();
        for (n, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<StepEvent>(line) {
                Ok(e) => steps.push(e),
                Err(e) => {
                    self.message = Some((
                        format!("{}:{}: not a step event: {e}", path.display(), n + 1),
                        true,
                    ));
                    return;
                }
            }
        }
        self.stop();
        self.clear_steps();
        self.steps = steps;
        self.run_status = Some(format!(
            "{} steps from {}",
            self.steps.len(),
            path.display()
        ));
        self.tab = Tab::Steps;
        if let Some(i) = self.steps.iter().rposition(|e| e.plan.is_some()) {
            let plan = self.steps[i].plan.clone().expect("has a plan");
            self.show_plan(
                step_label(i, &self.steps[i]),
                plan,
                Some(i),
                OnArrival::Keep,
            );
        }
        self.message = Some((format!("Opened {}", path.display()), false));
    }

    fn clear_steps(&mut self) {
        self.steps.clear();
        self.steps_epoch += 1;
        self.sequence = None;
        self.follow_held = false;
    }

    // ---- problem ----

    /// Edits the problem as the tabs do: the view follows, the problem is
    /// validated again and marked as edited.
    pub fn edit_problem(&mut self, edit: impl FnOnce(&mut Problem)) {
        edit(&mut self.problem);
        self.problem_edited();
    }

    /// Opens a problem file, asking first when there are unsaved edits.
    pub fn open_problem_file(&mut self, path: &Path) {
        if self.dirty {
            self.confirm = Some(Discarding::Open(path.to_path_buf()));
        } else {
            self.load_problem_file(path);
        }
    }

    /// Loads a problem file now, throwing edits away. A file that cannot
    /// be read shows the same error the CLI prints, and the problem stays.
    pub fn load_problem_file(&mut self, path: &Path) {
        match load_problem(path) {
            Ok(p) => {
                self.set_problem(p, Some(path.to_path_buf()));
                self.message = Some((format!("Opened {}", path.display()), false));
            }
            Err(e) => self.message = Some((e.to_string(), true)),
        }
    }

    fn set_problem(&mut self, problem: Problem, path: Option<PathBuf>) {
        self.stop();
        self.problem = problem;
        self.problem_path = path;
        self.dirty = false;
        self.clear_steps();
        self.run_status = None;
        self.shown = None;
        self.shown_step = None;
        self.shown_rev += 1;
        // A plan of the old problem still being sampled is not shown.
        self.pending_show = None;
        self.playback = Playback::default();
        self.scene3d.reframe(&self.problem.bounds);
        self.bump_problem();
    }

    /// Call after any change to the problem: the view redraws it, the
    /// default bounds follow the start and goal, and it is validated again.
    fn problem_edited(&mut self) {
        self.dirty = true;
        if self.problem.source.bounds.is_none() {
            let p = &self.problem;
            let ends =
                Bounds::point(&p.start.pos_in_world).union(&Bounds::point(&p.goal.pos_in_world));
            self.problem.bounds = p
                .scene
                .bounds()
                .map_or(ends, |b| b.union(&ends))
                .padded(DEFAULT_BOUNDS_PADDING);
        }
        self.bump_problem();
        // The shown plan is sampled again against the edited problem; the
        // old samples stay in view until the new ones arrive.
        if let Some(s) = &self.shown {
            let (label, plan) = (s.label.clone(), s.plan.clone());
            let _ = self.request_show(label, plan, self.shown_step, OnArrival::Keep);
        }
    }

    fn bump_problem(&mut self) {
        self.problem_rev += 1;
        self.problem_errors = self.problem.validate();
    }

    /// Writes the problem to `path` (TOML). A relative scene file is
    /// rewritten so that it still points to the same OBJ from the new place.
    pub fn save_problem_to(&mut self, path: &Path) {
        if let Some(f) = self.problem.source.file.clone()
            && f.is_relative()
        {
            let old = self.problem.source.base_dir.join(&f);
            let new_dir = path.parent().unwrap_or(Path::new(""));
            if new_dir != self.problem.source.base_dir {
                self.problem.source.file = Some(std::path::absolute(&old).unwrap_or(old));
            }
        }
        match std::fs::write(path, self.problem.to_toml()) {
            Ok(()) => {
                self.problem.source.base_dir =
                    path.parent().map(Path::to_path_buf).unwrap_or_default();
                self.problem_path = Some(path.to_path_buf());
                self.dirty = false;
                self.message = Some((format!("Saved {}", path.display()), false));
            }
            Err(e) => {
                self.message = Some((format!("{}: cannot write: {e}", path.display()), true));
            }
        }
    }

    /// Sets the scene's OBJ file and reloads the scene.
    pub fn set_scene_file(&mut self, path: Option<&Path>) {
        let old = self.problem.source.file.clone();
        self.problem.source.file = path.map(Path::to_path_buf);
        match self.problem.rebuild_scene() {
            Ok(()) => {
                self.message = None;
                self.problem_edited();
                self.scene3d.reframe(&self.problem.bounds);
            }
            Err(e) => {
                self.problem.source.file = old;
                self.message = Some((e, true));
            }
        }
    }

    // ---- plans ----

    /// Opens a plan file and shows it.
    pub fn open_plan_file(&mut self, path: &Path) {
        match Plan::load(path) {
            Ok(plan) if plan.segments.is_empty() => {
                self.message = Some((
                    format!("{}: the plan has no segments", path.display()),
                    true,
                ));
            }
            Ok(plan) => {
                let label = path.file_name().map_or_else(
                    || path.display().to_string(),
                    |f| f.to_string_lossy().into_owned(),
                );
                self.show_plan(label, plan, None, OnArrival::Keep);
                self.message = Some((format!("Opened {}", path.display()), false));
            }
            Err(e) => self.message = Some((e.to_string(), true)),
        }
    }

    /// Writes the shown plan to `path` (JSON).
    pub fn save_plan_to(&mut self, path: &Path) {
        let Some(s) = &self.shown else {
            self.message = Some((
                "No plan to save: run the planner or open a plan".into(),
                true,
            ));
            return;
        };
        self.message = Some(match std::fs::write(path, s.plan.to_json()) {
            Ok(()) => (format!("Saved {}", path.display()), false),
            Err(e) => (format!("{}: cannot write: {e}", path.display()), true),
        });
    }

    fn simulator(&self) -> Result<Box<dyn Simulator>, Vec<String>> {
        let info = self.registry.simulators()[self.simulator_idx];
        let values = self.simulator_params[self.simulator_idx]
            .values()
            .map_err(|e| e.into_iter().map(|e| e.message).collect::<Vec<_>>())?;
        self.registry
            .simulator(&info.name, &values)
            .map_err(|e| e.into_iter().map(|e| e.message).collect())
    }

    /// Shows `plan` once it is sampled (off the UI thread), then sets the
    /// clock as `then` says. A newer request supersedes one not yet shown.
    fn show_plan(&mut self, label: String, plan: Plan, step: Option<usize>, then: OnArrival) {
        if let Err(e) = self.request_show(label, plan, step, then) {
            self.message = Some((format!("cannot simulate: {}", e.join("; ")), true));
        }
    }

    fn request_show(
        &mut self,
        label: String,
        plan: Plan,
        step: Option<usize>,
        then: OnArrival,
    ) -> Result<(), Vec<String>> {
        let id = self.request_samples(label, plan, Purpose::Show { step, then })?;
        self.pending_show = Some(id);
        Ok(())
    }

    /// Hands `plan` to the sampling thread (or, without one, samples it
    /// here and applies it at once).
    fn request_samples(
        &mut self,
        label: String,
        plan: Plan,
        purpose: Purpose,
    ) -> Result<u64, Vec<String>> {
        let sim = self.simulator()?;
        let problem = match &self.problem_snapshot {
            Some((rev, p)) if *rev == self.problem_rev => p.clone(),
            _ => {
                let p = Arc::new(self.problem.clone());
                self.problem_snapshot = Some((self.problem_rev, p.clone()));
                p
            }
        };
        if matches!(purpose, Purpose::Table) {
            self.pending_tables += 1;
        }
        match &mut self.sampler {
            Some(sampler) => Ok(sampler.submit(label, plan, problem, sim, purpose)),
            None => {
                let shown = ShownPlan::new(label, plan, &problem, sim.as_ref());
                self.pending_show = None;
                self.apply_sampled(Sampled {
                    id: 0,
                    shown,
                    purpose,
                });
                Ok(0)
            }
        }
    }

    fn apply_sampled(&mut self, s: Sampled) {
        match s.purpose {
            Purpose::Show { step, then } => {
                if self.sampler.is_some() && self.pending_show != Some(s.id) {
                    return; // superseded
                }
                self.pending_show = None;
                let d = s.shown.duration_secs();
                self.shown = Some(s.shown);
                self.shown_step = step;
                self.shown_rev += 1;
                match then {
                    OnArrival::Keep => self.playback.seek(self.playback.time_secs, d),
                    OnArrival::PauseAt(t) => {
                        self.playback.seek(t, d);
                        self.playback.playing = false;
                    }
                    OnArrival::PlayFromStart => self.playback.play_from_start(),
                }
            }
            Purpose::Table => {
                self.pending_tables = self.pending_tables.saturating_sub(1);
                self.open_table(s.shown.label, s.shown.samples);
            }
        }
    }

    /// Whether plans asked to be shown (or opened as tables) are still
    /// being sampled.
    pub fn is_sampling(&self) -> bool {
        self.pending_show.is_some() || self.pending_tables > 0
    }

    /// Lets each frame wait up to `wait` for pending samples before it
    /// draws (default zero: a frame never waits). For UI tests that step
    /// frames faster than a plan samples and expect it shown.
    pub fn with_sample_wait(mut self, wait: std::time::Duration) -> Self {
        self.sample_wait = wait;
        self
    }

    /// Blocks until every pending plan is sampled and applied, or `timeout`
    /// passes; whether nothing is pending. Never called by the UI itself.
    pub fn wait_for_samples(&mut self, timeout: std::time::Duration) -> bool {
        let deadline = std::time::Instant::now() + timeout;
        while self.is_sampling() {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                break;
            }
            match self.sampler.as_ref().and_then(|s| s.wait(left)) {
                Some(s) => self.apply_sampled(s),
                None => break,
            }
        }
        !self.is_sampling()
    }

    /// Applies the samples that have arrived (waiting up to `sample_wait`
    /// for pending ones).
    fn poll_sampler(&mut self, ctx: &egui::Context) {
        let Some(sampler) = &self.sampler else {
            return;
        };
        if !self.sampler_woken {
            let ctx = ctx.clone();
            sampler.set_wake(move || ctx.request_repaint());
            self.sampler_woken = true;
        }
        for s in sampler.ready() {
            self.apply_sampled(s);
        }
        if self.is_sampling() && !self.sample_wait.is_zero() {
            self.wait_for_samples(self.sample_wait);
        }
        if self.is_sampling() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
    }

    /// Shows step `i`'s plan and plays it from the start; a local search
    /// plays its SQP iterations instead ([`Self::play_local_search`]).
    /// The follow checkbox keeps its tick: new candidates wait until the
    /// chosen step has played, then following goes on.
    pub fn play_step(&mut self, i: usize) {
        if self
            .steps
            .get(i)
            .is_some_and(|e| e.kind == StepKind::LocalSearch)
        {
            self.play_local_search(i);
            return;
        }
        let Some(plan) = self.steps.get(i).and_then(|e| e.plan.clone()) else {
            return;
        };
        self.sequence = None;
        self.follow_held = true;
        self.show_plan(
            step_label(i, &self.steps[i]),
            plan,
            Some(i),
            OnArrival::PlayFromStart,
        );
        // Playing now holds the follow checkbox while the plan samples.
        self.playback.play_from_start();
    }

    /// Shows step `i`'s plan, paused at the start (an SQP iterate chosen in
    /// the steps tab).
    pub fn show_step_plan(&mut self, i: usize) {
        let Some(plan) = self.steps.get(i).and_then(|e| e.plan.clone()) else {
            return;
        };
        self.sequence = None;
        self.follow_held = true;
        self.show_plan(
            step_label(i, &self.steps[i]),
            plan,
            Some(i),
            OnArrival::PauseAt(0.0),
        );
        self.playback.seek(0.0, 0.0);
        self.playback.playing = false;
    }

    /// Animates local search `i`'s iterations in order: the graph's path
    /// (the shortest-path step before them), then each SQP iterate, the
    /// trajectory bending and the gaps closing until the final plan.
    pub fn play_local_search(&mut self, i: usize) {
        let rows = step_rows(&self.steps);
        let Some(iterations) = rows.into_iter().find_map(|r| match r {
            StepRow::LocalSearch { iterations, local } if local == Some(i) => Some(iterations),
            _ => None,
        }) else {
            return;
        };
        let mut seq = Vec::new();
        if let Some(first) = iterations.first()
            && let Some(p) = self.steps[..*first]
                .iter()
                .rposition(|e| e.kind == StepKind::ShortestPath && e.plan.is_some())
        {
            seq.push(p);
        }
        seq.extend(iterations);
        seq.push(i);
        self.play_sequence(seq);
    }

    /// Runs through every step from generation to finish, each shown in
    /// turn (plans in the view, the exploration as it was at that step).
    pub fn play_all_steps(&mut self) {
        self.play_sequence((0..self.steps.len()).collect());
    }

    fn play_sequence(&mut self, steps: Vec<usize>) {
        if steps.is_empty() {
            return;
        }
        self.follow_held = true;
        self.sequence = Some(StepSequence {
            steps,
            pos: 0,
            shown_secs: 0.0,
        });
        self.show_sequence_step();
    }

    fn show_sequence_step(&mut self) {
        let Some(i) = self.sequence.as_ref().and_then(StepSequence::current) else {
            return;
        };
        if let Some(plan) = self.steps.get(i).and_then(|e| e.plan.clone()) {
            self.show_plan(
                step_label(i, &self.steps[i]),
                plan,
                Some(i),
                OnArrival::PauseAt(0.0),
            );
            self.playback.seek(0.0, 0.0);
            self.playback.playing = false;
        } else {
            self.shown_step = Some(i);
        }
    }

    /// Advances the sequence by `dt` seconds.
    fn advance_sequence(&mut self, dt: f64) {
        let Some(seq) = &mut self.sequence else {
            return;
        };
        seq.shown_secs += dt;
        let dwell = match seq.current().and_then(|i| self.steps.get(i)) {
            Some(e) if e.kind == StepKind::SqpIteration => ITERATION_DWELL_SECS,
            _ => STEP_DWELL_SECS,
        };
        if seq.shown_secs >= dwell {
            seq.shown_secs = 0.0;
            seq.pos += 1;
            if seq.pos >= seq.steps.len() {
                self.sequence = None;
                self.follow_held = false;
            } else {
                self.show_sequence_step();
            }
        }
    }

    /// Keeps the GPU's exploration lines in step with the steps shown: all
    /// of them, or those up to the step a sequence shows. Written only
    /// when that changes.
    fn update_exploration(&mut self) {
        let upto = match self.sequence.as_ref().and_then(StepSequence::current) {
            Some(i) => i + 1,
            None => self.steps.len(),
        }
        .min(self.steps.len());
        let key = (upto, self.steps_epoch, self.show_exploration);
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
        let (done, epoch) = self.explored_upto;
        if epoch != self.steps_epoch || upto < done {
            self.explored = ExplorationLines::from_steps(&self.steps[..upto]);
        } else {
            for e in &self.steps[done..upto] {
                if let Some(x) = &e.exploration {
                    self.explored.apply(x);
                }
            }
        }
        self.explored_upto = (upto, self.steps_epoch);
        self.cache
            .set_extra_lines(self.explored.instances(), self.extra_version);
    }

    /// Opens step `i`'s plan as a table.
    pub fn show_step(&mut self, i: usize) {
        let Some(plan) = self.steps.get(i).and_then(|e| e.plan.clone()) else {
            return;
        };
        let label = step_label(i, &self.steps[i]);
        if let Err(e) = self.request_samples(label, plan, Purpose::Table) {
            self.message = Some((format!("cannot simulate: {}", e.join("; ")), true));
        }
    }

    fn open_table(&mut self, title: String, samples: Vec<PlanSample>) {
        let id = self.next_table_id;
        self.next_table_id += 1;
        self.tables.push(TableWindow::new(id, title, samples));
    }

    // ---- running ----

    /// Every reason Start is refused now (empty: it may start).
    pub fn start_blockers(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .problem_errors
            .iter()
            .map(|e| format!("problem: {e}"))
            .collect();
        if let Err(errors) = self.planner_params[self.planner_idx].values() {
            out.extend(
                errors
                    .into_iter()
                    .map(|e| format!("planner: {}", e.message)),
            );
        }
        if let Err(errors) = self.simulator() {
            out.extend(errors.into_iter().map(|e| format!("simulator: {e}")));
        }
        out
    }

    /// Starts the selected planner on a worker thread. Refused (with every
    /// reason) while a parameter or the problem is invalid.
    pub fn start(&mut self, ctx: &egui::Context) -> Result<(), Vec<String>> {
        if self.run.is_some() {
            return Err(vec!["the planner is already running".into()]);
        }
        let blockers = self.start_blockers();
        if !blockers.is_empty() {
            return Err(blockers);
        }
        let planner = self.registry.planners()[self.planner_idx].clone();
        let params = self.planner_params[self.planner_idx]
            .values()
            .map_err(|e| e.into_iter().map(|e| e.message).collect::<Vec<_>>())?;
        let sim = self.simulator()?;
        let ctx = ctx.clone();
        let run = PlannerRun::spawn(planner, sim, self.problem.clone(), params, move || {
            ctx.request_repaint()
        })
        .map_err(|e| vec![format!("cannot start the planner thread: {e}")])?;
        self.run = Some(run);
        self.clear_steps();
        self.run_status = None;
        self.tab = Tab::Steps;
        Ok(())
    }

    /// Asks the running planner to stop; its best candidate stays viewable.
    pub fn stop(&mut self) {
        if let Some(run) = &self.run {
            run.cancel();
        }
    }

    fn poll_worker(&mut self) {
        let Some(run) = &mut self.run else {
            return;
        };
        let messages = run.poll();
        let elapsed = run.elapsed_secs();
        let mut latest_plan = None;
        for m in messages {
            match m {
                WorkerMessage::Event(e) => {
                    if e.plan.is_some() {
                        latest_plan = Some(self.steps.len());
                    }
                    self.steps.push(*e);
                }
                WorkerMessage::Finished(result) => {
                    self.run = None;
                    match result {
                        Ok(outcome) => {
                            self.run_status = Some(format!(
                                "{:?} after {elapsed:.2} s, {} steps{}",
                                outcome.status,
                                self.steps.len(),
                                outcome
                                    .reason
                                    .as_ref()
                                    .map_or(String::new(), |r| format!(": {r}"))
                            ));
                            if let Some(plan) = outcome.plan {
                                let label = format!("result ({:?})", outcome.status);
                                let at = OnArrival::PauseAt(self.show_result_at.unwrap_or(0.0));
                                self.show_plan(label, plan, None, at);
                                latest_plan = None;
                                self.playback.playing = false;
                            }
                        }
                        Err(e) => {
                            self.run_status = Some(format!("refused: {e}"));
                            self.message = Some((e, true));
                        }
                    }
                    break;
                }
            }
        }
        if self.follow_held && self.sequence.is_none() && !self.playback.playing {
            self.follow_held = false;
        }
        if let (Some(i), true, false) = (latest_plan, self.follow_latest, self.follow_held)
            && let Some(plan) = self.steps[i].plan.clone()
        {
            self.show_plan(
                step_label(i, &self.steps[i]),
                plan,
                Some(i),
                OnArrival::Keep,
            );
        }
    }

    // ---- files ----

    fn open_dialog(&mut self, request: FileRequest) {
        if self.dialog.is_some() {
            return;
        }
        let dir = match request {
            FileRequest::ChooseScene => Some(self.problem.source.base_dir.clone()),
            _ => self
                .problem_path
                .as_ref()
                .and_then(|p| p.parent().map(Path::to_path_buf)),
        }
        .filter(|d| !d.as_os_str().is_empty());
        let name = match request {
            FileRequest::SaveProblemAs => Some(
                self.problem_path
                    .as_ref()
                    .and_then(|p| p.file_name())
                    .map_or_else(
                        || DEMO_FILE_NAME.to_string(),
                        |f| f.to_string_lossy().into_owned(),
                    ),
            ),
            FileRequest::SavePlan => Some("plan.json".to_string()),
            FileRequest::ExportCsv => Some("plan.csv".to_string()),
            _ => None,
        };
        self.dialog = Some(Dialog::open(request, dir, name));
    }

    fn poll_dialog(&mut self) {
        let Some(d) = &self.dialog else {
            return;
        };
        let request = d.request;
        match d.poll() {
            DialogResult::Pending => {}
            DialogResult::Cancelled => self.dialog = None,
            DialogResult::Unavailable => {
                self.dialog = None;
                self.typed_path = Some((request, String::new()));
            }
            DialogResult::Chosen(path) => {
                self.dialog = None;
                self.file_chosen(request, &path);
            }
        }
    }

    /// Acts on a file chosen for `request` (from a dialog or typed).
    pub fn file_chosen(&mut self, request: FileRequest, path: &Path) {
        match request {
            FileRequest::OpenProblem => self.load_problem_file(path),
            FileRequest::SaveProblemAs => self.save_problem_to(path),
            FileRequest::ChooseScene => self.set_scene_file(Some(path)),
            FileRequest::OpenPlan => self.open_plan_file(path),
            FileRequest::SavePlan => self.save_plan_to(path),
            FileRequest::ExportCsv => {
                let target = self.csv_target.take();
                if let Some(t) = self.tables.iter_mut().find(|t| Some(t.id) == target) {
                    t.message = Some(match std::fs::write(path, to_csv(&t.groups)) {
                        Ok(()) => format!("Exported {}", path.display()),
                        Err(e) => format!("{}: cannot write: {e}", path.display()),
                    });
                }
            }
        }
    }

    fn discard_then(&mut self, action: Discarding) {
        if self.dirty {
            self.confirm = Some(action);
        } else {
            self.do_discarding(action);
        }
    }

    fn do_discarding(&mut self, action: Discarding) {
        match action {
            Discarding::Open(p) => self.load_problem_file(&p),
            Discarding::OpenDialog => self.open_dialog(FileRequest::OpenProblem),
            Discarding::Demo => {
                self.set_problem(demo_problem(), None);
                self.message = None;
            }
            Discarding::Quit => self.allow_close = true,
        }
    }

    /// Answers the unsaved-edits question: `discard` throws the edits away
    /// and goes on; otherwise the action is dropped.
    pub fn answer_confirm(&mut self, discard: bool, ctx: &egui::Context) {
        if let Some(action) = self.confirm.take()
            && discard
        {
            let quit = action == Discarding::Quit;
            self.do_discarding(action);
            if quit {
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
    }

    // ---- UI ----

    fn controls_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.heading("quadplan");
            if self.dirty {
                ui.label(egui::RichText::new("(edited)").color(ui.visuals().warn_fg_color));
            }
        });
        let where_from = match &self.problem_path {
            Some(p) => p.display().to_string(),
            None => format!("built-in demo ({DEMO_FILE_NAME})"),
        };
        ui.label(egui::RichText::new(&self.problem.name).strong());
        ui.label(egui::RichText::new(where_from).weak().small());
        ui.horizontal_wrapped(|ui| {
            if ui.button("Open problem…").clicked() {
                self.discard_then(Discarding::OpenDialog);
            }
            if ui.button("Save").clicked() {
                match self.problem_path.clone() {
                    Some(p) => self.save_problem_to(&p),
                    None => self.open_dialog(FileRequest::SaveProblemAs),
                }
            }
            if ui.button("Save as…").clicked() {
                self.open_dialog(FileRequest::SaveProblemAs);
            }
            if ui
                .button("Demo")
                .on_hover_text("Back to the built-in demo problem")
                .clicked()
            {
                self.discard_then(Discarding::Demo);
            }
        });
        ui.horizontal_wrapped(|ui| {
            if ui.button("Open plan…").clicked() {
                self.open_dialog(FileRequest::OpenPlan);
            }
            if ui
                .add_enabled(self.shown.is_some(), egui::Button::new("Save plan…"))
                .clicked()
            {
                self.open_dialog(FileRequest::SavePlan);
            }
        });
        if let Some((m, is_error)) = &self.message {
            let color = if *is_error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().weak_text_color()
            };
            ui.add(egui::Label::new(egui::RichText::new(m).color(color)).wrap());
        }
        ui.separator();

        egui::Grid::new("modules").num_columns(4).show(ui, |ui| {
            let planners: Vec<String> = self
                .registry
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

            let sims: Vec<String> = self
                .registry
                .simulators()
                .iter()
                .map(|s| s.name.clone())
                .collect();
            let label = ui.label("Simulator");
            if combo(ui, label.id, "simulator", &sims, &mut self.simulator_idx) {
                self.problem_edited_quietly();
            }
            self.module_buttons(ui, ModuleKind::Simulator);
            ui.end_row();

            let views: Vec<String> = self
                .registry
                .views()
                .iter()
                .map(|v| v.name().to_string())
                .collect();
            let label = ui.label("View");
            if combo(ui, label.id, "view", &views, &mut self.view_idx) {
                self.cache.invalidate();
            }
            self.module_buttons(ui, ModuleKind::View);
            ui.end_row();
        });

        ui.horizontal(|ui| {
            ui.label("Scene file:");
            let name = self
                .problem
                .source
                .file
                .as_ref()
                .map_or_else(|| "none".to_string(), |f| f.display().to_string());
            ui.label(egui::RichText::new(name).monospace());
            if ui.button("Choose…").clicked() {
                self.open_dialog(FileRequest::ChooseScene);
            }
            if self.problem.source.file.is_some()
                && ui
                    .small_button("Clear")
                    .on_hover_text("No scene file")
                    .clicked()
            {
                self.set_scene_file(None);
            }
        });
        ui.label(
            egui::RichText::new(format!(
                "{} obstacles, {} triangles, {} inline boxes",
                self.problem.scene.obstacles().len(),
                self.problem.scene.triangle_count(),
                self.problem.source.boxes.len()
            ))
            .weak()
            .small(),
        );
        ui.separator();

        let blockers = self.start_blockers();
        ui.horizontal(|ui| {
            let running = self.run.is_some();
            let start = ui.add_enabled(!running && blockers.is_empty(), egui::Button::new(START));
            let start = if blockers.is_empty() {
                start
            } else {
                start.on_disabled_hover_text(blockers.join("\n"))
            };
            if start.clicked() {
                let ctx = ui.ctx().clone();
                if let Err(e) = self.start(&ctx) {
                    self.message = Some((e.join("\n"), true));
                }
            }
            let cancelling = self.run.as_ref().is_some_and(PlannerRun::is_cancelling);
            if ui
                .add_enabled(running && !cancelling, egui::Button::new(STOP))
                .clicked()
            {
                self.stop();
            }
            if let Some(run) = &self.run {
                ui.spinner();
                let what = if cancelling { "stopping" } else { "planning" };
                ui.label(format!("{what}… {:.1} s", run.elapsed_secs()));
            } else if let Some(s) = &self.run_status {
                ui.label(s);
            }
        });
        if !blockers.is_empty() {
            ui.colored_label(
                ui.visuals().error_fg_color,
                format!("Start refused: {}", blockers.join("; ")),
            );
        }
        ui.separator();

        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.tab, Tab::States, "Start & goal");
            ui.selectable_value(&mut self.tab, Tab::Quadrotor, "Quadrotor");
            ui.selectable_value(
                &mut self.tab,
                Tab::Steps,
                format!("Steps ({})", self.steps.len()),
            );
        });
        ui.separator();
        match self.tab {
            Tab::States => self.states_ui(ui),
            Tab::Quadrotor => self.quadrotor_ui(ui),
            Tab::Steps => self.steps_ui(ui),
        }
    }

    /// The simulator changed: re-simulate the shown plan, keep `dirty`.
    fn problem_edited_quietly(&mut self) {
        let dirty = self.dirty;
        self.problem_edited();
        self.dirty = dirty;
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

    fn module_name_and_description(&self, kind: ModuleKind) -> (String, String) {
        match kind {
            ModuleKind::Planner => {
                let p = &self.registry.planners()[self.planner_idx];
                (p.name().to_string(), p.description().to_string())
            }
            ModuleKind::Simulator => {
                let s = self.registry.simulators()[self.simulator_idx];
                (s.name.clone(), s.description.clone())
            }
            ModuleKind::View => {
                let v = &self.registry.views()[self.view_idx];
                (v.name().to_string(), v.description().to_string())
            }
        }
    }

    fn states_ui(&mut self, ui: &mut egui::Ui) {
        let mut changed = false;
        egui::ScrollArea::vertical().show(ui, |ui| {
            for (title, which) in [("Start state", 0), ("Goal state", 1)] {
                ui.label(egui::RichText::new(title).strong());
                let state = if which == 0 {
                    &mut self.problem.start
                } else {
                    &mut self.problem.goal
                };
                changed |= state_editor(ui, title, state);
                ui.add_space(6.0);
            }
            for e in &self.problem_errors {
                ui.colored_label(ui.visuals().error_fg_color, e.to_string());
            }
        });
        if changed {
            self.problem_edited();
        }
    }

    fn quadrotor_ui(&mut self, ui: &mut egui::Ui) {
        let mut changed = crate::quadrotor_panel::show(ui, &mut self.problem.quadrotor);
        if ui.button("Defaults").clicked() {
            self.problem.quadrotor = Quadrotor::default();
            changed = true;
        }
        if changed {
            self.problem_edited();
        }
    }

    fn steps_ui(&mut self, ui: &mut egui::Ui) {
        if self.steps.is_empty() {
            ui.label(if self.run.is_some() {
                "Waiting for the planner's first step…"
            } else {
                "Press Start: the planner's steps appear here as they happen."
            });
            return;
        }
        let mut play_all = false;
        let mut stop_sequence = false;
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.follow_latest, FOLLOW_LATEST);
            if self.sequence.is_some() {
                if ui.button("Stop playing").clicked() {
                    stop_sequence = true;
                }
            } else if ui
                .button(PLAY_ALL)
                .on_hover_text("Show every step in turn, from generation to finish")
                .clicked()
            {
                play_all = true;
            }
        });
        if self.follow_held && self.follow_latest && self.run.is_some() {
            ui.label(
                egui::RichText::new(
                    "New candidates wait while the step you chose plays; following resumes after it.",
                )
                .small()
                .weak(),
            );
        }
        let mut play = None;
        let mut show = None;
        let mut pick = None;
        let current = self
            .sequence
            .as_ref()
            .and_then(StepSequence::current)
            .or(self.shown_step);
        let rows = step_rows(&self.steps);
        let steps = &self.steps;
        egui::ScrollArea::vertical()
            .stick_to_bottom(true)
            .show(ui, |ui| {
                for row in &rows {
                    match row {
                        StepRow::Step(i) => {
                            step_frame(ui, *i, &steps[*i], current, &mut play, &mut show, |_| {});
                        }
                        StepRow::LocalSearch { iterations, local } => {
                            let mut list = |ui: &mut egui::Ui| {
                                iterations_list(ui, steps, iterations, current, &mut pick);
                            };
                            match local {
                                Some(i) => step_frame(
                                    ui, *i, &steps[*i], current, &mut play, &mut show, list,
                                ),
                                None => {
                                    egui::Frame::group(ui.style()).show(ui, |ui| {
                                        ui.label(
                                            egui::RichText::new("local search (running)").strong(),
                                        );
                                        list(ui);
                                    });
                                }
                            }
                        }
                    }
                }
            });
        if play_all {
            self.play_all_steps();
        }
        if stop_sequence {
            self.sequence = None;
            self.follow_held = false;
        }
        if let Some(i) = play {
            self.play_step(i);
        }
        if let Some(i) = show {
            self.show_step(i);
        }
        if let Some(i) = pick {
            self.show_step_plan(i);
        }
    }

    fn timeline_ui(&mut self, ui: &mut egui::Ui) {
        let Some(shown) = &self.shown else {
            ui.label("No plan yet: press Start, or open a plan.");
            return;
        };
        let duration = shown.duration_secs();
        let mut open_table = false;
        ui.horizontal(|ui| {
            let label = if self.playback.playing {
                "Pause"
            } else {
                "Play plan"
            };
            if ui.button(label).clicked() {
                if self.playback.playing {
                    self.playback.playing = false;
                } else if self.playback.time_secs >= duration {
                    self.playback.play_from_start();
                } else {
                    self.playback.playing = true;
                }
            }
            if ui
                .button("Rewind")
                .on_hover_text("Back to the start")
                .clicked()
            {
                self.playback.seek(0.0, duration);
            }
            ui.label(
                egui::RichText::new(format!(
                    "elapsed {:.2} s · remaining {:.2} s",
                    self.playback.time_secs,
                    (duration - self.playback.time_secs).max(0.0)
                ))
                .monospace(),
            );
            let speed = ui.label("speed");
            egui::ComboBox::from_id_salt("speed")
                .width(60.0)
                .selected_text(format!("{}×", self.playback.speed))
                .show_ui(ui, |ui| {
                    for s in [0.1, 0.25, 0.5, 1.0, 2.0, 4.0] {
                        ui.selectable_value(&mut self.playback.speed, s, format!("{s}×"));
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
        ui.horizontal(|ui| {
            let mut t = self.playback.time_secs;
            let name = ui.label("time");
            ui.spacing_mut().slider_width = (ui.available_width() - 12.0).max(120.0);
            let slider = ui
                .add(egui::Slider::new(&mut t, 0.0..=duration.max(1e-9)).show_value(false))
                .labelled_by(name.id)
                .on_hover_text("Drag to scrub through the plan");
            if slider.changed() {
                self.playback.seek(t, duration);
            }
        });
        let mut facts = vec![
            format!("showing {}", shown.label),
            format!("{} segments", shown.plan.segments.len()),
            format!("{duration:.3} s"),
        ];
        if !shown.segment_ends.is_empty() {
            let v =
                quadplan_core::check::violations(&self.problem, &shown.plan, &shown.segment_ends);
            facts.push(format!("max gap {:.2e}", v.max()));
        }
        if let Some(e) = &shown.error {
            facts.push(e.clone());
        }
        ui.label(egui::RichText::new(facts.join(" · ")).small());
        if let Some(s) = shown.sample_at(self.playback.time_secs) {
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
        if open_table {
            let (title, samples) = (shown.label.clone(), shown.samples.clone());
            self.open_table(title, samples);
        }
    }

    fn view_ui(&mut self, ui: &mut egui::Ui) {
        let Some(view) = self.registry.views().get(self.view_idx).cloned() else {
            return;
        };
        let (samples, ends, plan) = match &self.shown {
            Some(s) => (
                s.samples.as_slice(),
                s.segment_ends.as_slice(),
                Some(&s.plan),
            ),
            None => (&[][..], &[][..], None),
        };
        let input = ViewInput {
            problem: &self.problem,
            plan,
            samples,
            segment_ends: ends,
            time_secs: self.playback.time_secs,
            style: self.style,
        };
        let keys = [
            (self.problem_rev, self.view_idx as u64),
            (self.problem_rev, self.shown_rev),
        ];
        view.draw(&input, &mut self.cache.begin(keys));
        self.update_exploration();
        let has_series = self.cache.series().next().is_some();
        let has_3d = self.cache.has_3d();
        if has_3d {
            self.display_ui(ui);
        }
        if has_3d && has_series {
            let h = ui.available_height() * 0.5;
            ui.allocate_ui(egui::vec2(ui.available_width(), h), |ui| {
                self.scene3d_ui(ui);
            });
            self.plot_ui(ui);
        } else if has_series {
            self.plot_ui(ui);
        } else {
            self.scene3d_ui(ui);
        }
    }

    fn scene3d_ui(&mut self, ui: &mut egui::Ui) {
        self.scene3d.ui(ui, &self.cache, self.wgpu);
    }

    /// What the 3D view draws, in words: the quadcopter's scale and the
    /// meaning of the colours.
    fn display_notes(&self) -> String {
        let mut notes = vec![if self.style.quad_scale == 1.0 {
            "quadcopter at true size".to_string()
        } else {
            format!(
                "quadcopter drawn ×{} (true size: arm {:.2} m)",
                self.style.quad_scale, self.problem.quadrotor.arm_length
            )
        }];
        notes.push("rotors white at hover, blue below, red above".into());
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
    /// collision body, speed colours.
    fn display_ui(&mut self, ui: &mut egui::Ui) {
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
        });
        ui.label(egui::RichText::new(self.display_notes()).small().weak());
        self.set_style(style);
    }

    fn plot_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.plot_tab, PlotTab::State, STATE_PLOTS);
            ui.selectable_value(&mut self.plot_tab, PlotTab::Convergence, CONVERGENCE);
        });
        match self.plot_tab {
            PlotTab::State => {
                if let Some(t) = crate::plot::plots_ui(ui, &self.cache) {
                    let d = self.shown.as_ref().map_or(0.0, ShownPlan::duration_secs);
                    self.playback.seek(t, d);
                }
            }
            PlotTab::Convergence => {
                let rounds = crate::plot::convergence(&self.steps);
                crate::plot::convergence_ui(ui, &rounds);
            }
        }
    }

    fn windows_ui(&mut self, ctx: &egui::Context) {
        if let Some(kind) = self.help_open {
            let (name, description) = self.module_name_and_description(kind);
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
            let (name, _) = self.module_name_and_description(kind);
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
                self.problem_edited_quietly();
            }
        }
        let mut export = None;
        // Escape closes the plan table opened last.
        if self.confirm.is_none()
            && self.typed_path.is_none()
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
            self.csv_target = Some(id);
            self.open_dialog(FileRequest::ExportCsv);
        }
        if let Some((request, text)) = &mut self.typed_path {
            let mut done = None;
            egui::Modal::new(egui::Id::unique("typed-path")).show(ctx, |ui| {
                ui.heading(request.title());
                ui.label("No file dialog is available here; type a path:");
                let r = ui.add(egui::TextEdit::singleline(text).desired_width(420.0));
                ui.horizontal(|ui| {
                    if ui.button("OK").clicked()
                        || (r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)))
                    {
                        done = Some(true);
                    }
                    if ui.button("Cancel").clicked() {
                        done = Some(false);
                    }
                });
            });
            if let Some(ok) = done {
                let (request, text) = self
                    .typed_path
                    .take()
                    .unwrap_or((FileRequest::OpenPlan, String::new()));
                if ok && !text.trim().is_empty() {
                    self.file_chosen(request, Path::new(text.trim()));
                }
            }
        }
        if self.confirm.is_some() {
            let mut answer = None;
            egui::Modal::new(egui::Id::unique("confirm-discard")).show(ctx, |ui| {
                ui.heading("Unsaved changes");
                ui.label("The problem has edits that are not saved. Throw them away?");
                ui.horizontal(|ui| {
                    if ui.button("Discard changes").clicked() {
                        answer = Some(true);
                    }
                    if ui.button("Cancel").clicked() {
                        answer = Some(false);
                    }
                });
            });
            if let Some(a) = answer {
                self.answer_confirm(a, ctx);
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

/// One step in a frame: number, time, kind, Play and Show, its
/// description and figures; `inner` adds what belongs to it (a local
/// search's iterations).
fn step_frame(
    ui: &mut egui::Ui,
    i: usize,
    e: &StepEvent,
    current: Option<usize>,
    play: &mut Option<usize>,
    show: &mut Option<usize>,
    inner: impl FnOnce(&mut egui::Ui),
) {
    let selected = current == Some(i);
    egui::Frame::group(ui.style())
        .fill(if selected {
            ui.visuals().selection.bg_fill.gamma_multiply(0.4)
        } else {
            egui::Color32::TRANSPARENT
        })
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(egui::RichText::new(format!("#{}", i + 1)).monospace());
                ui.label(egui::RichText::new(format!("{:7.3} s", e.elapsed_secs)).monospace());
                ui.label(egui::RichText::new(kind_name(e)).strong());
                if e.within_tolerance {
                    ui.label(
                        egui::RichText::new("within tolerance")
                            .color(egui::Color32::from_rgb(80, 190, 90)),
                    );
                }
                if e.plan.is_some() {
                    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                        if ui
                            .small_button(SHOW)
                            .on_hover_text("Open the plan as a table")
                            .clicked()
                        {
                            *show = Some(i);
                        }
                        let hint = if e.kind == StepKind::LocalSearch {
                            "Animate the SQP iterations: the path bends and the gaps close"
                        } else {
                            "Animate the plan in the view"
                        };
                        if ui.small_button(PLAY).on_hover_text(hint).clicked() {
                            *play = Some(i);
                        }
                    });
                }
            });
            ui.add(egui::Label::new(&e.description).wrap());
            let mut facts = Vec::new();
            if let Some(v) = &e.violations {
                facts.push(format!(
                    "gaps: start {:.2e}, joints max {:.2e} ({}), goal {:.2e}",
                    v.start,
                    v.max_joint(),
                    v.joints.len(),
                    v.goal
                ));
            }
            if let Some(d) = e.plan_duration_secs {
                facts.push(format!("plan {d:.3} s"));
            }
            if let Some(n) = e.iterations {
                facts.push(format!("{n} iterations"));
            }
            if !facts.is_empty() {
                ui.label(egui::RichText::new(facts.join(" · ")).small().weak());
            }
            inner(ui);
        });
}

/// A local search's SQP iterations, collapsed by default; opened, one
/// line each (click one to show its candidate).
fn iterations_list(
    ui: &mut egui::Ui,
    steps: &[StepEvent],
    iterations: &[usize],
    current: Option<usize>,
    pick: &mut Option<usize>,
) {
    let Some(first) = iterations.first() else {
        return;
    };
    egui::CollapsingHeader::new(format!("{} SQP iterations", iterations.len()))
        .id_salt(("sqp-iterations", first))
        .default_open(false)
        .show(ui, |ui| {
            for &k in iterations {
                let e = &steps[k];
                let text = format!(
                    "iteration {:>2}: gap {:.2e} · clearance {:.3} m · {:.3} s · trust {:.3}",
                    e.iterations.unwrap_or(0),
                    e.violations.as_ref().map_or(f64::NAN, |v| v.max()),
                    e.min_clearance_m.unwrap_or(f64::NAN),
                    e.plan_duration_secs.unwrap_or(f64::NAN),
                    e.trust_radius.unwrap_or(f64::NAN),
                );
                let r = ui.selectable_label(
                    current == Some(k),
                    egui::RichText::new(text).monospace().small(),
                );
                if r.clicked() {
                    *pick = Some(k);
                }
            }
        });
}

fn scale_name(k: f64) -> String {
    if k == 1.0 {
        "true size".to_string()
    } else {
        format!("×{k}")
    }
}

fn step_label(i: usize, e: &StepEvent) -> String {
    format!("step {} ({})", i + 1, kind_name(e))
}

fn kind_name(e: &StepEvent) -> String {
    serde_json::to_value(e.kind)
        .ok()
        .and_then(|v| v.as_str().map(|s| s.replace('_', " ")))
        .unwrap_or_else(|| format!("{:?}", e.kind))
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

impl eframe::App for QuadplanApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.poll_worker();
        self.poll_sampler(&ctx);
        self.poll_dialog();
        if self.dialog.is_some() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        if ctx.input(|i| i.viewport().close_requested()) && self.dirty && !self.allow_close {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.confirm = Some(Discarding::Quit);
        }
        if self.sequence.is_some() {
            let dt = ctx.input(|i| i.stable_dt);
            self.advance_sequence(f64::from(dt));
            ctx.request_repaint();
        }
        let duration = self.shown.as_ref().map_or(0.0, ShownPlan::duration_secs);
        if self.playback.playing {
            let dt = ctx.input(|i| i.stable_dt);
            self.playback.advance(f64::from(dt), duration);
            ctx.request_repaint();
        }

        egui::Panel::left("controls")
            .resizable(true)
            .default_size(430.0)
            .min_size(340.0)
            .show(ui, |ui| self.controls_ui(ui));
        egui::Panel::bottom("timeline")
            .resizable(false)
            .show(ui, |ui| self.timeline_ui(ui));
        let fill = ui.visuals().panel_fill;
        egui::CentralPanel::no_frame()
            .frame(egui::Frame::new().fill(fill))
            .show(ui, |ui| self.view_ui(ui));
        self.windows_ui(&ctx);
        if let Some(bench) = &mut self.bench {
            self.scene3d.camera.orbit(2.0, 0.0);
            ctx.request_repaint();
            if bench.frame() {
                let report = bench.report(
                    self.cache.triangle_count(),
                    self.cache.extra_lines.len(),
                    ctx.content_rect().size(),
                );
                println!("{report}");
                self.bench = None;
                self.allow_close = true;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn app() -> QuadplanApp {
        QuadplanApp::with_problem(demo_problem(), false)
    }

    #[test]
    fn a_problem_file_that_cannot_be_read_shows_the_cli_error_and_keeps_the_problem() {
        let dir = std::env::temp_dir().join(format!("quadplan-viewer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.toml");
        std::fs::write(
            &bad,
            "[start]\nposition = [1, 2]\n[goal]\nposition = [0, 0, 0]\n",
        )
        .unwrap();
        let mut a = app();
        a.open_problem_file(&bad);
        let expected = load_problem(&bad).unwrap_err().to_string();
        assert_eq!(a.message(), Some((expected.as_str(), true)));
        assert!(expected.contains("bad.toml:2:"), "{expected}");
        assert_eq!(a.problem().start.pos_in_world.x, 6.0, "demo kept");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn editing_then_opening_asks_first_and_save_round_trips() {
        let dir = std::env::temp_dir().join(format!("quadplan-viewer-save-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut a = app();
        a.problem.start.pos_in_world.z = 1.5;
        a.problem_edited();
        assert!(a.is_dirty());
        let other = dir.join("other.toml");
        std::fs::write(&other, crate::demo::DEMO_TOML).unwrap();
        a.open_problem_file(&other);
        assert_eq!(a.confirming(), Some(&Discarding::Open(other.clone())));
        assert_eq!(
            a.problem().start.pos_in_world.z,
            1.5,
            "nothing thrown away yet"
        );
        a.answer_confirm(false, &egui::Context::default());
        assert_eq!(a.problem().start.pos_in_world.z, 1.5);
        let saved = dir.join("saved.toml");
        a.save_problem_to(&saved);
        assert!(!a.is_dirty());
        let back = load_problem(&saved).unwrap();
        assert_eq!(back.start.pos_in_world.z, 1.5);
        assert_eq!(back.scene.obstacles().len(), 4);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn moving_the_start_outside_the_bounds_refuses_start() {
        let mut a = app();
        assert!(a.start_blockers().is_empty(), "{:?}", a.start_blockers());
        a.problem.start.pos_in_world.x = 100.0;
        a.problem_edited();
        let b = a.start_blockers();
        assert!(b.iter().any(|e| e.contains("outside the bounds")), "{b:?}");
    }

    #[test]
    fn a_plan_saved_and_opened_again_is_the_same_plan() {
        let dir = std::env::temp_dir().join(format!("quadplan-viewer-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut a = app();
        let hover = a.problem.quadrotor.hover_actuator();
        let plan = Plan::from_segments(vec![quadplan_core::Segment {
            start: a.problem.start,
            actuators: quadplan_core::Actuators::uniform(hover),
            duration: 1.0,
        }]);
        a.show_plan("test".into(), plan.clone(), None, OnArrival::Keep);
        assert!(a.wait_for_samples(std::time::Duration::from_secs(30)));
        let path = dir.join("p.json");
        a.save_plan_to(&path);
        a.shown = None;
        a.open_plan_file(&path);
        assert!(a.wait_for_samples(std::time::Duration::from_secs(30)));
        let shown = a.shown().expect("shown");
        assert_eq!(shown.plan.segments, plan.segments);
        assert!((shown.duration_secs() - 1.0).abs() < 1e-9);
        let bad = dir.join("bad.json");
        std::fs::write(&bad, "{\"segments\": 3}").unwrap();
        a.open_plan_file(&bad);
        let (m, err) = a.message().unwrap();
        assert!(err && m.starts_with(&bad.display().to_string()), "{m}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn choosing_a_scene_file_loads_its_meshes_and_a_missing_one_changes_nothing() {
        let obj = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems/rooms.obj");
        let mut a = QuadplanApp::with_problem(
            Problem::from_toml_str(
                "[start]\nposition = [1.2, 2.5, 1.0]\n[goal]\nposition = [1.2, 2.5, 1.5]\n",
                Path::new("inline.toml"),
            )
            .unwrap(),
            false,
        );
        assert_eq!(a.problem().scene.triangle_count(), 0);
        a.set_scene_file(Some(&obj));
        assert!(a.message().is_none(), "{:?}", a.message());
        assert!(a.problem().scene.triangle_count() > 12);
        assert!(a.is_dirty());
        let rev = a.problem_rev;
        let tris = a.problem().scene.triangle_count();
        a.set_scene_file(Some(Path::new("/nonexistent/scene.obj")));
        let (m, err) = a.message().unwrap();
        assert!(err && m.contains("/nonexistent/scene.obj"), "{m}");
        assert_eq!(a.problem().scene.triangle_count(), tris);
        assert_eq!(a.problem().source.file.as_deref(), Some(obj.as_path()));
        assert_eq!(a.problem_rev, rev);
    }
}
