//! The [`Planner`] trait, its status, cancellation and the event sink.

use crate::event::StepEvent;
use crate::params::{ParamDescriptor, ParamError, ParamValues};
use crate::plan::Plan;
use crate::problem::Problem;
use crate::simulator::Simulator;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// How a planner run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// A plan within tolerance was found.
    Solved,
    /// Only an approximate plan (outside tolerance) was found.
    Approximate,
    /// Nothing usable was found before the limits.
    NotFound,
    /// The time limit was reached.
    TimeLimit,
    /// The iteration limit was reached.
    IterationLimit,
    /// The run was cancelled.
    Cancelled,
}

impl PlanStatus {
    /// Whether the run produced a plan within tolerance.
    pub fn is_solved(self) -> bool {
        self == PlanStatus::Solved
    }
}

/// What a planner can do, so front ends ask instead of discovering it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Capabilities {
    /// Reaches the goal state exactly (within tolerance), not a region.
    pub exact_goal: bool,
    /// May return an approximate plan when no exact one was found.
    pub approximate_solutions: bool,
    /// Keeps improving its plan until the time limit.
    pub optimizing: bool,
    /// Uses several threads.
    pub multithreaded: bool,
}

/// What a run returns: its status and the best plan it has.
#[derive(Clone, Debug)]
pub struct PlanOutcome {
    /// How it ended.
    pub status: PlanStatus,
    /// The best plan (within tolerance when `status` is `Solved`).
    pub plan: Option<Plan>,
    /// Why the run ended without a plan within tolerance, in words (e.g.
    /// "no clear path from start to goal after growing the pool to 9000
    /// segments"), where the planner knows.
    pub reason: Option<String>,
}

/// Why a planner refused to run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlannerError {
    /// The parameters were invalid; every error is listed.
    #[error("invalid parameters: {}", .0.iter().map(|e| e.message.as_str()).collect::<Vec<_>>().join("; "))]
    Params(Vec<ParamError>),
    /// The problem cannot be planned (e.g. start touching an obstacle).
    #[error("invalid problem: {}", .0.join("; "))]
    Problem(Vec<String>),
}

/// Cancels a planner run from another thread. Cheap to clone.
#[derive(Clone, Debug, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A token not yet cancelled.
    pub fn new() -> Self {
        Self::default()
    }
    /// Asks the run to stop; it returns its best candidate promptly.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
    /// Whether [`Self::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Receives step events as they happen.
pub trait EventSink {
    /// One step.
    fn event(&mut self, event: StepEvent);
}

impl EventSink for Vec<StepEvent> {
    fn event(&mut self, event: StepEvent) {
        self.push(event);
    }
}

impl<F: FnMut(StepEvent)> EventSink for F {
    fn event(&mut self, event: StepEvent) {
        self(event);
    }
}

/// A motion planner. Object-safe.
pub trait Planner: Send + Sync {
    /// Registry name, e.g. `"global-local"`.
    fn name(&self) -> &str;
    /// A paragraph for the "?" button.
    fn description(&self) -> &str;
    /// Its parameters (the CLI and the app edit them generically).
    fn parameters(&self) -> Vec<ParamDescriptor>;
    /// What it can do.
    fn capabilities(&self) -> Capabilities;
    /// Plans. Validates `params` and `problem` first and returns every error
    /// at once; then streams events to `events` until done, out of time or
    /// cancelled.
    fn solve(
        &self,
        problem: &Problem,
        simulator: &dyn Simulator,
        params: &ParamValues,
        cancel: &CancelToken,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError>;
}
