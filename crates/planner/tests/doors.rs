//! Narrow passages: a square airframe through doors it fits only square
//! to them (assets/bench/doors-box/, made by scripts/make_door_problems.py
//! --body box), and through windows at three heights
//! (assets/bench/windows/ and windows-box/, `--opening window`).

use quadplan_core::load_problem;
use std::path::PathBuf;

fn bench_problem(family: &str, name: &str) -> quadplan_core::Problem {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/bench")
        .join(family)
        .join(name);
    load_problem(&path).unwrap()
}

mod common;
use common::{assert_exact_and_certified, solved_run, within};

#[test]
fn a_square_airframe_flies_through_three_doors_it_fits_only_square_to() {
    // door-0: a grown side of 0.793 m in 0.9 m doors (its diagonal, 1.12
    // m, does not fit). With uniformly random pool yaws none of seeds 0-4
    // found a path in 20 s; the pool's yaws at the start's and its multiples of
    // 45° find one (about a second here; 120 s is a safety net).
    let problem = bench_problem("doors-box", "door-0.toml");
    let (outcome, _) = solved_run(&problem, &[("seed", 0.0)], &within(120.0));
    assert_exact_and_certified(&problem, outcome.plan.as_ref().unwrap());
}

#[test]
fn a_sphere_threads_three_windows_at_three_heights() {
    // window-9: windows 0.538 m square, the grown sphere 0.417 m across,
    // the second window 0.9 m lower than the first and the third 1.5 m
    // higher than the second. With only the nearest obstacle's row per
    // sample, the local search carried the samples in a window into the
    // frame's other sides and through the walls, and no seed was solved
    // in 20 s; with the witness rows it is solved in its first local
    // search (about 0.3 s here).
    let problem = bench_problem("windows", "window-9.toml");
    let (outcome, _) = solved_run(&problem, &[("seed", 0.0)], &within(120.0));
    assert_exact_and_certified(&problem, outcome.plan.as_ref().unwrap());
}

#[test]
fn a_box_airframe_threads_windows_with_seven_centimetres_to_spare() {
    // window-7 of windows-box: the grown box 7.4 cm narrower than its
    // windows. The passage analysis found no corridor within its cells
    // while the way it refined wandered along the walls (the widest ways
    // tie in open space, where the distances are capped); of the widest
    // ways it now refines the one through the fewest undecided cells, and
    // lays a corridor.
    let problem = bench_problem("windows-box", "window-7.toml");
    let (outcome, events) = solved_run(&problem, &[("seed", 0.0)], &within(120.0));
    assert!(
        events
            .iter()
            .any(|e| e.description.starts_with("passage: a corridor")),
        "no corridor"
    );
    assert_exact_and_certified(&problem, outcome.plan.as_ref().unwrap());
}
