//! The global–local planner on the earlier tool's tasks and on bad input.

use quadplan_core::check::check_plan;
use quadplan_core::math::Vec3;
use quadplan_core::{
    CancelToken, ParamValues, Planner, PlannerError, State, StepEvent, StepKind, Termination,
};
use quadplan_planner::GlobalLocal;
use std::time::{Duration, Instant};

mod common;
use common::{asset, limit, params, sealed, sim, within};

#[test]
fn same_seed_gives_the_same_plan_bit_for_bit_on_one_and_two_threads() {
    // The window without the passage analysis: the pool grows several
    // times in parallel before a clear path exists, then an SQP of some 25
    // iterations; long enough that a thread-dependent loop would show.
    // With the analysis (its grid is judged in parallel) the corridor
    // gives a clear path at once; the plan must not depend on the threads
    // either.
    let problem = asset("window.toml");
    let run = |threads: f64, analysis: f64| {
        let mut events: Vec<StepEvent> = Vec::new();
        let outcome = GlobalLocal
            .solve(
                &problem,
                sim().as_ref(),
                &params(&[
                    ("seed", 5.0),
                    ("threads", threads),
                    ("passage_analysis", analysis),
                ]),
                &within(600.0),
                &mut events,
            )
            .unwrap();
        assert!(outcome.status.is_solved());
        let rounds = events
            .iter()
            .filter(|e| e.kind == StepKind::ShortestPath)
            .count();
        (outcome.plan.unwrap().to_json(), rounds)
    };
    let (one, rounds) = run(1.0, 0.0);
    assert!(rounds >= 3, "the pool grew {rounds} times");
    assert_eq!((one, rounds), run(2.0, 0.0));
    assert_eq!(run(1.0, 1.0), run(2.0, 1.0));
}

#[test]
fn every_step_streams_an_event_with_violations_and_the_end_carries_the_plan() {
    let problem = asset("clear.toml");
    let mut events: Vec<StepEvent> = Vec::new();
    let outcome = GlobalLocal
        .solve(
            &problem,
            sim().as_ref(),
            &ParamValues::default(),
            &limit(),
            &mut events,
        )
        .unwrap();
    assert!(outcome.status.is_solved());
    let kinds: Vec<StepKind> = events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds.first(), Some(&StepKind::Generation));
    assert!(kinds.contains(&StepKind::ShortestPath));
    assert_eq!(kinds.last(), Some(&StepKind::Finished));
    let local = events
        .iter()
        .find(|e| e.kind == StepKind::LocalSearch)
        .unwrap();
    let v = local.violations.as_ref().unwrap();
    assert_eq!(
        v.joints.len() + 1,
        local.plan.as_ref().unwrap().segments.len()
    );
    assert!(local.within_tolerance && v.max() <= 1e-6);
    assert!(local.iterations.unwrap() > 0);
    assert!(
        events
            .windows(2)
            .all(|w| w[0].elapsed_secs <= w[1].elapsed_secs)
    );
    let last = events.last().unwrap();
    assert!(last.within_tolerance && !last.plan.as_ref().unwrap().samples.is_empty());
}

#[test]
fn the_final_plan_joins_all_twelve_variables_and_stays_clear() {
    let problem = asset("room.toml");
    let outcome = GlobalLocal
        .solve(
            &problem,
            sim().as_ref(),
            &ParamValues::default(),
            &limit(),
            &mut Vec::new(),
        )
        .unwrap();
    let plan = outcome.plan.unwrap();
    let check = check_plan(&problem, sim().as_ref(), &plan).unwrap();
    assert!(check.passes(1e-6), "{:?}", check.violations);
    assert_eq!(plan.metrics.touching_samples, Some(0));
}

#[test]
fn sealed_goal_without_the_passage_analysis_ends_not_found_at_the_time_limit_without_panic() {
    let problem = sealed();
    let start = Instant::now();
    let outcome = GlobalLocal
        .solve(
            &problem,
            sim().as_ref(),
            &params(&[("passage_analysis", 0.0)]),
            &within(1.0),
            &mut Vec::new(),
        )
        .unwrap();
    assert!(!outcome.status.is_solved(), "{:?}", outcome.status);
    assert!(
        start.elapsed() < Duration::from_secs(20),
        "the time limit was not honoured"
    );
    if let Some(plan) = outcome.plan {
        assert_eq!(plan.within_tolerance, Some(false));
    }
}

#[test]
fn cancel_returns_promptly_with_cancelled_status() {
    // Without the passage analysis, which would prove it unreachable first.
    let problem = sealed();
    let cancel = CancelToken::new();
    let c2 = cancel.clone();
    let handle = std::thread::spawn(move || {
        let out = GlobalLocal.solve(
            &problem,
            sim().as_ref(),
            &params(&[("passage_analysis", 0.0)]),
            &Termination::with_time_limit(c2, 600.0),
            &mut Vec::new(),
        );
        (out, Instant::now())
    });
    std::thread::sleep(Duration::from_millis(300));
    let asked = Instant::now();
    cancel.cancel();
    let (out, done) = handle.join().unwrap();
    assert_eq!(out.unwrap().status, quadplan_core::PlanStatus::Cancelled);
    // Generous bound for a shared test machine; the latency is measured in the bench.
    assert!(done.duration_since(asked) < Duration::from_secs(5));
}

#[test]
fn start_inside_an_obstacle_is_refused_with_a_clear_error() {
    let mut problem = asset("wall.toml");
    problem.start = State::at_rest(Vec3::new(4.05, 1.0, 1.0));
    let err = GlobalLocal
        .solve(
            &problem,
            sim().as_ref(),
            &ParamValues::default(),
            &limit(),
            &mut Vec::new(),
        )
        .unwrap_err();
    match err {
        PlannerError::Problem(list) => assert!(
            list.iter()
                .any(|m| m.contains("start") && m.contains("penetrates")),
            "{list:?}"
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_parameters_are_all_reported_before_running() {
    let problem = asset("wall.toml");
    let err = GlobalLocal
        .solve(
            &problem,
            sim().as_ref(),
            &params(&[("tolerance", -1.0), ("neighbors", 3.0), ("threads", 1.5)]),
            &limit(),
            &mut Vec::new(),
        )
        .unwrap_err();
    let PlannerError::Params(list) = err else {
        panic!("{err:?}")
    };
    assert_eq!(list.len(), 3, "{list:?}");
    assert!(
        list.iter()
            .any(|e| e.message.contains("did you mean \"neighbours\""))
    );
}

#[test]
fn each_sqp_iteration_is_a_step_before_its_local_search_and_the_pool_is_drawn() {
    use quadplan_core::ExplorationLayer;
    let problem = asset("clear.toml");
    let mut events: Vec<StepEvent> = Vec::new();
    GlobalLocal
        .solve(
            &problem,
            sim().as_ref(),
            &ParamValues::default(),
            &limit(),
            &mut events,
        )
        .unwrap();
    let local = events
        .iter()
        .position(|e| e.kind == StepKind::LocalSearch)
        .unwrap();
    let n = events[local].iterations.unwrap();
    let its = &events[local - n - 1..local];
    assert!(
        its.iter().all(|e| e.kind == StepKind::SqpIteration),
        "{n} iterations and the candidate before the local search"
    );
    for (k, e) in its.iter().enumerate() {
        assert_eq!(e.iterations, Some(k));
        assert!(e.plan.is_some() && e.violations.is_some() && e.trust_radius.is_some());
    }
    assert_eq!(
        its.last().unwrap().plan.as_ref().unwrap().segments,
        events[local].plan.as_ref().unwrap().segments
    );
    let generation = events[0].exploration.as_ref().expect("the pool");
    assert_eq!(generation.layer, ExplorationLayer::Pool);
    assert!(generation.reset && generation.lines.len() > 10);
    let path = events
        .iter()
        .find(|e| e.kind == StepKind::ShortestPath)
        .and_then(|e| e.exploration.as_ref())
        .expect("the path");
    assert_eq!(path.layer, ExplorationLayer::Path);
}
