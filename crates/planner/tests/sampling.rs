//! The sampling planners `rrt`, `sst` and `rrt+sqp` on the earlier tool's
//! tasks and on bad input: plans join exactly and stay clear, reach the
//! goal region (or the exact goal for `rrt+sqp`), are deterministic for a
//! seed, and runs cancel promptly.

use quadplan_core::check::check_plan;
use quadplan_core::math::Vec3;
use quadplan_core::{
    CancelToken, ParamValues, PlanOutcome, PlanStatus, Planner, PlannerError, Problem, State,
    StepEvent, StepKind, Termination,
};
use quadplan_planner::{GoalRegion, Rrt, RrtSqp, SamplingSettings, Sst};
use std::time::{Duration, Instant};

mod common;
use common::{asset, limit, params, sealed, sim, within};

/// Runs `planner` with parameters `p` within `secs` of the clock.
fn solve(
    planner: &dyn Planner,
    problem: &Problem,
    p: &ParamValues,
    secs: f64,
) -> (PlanOutcome, Vec<StepEvent>) {
    let mut events = Vec::new();
    let outcome = planner
        .solve(problem, sim().as_ref(), p, &within(secs), &mut events)
        .unwrap();
    (outcome, events)
}

/// Re-simulates the plan: start and joints exactly joined (the node states
/// are the simulated ends), no sample touching or outside, and the end in
/// `region`.
fn assert_region_plan(problem: &Problem, outcome: &PlanOutcome, region: GoalRegion, what: &str) {
    // Inside a goal region is an approximate solution, never `Solved`.
    assert_eq!(
        outcome.status,
        PlanStatus::GoalRegion,
        "{what}: {:?}",
        outcome.reason
    );
    let plan = outcome.plan.as_ref().unwrap();
    let check = check_plan(problem, sim().as_ref(), plan).unwrap();
    assert_eq!(check.violations.start, 0.0, "{what}");
    assert_eq!(
        check.violations.max_joint(),
        0.0,
        "{what}: {:?}",
        check.violations
    );
    assert_eq!(
        (check.touching_samples, check.outside_samples),
        (0, 0),
        "{what}"
    );
    let end = check.segment_ends.last().unwrap();
    assert!(region.contains(&problem.goal, end), "{what}: end {end:?}");
    assert_eq!(plan.metrics.goal_gap, Some(check.violations.goal), "{what}");
    assert_eq!(plan.metrics.touching_samples, Some(0), "{what}");
    // In the region, not within tolerance of the goal state.
    assert_eq!(plan.within_tolerance, Some(false), "{what}");
}

/// At the default goal region (0.5 m, 1 m/s, 0.5 rad) `rrt` reaches the
/// region of `wall.toml` on 3 of 4 seeds in 10 s, of `clear.toml` (a 2 m
/// climb) on 1 of 4; these seeds reach it in about a second (and, being
/// deterministic, always do), `clear.toml` with a 1 m goal radius.
#[test]
fn rrt_reaches_the_goal_region_on_wall_and_clear() {
    let wall = asset("wall.toml");
    let clear = asset("clear.toml");
    let runs = [(&wall, 1.0, 0.5), (&wall, 3.0, 0.5), (&clear, 0.0, 1.0)];
    for (problem, seed, radius) in runs {
        let p = params(&[("seed", seed), ("goal_radius", radius)]);
        // The runs are deterministic: the limit only guards a loaded
        // machine (seed 1 on the wall needs some 250k iterations).
        let (outcome, events) = solve(&Rrt, problem, &p, 600.0);
        let what = format!("{} seed {seed}", problem.name);
        let region = GoalRegion {
            radius,
            ..SamplingSettings::default().goal
        };
        assert_region_plan(problem, &outcome, region, &what);
        let last = events.last().unwrap();
        assert_eq!(last.kind, StepKind::Finished);
        assert!(!last.within_tolerance && last.plan.is_some());
        assert!(
            events[..events.len() - 1]
                .iter()
                .all(|e| e.kind == StepKind::Progress)
        );
    }
}

/// `sst` on `wall.toml` (deterministic: the iteration limit ends the run):
/// a plan in the goal region, then shorter ones, each reported.
#[test]
fn sst_finds_and_improves_a_plan() {
    let problem = asset("wall.toml");
    let p = params(&[("seed", 3.0), ("max_iterations", SST_ITERATIONS)]);
    let (outcome, events) = solve(&Sst, &problem, &p, 60.0);
    assert_region_plan(&problem, &outcome, SamplingSettings::default().goal, "sst");
    let better: Vec<f64> = events
        .iter()
        .filter(|e| e.kind == StepKind::Progress && e.plan.is_some())
        .map(|e| e.plan_duration_secs.unwrap())
        .collect();
    assert!(better.len() >= 2, "{better:?}");
    assert!(better.windows(2).all(|w| w[1] < w[0]), "{better:?}");
    let plan = outcome.plan.unwrap();
    assert!((plan.duration_secs() - better.last().unwrap()).abs() < 1e-9);
}

/// The time limit of runs that their budgets end long before.
const GUARD_SECS: f64 = 600.0;

/// Iterations of the `sst` test run.
const SST_ITERATIONS: f64 = 60_000.0;

/// `rrt+sqp` with its rounds cut by budgets, not the clock: each round's
/// tree ends at `max_nodes` (its `rrt_time_limit` and the run's time limit,
/// [`GUARD_SECS`], only guard a loaded machine), the run at `max_rounds`;
/// so the same seed gives the same rounds on any machine.
fn rrt_sqp_budget(seed: u64) -> ParamValues {
    params(&[
        ("seed", seed as f64),
        ("rrt_time_limit", GUARD_SECS),
        ("max_nodes", 1000.0),
        ("max_rounds", 4.0),
    ])
}

#[test]
fn rrt_sqp_snaps_to_the_exact_goal() {
    let problem = asset("clear.toml");
    for seed in 0..2 {
        let (outcome, events) = solve(&RrtSqp, &problem, &rrt_sqp_budget(seed), GUARD_SECS);
        assert_eq!(outcome.status, PlanStatus::Solved, "seed {seed}");
        let plan = outcome.plan.unwrap();
        let check = check_plan(&problem, sim().as_ref(), &plan).unwrap();
        assert!(check.passes(1e-6), "seed {seed}: {:?}", check.violations);
        assert!(
            events
                .iter()
                .any(|e| e.kind == StepKind::LocalSearch && e.within_tolerance)
        );
        assert_eq!(plan.planner.as_deref(), Some("rrt+sqp"));
        assert_eq!(plan.within_tolerance, Some(true));
    }
}

/// On `wall.toml` seed 1 (trees of 1000 nodes, so the same on any
/// machine) the first round's local search fails: a second round grows a
/// fresh tree, and its local search snaps.
#[test]
fn rrt_sqp_tries_a_fresh_tree_when_the_local_search_fails() {
    let problem = asset("wall.toml");
    let (outcome, events) = solve(&RrtSqp, &problem, &rrt_sqp_budget(1), GUARD_SECS);
    assert_eq!(outcome.status, PlanStatus::Solved);
    let local: Vec<bool> = events
        .iter()
        .filter(|e| e.kind == StepKind::LocalSearch)
        .map(|e| e.within_tolerance)
        .collect();
    assert_eq!(
        local,
        [false, true],
        "one failed round, then one that snaps"
    );
    assert!(
        events
            .iter()
            .any(|e| e.description.starts_with("round 2: rrt")),
        "the second round grew its own tree"
    );
    let check = check_plan(&problem, sim().as_ref(), &outcome.plan.unwrap()).unwrap();
    assert!(check.passes(1e-6), "{:?}", check.violations);
}

#[test]
fn same_seed_gives_the_same_plan_bit_for_bit() {
    let problem = asset("wall.toml");
    let run = |planner: &dyn Planner, p: &ParamValues| {
        solve(planner, &problem, p, 60.0).0.plan.unwrap().to_json()
    };
    let p = params(&[("seed", 3.0)]);
    assert_eq!(run(&Rrt, &p), run(&Rrt, &p));
    let p = params(&[("seed", 7.0), ("max_iterations", 3000.0)]);
    assert_eq!(run(&Sst, &p), run(&Sst, &p));
    let other = params(&[("seed", 4.0), ("max_iterations", 3000.0)]);
    assert_ne!(run(&Sst, &p), run(&Sst, &other));
}

#[test]
fn cancel_returns_promptly_with_cancelled_status() {
    let planners: [std::sync::Arc<dyn Planner>; 3] = [
        std::sync::Arc::new(Rrt),
        std::sync::Arc::new(Sst),
        std::sync::Arc::new(RrtSqp),
    ];
    for planner in planners {
        let problem = sealed();
        let cancel = CancelToken::new();
        let c2 = cancel.clone();
        let p2 = planner.clone();
        let handle = std::thread::spawn(move || {
            let out = p2.solve(
                &problem,
                sim().as_ref(),
                &ParamValues::default(),
                &Termination::with_time_limit(c2, GUARD_SECS),
                &mut Vec::new(),
            );
            (out, Instant::now())
        });
        std::thread::sleep(Duration::from_millis(300));
        let asked = Instant::now();
        cancel.cancel();
        let (out, done) = handle.join().unwrap();
        let out = out.unwrap();
        // With a candidate in hand a cancelled run is approximate and says
        // it was cancelled; without one it is `Cancelled`.
        match out.status {
            PlanStatus::Cancelled => assert!(out.plan.is_none()),
            PlanStatus::Approximate => assert!(
                out.reason
                    .as_deref()
                    .is_some_and(|r| r.starts_with("cancelled")),
                "{}: {:?}",
                planner.name(),
                out.reason
            ),
            other => panic!("{}: {other:?}", planner.name()),
        }
        assert!(
            done.duration_since(asked) < Duration::from_secs(2),
            "{}",
            planner.name()
        );
        if let Some(plan) = out.plan {
            assert_eq!(plan.within_tolerance, Some(false));
        }
    }
}

#[test]
fn sealed_goal_ends_at_the_time_limit_with_the_nearest_node() {
    let problem = sealed();
    let start = Instant::now();
    let (outcome, events) = solve(&Rrt, &problem, &ParamValues::default(), 0.5);
    assert_eq!(outcome.status, PlanStatus::Approximate);
    let reason = outcome.reason.as_deref().unwrap();
    assert!(reason.starts_with("stopped by the time limit"), "{reason}");
    assert!(start.elapsed() < Duration::from_secs(5));
    let plan = outcome.plan.unwrap();
    assert_eq!(plan.within_tolerance, Some(false));
    assert_eq!(plan.metrics.touching_samples, Some(0));
    assert!(!events.last().unwrap().within_tolerance);
}

#[test]
fn bad_parameters_are_all_reported_before_running() {
    let problem = asset("wall.toml");
    let bad = params(&[
        ("goal_radius", -1.0),
        ("goal_bais", 0.1),
        ("seed", 1.5),
        ("min_duration", 2.0),
        ("max_duration", 1.0),
    ]);
    for planner in [&Rrt as &dyn Planner, &Sst, &RrtSqp] {
        let err = planner
            .solve(&problem, sim().as_ref(), &bad, &limit(), &mut Vec::new())
            .unwrap_err();
        let PlannerError::Params(list) = err else {
            panic!("{err:?}")
        };
        assert_eq!(list.len(), 4, "{}: {list:?}", planner.name());
        assert!(
            list.iter()
                .any(|e| e.message.contains("did you mean \"goal_bias\"")),
            "{list:?}"
        );
        assert!(
            list.iter()
                .any(|e| e.message.contains("above max_duration")),
            "{list:?}"
        );
    }
    let err = Sst.solve(
        &problem,
        sim().as_ref(),
        &params(&[("witness_radius", f64::NAN)]),
        &limit(),
        &mut Vec::new(),
    );
    assert!(matches!(err, Err(PlannerError::Params(l)) if l.len() == 1));
}

#[test]
fn start_touching_an_obstacle_is_refused() {
    let mut problem = asset("wall.toml");
    problem.start = State::at_rest(Vec3::new(4.05, 1.0, 1.0));
    for planner in [&Rrt as &dyn Planner, &Sst, &RrtSqp] {
        let err = planner.solve(
            &problem,
            sim().as_ref(),
            &ParamValues::default(),
            &limit(),
            &mut Vec::new(),
        );
        assert!(
            matches!(err, Err(PlannerError::Problem(_))),
            "{}",
            planner.name()
        );
    }
}

#[test]
fn the_registry_offers_every_planner_and_both_simulators() {
    let r = common::builtin_registry();
    for name in ["global-local", "rrt", "sst", "rrt+sqp"] {
        let p = r.planner(name).unwrap_or_else(|| panic!("{name} missing"));
        assert!(
            ParamValues::defaults(&p.parameters())
                .validate(&p.parameters())
                .is_ok()
        );
    }
    assert!(r.planner("sst").unwrap().capabilities().optimizing);
    assert!(r.planner("rrt+sqp").unwrap().capabilities().exact_goal);
    assert!(r.simulator("rk4", &params(&[("step", 0.005)])).is_ok());
    assert!(r.simulator("rk4", &params(&[("step", 0.0)])).is_err());
}

/// A plan found with RK4 (step 0.01 s) re-simulated by RK45: its joints no
/// longer meet exactly, but within RK4's accuracy at its step.
#[test]
fn rrt_plan_with_rk4_joins_within_rk4_accuracy_under_rk45() {
    let problem = asset("wall.toml");
    let r = common::builtin_registry();
    let rk4 = r.simulator("rk4", &ParamValues::default()).unwrap();
    let p = params(&[("seed", 3.0)]);
    let outcome = Rrt
        .solve(&problem, rk4.as_ref(), &p, &within(30.0), &mut Vec::new())
        .unwrap();
    assert_eq!(outcome.status, PlanStatus::GoalRegion);
    let plan = outcome.plan.unwrap();
    let exact = check_plan(&problem, rk4.as_ref(), &plan).unwrap();
    assert_eq!(exact.violations.max_joint(), 0.0);
    let other = check_plan(&problem, sim().as_ref(), &plan).unwrap();
    let gap = other.violations.max_joint();
    assert!(gap > 0.0 && gap < 1e-4, "{:?}", other.violations);
}

/// Timings on the earlier tool's tasks; run with `--ignored --nocapture`
/// (in release for meaningful figures). Environment: `SEEDS` (default 5),
/// `PLANNERS` (comma-separated, default the three sampling planners),
/// `PROBLEMS` (default `clear.toml,wall.toml`), `TIME_LIMIT` (s, default
/// 20), `PARAMS` (`name=value,...`).
#[test]
#[ignore]
fn measure_solve_times() {
    let env = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
    let seeds: u64 = env("SEEDS", "5").parse().unwrap();
    let secs: f64 = env("TIME_LIMIT", "20").parse().unwrap();
    let mut p = ParamValues::default();
    for kv in env("PARAMS", "").split(',').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').unwrap();
        p.set(k, v.parse().unwrap());
    }
    let registry = common::builtin_registry();
    for name in env("PLANNERS", "rrt,sst,rrt+sqp").split(',') {
        let planner = registry.planner(name).unwrap();
        for problem_name in env("PROBLEMS", "clear.toml,wall.toml").split(',') {
            let problem = asset(problem_name);
            let (mut solved, mut times) = (0, Vec::new());
            for seed in 0..seeds {
                let mut p = p.clone();
                p.set("seed", seed as f64);
                let t = Instant::now();
                let (outcome, events) = solve(planner.as_ref(), &problem, &p, secs);
                let secs = t.elapsed().as_secs_f64();
                if outcome.status.is_solved() {
                    solved += 1;
                    times.push(secs);
                }
                println!(
                    "{name:8} {problem_name:11} seed {seed}: {secs:.3} s; {}",
                    events.last().unwrap().description
                );
            }
            times.sort_by(f64::total_cmp);
            println!(
                "{name:8} {problem_name:11}: solved {solved}/{seeds}, median time {:?}",
                times.get(times.len() / 2)
            );
        }
    }
}

/// Every edge of a tree, as the events' exploration lines give them:
/// reset once at the start, then grown; each edge starts at the root or at
/// the end of an earlier edge.
fn assert_tree_lines(events: &[StepEvent], root: &State, what: &str) -> usize {
    use quadplan_core::ExplorationLayer;
    let trees: Vec<&quadplan_core::Exploration> = events
        .iter()
        .filter_map(|e| e.exploration.as_ref())
        .filter(|x| x.layer == ExplorationLayer::Tree)
        .collect();
    assert!(!trees.is_empty(), "{what}: no tree lines");
    assert!(trees[0].reset, "{what}: the first batch starts the tree");
    assert!(trees[1..].iter().all(|x| !x.reset), "{what}: one tree");
    let p = root.pos_in_world;
    let mut ends = vec![[p.x as f32, p.y as f32, p.z as f32]];
    for line in trees.iter().flat_map(|x| &x.lines) {
        assert!(
            ends.contains(&line[0]),
            "{what}: edge from nowhere {line:?}"
        );
        ends.push(line[1]);
    }
    ends.len() - 1
}

#[test]
fn rrt_and_sst_stream_their_trees_as_exploration_lines() {
    let problem = asset("wall.toml");
    let (_, events) = solve(
        &Rrt,
        &problem,
        &params(&[("seed", 1.0), ("goal_radius", 0.5)]),
        30.0,
    );
    let edges = assert_tree_lines(&events, &problem.start, "rrt");
    let nodes = format!("tree of {} nodes", edges + 1);
    assert!(
        events.last().unwrap().description.contains(&nodes),
        "every edge sent: {nodes} vs {}",
        events.last().unwrap().description
    );
    let (_, events) = solve(
        &Sst,
        &problem,
        &params(&[("seed", 3.0), ("max_iterations", 3000.0)]),
        30.0,
    );
    let edges = assert_tree_lines(&events, &problem.start, "sst");
    assert!(edges > 10, "{edges} sst edges");
}
