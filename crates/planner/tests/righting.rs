//! Starts far from hover: global-local's righting move from an upside-down
//! start, and the first plan that begins with it.

use quadplan_core::StepKind;
use quadplan_core::validity::ValidityRule;
use quadplan_planner::global::righting;

mod common;
use common::{asset, limit, sim, solved_run};

/// The righting move of `problem` at the default settings (1 s longest
/// segment, 0.05 m margin).
fn move_of(problem: &quadplan_core::Problem) -> Vec<quadplan_planner::global::PoolSegment> {
    let hover = problem.quadrotor.hover_actuator();
    let rule = ValidityRule::new(problem, 0.05);
    righting(problem, sim().as_ref(), hover, 1.0, &rule)
}

#[test]
fn an_upside_down_start_is_turned_level_and_still_within_the_rate_limits() {
    let problem = asset("dynobench/recovery.toml");
    assert!(
        problem.start.rotation.x.abs() > 3.0,
        "the start is upside down"
    );
    let chain = move_of(&problem);
    assert!(chain.len() >= 3, "a turn of {} segments", chain.len());
    assert_eq!(chain[0].segment.start, problem.start);
    for w in chain.windows(2) {
        assert_eq!(w[1].segment.start, w[0].end, "the move is one chain");
    }
    let end = chain.last().unwrap().end;
    assert!(
        end.rotation.x.abs() < 0.35 && end.rotation.y.abs() < 0.35,
        "ends level: roll {} pitch {}",
        end.rotation.x,
        end.rotation.y
    );
    let limits = problem.limits.angular_velocity.unwrap();
    for p in &chain {
        let samples = sim().sample(&problem.quadrotor, &p.segment, 0.005).unwrap();
        for s in &samples {
            let w = s.state.ang_vel_in_body;
            assert!(
                w.x.abs() <= limits[0] && w.y.abs() <= limits[1],
                "rate {w:?}"
            );
            assert!(problem.limits.holds(&s.state));
        }
        let a = p.segment.actuators.0;
        assert!(
            a.iter()
                .all(|d| (0.0..=problem.quadrotor.actuator_limit()).contains(d))
        );
    }
}

#[test]
fn a_start_at_hover_gets_no_righting_move() {
    assert!(move_of(&asset("wall.toml")).is_empty());
}

#[test]
fn the_first_candidate_from_upside_down_begins_with_the_righting_move() {
    let problem = asset("dynobench/recovery.toml");
    let chain = move_of(&problem);
    let (_, events) = solved_run(&problem, &[("seed", 0.0)], &limit());
    let candidate = events
        .iter()
        .find(|e| e.kind == StepKind::ShortestPath && e.plan.is_some())
        .and_then(|e| e.plan.as_ref())
        .expect("a candidate");
    assert_eq!(candidate.segments[0], chain[0].segment);
    // From it the local search converges in far fewer iterations than
    // from the straight connector it had before (30 on this seed).
    let search = events
        .iter()
        .find(|e| e.kind == StepKind::LocalSearch)
        .expect("a local search");
    let iterations = search.iterations.expect("iterations");
    assert!(iterations <= 20, "{iterations} SQP iterations");
}
