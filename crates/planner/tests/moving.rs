//! `rrt`, `sst` and `rrt+sqp` among obstacles that move on known paths: a sliding
//! door that opens late (the plan must wait and pass after it opens) and a
//! corridor crossed by a box going back and forth. Every plan is
//! re-simulated by `check_plan`: clear at every sample where the obstacles
//! are then, certified between samples, the hover at the goal clear after
//! arrival. Fixed seeds; `sst` is cut by `max_iterations`, not the clock,
//! so every run is deterministic and the time limit only guards a loaded
//! machine.

use quadplan_core::check::check_plan;
use quadplan_core::{PlanOutcome, PlanStatus, Planner, Problem};
use quadplan_planner::{Rrt, RrtSqp, Sst};
use std::path::Path;

mod common;
use common::{params, sim, within};

/// A wall at x = 2.0–2.1 with a 1 m door closed by a panel (its face at
/// x = 1.8–1.9) until t = 3 s, slid aside by t = 4 s.
const DOOR: &str = r#"
name = "sliding door: closed until 3 s, open by 4 s"
[start]
position = [1.0, 0.0, 1.0]
[goal]
position = [3.2, 0.0, 1.0]
[scene]
boxes = [
  { min = [2.0, -2.0, 0.0], max = [2.1, -0.5, 2.2] },
  { min = [2.0, 0.5, 0.0], max = [2.1, 2.0, 2.2] },
]
bounds = { min = [0.0, -2.0, 0.0], max = [4.5, 2.0, 2.2] }
[[scene.moving]]
box = { size = [0.1, 1.2, 2.2] }
path = [ { t = 0.0, position = [1.85, 0.0, 1.1] }, { t = 3.0, position = [1.85, 0.0, 1.1] }, { t = 4.0, position = [1.85, 1.3, 1.1] } ]
"#;

/// When the door panel starts to slide, s.
const DOOR_OPENS: f64 = 3.0;

/// A corridor 1.8 m wide along x, crossed at x = 2 by a 0.4 m box going
/// from wall to wall and back at 1 m/s.
const CROSSING: &str = r#"
name = "corridor crossed by a box going back and forth at 1 m/s"
[start]
position = [0.5, 0.0, 1.0]
[goal]
position = [3.5, 0.0, 1.0]
[scene]
boxes = [
  { min = [0.0, -1.0, 0.0], max = [4.0, -0.9, 2.0] },
  { min = [0.0, 0.9, 0.0], max = [4.0, 1.0, 2.0] },
]
bounds = { min = [0.0, -1.0, 0.0], max = [4.0, 1.0, 2.0] }
[[scene.moving]]
box = { size = [0.4, 0.4, 2.0] }
path = [ { t = 0.0, position = [2.0, -0.7, 1.0] }, { t = 1.4, position = [2.0, 0.7, 1.0] } ]
repeat = "reverse"
"#;

fn problem(text: &str) -> Problem {
    Problem::from_toml_str(text, Path::new("moving.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn run(planner: &dyn Planner, problem: &Problem, pairs: &[(&str, f64)]) -> PlanOutcome {
    planner
        .solve(
            problem,
            sim().as_ref(),
            &params(pairs),
            &within(120.0),
            &mut Vec::new(),
        )
        .unwrap()
}

/// The plan reaches the goal region, joins exactly, touches nothing at any
/// sample (the obstacles where they are then) and is certified between
/// samples (which includes the hover at the goal after arrival); returns
/// its samples' (time, x) pairs.
fn assert_certified_region_plan(
    problem: &Problem,
    outcome: &PlanOutcome,
    what: &str,
) -> Vec<(f64, f64)> {
    assert_eq!(
        outcome.status,
        PlanStatus::GoalRegion,
        "{what}: {:?}",
        outcome.reason
    );
    let plan = outcome.plan.as_ref().expect("a plan");
    let check = check_plan(problem, sim().as_ref(), plan).expect("simulates");
    assert_eq!(check.violations.max_joint(), 0.0, "{what}");
    assert_eq!(
        (check.touching_samples, check.outside_samples),
        (0, 0),
        "{what}"
    );
    assert!(
        check.certificate.certified(),
        "{what}: not certified: {:?}",
        check.certificate
    );
    plan.samples
        .iter()
        .map(|s| (s.time_secs, s.state.pos_in_world.x))
        .collect()
}

/// The first time the centre is past the door's panel (x > 1.9).
fn door_crossing(samples: &[(f64, f64)]) -> f64 {
    samples
        .iter()
        .find(|(_, x)| *x > 1.9)
        .map_or(f64::INFINITY, |(t, _)| *t)
}

#[test]
fn rrt_waits_for_the_sliding_door_then_passes() {
    let door = problem(DOOR);
    for seed in [0.0, 1.0] {
        let outcome = run(&Rrt, &door, &[("seed", seed)]);
        let what = format!("rrt seed {seed}");
        let samples = assert_certified_region_plan(&door, &outcome, &what);
        let through = door_crossing(&samples);
        assert!(
            (DOOR_OPENS..f64::INFINITY).contains(&through),
            "{what}: through the door at {through} s"
        );
    }
}

#[test]
fn sst_waits_for_the_sliding_door_then_passes() {
    let door = problem(DOOR);
    let outcome = run(&Sst, &door, &[("seed", 0.0), ("max_iterations", 100_000.0)]);
    let samples = assert_certified_region_plan(&door, &outcome, "sst seed 0");
    let through = door_crossing(&samples);
    assert!(
        (DOOR_OPENS..f64::INFINITY).contains(&through),
        "through the door at {through} s"
    );
}

#[test]
fn rrt_crosses_the_corridor_between_the_passes_of_a_box() {
    let crossing = problem(CROSSING);
    let outcome = run(&Rrt, &crossing, &[("seed", 2.0)]);
    assert_certified_region_plan(&crossing, &outcome, "rrt seed 2");
}

#[test]
fn sst_crosses_the_corridor_between_the_passes_of_a_box() {
    let crossing = problem(CROSSING);
    let outcome = run(
        &Sst,
        &crossing,
        &[("seed", 3.0), ("max_iterations", 40_000.0)],
    );
    assert_certified_region_plan(&crossing, &outcome, "sst seed 3");
}

/// rrt+sqp: its tree (cut by `max_nodes`, not the clock) plans in space
/// and time, its local search closes the plan exactly with the clearance
/// at each sample's plan time; the door is passed after it opens.
#[test]
fn rrt_sqp_plans_exactly_through_the_sliding_door_and_the_crossing() {
    let budget = [("max_nodes", 20_000.0), ("rrt_time_limit", 100.0)];
    for (text, seed) in [(DOOR, 0.0), (CROSSING, 0.0)] {
        let p = problem(text);
        let mut pairs = vec![("seed", seed)];
        pairs.extend(budget);
        let outcome = run(&RrtSqp, &p, &pairs);
        assert_eq!(
            outcome.status,
            PlanStatus::Solved,
            "{}: {:?}",
            p.name,
            outcome.reason
        );
        let plan = outcome.plan.as_ref().expect("a plan");
        let check = check_plan(&p, sim().as_ref(), plan).expect("simulates");
        assert!(
            check.passes(1e-6),
            "{}: {:?}",
            p.name,
            check.certificate.listed
        );
        if text == DOOR {
            let samples: Vec<(f64, f64)> = plan
                .samples
                .iter()
                .map(|s| (s.time_secs, s.state.pos_in_world.x))
                .collect();
            let through = door_crossing(&samples);
            assert!(through >= DOOR_OPENS, "through the door at {through} s");
        }
    }
}
