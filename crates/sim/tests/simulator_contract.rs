//! The `Simulator` contract: sampling, bad input, agreement between the
//! entry points, the registry entry, and hover by bisection.

mod common;

use common::{at_rest, segment};
use quadplan_core::hover_actuator_by_bisection;
use quadplan_core::math::Vec3;
use quadplan_core::{ParamValues, Quadrotor, Registry, Segment, SimError, Simulator, State};
use quadplan_sim::{Rk45Settings, Rk45Simulator};

fn moving_start() -> State {
    State::from_array([
        1.0, -2.0, 3.0, 0.2, -0.15, 0.4, 0.5, -0.3, 0.2, 0.3, -0.2, 0.6,
    ])
}

fn moving_segment(duration: f64) -> Segment {
    segment(moving_start(), [2.3, 2.1, 2.15, 2.25], duration)
}

/// Samples start at the start state, step evenly, end exactly at
/// `duration` (not a multiple of the step) with exactly `end_state`.
#[test]
fn sample_starts_at_start_and_ends_exactly_at_end_state() {
    let sim = Rk45Simulator::default();
    let quad = Quadrotor::default();
    let seg = moving_segment(1.234);
    let samples = sim.sample(&quad, &seg, 0.1).unwrap();
    assert_eq!(samples.len(), 14, "0, 0.1, …, 1.2 and 1.234");
    assert_eq!(samples[0].time_secs, 0.0);
    assert_eq!(samples[0].state, seg.start);
    let last = samples.last().unwrap();
    assert_eq!(last.time_secs, 1.234);
    assert_eq!(last.state, sim.end_state(&quad, &seg).unwrap());
    for (k, s) in samples.iter().enumerate().take(13) {
        assert!((s.time_secs - k as f64 * 0.1).abs() < 1e-15);
    }
    assert!(
        samples
            .iter()
            .all(|s| s.segment == 0 && s.actuators == seg.actuators)
    );
}

/// A duration that is a multiple of the step gives no near-duplicate
/// sample just before the end; a zero duration gives the start alone.
#[test]
fn sample_has_no_duplicate_at_the_end_and_handles_zero_duration() {
    let sim = Rk45Simulator::default();
    let quad = Quadrotor::default();
    let samples = sim.sample(&quad, &moving_segment(1.0), 0.1).unwrap();
    assert_eq!(samples.len(), 11);
    assert!(
        samples
            .windows(2)
            .all(|w| w[1].time_secs - w[0].time_secs > 0.09)
    );
    let zero = sim.sample(&quad, &moving_segment(0.0), 0.1).unwrap();
    assert_eq!(zero.len(), 1);
    assert_eq!(zero[0].state, moving_start());
}

/// Dense output between steps agrees with integrating to that time.
#[test]
fn dense_samples_agree_with_separate_integrations() {
    let sim = Rk45Simulator::default();
    let quad = Quadrotor::default();
    let samples = sim.sample(&quad, &moving_segment(1.5), 0.05).unwrap();
    let mut worst: f64 = 0.0;
    for s in &samples {
        let direct = sim.end_state(&quad, &moving_segment(s.time_secs)).unwrap();
        worst = worst.max(s.state.max_abs_diff(&direct));
    }
    assert!(worst < 1e-8, "dense output off by {worst:e}");
}

/// The planner relies on `end_state` and `end_state_with_sensitivities`
/// giving the same end state (same steps), bit for bit.
#[test]
fn end_state_is_identical_with_and_without_sensitivities() {
    let sim = Rk45Simulator::default();
    let quad = Quadrotor::default();
    for duration in [0.0, 0.3, 1.0, 2.7] {
        let seg = moving_segment(duration);
        let (with, sens) = sim.end_state_with_sensitivities(&quad, &seg).unwrap();
        assert_eq!(with, sim.end_state(&quad, &seg).unwrap());
        if duration == 0.0 {
            let identity: [[f64; 12]; 12] =
                std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j))));
            assert_eq!(sens.wrt_start, identity);
            assert_eq!(sens.wrt_actuators, [[0.0; 4]; 12]);
        }
    }
    let all = sim
        .simulate(&quad, &moving_segment(1.1), true, Some(0.1))
        .unwrap();
    assert_eq!(all.end, sim.end_state(&quad, &moving_segment(1.1)).unwrap());
    assert_eq!(
        all.samples,
        sim.sample(&quad, &moving_segment(1.1), 0.1).unwrap()
    );
    assert!(all.sensitivities.is_some() && all.stats.accepted > 0);
}

/// NaN, infinities, negative durations, bad sample steps and a
/// non-physical quadrotor are refused as invalid input, never a panic.
#[test]
fn bad_input_is_invalid_input_not_a_panic() {
    let sim = Rk45Simulator::default();
    let quad = Quadrotor::default();
    let mut nan_start = moving_segment(1.0);
    nan_start.start.vel_in_body.y = f64::NAN;
    let mut inf_actuator = moving_segment(1.0);
    inf_actuator.actuators.0[2] = f64::INFINITY;
    let bad_segments = [
        nan_start,
        inf_actuator,
        moving_segment(f64::NAN),
        moving_segment(-1.0),
    ];
    for seg in &bad_segments {
        assert!(
            matches!(sim.end_state(&quad, seg), Err(SimError::InvalidInput(_))),
            "{seg:?}"
        );
        assert!(matches!(
            sim.end_state_with_sensitivities(&quad, seg),
            Err(SimError::InvalidInput(_))
        ));
        assert!(matches!(
            sim.sample(&quad, seg, 0.1),
            Err(SimError::InvalidInput(_))
        ));
    }
    for step in [0.0, -0.1, f64::NAN, f64::INFINITY, 1e-12] {
        let r = sim.sample(&quad, &moving_segment(100.0), step);
        assert!(
            matches!(r, Err(SimError::InvalidInput(_))),
            "step {step}: {r:?}"
        );
    }
    let massless = Quadrotor {
        center_mass: 0.0,
        k1: f64::NAN,
        ..quad
    };
    let r = sim.end_state(&massless, &moving_segment(1.0));
    assert!(
        matches!(&r, Err(SimError::InvalidInput(m)) if m.contains("center_mass") && m.contains("k1")),
        "{r:?}"
    );
}

/// Tipping over to pitch ±90° (the Euler-angle singularity) is reported as
/// divergence, with the time, not as NaN or a panic.
#[test]
fn tipping_over_to_ninety_degrees_pitch_is_divergence() {
    let sim = Rk45Simulator::default();
    let quad = Quadrotor::default();
    let mut start = at_rest();
    start.rotation.y = 1.2;
    start.ang_vel_in_body.y = 3.0;
    let r = sim.end_state(&quad, &segment(start, [2.2; 4], 2.0));
    assert!(
        matches!(r, Err(SimError::Diverged { time_secs }) if time_secs > 0.0 && time_secs < 1.0),
        "{r:?}"
    );
    let r = sim.end_state_with_sensitivities(&quad, &segment(start, [2.2; 4], 2.0));
    assert!(matches!(r, Err(SimError::Diverged { .. })), "{r:?}");
    start.rotation.y = std::f64::consts::FRAC_PI_2;
    let r = sim.end_state(&quad, &segment(start, [2.2; 4], 1.0));
    assert_eq!(r, Err(SimError::Diverged { time_secs: 0.0 }));
}

/// A step budget that is too small fails cleanly, as too many steps (not
/// as a step underflow: the steps were of a normal size).
#[test]
fn exhausted_step_budget_is_an_error() {
    let sim = Rk45Simulator::new(Rk45Settings {
        max_steps: 5,
        ..Rk45Settings::default()
    })
    .unwrap();
    let r = sim.end_state(&Quadrotor::default(), &moving_segment(3.0));
    assert!(
        matches!(r, Err(SimError::TooManySteps { steps: 5, time_secs }) if time_secs > 0.0 && time_secs < 3.0),
        "{r:?}"
    );
    let shown = r.unwrap_err().to_string();
    assert!(
        shown.contains("too many steps") && shown.contains("5 steps"),
        "{shown}"
    );
    let r = sim.end_state_with_sensitivities(&Quadrotor::default(), &moving_segment(3.0));
    assert!(matches!(r, Err(SimError::TooManySteps { .. })), "{r:?}");
}

/// SPEC planner step 1: bisection with a generic simulator finds the
/// closed-form hover value `mt·g/(4k1)`.
#[test]
fn hover_by_bisection_agrees_with_closed_form() {
    let sim = Rk45Simulator::default();
    let heavy = Quadrotor {
        center_mass: 1.3,
        rotor_mass: 0.17,
        k1: 1.7,
        ..Quadrotor::default()
    };
    for quad in [Quadrotor::default(), heavy] {
        let d = hover_actuator_by_bisection(&sim, &quad).unwrap();
        assert!(
            (d - quad.hover_actuator()).abs() < 1e-9,
            "{d} vs {}",
            quad.hover_actuator()
        );
    }
    let weightless = Quadrotor {
        gravity: 0.0,
        ..Quadrotor::default()
    };
    assert_eq!(hover_actuator_by_bisection(&sim, &weightless), Ok(0.0));
}

/// The registry builds "rk45" from parameter values and validates them.
#[test]
fn registry_builds_rk45_from_params() {
    let mut registry = Registry::default();
    registry.add_simulator(quadplan_sim::module_info(), quadplan_sim::factory());
    let info = registry.simulator_info("rk45").unwrap();
    assert!(info.parameters.iter().any(|p| p.name == "rel_tol"));
    let mut params = ParamValues::default();
    params.set("rel_tol", 1e-8).set("abs_tol", 1e-9);
    let sim = registry.simulator("rk45", &params).unwrap();
    assert_eq!(sim.name(), "rk45");
    let shown = sim.parameters();
    assert_eq!(
        shown.iter().find(|p| p.name == "rel_tol").unwrap().default,
        1e-8
    );
    let end = sim
        .end_state(
            &Quadrotor::default(),
            &segment(State::at_rest(Vec3::new(1.0, 2.0, 3.0)), [2.20725; 4], 1.0),
        )
        .unwrap();
    assert!((end.pos_in_world - Vec3::new(1.0, 2.0, 3.0)).norm() < 1e-12);
    params.set("rel_tol", 0.0);
    assert!(registry.simulator("rk45", &params).is_err());
}

/// A step that must shrink below the smallest allowed is a step underflow,
/// told apart from too many steps.
#[test]
fn a_step_below_the_minimum_is_a_step_underflow() {
    let sim = Rk45Simulator::new(Rk45Settings {
        rel_tol: 1e-12,
        abs_tol: 1e-14,
        min_step_secs: 0.5,
        initial_step_secs: 0.6,
        ..Rk45Settings::default()
    })
    .unwrap();
    let r = sim.end_state(&Quadrotor::default(), &moving_segment(3.0));
    assert!(matches!(r, Err(SimError::StepUnderflow { .. })), "{r:?}");
}

/// Problem validation and the simulator agree on the pitch: a start the
/// problem accepts simulates, and the first pitch it refuses is the one
/// the simulator calls diverged.
#[test]
fn validation_and_the_simulator_agree_on_the_largest_pitch() {
    let sim = Rk45Simulator::default();
    let quad = Quadrotor::default();
    let with_pitch = |pitch: f64| {
        let mut s = at_rest();
        s.rotation.y = pitch;
        s
    };
    let goal = State::at_rest(Vec3::new(1.0, 0.0, 1.0));
    let problem = |pitch: f64| {
        quadplan_core::Problem::new("pitch", quad, with_pitch(pitch), goal, Vec::new(), None)
    };
    let hover = [quad.hover_actuator(); 4];
    let inside = quadplan_core::state::MAX_ABS_PITCH - 1e-12;
    assert!(problem(inside).is_ok());
    assert!(
        sim.end_state(&quad, &segment(with_pitch(inside), hover, 0.0))
            .is_ok()
    );
    for pitch in [
        quadplan_core::state::MAX_ABS_PITCH,
        std::f64::consts::FRAC_PI_2 - 5e-10,
    ] {
        assert!(problem(pitch).is_err(), "{pitch}");
        assert_eq!(
            sim.end_state(&quad, &segment(with_pitch(pitch), hover, 0.1)),
            Err(SimError::Diverged { time_secs: 0.0 })
        );
    }
}
