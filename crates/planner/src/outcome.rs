//! How every planner of this crate ends: the finished plan, checked and
//! certified for its metrics, and the answer when the start is already the
//! goal.

use quadplan_core::plan::PlanMetrics;
use quadplan_core::{
    Actuators, EventSink, Plan, PlanOutcome, PlanStatus, Problem, Segment, Simulator, StepEvent,
    StepKind, Termination, Violations,
};

/// Least time the final check of a plan gets after the run's deadline, s.
pub(crate) const FINISH_CHECK_SECS: f64 = 0.01;

/// [`already_at_goal`] for the planners with an exact goal: the start lies
/// within `tolerance` of the goal state.
pub(crate) fn start_within_tolerance(
    problem: &Problem,
    sim: &dyn Simulator,
    planner: &str,
    seed: u64,
    tolerance: f64,
    events: &mut dyn EventSink,
) -> Option<PlanOutcome> {
    let at_goal = problem.start.max_abs_diff(&problem.goal) <= tolerance;
    let why = format!("within the tolerance {tolerance:.1e} of the goal");
    already_at_goal(
        problem,
        sim,
        planner,
        seed,
        at_goal,
        &why,
        PlanStatus::Solved,
        events,
    )
}

/// The answer when the start already counts as the goal (`at_goal`, for
/// the reason `why`): a plan of one zero-length segment at hover from the
/// start (it ends where it starts, so its goal error is the start's),
/// solved at once; `None` otherwise. Every planner of this crate asks this
/// first.
pub(crate) fn already_at_goal(
    problem: &Problem,
    sim: &dyn Simulator,
    planner: &str,
    seed: u64,
    at_goal: bool,
    why: &str,
    status: PlanStatus,
    events: &mut dyn EventSink,
) -> Option<PlanOutcome> {
    if !at_goal {
        return None;
    }
    let exact = status.is_solved();
    let segment = Segment {
        start: problem.start,
        actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
        duration: 0.0,
    };
    let plan = finished_plan(
        problem,
        sim,
        vec![segment],
        planner,
        seed,
        exact,
        &Termination::never(),
    );
    events.event(StepEvent {
        kind: StepKind::Finished,
        elapsed_secs: 0.0,
        description: format!(
            "finished: {status:?} at once: the start is {why} (goal error {:.3e}); the plan is one segment of 0 s",
            problem.start.max_abs_diff(&problem.goal)
        ),
        iterations: None,
        violations: metrics_violations(&plan),
        plan_duration_secs: Some(0.0),
        within_tolerance: exact,
        plan: Some(plan.clone()),
        min_clearance_m: None,
        trust_radius: None,
        exploration: None,
        timings: Default::default(),
    });
    Some(PlanOutcome {
        status,
        plan: Some(plan),
        reason: (!exact).then(|| format!("the start is {why}, not at the goal state")),
    })
}

/// The final plan of a run: `segments` with the planner's name, the seed,
/// the problem's name and whether it is within tolerance; re-simulated by
/// [`check_plan`](quadplan_core::check::check_plan) for its metrics (gaps,
/// goal error, touching samples), with samples for display at about 50 per
/// second. Shared by every planner of this crate.
pub(crate) fn finished_plan(
    problem: &Problem,
    sim: &dyn Simulator,
    segments: Vec<Segment>,
    planner: &str,
    seed: u64,
    solved: bool,
    stop: &Termination,
) -> Plan {
    // The check may use what is left of the run's time, and at least
    // FINISH_CHECK_SECS; cut short, the plan has no metrics.
    let budget = stop
        .remaining_secs()
        .unwrap_or(f64::INFINITY)
        .max(FINISH_CHECK_SECS);
    let check_stop = Termination::never().within(budget);
    let mut plan = Plan::from_segments(segments);
    plan.planner = Some(planner.to_string());
    plan.seed = Some(seed);
    plan.problem = Some(problem.name.clone());
    plan.within_tolerance = Some(solved);
    // Keep the samples for display at about 50 per second.
    let every = ((0.02 / quadplan_core::check::CHECK_STEP_SECS) as usize).max(1);
    let mut shown = Vec::new();
    let mut count = 0usize;
    let mut last = None;
    let checked =
        quadplan_core::check::check_plan_with(problem, sim, &plan, &check_stop, &mut |s| {
            if count.is_multiple_of(every) || s.time_secs == 0.0 {
                shown.push(*s);
                last = None;
            } else {
                last = Some(*s);
            }
            count += 1;
        });
    if let Ok(check) = checked
        && check.certificate.stopped.is_none()
    {
        plan.metrics = PlanMetrics {
            start_gap: Some(check.violations.start),
            max_joint_gap: Some(check.violations.max_joint()),
            goal_gap: Some(check.violations.goal),
            touching_samples: Some(check.touching_samples + check.outside_samples),
        };
        plan.certified = Some(check.certificate.certified());
        shown.extend(last);
        plan.samples = shown;
    }
    plan
}

/// The violations a finished plan's metrics report (the joints as one
/// entry, the largest), for the `Finished` event.
pub(crate) fn metrics_violations(p: &Plan) -> Option<Violations> {
    Some(Violations {
        start: p.metrics.start_gap?,
        joints: vec![p.metrics.max_joint_gap?],
        goal: p.metrics.goal_gap?,
    })
}
