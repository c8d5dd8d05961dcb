//! The continuous-time collision certificate of `check` (see
//! `quadplan_core::motion`): what samples miss, it catches and names; what
//! is clear, it proves.

use quadplan_core::check::check_plan;
use quadplan_core::math::Vec3;
use quadplan_core::motion::Unproved;
use quadplan_core::{Actuators, Bounds, Plan, Problem, Quadrotor, Segment, Simulator, State};
use quadplan_sim::Rk45Simulator;

const POLE_HALF_WIDTH: f64 = 0.01;

/// A hovering quadcopter at (0, 0, 1) spinning about z at `rate` rad/s, a
/// 2 cm square pole whose axis is `radius` from the centre at `angle`.
fn spin_beside_a_pole(rate: f64, radius: f64, angle: f64) -> (Problem, Plan) {
    let quad = Quadrotor::default();
    let c = Vec3::new(radius * angle.cos(), radius * angle.sin(), 0.0);
    let pole = Bounds {
        min: [c.x - POLE_HALF_WIDTH, c.y - POLE_HALF_WIDTH, 0.0],
        max: [c.x + POLE_HALF_WIDTH, c.y + POLE_HALF_WIDTH, 2.0],
    };
    let start = State {
        ang_vel_in_body: Vec3::new(0.0, 0.0, rate),
        ..State::at_rest(Vec3::new(0.0, 0.0, 1.0))
    };
    let bounds = Bounds {
        min: [-2.0, -2.0, 0.0],
        max: [2.0, 2.0, 2.0],
    };
    let goal = State::at_rest(Vec3::new(1.0, 1.0, 1.0));
    let problem = Problem::new("pole", quad, start, goal, vec![pole], Some(bounds)).unwrap();
    let plan = Plan::from_segments(vec![Segment {
        start,
        actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
        duration: 0.02,
    }]);
    (problem, plan)
}

/// Whether the body penetrates the pole at some time of `plan`, sampled
/// at 4000 points.
fn penetrates_somewhere(problem: &Problem, plan: &Plan) -> Option<f64> {
    let sim = Rk45Simulator::default();
    let seg = &plan.segments[0];
    let step = seg.duration / 4000.0;
    sim.sample(&problem.quadrotor, seg, step)
        .unwrap()
        .into_iter()
        .find(|s| quadplan_core::validity::penetrates(problem, &s.state))
        .map(|s| s.time_secs)
}

/// The body (0.3 × 0.3 m) turns 0.5 rad between 5 ms samples at 100 rad/s;
/// a corner 0.2 m from the centre sweeps through the pole half-way between
/// the samples at yaw 0 and 0.5, and again between 1.5 and 2.
#[test]
fn an_arm_sweeping_through_a_pole_between_samples_fails_the_check_with_the_interval_named() {
    let angle = std::f64::consts::FRAC_PI_4 + 0.25;
    let (problem, plan) = spin_beside_a_pole(100.0, 0.2, angle);
    let hit = penetrates_somewhere(&problem, &plan).expect("the arm goes through the pole");
    let check = check_plan(&problem, &Rk45Simulator::default(), &plan).unwrap();
    // The samples alone see nothing.
    assert_eq!(check.samples_checked, 5);
    assert_eq!(check.touching_samples, 0, "{check:?}");
    assert_eq!(check.outside_samples, 0);
    // The certificate does, and says when.
    assert!(!check.certificate.certified());
    assert!(!check.passes(1.0));
    let first = check.certificate.listed[0];
    assert!(
        matches!(first.why, Unproved::Penetrates { .. }),
        "{first:?}"
    );
    assert_eq!(first.segment, 0);
    assert!(
        first.from_secs <= hit && hit <= first.to_secs + 1e-9,
        "the interval {first} holds the collision at {hit} s"
    );
    assert!(first.to_secs - first.from_secs <= 0.005);
    let text = first.to_string();
    assert!(
        text.contains("segment 0") && text.contains("closer than allowed"),
        "{text}"
    );
}

#[test]
fn the_same_spin_clear_of_the_pole_is_certified() {
    // 0.3 m from the centre the corner (0.212 m) never reaches the pole.
    let angle = std::f64::consts::FRAC_PI_4 + 0.25;
    let (problem, plan) = spin_beside_a_pole(100.0, 0.3, angle);
    assert_eq!(penetrates_somewhere(&problem, &plan), None);
    let check = check_plan(&problem, &Rk45Simulator::default(), &plan).unwrap();
    assert!(check.certificate.certified(), "{:?}", check.certificate);
    assert!(check.certificate.proved >= 4);
}

#[test]
fn a_body_grazing_the_pole_is_still_proved_clear_by_bisection() {
    // The corner passes at least 2 mm (at most 6 mm) from the pole: the end samples alone
    // cannot prove it (the body moves 0.1 m in 5 ms), bisection can.
    let corner = (0.15f64 * 0.15 * 2.0).sqrt();
    let angle = std::f64::consts::FRAC_PI_4 + 0.25;
    let (problem, plan) =
        spin_beside_a_pole(100.0, corner + POLE_HALF_WIDTH * 2f64.sqrt() + 0.002, angle);
    assert_eq!(penetrates_somewhere(&problem, &plan), None);
    let check = check_plan(&problem, &Rk45Simulator::default(), &plan).unwrap();
    assert!(check.certificate.certified(), "{:?}", check.certificate);
    assert!(
        check.certificate.proved > 4,
        "bisection was needed: {:?}",
        check.certificate
    );
}

#[test]
fn a_segment_that_passes_through_an_obstacle_between_coarse_samples_is_caught() {
    // Moving at 40 m/s through a 2 cm wall: the sampled check at 5 ms
    // (0.2 m apart) might jump over it; the certificate does not.
    let quad = Quadrotor::default();
    let wall = Bounds {
        min: [1.0, -1.0, 0.0],
        max: [1.02, 1.0, 2.0],
    };
    let start = State {
        vel_in_body: Vec3::new(40.0, 0.0, 0.0),
        ..State::at_rest(Vec3::new(0.0, 0.0, 1.0))
    };
    let bounds = Bounds {
        min: [-2.0, -2.0, 0.0],
        max: [4.0, 2.0, 2.0],
    };
    let goal = State::at_rest(Vec3::new(3.0, 0.0, 1.0));
    let problem = Problem::new("thin", quad, start, goal, vec![wall], Some(bounds)).unwrap();
    let plan = Plan::from_segments(vec![Segment {
        start,
        actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
        duration: 0.06,
    }]);
    let check = check_plan(&problem, &Rk45Simulator::default(), &plan).unwrap();
    assert!(!check.certificate.certified());
    let first = check.certificate.listed[0];
    // The body's front reaches x = 1 at t = (1 − 0.15)/40 ≈ 0.021 s.
    assert!(
        first.from_secs <= 0.0215 && first.to_secs >= 0.021,
        "{first}"
    );
}

#[test]
fn a_spinning_collision_sphere_a_millimetre_from_a_wall_is_certified_without_bisection() {
    // Turning leaves a ball in place: only its centre's motion counts.
    let quad = Quadrotor {
        collision: Some(quadplan_core::CollisionShape::Sphere(0.2)),
        ..Quadrotor::default()
    };
    let wall = Bounds {
        min: [0.201, -1.0, 0.0],
        max: [0.3, 1.0, 2.0],
    };
    let start = State {
        ang_vel_in_body: Vec3::new(0.0, 0.0, 100.0),
        ..State::at_rest(Vec3::new(0.0, 0.0, 1.0))
    };
    let bounds = Bounds {
        min: [-2.0, -2.0, 0.0],
        max: [2.0, 2.0, 2.0],
    };
    let goal = State::at_rest(Vec3::new(-1.0, 0.0, 1.0));
    let problem = Problem::new("ball", quad, start, goal, vec![wall], Some(bounds)).unwrap();
    let plan = Plan::from_segments(vec![Segment {
        start,
        actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
        duration: 0.02,
    }]);
    let check = check_plan(&problem, &Rk45Simulator::default(), &plan).unwrap();
    assert!(check.certificate.certified(), "{:?}", check.certificate);
    assert_eq!(check.certificate.proved, 4, "{:?}", check.certificate);
}
