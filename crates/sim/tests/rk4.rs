//! The fixed-step RK4 simulator: agreement with the reference vectors and
//! the adaptive simulator, fourth-order convergence, exact sensitivities of
//! the discrete map, hover, and the shortened last step.

mod common;

use common::{at_rest, reference_cases, segment};
use quadplan_core::hover_actuator_by_bisection;
use quadplan_core::math::Vec3;
use quadplan_core::{ParamValues, Quadrotor, Segment, Simulator, State};
use quadplan_sim::rk4::{self, Rk4Settings};
use quadplan_sim::{Rk4Simulator, Rk45Simulator};

fn rk4(step_secs: f64) -> Rk4Simulator {
    Rk4Simulator::new(Rk4Settings { step_secs }).unwrap()
}

fn max_gap(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Largest end-state error over the reference cases at `step`, and the
/// errors of each case.
fn reference_errors(step: f64) -> Vec<(String, f64)> {
    let sim = rk4(step);
    reference_cases()
        .iter()
        .map(|case| {
            let end = sim
                .end_state(&case.quadrotor, &case.segment())
                .unwrap()
                .to_array();
            (case.name.clone(), max_gap(&end, &case.end))
        })
        .collect()
}

/// At the default step (0.01 s) the ten physical reference cases (hover,
/// climbs, yaws, the four diagonal moves) are matched to 1e-7 and the
/// random ones, some spinning at up to 37 rad/s, to 1e-2; at a step of
/// 1 ms every case is matched to 2e-6, and agrees with the adaptive
/// simulator as closely.
#[test]
fn reference_vectors_are_matched_to_the_accuracy_of_the_step() {
    let errors = reference_errors(Rk4Settings::default().step_secs);
    assert_eq!(errors.len(), 24);
    if std::env::var_os("SIM_VERBOSE").is_some() {
        for (name, e) in &errors {
            eprintln!("{name:32} {e:.2e}");
        }
    }
    for (name, e) in &errors {
        let bound = if name.starts_with("random") {
            1e-2
        } else {
            1e-7
        };
        assert!(*e <= bound, "{name}: {e:e} > {bound:e}");
    }
    let fine = reference_errors(0.001);
    assert!(fine.iter().all(|(_, e)| *e <= 2e-6), "{fine:#?}");
    let (a, b) = (rk4(0.001), Rk45Simulator::default());
    for case in reference_cases() {
        let ea = a
            .end_state(&case.quadrotor, &case.segment())
            .unwrap()
            .to_array();
        let eb = b
            .end_state(&case.quadrotor, &case.segment())
            .unwrap()
            .to_array();
        assert!(max_gap(&ea, &eb) <= 2e-6, "{}", case.name);
    }
}

/// Halving the step divides the global error by about 2⁴ = 16 (fourth
/// order), on every reference case whose error is well above the
/// reference's own accuracy.
#[test]
fn error_falls_at_fourth_order_when_the_step_halves() {
    let coarse = reference_errors(0.02);
    let fine = reference_errors(0.01);
    let mut ratios = Vec::new();
    for ((name, ec), (_, ef)) in coarse.iter().zip(&fine) {
        if *ef > 1e-9 {
            let order = (ec / ef).log2();
            assert!(
                (3.5..4.6).contains(&order),
                "{name}: error {ec:e} -> {ef:e}, order {order:.2}"
            );
            ratios.push(order);
        }
    }
    assert!(
        ratios.len() >= 6,
        "too few cases above the noise: {ratios:?}"
    );
}

/// The sensitivities against central finite differences of `end_state`
/// (they are the exact derivatives of the discrete map, so they match at
/// the finite-difference accuracy whatever the step). The duration column
/// is the right-hand side at the end, the ODE's derivative, within
/// `O(step⁴)` of the discrete map's.
#[test]
fn sensitivities_match_central_finite_differences() {
    let sim = rk4(0.02);
    let quad = Quadrotor::default();
    let hover = quad.hover_actuator();
    let mut start = State::at_rest(Vec3::new(1.0, -2.0, 0.5));
    start.rotation = Vec3::new(0.1, -0.2, 0.3);
    start.vel_in_body = Vec3::new(0.5, -0.3, 0.2);
    start.ang_vel_in_body = Vec3::new(0.4, 0.2, -0.6);
    let seg = segment(
        start,
        [hover * 1.02, hover * 0.99, hover * 1.01, hover * 0.98],
        0.73,
    );
    let (_, sens) = sim.end_state_with_sensitivities(&quad, &seg).unwrap();
    let end_at = |s: &Segment| sim.end_state(&quad, s).unwrap().to_array();
    let eps = 1e-6;
    for j in 0..17 {
        let (mut plus, mut minus) = (seg, seg);
        match j {
            0..12 => {
                let (mut a, mut b) = (seg.start.to_array(), seg.start.to_array());
                a[j] += eps;
                b[j] -= eps;
                plus.start = State::from_array(a);
                minus.start = State::from_array(b);
            }
            12..16 => {
                plus.actuators.0[j - 12] += eps;
                minus.actuators.0[j - 12] -= eps;
            }
            _ => {
                plus.duration += eps;
                minus.duration -= eps;
            }
        }
        let (ep, em) = (end_at(&plus), end_at(&minus));
        for i in 0..12 {
            let fd = (ep[i] - em[i]) / (2.0 * eps);
            let got = match j {
                0..12 => sens.wrt_start[i][j],
                12..16 => sens.wrt_actuators[i][j - 12],
                _ => sens.wrt_duration[i],
            };
            let tol = if j == 16 { 1e-5 } else { 1e-6 } * fd.abs().max(1.0);
            assert!(
                (got - fd).abs() <= tol,
                "d end[{i}] / d var[{j}]: {got} vs fd {fd}"
            );
        }
    }
}

/// The end state does not depend on whether sensitivities or samples were
/// asked for, bit for bit.
#[test]
fn end_state_is_the_same_with_sensitivities_and_samples() {
    let sim = Rk4Simulator::default();
    for case in reference_cases() {
        let seg = case.segment();
        let plain = sim.end_state(&case.quadrotor, &seg).unwrap();
        let (with_sens, _) = sim
            .end_state_with_sensitivities(&case.quadrotor, &seg)
            .unwrap();
        let samples = sim.sample(&case.quadrotor, &seg, 0.005).unwrap();
        assert_eq!(plain, with_sens, "{}", case.name);
        assert_eq!(samples.last().unwrap().state, plain, "{}", case.name);
        assert_eq!(samples.last().unwrap().time_secs, seg.duration);
    }
}

/// Hover holds for 10 s at `mt·g/(4k1)`; all rotors +1% climbs 4.905 m in
/// 10 s (RK4 is exact on this quadratic).
#[test]
fn hover_holds_and_one_percent_climbs_4_905_m() {
    let quad = Quadrotor::default();
    let sim = Rk4Simulator::default();
    let hover = quad.hover_actuator();
    let still = sim
        .end_state(&quad, &segment(at_rest(), [hover; 4], 10.0))
        .unwrap();
    assert!(still.max_abs_diff(&at_rest()) < 1e-9, "{still:?}");
    let up = sim
        .end_state(&quad, &segment(at_rest(), [hover * 1.01; 4], 10.0))
        .unwrap();
    assert!(
        (up.pos_in_world.z - 4.905).abs() < 1e-9,
        "{}",
        up.pos_in_world.z
    );
    let found = hover_actuator_by_bisection(&sim, &quad).unwrap();
    assert!((found - hover).abs() < 1e-9, "{found} vs {hover}");
}

/// A duration that is not a multiple of the step ends exactly at the
/// duration: the end is continuous in the duration across a multiple of
/// the step, and matches the adaptive simulator.
#[test]
fn shortened_last_step_ends_exactly_at_the_duration() {
    let quad = Quadrotor::default();
    let sim = Rk4Simulator::default();
    let hover = quad.hover_actuator();
    let mut start = at_rest();
    start.vel_in_body = Vec3::new(1.0, 0.5, -0.2);
    let d = [hover * 1.03, hover, hover * 0.98, hover];
    let at = |t: f64| sim.end_state(&quad, &segment(start, d, t)).unwrap();
    // Across the multiple 0.3 s the end moves by about speed × Δt.
    let (a, b) = (at(0.3 - 1e-7), at(0.3 + 1e-7));
    assert!(a.max_abs_diff(&b) < 1e-6, "{}", a.max_abs_diff(&b));
    let reference = Rk45Simulator::default();
    for t in [0.305, 0.3333, 0.0037, 1.2345] {
        let got = at(t);
        let want = reference.end_state(&quad, &segment(start, d, t)).unwrap();
        assert!(
            got.max_abs_diff(&want) < 1e-7,
            "t = {t}: {}",
            got.max_abs_diff(&want)
        );
        let samples = sim.sample(&quad, &segment(start, d, t), 0.01).unwrap();
        assert_eq!(samples.last().unwrap().time_secs, t);
        assert!(samples.windows(2).all(|w| w[0].time_secs < w[1].time_secs));
    }
    assert_eq!(at(0.0), start);
}

/// Interpolated samples lie on the trajectory: each matches the end state
/// of a segment that stops at the sample's time, to the interpolation's
/// (third-order) accuracy.
#[test]
fn samples_between_steps_follow_the_trajectory() {
    let quad = Quadrotor::default();
    let sim = Rk4Simulator::default();
    let hover = quad.hover_actuator();
    let seg = segment(at_rest(), [hover * 1.02, hover * 1.02, hover, hover], 1.0);
    let samples = sim.sample(&quad, &seg, 0.0037).unwrap();
    assert_eq!(samples.len(), 272);
    let fine = rk4(0.0005);
    for s in samples.iter().step_by(17) {
        let want = fine
            .end_state(
                &quad,
                &Segment {
                    duration: s.time_secs,
                    ..seg
                },
            )
            .unwrap();
        assert!(s.state.max_abs_diff(&want) < 1e-6, "t = {}", s.time_secs);
    }
}

/// Bad input is an error, not a panic; the registry entry validates.
#[test]
fn bad_input_and_parameters_are_refused() {
    let quad = Quadrotor::default();
    let sim = Rk4Simulator::default();
    let mut seg = segment(at_rest(), [1.0; 4], 1.0);
    seg.duration = f64::NAN;
    assert!(sim.end_state(&quad, &seg).is_err());
    seg.duration = 1e9;
    assert!(sim.end_state(&quad, &seg).is_err());
    seg.duration = 1.0;
    assert!(sim.sample(&quad, &seg, 0.0).is_err());
    let mut tumbling = at_rest();
    tumbling.rotation.y = 1.5;
    tumbling.ang_vel_in_body.y = 10.0;
    assert!(
        sim.end_state(&quad, &segment(tumbling, [1.0; 4], 2.0))
            .is_err()
    );

    let info = rk4::module_info();
    assert_eq!(info.name, "rk4");
    assert_eq!(info.parameters.len(), 1);
    assert_eq!(info.parameters[0].name, "step");
    let mut v = ParamValues::default();
    v.set("step", 0.002);
    let built = (rk4::factory())(&v);
    assert_eq!(built.name(), "rk4");
    assert_eq!(built.parameters()[0].default, 0.002);
    v.set("step", -1.0);
    assert!(Rk4Simulator::from_params(&v).is_err());
}
