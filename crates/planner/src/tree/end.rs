//! How a sampling planner's run begins and ends: the problem checked and
//! hover found (or the run ends at once), the start already in the goal,
//! and the one `Finished` event every run ends with.

use super::SamplingSettings;
use crate::outcome::{already_at_goal, metrics_violations};
use quadplan_core::{
    EventSink, Exploration, Plan, PlanOutcome, PlanStatus, PlannerError, Problem, Simulator,
    StepEvent, StepKind,
};
use std::time::{Duration, Instant};

/// `events`, with `exploration` attached to the first event that has none
/// (the last lines of a tree ride on the event that follows it).
pub(crate) fn attaching(
    events: &mut dyn EventSink,
    exploration: Exploration,
) -> impl FnMut(StepEvent) + '_ {
    let mut pending = Some(exploration);
    move |mut e: StepEvent| {
        if e.exploration.is_none() {
            e.exploration = pending.take();
        }
        events.event(e);
    }
}

/// Emits the `Finished` event for `plan` and returns the outcome, its
/// status by [`PlanOutcome::normalised`]'s rule (the event says both when
/// they differ: "finished: Approximate (TimeLimit) ...").
pub(crate) fn finish(
    events: &mut dyn EventSink,
    t_start: Instant,
    status: PlanStatus,
    plan: Option<Plan>,
    description: String,
    timings: &[(&str, f64)],
) -> PlanOutcome {
    // Unsolved: the description says why (limit, tree size, how far the
    // nearest node is from the goal).
    let reason =
        (!status.is_solved()).then(|| description.trim_start_matches("finished: ").to_string());
    let outcome = PlanOutcome {
        status,
        plan,
        reason,
    }
    .normalised();
    let description = if outcome.status == status {
        description
    } else {
        description.replacen(
            &format!("finished: {status:?}"),
            &format!("finished: {:?} ({status:?})", outcome.status),
            1,
        )
    };
    let mut e = StepEvent::note(
        StepKind::Finished,
        t_start.elapsed().as_secs_f64(),
        description,
    );
    e.violations = outcome.plan.as_ref().and_then(metrics_violations);
    e.plan_duration_secs = outcome.plan.as_ref().map(Plan::duration_secs);
    e.within_tolerance = outcome.status.is_solved();
    e.plan = outcome.plan.clone();
    e.timings = timings.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    events.event(e);
    outcome
}

/// Largest gap between start and goal at which a start in the goal region
/// counts as the exact goal state (the default tolerance of the exact-goal
/// planners).
const START_AT_GOAL_TOLERANCE: f64 = 1e-6;

/// [`already_at_goal`] for the sampling planners: the start lies in the
/// goal region.
pub(crate) fn start_in_goal_region(
    problem: &Problem,
    sim: &dyn Simulator,
    planner: &str,
    s: &SamplingSettings,
    events: &mut dyn EventSink,
) -> Option<PlanOutcome> {
    let inside = s.goal.contains(&problem.goal, &problem.start);
    already_at_goal(
        problem,
        sim,
        planner,
        s.seed,
        inside,
        "in the goal region",
        // Exact only when the start is the goal state itself.
        if problem.start.max_abs_diff(&problem.goal) <= START_AT_GOAL_TOLERANCE {
            PlanStatus::Solved
        } else {
            PlanStatus::GoalRegion
        },
        events,
    )
}

/// How every sampling planner's run begins: the problem is checked (its
/// errors are the planner's error), the hover actuator is found (by
/// bisection with the simulator, as `global-local` does), and `at_goal`
/// answers when the start already counts as the goal. `Ok(Ok(hover))`: the
/// run goes on; `Ok(Err(outcome))`: it has ended, through [`finish`]
/// (`NotFound` without hover) or `at_goal`'s answer.
pub(crate) fn prepare(
    problem: &Problem,
    sim: &dyn Simulator,
    t_start: Instant,
    events: &mut dyn EventSink,
    at_goal: impl FnOnce(&mut dyn EventSink) -> Option<PlanOutcome>,
) -> Result<Result<f64, PlanOutcome>, PlannerError> {
    let errors = problem.validate();
    if !errors.is_empty() {
        return Err(PlannerError::Problem(errors));
    }
    let hover = match quadplan_core::hover_actuator_by_bisection(sim, &problem.quadrotor) {
        Ok(h) => h,
        Err(e) => {
            let d = format!("finished: NotFound; no hover actuator value: {e}");
            let done = finish(events, t_start, PlanStatus::NotFound, None, d, &[]);
            return Ok(Err(done));
        }
    };
    Ok(at_goal(events).map_or(Ok(hover), Err))
}

/// The deadline `secs` from `t_start`.
pub(crate) fn deadline_after(t_start: Instant, secs: f64) -> Instant {
    t_start + Duration::from_secs_f64(secs)
}
