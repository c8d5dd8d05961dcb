//! Every demo problem in `assets/problems/` loads, survives a save and
//! reload unchanged, and is solved by the default planner with a plan that
//! an independent re-simulation accepts at 1e-6 with no sample penetrating
//! an obstacle or leaving the bounds and every actuator within its limits;
//! likewise the six dynobench quadrotor problems.

use quadplan_core::check::check_plan;
use quadplan_core::{CancelToken, ParamValues, Problem, Termination, load_problem};
use quadplan_tests::{demo_problems, dynobench_problems};

/// global-local is deterministic for a run its time limit does not cut:
/// these runs end solved (or on their rounds), and the limit
/// ([`GUARD_SECS`]) only guards a loaded machine, so what they test does
/// not depend on the clock.
fn params(seed: u64) -> ParamValues {
    let mut v = ParamValues::default();
    v.set("seed", seed as f64);
    v
}

/// The time limit of every run here, s.
const GUARD_SECS: f64 = 600.0;

#[test]
fn the_suite_has_at_least_six_problems_each_saying_what_it_tests() {
    let files = demo_problems();
    assert!(files.len() >= 6, "{files:?}");
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            text.starts_with("# "),
            "{}: the first line should say what the problem tests",
            f.display()
        );
    }
}

#[test]
fn every_demo_problem_round_trips_through_its_file_format() {
    for f in demo_problems().into_iter().chain(dynobench_problems()) {
        let p = load_problem(&f).unwrap_or_else(|e| panic!("{e}"));
        let text = p.to_toml();
        let q = Problem::from_toml_str(&text, &f).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(p.start, q.start, "{}", f.display());
        assert_eq!(p.goal, q.goal, "{}", f.display());
        assert_eq!(p.quadrotor, q.quadrotor, "{}", f.display());
        assert_eq!(p.bounds, q.bounds, "{}", f.display());
        assert_eq!(p.limits, q.limits, "{}", f.display());
        assert_eq!(
            p.scene.obstacles().len(),
            q.scene.obstacles().len(),
            "{}",
            f.display()
        );
    }
}

fn solve_and_check(problem: &Problem, name: &str, seed: u64) {
    let registry = quadplan_builtin::builtin_registry();
    let planner = registry.planner("global-local").expect("global-local");
    let sim = registry.simulator("rk45", &ParamValues::default()).unwrap();
    let outcome = planner
        .solve(
            problem,
            sim.as_ref(),
            &params(seed),
            &Termination::with_time_limit(CancelToken::new(), GUARD_SECS),
            &mut Vec::new(),
        )
        .unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
    assert!(
        outcome.status.is_solved(),
        "{name} seed {seed}: {:?}",
        outcome.status
    );
    let plan = outcome.plan.expect("a solved run has a plan");
    let check = check_plan(problem, sim.as_ref(), &plan).unwrap();
    assert!(
        check.passes(1e-6),
        "{name} seed {seed}: gaps {:?}, {} colliding, {} outside, {} segments beyond the actuator limits, {} samples beyond a limit, certificate {:?}",
        check.violations,
        check.touching_samples,
        check.outside_samples,
        check.actuator_violations,
        check.limit_samples,
        check.certificate.listed
    );
    assert!(check.certificate.certified(), "{name} seed {seed}");
}

#[test]
fn global_local_solves_every_demo_problem_to_1e_6() {
    for f in demo_problems() {
        let p = load_problem(&f).unwrap_or_else(|e| panic!("{e}"));
        solve_and_check(&p, &f.display().to_string(), 0);
    }
}

#[test]
fn both_tasks_of_the_earlier_tool_are_solved_for_several_seeds() {
    for f in demo_problems() {
        let stem = f.file_stem().unwrap().to_string_lossy().to_string();
        if stem == "clear" || stem == "wall" {
            let p = load_problem(&f).unwrap();
            for seed in 1..4 {
                solve_and_check(&p, &stem, seed);
            }
        }
    }
}

#[test]
fn global_local_solves_the_six_dynobench_quadrotor_problems_to_1e_6() {
    // Checked with the problems' own rotor limit (max_actuator) and
    // collision sphere, as check_plan always does.
    let files = dynobench_problems();
    assert_eq!(files.len(), 6, "{files:?}");
    for f in files {
        let p = load_problem(&f).unwrap_or_else(|e| panic!("{e}"));
        assert!(p.quadrotor.max_actuator.is_some() && p.quadrotor.collision.is_some());
        solve_and_check(&p, &f.display().to_string(), 0);
    }
}
