//! The steps tab: the planner's steps as they arrive, each local search
//! with its SQP iterations, Play and Show on each; and [`StepsPanel`], the
//! follow checkbox and the step sequence that plays one step after another.

use super::Action;
use super::shared::Shared;
use eframe::egui;
use quadplan_core::{StepEvent, StepKind};

/// Label of a step's Play button.
pub const PLAY: &str = "Play";
/// Label of a step's Show button.
pub const SHOW: &str = "Show";
/// Label of the button that plays the whole search step by step.
pub const PLAY_ALL: &str = "Play all steps";
/// Label of the "follow" checkbox of the steps tab.
pub const FOLLOW_LATEST: &str = "Show each new candidate as it arrives";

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

/// The steps tab's own state: whether new candidates are shown as they
/// arrive, and the sequence playing. While `follow_held`, a step the user
/// chose is playing and new candidates wait until it ends.
pub(crate) struct StepsPanel {
    /// The follow checkbox.
    pub follow_latest: bool,
    /// The step sequence playing, if any.
    pub sequence: Option<StepSequence>,
    /// A chosen step is playing: new candidates wait.
    follow_held: bool,
}

impl StepsPanel {
    /// Following, nothing playing.
    pub fn new() -> Self {
        Self {
            follow_latest: true,
            sequence: None,
            follow_held: false,
        }
    }

    /// The step the sequence shows now, if one plays.
    pub fn sequence_step(&self) -> Option<usize> {
        self.sequence.as_ref().and_then(StepSequence::current)
    }

    /// Stops the sequence; following goes on.
    pub fn reset(&mut self) {
        self.sequence = None;
        self.follow_held = false;
    }

    /// A step the user chose plays: no sequence, new candidates wait.
    pub fn hold(&mut self) {
        self.sequence = None;
        self.follow_held = true;
    }

    /// Starts a sequence over `steps` (none if empty); the step to show
    /// first.
    pub fn start_sequence(&mut self, steps: Vec<usize>) -> Option<usize> {
        if steps.is_empty() {
            return None;
        }
        self.follow_held = true;
        self.sequence = Some(StepSequence {
            steps,
            pos: 0,
            shown_secs: 0.0,
        });
        self.sequence_step()
    }

    /// Advances the sequence by `dt` seconds over `steps`; the step it
    /// moved on to, to be shown.
    pub fn advance(&mut self, dt: f64, steps: &[StepEvent]) -> Option<usize> {
        let Some(seq) = &mut self.sequence else {
            return None;
        };
        seq.shown_secs += dt;
        let dwell = match seq.current().and_then(|i| steps.get(i)) {
            Some(e) if e.kind == StepKind::SqpIteration => ITERATION_DWELL_SECS,
            _ => STEP_DWELL_SECS,
        };
        if seq.shown_secs < dwell {
            return None;
        }
        seq.shown_secs = 0.0;
        seq.pos += 1;
        if seq.pos >= seq.steps.len() {
            self.reset();
            None
        } else {
            self.sequence_step()
        }
    }

    /// After a poll of the worker: the held step has ended once nothing
    /// plays; the new candidate `latest` to show, if following.
    pub fn follow(&mut self, latest: Option<usize>, playing: bool) -> Option<usize> {
        if self.follow_held && self.sequence.is_none() && !playing {
            self.follow_held = false;
        }
        latest.filter(|_| self.follow_latest && !self.follow_held)
    }

    /// Draws the tab.
    pub fn ui(&mut self, ui: &mut egui::Ui, shared: &Shared, actions: &mut Vec<Action>) {
        let steps = &shared.run.steps;
        if steps.is_empty() {
            ui.label(if shared.run.worker.is_some() {
                "Waiting for the planner's first step…"
            } else {
                "Press Start: the planner's steps appear here as they happen."
            });
            return;
        }
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.follow_latest, FOLLOW_LATEST);
            if self.sequence.is_some() {
                if ui.button("Stop playing").clicked() {
                    actions.push(Action::StopSequence);
                }
            } else if ui
                .button(PLAY_ALL)
                .on_hover_text("Show every step in turn, from generation to finish")
                .clicked()
            {
                actions.push(Action::PlayAllSteps);
            }
        });
        if self.follow_held && self.follow_latest && shared.run.worker.is_some() {
            ui.label(
                egui::RichText::new(
                    "New candidates wait while the step you chose plays; following resumes after it.",
                )
                .small()
                .weak(),
            );
        }
        let current = self.sequence_step().or(shared.shown.step);
        let (play, show, pick) = step_list(ui, steps, current);
        actions.extend(play.map(Action::PlayStep));
        actions.extend(show.map(Action::TableOfStep));
        actions.extend(pick.map(Action::ShowIterate));
    }
}

/// The steps of a step log (`quadplan-cli plan --log`: one JSON step event
/// a line, blank lines skipped), or what is wrong with it.
pub fn read_step_log(path: &std::path::Path) -> Result<Vec<StepEvent>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let mut steps = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let e = serde_json::from_str::<StepEvent>(line)
            .map_err(|e| format!("{}:{}: not a step event: {e}", path.display(), n + 1))?;
        steps.push(e);
    }
    Ok(steps)
}

/// Step `i`'s local search as a sequence: the graph's path (the
/// shortest-path step before its iterations), each SQP iterate, then the
/// local search's own plan. `None` if `i` is not a finished local search.
pub fn local_search_sequence(steps: &[StepEvent], i: usize) -> Option<Vec<usize>> {
    let iterations = step_rows(steps).into_iter().find_map(|r| match r {
        StepRow::LocalSearch { iterations, local } if local == Some(i) => Some(iterations),
        _ => None,
    })?;
    let mut seq = Vec::new();
    if let Some(first) = iterations.first()
        && let Some(p) = steps[..*first]
            .iter()
            .rposition(|e| e.kind == StepKind::ShortestPath && e.plan.is_some())
    {
        seq.push(p);
    }
    seq.extend(iterations);
    seq.push(i);
    Some(seq)
}

/// The rows, scrolled to the newest; what was clicked: (Play, Show, an
/// iterate picked).
fn step_list(
    ui: &mut egui::Ui,
    steps: &[StepEvent],
    current: Option<usize>,
) -> (Option<usize>, Option<usize>, Option<usize>) {
    let mut play = None;
    let mut show = None;
    let mut pick = None;
    let rows = step_rows(steps);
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
                            Some(i) => {
                                step_frame(ui, *i, &steps[*i], current, &mut play, &mut show, list)
                            }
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
    (play, show, pick)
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

/// What a step's plan is called when shown ("step 4 (local search)").
pub(crate) fn step_label(i: usize, e: &StepEvent) -> String {
    format!("step {} ({})", i + 1, kind_name(e))
}

fn kind_name(e: &StepEvent) -> String {
    serde_json::to_value(e.kind)
        .ok()
        .and_then(|v| v.as_str().map(|s| s.replace('_', " ")))
        .unwrap_or_else(|| format!("{:?}", e.kind))
}
