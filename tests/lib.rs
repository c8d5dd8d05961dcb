//! Workspace-level tests of quadplan (the tests are in `suite.rs`), and the
//! README's library example, compiled and run as a doc test.
#![doc = include_str!("../README.md")]

use quadplan_core::check::check_plan;
use quadplan_core::{CancelToken, ParamValues, Plan, Problem, Termination};
use std::path::PathBuf;

pub mod fuzz;

/// The demo problems in `assets/problems/`, by file stem, sorted.
pub fn demo_problems() -> Vec<PathBuf> {
    problems_in("../assets/problems")
}

/// The dynobench quadrotor problems in `assets/problems/dynobench/`, sorted.
pub fn dynobench_problems() -> Vec<PathBuf> {
    problems_in("../assets/problems/dynobench")
}

/// The demo problems with moving obstacles in `assets/problems/moving/`,
/// sorted.
pub fn moving_demo_problems() -> Vec<PathBuf> {
    problems_in("../assets/problems/moving")
}

/// The moving-obstacle bench family in `assets/bench/moving/`, sorted.
pub fn moving_bench_problems() -> Vec<PathBuf> {
    problems_in("../assets/bench/moving")
}

/// global-local's plan of `problem` with `seed` within `time_limit` s,
/// asserted solved and passing the certified check at 1e-6.
pub fn solve_and_check(problem: &Problem, seed: u64, time_limit: f64) -> Plan {
    let registry = quadplan_builtin::builtin_registry();
    let planner = registry.planner("global-local").expect("global-local");
    let sim = registry
        .simulator("rk45", &ParamValues::default())
        .expect("rk45");
    let mut params = ParamValues::default();
    params.set("seed", seed as f64);
    let outcome = planner
        .solve(
            problem,
            sim.as_ref(),
            &params,
            &Termination::with_time_limit(CancelToken::new(), time_limit),
            &mut Vec::new(),
        )
        .expect("the planner runs");
    assert!(outcome.status.is_solved(), "{:?}", outcome.status);
    let plan = outcome.plan.expect("a solved run has a plan");
    let check = check_plan(problem, sim.as_ref(), &plan).expect("simulates");
    assert!(
        check.passes(1e-6),
        "gaps {:?}, certificate {:?}",
        check.violations,
        check.certificate.listed
    );
    plan
}

fn problems_in(relative: &str) -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}
