//! The [`Planner`] trait, its status, its errors and the event sink.
//!
//! The caller owns a run's termination, as OMPL's callers pass a
//! termination condition to `solve`: [`Planner::solve`] takes a
//! [`Termination`] (the time limit and the cancel token together) that the
//! CLI, the app or the bench builds, and no planner starts a clock of its
//! own.

use crate::event::StepEvent;
use crate::params::{ParamDescriptor, ParamError, ParamValues};
use crate::plan::Plan;
use crate::problem::Problem;
use crate::simulator::Simulator;
use crate::termination::{Stop, Termination};
use serde::{Deserialize, Serialize};

/// How a planner run ended. The same words mean the same thing for every
/// planner (OMPL's exact and approximate solutions):
///
/// * [`Solved`](Self::Solved) is an *exact* solution: every gap (start,
///   joints, goal state, all 12 variables) within the tolerance, and the
///   certified check passes.
/// * [`GoalRegion`](Self::GoalRegion) and [`Approximate`](Self::Approximate)
///   carry a plan that is not exact: it ends inside a goal region around the
///   goal position (rrt, sst), or it is the closest candidate found.
/// * The others carry no plan.
///
/// [`PlanOutcome::normalised`] keeps this rule: a run stopped by its limits
/// with a candidate in hand is `Approximate`, with the limit in its reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// Exact: a plan within tolerance of the start and the goal state at
    /// every joint, certified free of collisions.
    Solved,
    /// Approximate: the plan ends inside the planner's goal region around
    /// the goal position (any velocity, any attitude), not at the goal state.
    GoalRegion,
    /// Approximate: the closest candidate found (outside tolerance).
    Approximate,
    /// Nothing usable was found before the limits.
    NotFound,
    /// No plan exists: a sound geometric proof shows that no path of the
    /// body's centre joins the start to the goal while the body, grown by
    /// the planner's clearance margin, keeps clear of the obstacles (the
    /// reason says what blocks it). A longer time limit would not help.
    Infeasible,
    /// The time limit was reached with no plan.
    TimeLimit,
    /// The iteration limit was reached with no plan.
    IterationLimit,
    /// The run was cancelled with no plan.
    Cancelled,
}

impl PlanStatus {
    /// Whether the run produced an exact plan (within tolerance of the goal
    /// state).
    pub fn is_solved(self) -> bool {
        self == PlanStatus::Solved
    }

    /// Whether the run produced a plan that is not exact.
    pub fn is_approximate(self) -> bool {
        matches!(self, PlanStatus::GoalRegion | PlanStatus::Approximate)
    }
}

/// What a planner can do, so front ends ask instead of discovering it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Capabilities {
    /// Reaches the goal state exactly (within tolerance), not a region.
    pub exact_goal: bool,
    /// May return an approximate plan when no exact one was found.
    pub approximate_solutions: bool,
    /// Keeps improving its plan until the time limit (always, or when a
    /// parameter asks, as global-local's `improve`).
    pub optimizing: bool,
    /// Uses several threads.
    pub multithreaded: bool,
}

impl Capabilities {
    /// None of them (the default), for `..Capabilities::NONE` in a constant.
    pub const NONE: Capabilities = Capabilities {
        exact_goal: false,
        approximate_solutions: false,
        optimizing: false,
        multithreaded: false,
    };

    /// All of them.
    pub const ALL: Capabilities = Capabilities {
        exact_goal: true,
        approximate_solutions: true,
        optimizing: true,
        multithreaded: true,
    };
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

impl PlanOutcome {
    /// This outcome with its status made to follow [`PlanStatus`]'s rule:
    /// a plan that is not exact under a status that means "no plan"
    /// (stopped by the time or iteration limit, or cancelled) becomes
    /// `Approximate`, the stop recorded in the reason; `Solved` or
    /// `GoalRegion` with no plan become `NotFound`.
    pub fn normalised(mut self) -> Self {
        let stopped = match self.status {
            PlanStatus::TimeLimit => Some("stopped by the time limit"),
            PlanStatus::IterationLimit => Some("stopped by the iteration limit"),
            PlanStatus::Cancelled => Some("cancelled"),
            PlanStatus::NotFound => Some("not found"),
            PlanStatus::Infeasible => Some("infeasible"),
            _ => None,
        };
        match (&self.plan, stopped) {
            (Some(_), Some(why)) => {
                self.status = PlanStatus::Approximate;
                self.reason = Some(match self.reason.take() {
                    Some(r) => format!("{why}: {r}; the best candidate is not within tolerance"),
                    None => format!("{why}; the best candidate is not within tolerance"),
                });
            }
            (None, None) => self.status = PlanStatus::NotFound,
            _ => {}
        }
        self
    }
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

impl Stop {
    /// The status of a run this stopped before it had a plan.
    pub fn status(self) -> PlanStatus {
        match self {
            Stop::Cancelled => PlanStatus::Cancelled,
            Stop::TimeLimit => PlanStatus::TimeLimit,
        }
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
    /// Checks `params` as [`Self::solve`] does before it plans: each value
    /// against its descriptor (unknown names with the nearest valid one)
    /// and any check across parameters; every error at once. Front ends
    /// ask it before they start (the bench before its first run). The
    /// default checks against [`Self::parameters`] only.
    fn check_params(&self, params: &ParamValues) -> Result<(), PlannerError> {
        params
            .validate(&self.parameters())
            .map_err(PlannerError::Params)
    }
    /// Plans. Validates `params` (as [`Self::check_params`]) and `problem`
    /// first and returns every error at once; then streams events to
    /// `events` until done or `stop` fires (the caller's time limit or
    /// cancel), returning its best candidate then.
    fn solve(
        &self,
        problem: &Problem,
        simulator: &dyn Simulator,
        params: &ParamValues,
        stop: &Termination,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(status: PlanStatus, plan: bool) -> PlanOutcome {
        PlanOutcome {
            status,
            plan: plan.then(Plan::default),
            reason: Some("why".into()),
        }
    }

    #[test]
    fn a_candidate_stopped_by_a_limit_is_approximate_with_the_limit_named() {
        let o = outcome(PlanStatus::TimeLimit, true).normalised();
        assert_eq!(o.status, PlanStatus::Approximate);
        let r = o.reason.unwrap();
        assert!(r.starts_with("stopped by the time limit: why"), "{r}");
        assert_eq!(
            outcome(PlanStatus::Cancelled, true).normalised().status,
            PlanStatus::Approximate
        );
    }

    #[test]
    fn statuses_that_promise_a_plan_without_one_become_not_found() {
        for s in [
            PlanStatus::Solved,
            PlanStatus::GoalRegion,
            PlanStatus::Approximate,
        ] {
            assert_eq!(outcome(s, false).normalised().status, PlanStatus::NotFound);
        }
        for s in [
            PlanStatus::TimeLimit,
            PlanStatus::Cancelled,
            PlanStatus::IterationLimit,
            PlanStatus::Infeasible,
        ] {
            assert_eq!(outcome(s, false).normalised().status, s);
        }
        for s in [PlanStatus::Solved, PlanStatus::GoalRegion] {
            assert_eq!(outcome(s, true).normalised().status, s);
        }
    }
}
