//! Global-local's anytime improvement (`improve`): every improvement is an
//! exact, certified plan strictly shorter than the one before, and the cost
//! threshold ends the run.

use quadplan_core::{PlanOutcome, StepEvent, StepKind, Termination};

mod common;
use common::{assert_exact_and_certified, asset, solved_run, within};

/// A global-local run on the demo problem `problem` with the parameters
/// `pairs` until `stop`, which must end solved: its outcome and events.
fn solved(
    problem: &str,
    pairs: &[(&str, f64)],
    stop: &Termination,
) -> (PlanOutcome, Vec<StepEvent>) {
    solved_run(&asset(problem), pairs, stop)
}

#[test]
fn improvements_strictly_shorten_the_flight_each_exact_and_certified_until_the_threshold() {
    let problem = asset("wall.toml");
    // The first exact plan, as a run without improvement returns it.
    let (first, plain) = solved("wall.toml", &[("seed", 0.0)], &within(600.0));
    let first = first.plan.unwrap();
    assert!(plain.iter().all(|e| e.kind != StepKind::Improved));
    let threshold = 0.8 * first.duration_secs();
    // The threshold, not the clock, ends the run (600 s is a safety net).
    let (best, events) = solved(
        "wall.toml",
        &[
            ("seed", 0.0),
            ("improve", 1.0),
            ("cost_threshold", threshold),
        ],
        &within(600.0),
    );
    let best = best.plan.unwrap();
    let improved: Vec<&StepEvent> = events
        .iter()
        .filter(|e| e.kind == StepKind::Improved)
        .collect();
    assert!(!improved.is_empty(), "no improvement");
    let mut previous = first.duration_secs();
    for e in &improved {
        let plan = e.plan.as_ref().expect("an improvement carries its plan");
        let d = plan.duration_secs();
        assert_eq!(e.plan_duration_secs, Some(d));
        assert!(d < previous, "{d} s is not shorter than {previous} s");
        previous = d;
        assert!(e.within_tolerance);
        assert_exact_and_certified(&problem, plan);
    }
    // The run ended at the first plan within the threshold, and returned it.
    let last = improved.last().unwrap();
    assert!(
        previous <= threshold,
        "ended at {previous} s > {threshold} s"
    );
    assert!(
        improved[..improved.len() - 1]
            .iter()
            .all(|e| e.plan_duration_secs.unwrap() > threshold)
    );
    assert_eq!(best.segments, last.plan.as_ref().unwrap().segments);
    let finished = events.last().unwrap();
    assert_eq!(finished.kind, StepKind::Finished);
    assert!(finished.elapsed_secs < 600.0);
}

#[test]
fn without_a_time_limit_improvement_ends_after_rounds_that_find_nothing_shorter() {
    // A library caller's `Termination::never()`: no clock, no threshold;
    // the run still ends, solved, once `max_rounds` rounds in a row found
    // no shorter plan.
    let (outcome, events) = solved(
        "clear.toml",
        &[("seed", 0.0), ("improve", 1.0), ("max_rounds", 2.0)],
        &Termination::never(),
    );
    assert!(outcome.reason.is_none(), "{:?}", outcome.reason);
    let best = outcome.plan.unwrap().duration_secs();
    let last_improved = events
        .iter()
        .rev()
        .find(|e| e.kind == StepKind::Improved)
        .and_then(|e| e.plan_duration_secs);
    if let Some(d) = last_improved {
        assert_eq!(d, best, "the run returns its last improvement");
    }
}
