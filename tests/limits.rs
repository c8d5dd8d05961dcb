//! The limits of a problem's `[limits]` table: validated at load, held by
//! every planner, and certified by `check` between samples as well as at
//! them.

use quadplan_core::check::{CHECK_STEP_SECS, check_plan};
use quadplan_core::math::Vec3;
use quadplan_core::motion::Unproved;
use quadplan_core::{
    Actuators, CancelToken, Limited, Limits, ParamValues, Plan, Problem, Quadrotor, Segment, State,
    Termination, load_problem,
};
use quadplan_sim::Rk45Simulator;
use std::path::Path;

fn parse(text: &str) -> Result<Problem, String> {
    Problem::from_toml_str(text, Path::new("limits.toml")).map_err(|e| e.to_string())
}

const ENDS: &str = "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [2.0, 0.0, 1.0]\n";

#[test]
fn every_key_is_read_as_one_number_or_three() {
    let p = parse(&format!(
        "{ENDS}[limits]\nvelocity = 4.0\nspeed = 5.0\nangular_velocity = [3.84, 3.84, 3.49]\ntilt = 0.785\ndiagonal_rate = 5.4\n"
    ))
    .unwrap();
    assert_eq!(
        p.limits,
        Limits {
            velocity: Some([4.0; 3]),
            speed: Some(5.0),
            angular_velocity: Some([3.84, 3.84, 3.49]),
            tilt: Some(0.785),
            diagonal_rate: Some(5.4),
        }
    );
    // Saved and read again, the limits are the same.
    let again = Problem::from_toml_str(&p.to_toml(), Path::new("again.toml")).unwrap();
    assert_eq!(again.limits, p.limits);
    let p = parse(&format!("{ENDS}[limits]\nvelocity = [1.0, 2.0, 3.0]\n")).unwrap();
    assert_eq!(p.limits.velocity, Some([1.0, 2.0, 3.0]));
    assert_eq!(p.limits.speed, None);
}

#[test]
fn each_bad_value_is_refused_at_its_key_with_line_and_column() {
    for (line, key) in [
        ("velocity = -1.0", "limits.velocity[0]"),
        ("velocity = [4.0, 0.0, 4.0]", "limits.velocity[1]"),
        ("speed = nan", "limits.speed"),
        (
            "angular_velocity = [8.0, 8.0, inf]",
            "limits.angular_velocity[2]",
        ),
        ("tilt = 0.0", "limits.tilt"),
    ] {
        let text =
            format!("{ENDS}[limits]\nspeed = 3.0\n{line}\n").replace("speed = 3.0\nspeed", "speed");
        let e = parse(&text).unwrap_err();
        assert!(e.contains(key), "{line}: {e}");
        let row = text.lines().position(|l| l == line).unwrap() + 1;
        assert!(
            e.contains(&format!("limits.toml:{row}:1")),
            "{line}: the key's line {row}: {e}"
        );
    }
    for (line, what) in [
        ("velocity = [1.0, 2.0]", "one number or a list of three"),
        (
            "speed = \"fast\"",
            "limits.toml:6:9: invalid type: string \"fast\"",
        ),
        ("spead = 3.0", "did you mean `speed`"),
    ] {
        let e = parse(&format!("{ENDS}[limits]\n{line}\n")).unwrap_err();
        assert!(e.contains(what), "{line}: {e}");
    }
}

#[test]
fn a_start_or_goal_beyond_a_limit_is_refused_with_the_key_the_state_and_the_value() {
    let text = "[start]\nposition = [0.0, 0.0, 1.0]\nangular_velocity = [0.0, 9.0, 0.0]\n\
                [goal]\nposition = [2.0, 0.0, 1.0]\nrotation = [0.7, 0.0, 0.0]\n\
                [limits]\nangular_velocity = 8.0\ntilt = 0.6\n";
    let e = parse(text).unwrap_err();
    assert!(
        e.contains("start is beyond limits.angular_velocity[1]") && e.contains("9.000000 rad/s"),
        "{e}"
    );
    assert!(
        e.contains("goal is beyond limits.tilt") && e.contains("0.700000 rad"),
        "{e}"
    );
}

/// A hovering quadcopter with SPEC's inertia (Jz = 1.5 Jx) spinning about z
/// at 100 rad/s precesses its roll and pitch rates at 50 rad/s: `p` peaks
/// at 5 rad/s 2 ms into a 4 ms segment, and at both samples (its start and
/// its end) is 5·cos 0.1 = 4.975 rad/s.
fn precessing(limit_p: f64) -> (Problem, Plan) {
    let quad = Quadrotor::default();
    let (a, phase) = (5.0, -0.1_f64);
    let start = State {
        ang_vel_in_body: Vec3::new(a * phase.cos(), a * phase.sin(), 100.0),
        ..State::at_rest(Vec3::new(0.0, 0.0, 1.0))
    };
    let goal = State::at_rest(Vec3::new(1.0, 0.0, 1.0));
    let problem = Problem::new("precession", quad, start, goal, vec![], None)
        .unwrap()
        .with_limits(Limits {
            angular_velocity: Some([limit_p, 1000.0, 1000.0]),
            ..Limits::default()
        })
        .unwrap();
    let plan = Plan::from_segments(vec![Segment {
        start,
        actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
        duration: 0.004,
    }]);
    (problem, plan)
}

#[test]
fn a_body_rate_peaking_above_its_limit_between_two_samples_fails_check_with_the_interval_named() {
    const { assert!(0.004 < CHECK_STEP_SECS, "the segment is one check interval") };
    let (problem, plan) = precessing(4.99);
    let sim = Rk45Simulator::default();
    let c = check_plan(&problem, &sim, &plan).unwrap();
    assert_eq!(c.samples_checked, 2, "only the ends are sampled");
    assert_eq!(c.limit_samples, 0, "both samples hold the limit");
    let peak = c.limit_peaks[0];
    assert_eq!(peak.quantity, Limited::RollRate);
    assert!(peak.largest < 4.99 && peak.largest > 4.97, "{peak:?}");
    assert!(
        !c.certificate.certified(),
        "the plan breaks the limit between the samples"
    );
    let listed = &c.certificate.listed[0];
    assert_eq!(listed.segment, 0);
    assert_eq!((listed.from_secs, listed.to_secs), (0.0, 0.004));
    match listed.why {
        Unproved::BeyondLimit {
            quantity,
            value,
            limit,
        } => {
            assert_eq!((quantity, limit), (Limited::RollRate, 4.99));
            assert!(value > 4.99, "the value found between the samples: {value}");
        }
        other => panic!("expected the limit to be named: {other:?}"),
    }
    assert!(listed.to_string().contains("roll rate |p|"), "{listed}");
}

#[test]
fn the_same_precession_under_a_limit_above_its_peak_is_certified() {
    let (problem, plan) = precessing(5.01);
    let c = check_plan(&problem, &Rk45Simulator::default(), &plan).unwrap();
    assert!(c.certificate.certified(), "{:?}", c.certificate.listed);
    assert_eq!(c.limit_samples, 0);
}

fn limited_wall() -> Problem {
    let mut p = load_problem(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/problems/wall.toml"
    )))
    .unwrap();
    p.limits = Limits {
        speed: Some(1.5),
        angular_velocity: Some([2.0, 2.0, 2.0]),
        tilt: Some(0.35),
        ..Limits::default()
    };
    assert!(p.validate().is_empty());
    p
}

/// Runs `planner` on `problem` with `params` within `secs` and returns
/// its plan, checked.
fn plan_of(planner: &str, problem: &Problem, params: &[(&str, f64)], secs: f64) -> Option<Plan> {
    let registry = quadplan_builtin::builtin_registry();
    let sim = registry.simulator("rk45", &ParamValues::default()).unwrap();
    let mut values = ParamValues::default();
    for (k, v) in params {
        values.set(k, *v);
    }
    registry
        .planner(planner)
        .unwrap()
        .solve(
            problem,
            sim.as_ref(),
            &values,
            &Termination::with_time_limit(CancelToken::new(), secs),
            &mut Vec::new(),
        )
        .unwrap_or_else(|e| panic!("{planner}: {e}"))
        .plan
}

/// Every sample of `plan` (every 5 ms) holds every limit, and no interval
/// between them is found beyond one.
fn holds_every_limit(problem: &Problem, plan: &Plan, who: &str) {
    let c = check_plan(problem, &Rk45Simulator::default(), plan).unwrap();
    assert_eq!(c.limit_samples, 0, "{who}: {:?}", c.limit_peaks);
    for peak in &c.limit_peaks {
        assert!(peak.largest <= peak.limit, "{who}: {peak:?}");
    }
    for i in &c.certificate.listed {
        assert!(!matches!(i.why, Unproved::BeyondLimit { .. }), "{who}: {i}");
    }
}

#[test]
fn the_sampling_planners_never_return_a_plan_that_breaks_a_limit() {
    let p = limited_wall();
    for planner in ["rrt", "sst"] {
        let plan = plan_of(planner, &p, &[("seed", 1.0)], 1.0);
        let plan = plan.unwrap_or_else(|| panic!("{planner} returns its best branch"));
        assert!(!plan.segments.is_empty(), "{planner}");
        holds_every_limit(&p, &plan, planner);
    }
}

#[test]
fn rrt_sqp_holds_every_limit_through_its_local_search() {
    let p = limited_wall();
    let plan = plan_of("rrt+sqp", &p, &[("seed", 1.0)], 10.0);
    let plan = plan.expect("a plan");
    holds_every_limit(&p, &plan, "rrt+sqp");
}

#[test]
fn global_local_solves_the_wall_under_limits_and_check_certifies_every_one() {
    let p = limited_wall();
    let plan = plan_of("global-local", &p, &[("seed", 1.0)], 30.0).expect("a plan");
    let c = check_plan(&p, &Rk45Simulator::default(), &plan).unwrap();
    assert!(
        c.passes(1e-6),
        "{:?} {:?} {:?}",
        c.violations,
        c.limit_peaks,
        c.certificate.listed
    );
    assert_eq!(c.limit_peaks.len(), 5, "speed, three rates, tilt");
    for peak in &c.limit_peaks {
        assert!(peak.largest <= peak.limit, "{peak:?}");
    }
    assert_eq!(plan.certified, Some(true));
}
