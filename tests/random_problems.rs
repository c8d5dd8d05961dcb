//! Random valid problems (random boxes, start, goal and quadrotor
//! properties within validation), each run briefly by every planner of the
//! built-in registry: no planner panics, every run returns (within a
//! generous bound past its time limit: timed assertions are noisy on a
//! shared machine; the overshoot bench measures lateness), and whatever a
//! planner reports solved passes the independent check.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use quadplan_core::math::Vec3;
use quadplan_core::{
    Bounds, CancelToken, CollisionShape, ParamValues, Plan, PlanStatus, Planner, Problem,
    Quadrotor, Simulator, State, Termination,
};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

/// Each planner's time limit, s.
const TIME_LIMIT: f64 = 0.2;
/// The limit of the exact-goal planners on a short hop: on this 2-core
/// machine global-local joins even a 0.4 m hop at 1e-6 in about 0.9 s, so
/// at 0.2 s no plan of theirs would ever reach the check.
const HOP_TIME_LIMIT: f64 = 1.5;
/// How late a run may return past its limit here before the test fails:
/// a hang, not a measurement (runs here share two cores with the rest of
/// the test suite; one returned 2.4 s late at a load average of 7.6). How
/// late runs return is measured by `quadplan-cli bench overshoot`.
const LATE: Duration = Duration::from_secs(5);
/// Gap tolerance of the planners that have one, and of the check.
const TOLERANCE: f64 = 1e-6;

fn quadrotor() -> impl Strategy<Value = Quadrotor> {
    (
        (0.08..0.25f64, 0.03..0.15f64, 0.05..0.2f64),
        (0.2..1.5f64, 0.0..0.2f64, 0.5..2.0f64, 0.5..2.0f64),
        1.0..15.0f64,
        prop::option::of(1.5..4.0f64),
        prop::option::of(0.1..0.35f64),
    )
        .prop_map(
            |((arm, height, radius), (m, rotor, k1, k2), g, max_over_hover, sphere)| {
                let mut q = Quadrotor {
                    arm_length: arm,
                    height,
                    center_radius: radius,
                    center_mass: m,
                    rotor_mass: rotor,
                    k1,
                    k2,
                    gravity: g,
                    ..Quadrotor::default()
                };
                q.max_actuator = max_over_hover.map(|f| f * q.hover_actuator());
                q.collision = sphere.map(CollisionShape::Sphere);
                q
            },
        )
}

fn fraction3() -> impl Strategy<Value = [f64; 3]> {
    [0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64]
}

fn state_in(size: [f64; 3]) -> impl Strategy<Value = State> {
    (
        fraction3(),
        [-0.3..0.3f64, -0.3..0.3f64, -3.1..3.1f64],
        [-0.5..0.5f64, -0.5..0.5f64, -0.5..0.5f64],
        [-0.5..0.5f64, -0.5..0.5f64, -0.5..0.5f64],
        any::<bool>(),
    )
        .prop_map(move |(f, rotation, velocity, rate, at_rest)| {
            let pos = Vec3::new(
                0.4 + f[0] * (size[0] - 0.8),
                0.4 + f[1] * (size[1] - 0.8),
                0.4 + f[2] * (size[2] - 0.8),
            );
            if at_rest {
                State::at_rest(pos)
            } else {
                State {
                    pos_in_world: pos,
                    rotation: Vec3::from(rotation),
                    vel_in_body: Vec3::from(velocity),
                    ang_vel_in_body: Vec3::from(rate),
                }
            }
        })
}

/// A random valid problem, and whether its goal is a short hop from the
/// start.
fn problem() -> impl Strategy<Value = (Problem, bool)> {
    [2.0..6.0f64, 2.0..6.0f64, 1.5..3.0f64]
        .prop_flat_map(|size| {
            let boxes = prop::collection::vec(
                (fraction3(), [0.05..1.0f64, 0.05..1.0f64, 0.05..1.5f64]),
                0..4,
            )
            .prop_map(move |list| {
                list.into_iter()
                    .map(|(f, side)| {
                        let min = Vec3::new(f[0] * size[0], f[1] * size[1], f[2] * size[2]);
                        let max = Vec3::new(
                            (min.x + side[0]).min(size[0]),
                            (min.y + side[1]).min(size[1]),
                            (min.z + side[2]).min(size[2]),
                        );
                        Bounds {
                            min: min.into(),
                            max: max.into(),
                        }
                    })
                    .filter(|b| (0..3).all(|i| b.max[i] > b.min[i] + 1e-3))
                    .collect::<Vec<_>>()
            });
            (
                Just(size),
                quadrotor(),
                state_in(size),
                state_in(size),
                boxes,
                prop::option::of([-0.4..0.4f64, -0.4..0.4f64, -0.3..0.3f64]),
            )
        })
        .prop_filter_map(
            "start or goal inside a box or the bounds",
            |(size, quad, start, goal, boxes, near)| {
                // Some goals a short hop from the start, at rest, so that
                // some runs solve within the short limit and their plans
                // get checked.
                let goal = match near {
                    Some(d) => State::at_rest(start.pos_in_world + Vec3::from(d)),
                    None => goal,
                };
                let bounds = Bounds {
                    min: [0.0; 3],
                    max: size,
                };
                Problem::new("random", quad, start, goal, boxes, Some(bounds))
                    .ok()
                    .map(|p| (p, near.is_some()))
            },
        )
}

/// The one place this test judges a plan: re-simulated by the independent
/// check, every gap within the tolerance (a goal-region planner's goal gap
/// is its region's, so only its start and joints), no sample penetrating
/// an obstacle or leaving the bounds, every actuator within its limits, and
/// the continuous-time certificate between the samples.
fn judge(
    problem: &Problem,
    sim: &dyn Simulator,
    plan: &Plan,
    exact_goal: bool,
) -> Result<(), String> {
    let check = quadplan_core::check::check_plan(problem, sim, plan)
        .map_err(|e| format!("the plan does not simulate: {e}"))?;
    let passes = if exact_goal {
        check.passes(TOLERANCE)
    } else {
        let mut v = check.violations.clone();
        v.goal = 0.0;
        v.max() <= TOLERANCE
            && check.touching_samples == 0
            && check.outside_samples == 0
            && check.actuator_violations == 0
            && check.certificate.certified()
    };
    if passes {
        Ok(())
    } else {
        Err(format!(
            "gaps {:?}, touching {}, outside {}, actuators {}, certificate {:?}",
            check.violations,
            check.touching_samples,
            check.outside_samples,
            check.actuator_violations,
            check.certificate
        ))
    }
}

fn run(planner: &dyn Planner, problem: &Problem, sim: &dyn Simulator, seed: u64, hop: bool) {
    let descriptors = planner.parameters();
    let mut params = ParamValues::default();
    let limit = if hop && planner.capabilities().exact_goal {
        HOP_TIME_LIMIT
    } else {
        TIME_LIMIT
    };
    for (name, v) in [
        ("seed", seed as f64),
        ("threads", 1.0),
        ("tolerance", TOLERANCE),
    ] {
        if descriptors.iter().any(|d| d.name == name) {
            params.set(name, v);
        }
    }
    let name = planner.name();
    let t0 = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let stop = Termination::with_time_limit(CancelToken::new(), limit);
        planner.solve(problem, sim, &params, &stop, &mut Vec::new())
    }))
    .unwrap_or_else(|_| panic!("{name} panicked on\n{}", problem.to_toml()));
    let took = t0.elapsed();
    assert!(
        took <= Duration::from_secs_f64(limit) + LATE,
        "{name} returned {took:?} after a {limit} s limit on\n{}",
        problem.to_toml()
    );
    let outcome = outcome.unwrap_or_else(|e| panic!("{name} refused a valid problem: {e}"));
    eprintln!("{name}: {:?} in {took:.2?}", outcome.status);
    // Exact plans pass the certified check at the tolerance; region plans
    // (rrt, sst) at their start and joints.
    if matches!(outcome.status, PlanStatus::Solved | PlanStatus::GoalRegion) {
        let plan = outcome
            .plan
            .as_ref()
            .unwrap_or_else(|| panic!("{name}: solved without a plan"));
        if let Err(why) = judge(problem, sim, plan, outcome.status == PlanStatus::Solved) {
            panic!(
                "{name} reported solved, but the check says: {why}\non\n{}",
                problem.to_toml()
            );
        }
    }
}

proptest! {
    #![proptest_config(Config {
        cases: 10,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(20261214),
        // A failing case is reported as it is; shrinking reruns planners.
        max_shrink_iters: 0,
        ..Config::default()
    })]

    #[test]
    fn every_planner_survives_random_valid_problems((problem, hop) in problem(), seed in 0..1000u64) {
        let registry = quadplan_builtin::builtin_registry();
        let sim = registry.simulator("rk45", &ParamValues::default()).unwrap();
        for planner in registry.planners() {
            run(planner.as_ref(), &problem, sim.as_ref(), seed, hop);
        }
    }
}
