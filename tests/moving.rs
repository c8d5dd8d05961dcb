//! Obstacles that move on known paths (`[[scene.moving]]`, see
//! `quadplan_core::moving`): every bad value is named at its place; a
//! problem saves and reloads the same; `check` certifies plans against them
//! in continuous time, naming an interval where one passes between two
//! samples and the hover at the goal after arrival; global-local waits for
//! a sliding door and slips between the sweeps of a crossing box, and solves
//! every problem of the moving bench family, its plans touching nothing when
//! re-simulated at 10 kHz.

use quadplan_core::check::check_plan;
use quadplan_core::motion::Unproved;
use quadplan_core::validity::penetrates_at;
use quadplan_core::{Actuators, Plan, Problem, Segment, Simulator, load_problem};
use quadplan_sim::Rk45Simulator;
use std::path::{Path, PathBuf};

fn parse(text: &str) -> Result<Problem, String> {
    Problem::from_toml_str(text, Path::new("moving.toml")).map_err(|e| e.to_string())
}

/// A problem in an empty room with one moving obstacle given by `moving`
/// (the lines of its `[[scene.moving]]` table).
fn room_with(moving: &str) -> String {
    format!(
        "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [3.0, 0.0, 1.0]\n\
         [scene]\nbounds = {{ min = [-1.0, -3.0, 0.0], max = [4.0, 3.0, 2.0] }}\n\
         [[scene.moving]]\n{moving}\n"
    )
}

#[test]
fn every_bad_moving_value_is_named_at_its_line_and_column() {
    let good_path = "path = [ { t = 0.0, position = [1.5, -2.0, 1.0] }, { t = 4.0, position = [1.5, 2.0, 1.0] } ]";
    let cases = [
        (
            format!("box = {{ size = [0.4, -0.4, 2.0] }}\n{good_path}"),
            "moving.toml:8:7: scene.moving[0].box.size",
        ),
        (
            format!("sphere = 0.0\n{good_path}"),
            "moving.toml:8:10: scene.moving[0].sphere 0 must be a positive",
        ),
        (
            format!("sphere = 0.3\nbox = {{ size = [1.0, 1.0, 1.0] }}\n{good_path}"),
            "scene.moving[0]: give either box or sphere, not both",
        ),
        (
            good_path.to_string(),
            "scene.moving[0]: give its shape",
        ),
        (
            "sphere = 0.3\npath = []".to_string(),
            "moving.toml:9:8: scene.moving[0].path has no waypoint",
        ),
        (
            "sphere = 0.3\npath = [ { t = 1.0, position = [1.5, -2.0, 1.0] }, { t = 1.0, position = [1.5, 2.0, 1.0] } ]".to_string(),
            "moving.toml:9:52: scene.moving[0].path[1].t 1 must be later than path[0].t 1",
        ),
        (
            "sphere = 0.3\npath = [ { t = -1.0, position = [1.5, -2.0, 1.0] } ]".to_string(),
            "moving.toml:9:10: scene.moving[0].path[0].t -1 must be a finite time",
        ),
        (
            "sphere = 0.3\npath = [ { t = 0.0, position = [1.5, -2.0, nan] } ]".to_string(),
            "scene.moving[0].path[0].position",
        ),
        (
            "sphere = 0.3\npath = [ { t = 0.0, position = [1.5, -2.0, 1.0] }, { t = 0.001, position = [1.5, 2.0, 1.0] } ]".to_string(),
            "scene.moving[0].path[0] to path[1]: 4.0000e3 m/s is faster than 1000 m/s",
        ),
        (
            format!("sphere = 0.3\n{good_path}\nrepeat = \"loop\""),
            "moving.toml:10:10: scene.moving[0].repeat = \"loop\" needs the last waypoint's position",
        ),
        (
            "sphere = 0.3\npath = [ { t = 0.0, position = [1.5, -2.0, 1.0] } ]\nrepeat = \"reverse\"".to_string(),
            "needs at least two waypoints",
        ),
        (
            format!("sphere = 0.3\n{good_path}\nrepeat = \"sometimes\""),
            "moving.toml:10:10: unknown variant `sometimes`, expected one of `hold`, `loop`, `reverse`",
        ),
        (
            format!("sphere = 0.3\n{good_path}\nspeed = 2.0"),
            "moving.toml:10:1: unknown key `speed`; did you mean `sphere`?",
        ),
        (
            "sphere = 0.3\npath = [ { t = 0.0, position = [0.0, 0.0, 1.0] }, { t = 4.0, position = [0.0, 2.0, 1.0] } ]".to_string(),
            "moving.toml:1:1: start at [0, 0, 1]: the body overlaps the moving obstacle scene.moving[0] at t = 0",
        ),
        (
            "sphere = 0.3\npath = [ { t = 0.0, position = [3.0, 2.0, 1.0] }, { t = 4.0, position = [3.0, 0.0, 1.0] } ]".to_string(),
            "goal at [3, 0, 1]: the moving obstacle scene.moving[0] comes onto it",
        ),
        (
            "sphere = 0.3\npath = [ { t = 0.0, position = [3.0, -2.0, 1.0] }, { t = 4.0, position = [3.0, 2.0, 1.0] } ]\nrepeat = \"reverse\"".to_string(),
            "goal at [3, 0, 1]: the moving obstacle scene.moving[0] comes onto it",
        ),
    ];
    for (table, expected) in cases {
        let text = room_with(&table);
        let err = parse(&text).expect_err(&table);
        assert!(
            err.contains(expected),
            "{table}\n  gave: {err}\n  want: {expected}"
        );
    }
    // Passing through the goal once, under hold, leaves it clear later.
    let once = "sphere = 0.3\npath = [ { t = 0.0, position = [3.0, -2.0, 1.0] }, { t = 4.0, position = [3.0, 2.0, 1.0] } ]";
    parse(&room_with(once)).expect("the goal is clear after t = 4 s");
}

#[test]
fn a_problem_with_moving_obstacles_saves_and_reloads_the_same() {
    for f in quadplan_tests::moving_demo_problems() {
        let p = load_problem(&f).unwrap_or_else(|e| panic!("{e}"));
        assert!(!p.scene.moving().is_empty(), "{}", f.display());
        let q = Problem::from_toml_str(&p.to_toml(), &f).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(p.scene.moving(), q.scene.moving(), "{}", f.display());
        assert_eq!(p.source.moving, q.source.moving);
    }
}

/// A quadcopter hovering at (0, 0, 1) for 0.1 s (its body 0.3 × 0.3 ×
/// 0.1 m, top face at z = 1.05) while a thin slab (2 cm in x and z, 40 cm
/// in y) crosses above it along x at 100 m/s, its centre over the body's at
/// t = 0.0525 s: half-way between the samples at 0.050 and 0.055 s, where it
/// is 0.25 m to either side, clear of the body. `gap` is how far the slab's
/// underside passes above the body's top (negative: through it).
fn slab_over_a_hover(gap: f64) -> (Problem, Plan) {
    let z = 1.05 + 0.01 + gap;
    let text = format!(
        "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [0.0, 0.0, 1.0]\n\
         [scene]\nbounds = {{ min = [-6.0, -1.0, 0.0], max = [6.0, 1.0, 2.0] }}\n\
         [[scene.moving]]\nbox = {{ size = [0.02, 0.4, 0.02] }}\n\
         path = [ {{ t = 0.0, position = [-5.25, 0.0, {z}] }}, {{ t = 0.1, position = [4.75, 0.0, {z}] }} ]\n"
    );
    hover_in_place(&text, 0.1)
}

#[test]
fn a_box_crossing_between_two_samples_is_caught_and_its_interval_named() {
    let sim = Rk45Simulator::default();
    let (problem, plan) = slab_over_a_hover(-0.002);
    let check = check_plan(&problem, &sim, &plan).unwrap();
    assert_eq!(check.touching_samples, 0, "no sample sees it");
    assert!(!check.certificate.certified());
    assert!(!check.passes(1e-6));
    let named = &check.certificate.listed;
    assert!(!named.is_empty());
    for i in named {
        assert!(
            i.from_secs >= 0.050 - 1e-9 && i.to_secs <= 0.055 + 1e-9,
            "{i}: between the samples at 0.050 and 0.055 s"
        );
        assert!(
            matches!(i.why, Unproved::Penetrates { .. } | Unproved::TooClose),
            "{i}"
        );
    }
    // Its twin, 5 mm higher, passes 3 mm above the body: proved clear.
    let (problem, plan) = slab_over_a_hover(0.003);
    let check = check_plan(&problem, &sim, &plan).unwrap();
    assert!(
        check.certificate.certified(),
        "{:?}",
        check.certificate.listed
    );
    assert!(check.passes(1e-6));
}

/// A plan that hovers in place for 0.5 s and ends at the goal, its start;
/// a sphere (radius 0.2 m) sweeps along x through `y` between t = 2 and 4 s
/// and parks beyond.
fn early_arrival(y: f64) -> (Problem, Plan) {
    let text = format!(
        "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [0.0, 0.0, 1.0]\n\
         [scene]\nbounds = {{ min = [-3.0, -3.0, 0.0], max = [3.0, 3.0, 2.0] }}\n\
         [[scene.moving]]\nsphere = 0.2\n\
         path = [ {{ t = 2.0, position = [-2.0, {y}, 1.0] }}, {{ t = 4.0, position = [2.0, {y}, 1.0] }} ]\n"
    );
    hover_in_place(&text, 0.5)
}

/// The problem `text` (its start its goal) and a plan hovering at its start
/// for `duration` s.
fn hover_in_place(text: &str, duration: f64) -> (Problem, Plan) {
    let problem = parse(text).unwrap();
    let plan = Plan::from_segments(vec![Segment {
        start: problem.start,
        actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
        duration,
    }]);
    (problem, plan)
}

#[test]
fn a_plan_whose_hover_at_the_goal_is_later_hit_fails_the_check() {
    let sim = Rk45Simulator::default();
    let (problem, plan) = early_arrival(0.0);
    let check = check_plan(&problem, &sim, &plan).unwrap();
    assert!(!check.passes(1e-6));
    let hit = check
        .certificate
        .listed
        .iter()
        .find(|i| matches!(i.why, Unproved::GoalHit { obstacle: 0 }))
        .expect("the hover after arrival is hit");
    // The sphere's surface meets the body's side (x = −0.15) when its
    // centre is at x = −0.35: t = 2 + 1.65/2 s.
    assert!((hit.from_secs - 0.5).abs() < 1e-9, "{hit}");
    assert!((hit.to_secs - 2.825).abs() < 1e-3, "{hit}");
    assert!(hit.to_string().contains("hovering at the goal"), "{hit}");
    // The same sweep 0.5 m to the side misses the hovering body.
    let (problem, plan) = early_arrival(0.5);
    assert!(check_plan(&problem, &sim, &plan).unwrap().passes(1e-6));
}

fn solve(problem: &Problem, seed: u64) -> Plan {
    let plan = quadplan_tests::solve_and_check(problem, seed, 120.0);
    assert_eq!(contacts_at_10_khz(problem, &plan), 0);
    plan
}

/// Samples of `plan` re-simulated every 0.1 ms (10 kHz) in which the body
/// penetrates an obstacle, the moving ones where they are then: an
/// independent look at what the certificate proves.
fn contacts_at_10_khz(problem: &Problem, plan: &Plan) -> usize {
    let sim = Rk45Simulator::default();
    let mut t0 = 0.0;
    let mut contacts = 0;
    for seg in &plan.segments {
        let samples = sim.sample(&problem.quadrotor, seg, 1e-4).unwrap();
        contacts += samples
            .iter()
            .filter(|s| penetrates_at(problem, &s.state, t0 + s.time_secs))
            .count();
        t0 += seg.duration;
    }
    contacts
}

#[test]
fn global_local_waits_for_the_sliding_door_and_passes_between_the_sweeps() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/problems/moving");
    let door = load_problem(&root.join("sliding_door.toml")).unwrap();
    let plan = solve(&door, 0);
    // The panel is closed until t = 5 s: a flight through the door (x =
    // 3) cannot be there before then.
    let sim = Rk45Simulator::default();
    let (samples, _) = quadplan_core::check::sample_plan(&door, &sim, &plan).unwrap();
    let through = samples
        .iter()
        .find(|s| s.state.pos_in_world.x > 3.0)
        .expect("it goes through");
    assert!(
        through.time_secs > 5.0,
        "through the door at {} s",
        through.time_secs
    );
    let crossing = load_problem(&root.join("crossing.toml")).unwrap();
    solve(&crossing, 0);
}

/// Every problem of the moving bench family (`assets/bench/moving/`,
/// `scripts/make_moving_problems.py`) is solved by global-local, seed 0:
/// exact, certified, and touching nothing when re-simulated at 10 kHz.
#[test]
fn global_local_solves_the_moving_family_and_no_plan_touches_at_10_khz() {
    let files = quadplan_tests::moving_bench_problems();
    assert_eq!(files.len(), 30);
    for f in files {
        let p = load_problem(&f).unwrap_or_else(|e| panic!("{e}"));
        // `solve` asserts Solved, the certified check and no contact at 10 kHz.
        solve(&p, 0);
    }
}
