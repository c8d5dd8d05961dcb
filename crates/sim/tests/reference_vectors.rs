//! The simulator against `shared/vectors/dynamics.json` (an independent
//! 8th-order integrator at relative tolerance 1e-11).

mod common;

use common::reference_cases;
use quadplan_core::Simulator;
use quadplan_sim::Rk45Simulator;

/// End states of all 24 reference cases, max over the 12 variables.
#[test]
fn end_states_match_reference_vectors_to_1e_7() {
    let sim = Rk45Simulator::default();
    let cases = reference_cases();
    assert_eq!(cases.len(), 24);
    let mut failures = Vec::new();
    for case in &cases {
        let end = sim
            .end_state(&case.quadrotor, &case.segment())
            .unwrap()
            .to_array();
        let gap = end
            .iter()
            .zip(&case.end)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if std::env::var_os("SIM_VERBOSE").is_some() {
            eprintln!("{:32} gap {gap:.2e}", case.name);
        }
        if gap.is_nan() || gap > 1e-7 {
            failures.push(format!("{}: max gap {gap:e}", case.name));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The four reference Jacobians (12 × 17: start, actuators, duration) from
/// the variational equations, within `1e-4 · max(1, |entry|)`.
#[test]
fn sensitivities_match_reference_jacobians() {
    let sim = Rk45Simulator::default();
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for case in reference_cases() {
        let Some(jac) = &case.jacobian_rows_state_cols_start_actuators_duration else {
            continue;
        };
        checked += 1;
        let (_, sens) = sim
            .end_state_with_sensitivities(&case.quadrotor, &case.segment())
            .unwrap();
        assert_eq!(jac.len(), 12);
        for (i, row) in jac.iter().enumerate() {
            assert_eq!(row.len(), 17);
            for (j, &want) in row.iter().enumerate() {
                let got = match j {
                    0..12 => sens.wrt_start[i][j],
                    12..16 => sens.wrt_actuators[i][j - 12],
                    _ => sens.wrt_duration[i],
                };
                let rel = (got - want).abs() / want.abs().max(1.0);
                worst = worst.max(rel);
                assert!(
                    rel <= 1e-4,
                    "{}: entry [{i}][{j}] = {got}, reference {want}",
                    case.name
                );
            }
        }
    }
    if std::env::var_os("SIM_VERBOSE").is_some() {
        eprintln!("worst scaled Jacobian error {worst:.2e}");
    }
    assert_eq!(checked, 4);
}
