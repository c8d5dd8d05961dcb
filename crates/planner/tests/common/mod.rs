//! Helpers shared by the planner integration tests.

use quadplan_core::math::Vec3;
use quadplan_core::{
    Bounds, CancelToken, DEFAULT_TIME_LIMIT_SECS, ParamValues, Problem, Quadrotor, State,
    Termination, load_problem,
};
use std::path::PathBuf;

/// A global-local run on `problem` with the parameters `pairs` until
/// `stop`: its outcome and events.
#[allow(dead_code)]
pub fn global_local_run(
    problem: &Problem,
    pairs: &[(&str, f64)],
    stop: &Termination,
) -> (quadplan_core::PlanOutcome, Vec<quadplan_core::StepEvent>) {
    use quadplan_core::Planner;
    let mut events = Vec::new();
    let outcome = quadplan_planner::GlobalLocal
        .solve(problem, sim().as_ref(), &params(pairs), stop, &mut events)
        .unwrap();
    (outcome, events)
}

/// [`global_local_run`], which must end solved.
#[allow(dead_code)]
pub fn solved_run(
    problem: &Problem,
    pairs: &[(&str, f64)],
    stop: &Termination,
) -> (quadplan_core::PlanOutcome, Vec<quadplan_core::StepEvent>) {
    let (outcome, events) = global_local_run(problem, pairs, stop);
    assert!(outcome.status.is_solved(), "{:?}", outcome.reason);
    (outcome, events)
}

/// Asserts that `plan` re-simulated against `problem` joins within 1e-6
/// (the goal included), touches nothing, stays in bounds and is certified.
#[allow(dead_code)]
pub fn assert_exact_and_certified(problem: &Problem, plan: &quadplan_core::Plan) {
    let chk = quadplan_core::check::check_plan(problem, sim().as_ref(), plan).expect("simulates");
    let gap = chk.violations.max();
    assert!(gap <= 1e-6, "largest gap (goal included) {gap}");
    assert_eq!(chk.touching_samples + chk.outside_samples, 0);
    assert!(chk.certificate.certified(), "not certified");
}

/// A demo problem from `assets/problems/`.
#[allow(dead_code)]
pub fn asset(name: &str) -> Problem {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/problems")
        .join(name);
    load_problem(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Parameter values from name–value pairs.
#[allow(dead_code)]
pub fn params(pairs: &[(&str, f64)]) -> ParamValues {
    let mut v = ParamValues::default();
    for (k, x) in pairs {
        v.set(k, *x);
    }
    v
}

/// A run's termination: `secs` from now (or a cancel nobody sends).
#[allow(dead_code)]
pub fn within(secs: f64) -> Termination {
    Termination::with_time_limit(CancelToken::new(), secs)
}

/// The termination of a run given no time limit by its caller: the CLI's
/// and the app's default.
#[allow(dead_code)]
pub fn limit() -> Termination {
    within(DEFAULT_TIME_LIMIT_SECS)
}

/// This crate's planners and `quadplan-sim`'s simulators, registered as
/// `quadplan_builtin::builtin_registry` does (that crate depends on this
/// one, so its tests cannot use it).
#[allow(dead_code)]
pub fn builtin_registry() -> quadplan_core::Registry {
    let mut r = quadplan_core::Registry::with_core_views();
    quadplan_sim::register(&mut r);
    quadplan_planner::register(&mut r);
    r
}

/// The adaptive simulator of the registry.
pub fn sim() -> Box<dyn quadplan_core::Simulator> {
    builtin_registry()
        .simulator("rk45", &ParamValues::default())
        .unwrap()
}

/// A goal inside a closed box of walls.
#[allow(dead_code)]
pub fn sealed() -> Problem {
    let (c, r, t) = ([3.0, 3.0, 1.5], 0.6, 0.1);
    let mut boxes = Vec::new();
    for axis in 0..3 {
        for side in [-1.0, 1.0] {
            let mut min = [c[0] - r - t, c[1] - r - t, c[2] - r - t];
            let mut max = [c[0] + r + t, c[1] + r + t, c[2] + r + t];
            if side < 0.0 {
                max[axis] = c[axis] - r;
            } else {
                min[axis] = c[axis] + r;
            }
            boxes.push(Bounds { min, max });
        }
    }
    Problem::new(
        "sealed goal",
        Quadrotor::default(),
        State::at_rest(Vec3::new(0.5, 0.5, 1.0)),
        State::at_rest(Vec3::new(3.0, 3.0, 1.5)),
        boxes,
        Some(Bounds {
            min: [0.0, 0.0, 0.0],
            max: [5.0, 5.0, 3.0],
        }),
    )
    .unwrap()
}
