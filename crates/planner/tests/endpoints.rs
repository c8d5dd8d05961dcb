//! Endpoints on or near surfaces, and degenerate problems, for every
//! planner of the registry: answers, never panics.

use quadplan_core::check::check_plan;
use quadplan_core::math::Vec3;
use quadplan_core::{
    CancelToken, ParamValues, PlanStatus, Planner, Problem, State, StepEvent, StepKind, Termination,
};
use quadplan_planner::GlobalLocal;
use std::time::{Duration, Instant};

mod common;
use common::{asset, builtin_registry, sealed, sim, within};

fn plan_with(
    planner: &dyn Planner,
    problem: &Problem,
    time_limit: f64,
) -> (quadplan_core::PlanOutcome, Vec<StepEvent>) {
    let mut events = Vec::new();
    let outcome = planner
        .solve(
            problem,
            sim().as_ref(),
            &ParamValues::default(),
            &within(time_limit),
            &mut events,
        )
        .unwrap_or_else(|e| panic!("{}: {e}", planner.name()));
    (outcome, events)
}

#[test]
fn take_off_from_the_floor_and_land_on_a_platform() {
    let problem = asset("takeoff.toml");
    let (outcome, _) = plan_with(&GlobalLocal, &problem, 20.0);
    assert_eq!(outcome.status, PlanStatus::Solved);
    let plan = outcome.plan.unwrap();
    let check = check_plan(&problem, sim().as_ref(), &plan).unwrap();
    assert!(check.passes(1e-6), "{check:?}");
    // It really left the floor and came down on the platform.
    let top = plan
        .samples
        .iter()
        .map(|s| s.state.pos_in_world.z)
        .fold(0.0, f64::max);
    assert!(top > 1.2, "it must fly over the 1.2 m wall, got {top}");
    let end = check.segment_ends.last().unwrap();
    assert!((end.pos_in_world.z - 0.551).abs() < 1e-6);
}

#[test]
fn a_start_two_centimetres_from_a_wall_is_plannable() {
    // The wall's face is at x = 4.1 and the arms 0.15 m long: a centre at
    // x = 4.27 leaves 2 cm, inside the 5 cm margin. The goal is behind it.
    let mut problem = asset("wall.toml");
    problem.start = State::at_rest(Vec3::new(4.27, 1.0, 1.0));
    assert!(problem.validate().is_empty());
    let (outcome, _) = plan_with(&GlobalLocal, &problem, 20.0);
    assert_eq!(outcome.status, PlanStatus::Solved, "{:?}", outcome.reason);
    let check = check_plan(&problem, sim().as_ref(), &outcome.plan.unwrap()).unwrap();
    assert!(check.passes(1e-6), "{check:?}");
}

#[test]
fn start_equal_to_goal_is_solved_at_once_by_every_planner() {
    let mut problem = asset("wall.toml");
    problem.goal = problem.start;
    for planner in builtin_registry().planners() {
        let t = Instant::now();
        let (outcome, events) = plan_with(planner.as_ref(), &problem, 5.0);
        assert_eq!(outcome.status, PlanStatus::Solved, "{}", planner.name());
        assert!(
            t.elapsed() < Duration::from_secs(1),
            "{}: not at once",
            planner.name()
        );
        let plan = outcome.plan.unwrap();
        assert_eq!(plan.duration_secs(), 0.0);
        let check = check_plan(&problem, sim().as_ref(), &plan).unwrap();
        assert!(check.passes(1e-12), "{}: {check:?}", planner.name());
        let last = events.last().unwrap();
        assert_eq!(last.kind, StepKind::Finished);
        assert!(last.within_tolerance && last.description.contains("at once"));
    }
}

#[test]
fn an_enclosed_goal_is_proved_or_not_found_within_the_time_limit_with_a_reason_by_every_planner() {
    let problem = sealed();
    for planner in builtin_registry().planners() {
        let t = Instant::now();
        let (outcome, events) = plan_with(planner.as_ref(), &problem, 0.5);
        assert!(!outcome.status.is_solved(), "{}", planner.name());
        // Generous for a shared machine; lateness is measured in benches.
        assert!(t.elapsed() < Duration::from_secs(5), "{}", planner.name());
        let reason = outcome
            .reason
            .unwrap_or_else(|| panic!("{}: no reason", planner.name()));
        let last = events.last().unwrap();
        assert_eq!(last.kind, StepKind::Finished);
        if planner.name() == "global-local" {
            // Its passage analysis proves that no path exists.
            assert_eq!(outcome.status, PlanStatus::Infeasible);
            assert!(
                reason.starts_with("no path for the grown body: it needs 0.100 m"),
                "{reason}"
            );
        } else {
            // The sampling planners say which limit stopped them and how
            // far from the goal their best plan ends.
            assert!(
                reason.contains("TimeLimit")
                    && (reason.contains("goal error") || reason.contains("nearest the goal")),
                "{}: {reason}",
                planner.name()
            );
        }
        // The last event says the reason, or both say the same after the
        // status ("... in 0.504 s after 3634 iterations, ...").
        let after_status = |t: &str| t.split_once(" in ").map(|(_, rest)| rest.to_string());
        assert!(
            last.description.contains(&reason)
                || after_status(&last.description).is_some_and(|d| reason.contains(&d)),
            "{}: {} / {reason}",
            planner.name(),
            last.description
        );
    }
}

/// The caller owns the run's time. A deadline already passed when `solve`
/// is called stops every planner at its first check, before it has a plan,
/// on a problem each of them plans otherwise (deterministic: the deadline
/// has passed however fast the machine is); the status and the reason say
/// it was the time limit, and the run still ends with its `Finished` event.
#[test]
fn a_deadline_the_caller_has_passed_stops_every_planner_before_a_plan() {
    let problem = asset("clear.toml");
    for planner in builtin_registry().planners() {
        let name = planner.name();
        let stop = Termination::with_time_limit(CancelToken::new(), 0.0);
        let mut events = Vec::new();
        let t = Instant::now();
        let outcome = planner
            .solve(
                &problem,
                sim().as_ref(),
                &ParamValues::default(),
                &stop,
                &mut events,
            )
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        // Generous for a shared machine: the planners' own limits (10 s
        // and more) are not what stopped them.
        assert!(t.elapsed() < Duration::from_secs(5), "{name}");
        assert!(outcome.plan.is_none(), "{name}: {:?}", outcome.status);
        let reason = outcome.reason.unwrap_or_default();
        match outcome.status {
            PlanStatus::TimeLimit => assert!(reason.starts_with("TimeLimit"), "{name}: {reason}"),
            // global-local says it found no path before the time limit.
            PlanStatus::NotFound => {
                assert!(reason.contains("before the time limit"), "{name}: {reason}")
            }
            other => panic!("{name}: {other:?} ({reason})"),
        }
        let last = events.last().unwrap();
        assert_eq!(last.kind, StepKind::Finished, "{name}");
        assert!(!last.within_tolerance, "{name}");
    }
}
