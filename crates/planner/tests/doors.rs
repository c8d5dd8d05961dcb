//! Narrow passages: a square airframe through doors it fits only square
//! to them (assets/bench/doors-box/, made by scripts/make_door_problems.py
//! --body box).

use quadplan_core::load_problem;
use std::path::PathBuf;

mod common;
use common::{assert_exact_and_certified, solved_run, within};

#[test]
fn a_square_airframe_flies_through_three_doors_it_fits_only_square_to() {
    // door-0: a grown side of 0.793 m in 0.9 m doors (its diagonal, 1.12
    // m, does not fit). With uniformly random pool yaws none of seeds 0-4
    // found a path in 20 s; the pool's yaws at the start's and its multiples of
    // 45° find one (about a second here; 120 s is a safety net).
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/bench/doors-box/door-0.toml");
    let problem = load_problem(&path).unwrap();
    let (outcome, _) = solved_run(&problem, &[("seed", 0.0)], &within(120.0));
    assert_exact_and_certified(&problem, outcome.plan.as_ref().unwrap());
}
