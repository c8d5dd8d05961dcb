//! The variational equations against central finite differences of the
//! end state, on random segments.
//!
//! The finite differences must be much more accurate than what they check.
//! Plain central differences are not: their truncation error `δ²/6 · ∂³Φ`
//! reaches 1e-5 relative at `δ = 1e-4` (near hover, `∂x/∂d1` bends that
//! much), and a smaller `δ` amplifies the integrator's error `ε/δ`. So they
//! are Richardson-extrapolated, `(4 D(δ/2) − D(δ)) / 3`, which cancels the
//! `δ²` term, with `δ = 1e-4` and the integrator at tolerance 1e-13.
//! Measured on 300 random segments against the variational equations at
//! that tolerance, they agree to 3e-8 (relative, scaled by
//! `max(1, |entry|)`; the `δ⁴` term still dominates: 4e-7 at `δ = 2e-4`).
//!
//! The default simulator (tolerance 3e-10, steps chosen by the state alone)
//! gives sensitivities within 3e-7 of the tight ones on the same 300
//! segments with the Dormand–Prince 5(4) pair (typically 1e-8 to 1e-7),
//! within 5.1e-7 with the 8(5,3) pair, the default since
//! (`examples/sensitivity_accuracy.rs`). Each of the 12 × 17 entries must
//! agree within `TOL · max(1, |entry|)`, `TOL = 1e-6`: twice the worst
//! measured error, thirty times the finite differences' own, a
//! hundred times below the reference test's 1e-4. The seed is fixed so the
//! 16 cases are the same on every run.

mod common;

use common::segment;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quadplan_core::{Quadrotor, Segment, Simulator, State};
use quadplan_sim::{Rk45Settings, Rk45Simulator};

const TOL: f64 = 1e-6;
const DELTA: f64 = 1e-4;

fn fd_simulator() -> Rk45Simulator {
    Rk45Simulator::new(Rk45Settings {
        rel_tol: 1e-13,
        abs_tol: 1e-13,
        ..Rk45Settings::default()
    })
    .unwrap()
}

/// Column `j` of the 12 × 17 Jacobian by extrapolated central differences.
fn fd_column(sim: &Rk45Simulator, quad: &Quadrotor, seg: &Segment, j: usize) -> [f64; 12] {
    let coarse = central_difference(sim, quad, seg, j, DELTA);
    let fine = central_difference(sim, quad, seg, j, DELTA / 2.0);
    std::array::from_fn(|i| (4.0 * fine[i] - coarse[i]) / 3.0)
}

/// Column `j` by central differences with step `delta`.
fn central_difference(
    sim: &Rk45Simulator,
    quad: &Quadrotor,
    seg: &Segment,
    j: usize,
    delta: f64,
) -> [f64; 12] {
    let shifted = |sign: f64| {
        let mut s = *seg;
        match j {
            0..12 => {
                let mut x = s.start.to_array();
                x[j] += sign * delta;
                s.start = State::from_array(x);
            }
            12..16 => s.actuators.0[j - 12] += sign * delta,
            _ => s.duration += sign * delta,
        }
        sim.end_state(quad, &s).unwrap().to_array()
    };
    let (plus, minus) = (shifted(1.0), shifted(-1.0));
    std::array::from_fn(|i| (plus[i] - minus[i]) / (2.0 * delta))
}

fn check(start: [f64; 12], actuators: [f64; 4], duration: f64) -> Result<(), TestCaseError> {
    let quad = Quadrotor::default();
    let seg = segment(State::from_array(start), actuators, duration);
    let (_, sens) = Rk45Simulator::default()
        .end_state_with_sensitivities(&quad, &seg)
        .unwrap();
    let fd = fd_simulator();
    for j in 0..17 {
        let want = fd_column(&fd, &quad, &seg, j);
        for (i, w) in want.iter().enumerate() {
            let got = match j {
                0..12 => sens.wrt_start[i][j],
                12..16 => sens.wrt_actuators[i][j - 12],
                _ => sens.wrt_duration[i],
            };
            let err = (got - w).abs() / w.abs().max(1.0);
            prop_assert!(
                err <= TOL,
                "entry [{i}][{j}]: variational {got}, finite differences {w}, error {err:e}"
            );
        }
    }
    Ok(())
}

fn start_state() -> impl Strategy<Value = [f64; 12]> {
    (
        prop::array::uniform3(-5.0..5.0f64),
        prop::array::uniform3(-0.6..0.6f64),
        prop::array::uniform3(-1.5..1.5f64),
        prop::array::uniform3(-1.0..1.0f64),
    )
        .prop_map(|(p, a, v, w)| {
            [
                p[0], p[1], p[2], a[0], a[1], a[2], v[0], v[1], v[2], w[0], w[1], w[2],
            ]
        })
}

fn near_hover() -> impl Strategy<Value = [f64; 4]> {
    let hover = Quadrotor::default().hover_actuator();
    prop::array::uniform4(0.95..1.05f64).prop_map(move |f| f.map(|x| x * hover))
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 16,
        rng_seed: RngSeed::Fixed(0x5eed_0f5e45),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// ∂Φ/∂x0, ∂Φ/∂d and ∂Φ/∂t from the variational equations equal
    /// central differences of the end state.
    #[test]
    fn variational_sensitivities_match_central_differences(
        start in start_state(),
        actuators in near_hover(),
        duration in 0.1..1.5f64,
    ) {
        check(start, actuators, duration)?;
    }
}
