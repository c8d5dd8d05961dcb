//! Narrow passages: a square airframe through doors it fits only square
//! to them (assets/bench/doors-box/, made by scripts/make_door_problems.py
//! --body box).

use quadplan_core::check::check_plan;
use quadplan_core::{Planner, StepEvent, load_problem};
use quadplan_planner::GlobalLocal;
use std::path::PathBuf;

mod common;
use common::{params, sim, within};

#[test]
fn a_square_airframe_flies_through_three_doors_it_fits_only_square_to() {
    // door-0: a grown side of 0.793 m in 0.9 m doors (its diagonal, 1.12
    // m, does not fit). With uniformly random pool yaws no seed found a
    // path in 20 s; the pool's yaws at the start's and its multiples of
    // 45° find one (about a second here; 120 s is a safety net).
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/bench/doors-box/door-0.toml");
    let problem = load_problem(&path).unwrap();
    let mut events: Vec<StepEvent> = Vec::new();
    let outcome = GlobalLocal
        .solve(
            &problem,
            sim().as_ref(),
            &params(&[("seed", 0.0)]),
            &within(120.0),
            &mut events,
        )
        .unwrap();
    assert!(outcome.status.is_solved(), "{:?}", outcome.reason);
    let chk =
        check_plan(&problem, sim().as_ref(), outcome.plan.as_ref().unwrap()).expect("simulates");
    assert!(chk.violations.max() <= 1e-6, "gap {}", chk.violations.max());
    assert_eq!(chk.touching_samples + chk.outside_samples, 0);
    assert!(chk.certificate.certified(), "not certified");
}
