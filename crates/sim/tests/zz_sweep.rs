mod common;
use common::reference_cases;
use quadplan_sim::{Rk45Settings, Rk45Simulator};
#[test]
fn sweep() {
    for tol in [1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11] {
        for sec in [false, true] {
            let sim = Rk45Simulator::new(Rk45Settings {
                rel_tol: tol,
                abs_tol: tol,
                sensitivity_error_control: sec,
                ..Default::default()
            })
            .unwrap();
            let mut worst_end: f64 = 0.0;
            let mut worst_jac: f64 = 0.0;
            let mut steps = 0;
            let mut steps_s = 0;
            let mut name = String::new();
            for case in reference_cases() {
                let t = sim
                    .simulate(&case.quadrotor, &case.segment(), false, None)
                    .unwrap();
                steps += t.stats.accepted + t.stats.rejected;
                let gap = t
                    .end
                    .to_array()
                    .iter()
                    .zip(&case.end)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                if gap > worst_end {
                    worst_end = gap;
                    name = case.name.clone();
                }
                if let Some(jac) = &case.jacobian_rows_state_cols_start_actuators_duration {
                    let t = sim
                        .simulate(&case.quadrotor, &case.segment(), true, None)
                        .unwrap();
                    steps_s += t.stats.accepted + t.stats.rejected;
                    let s = t.sensitivities.unwrap();
                    for (i, row) in jac.iter().enumerate() {
                        for (j, &w) in row.iter().enumerate() {
                            let g = match j {
                                0..12 => s.wrt_start[i][j],
                                12..16 => s.wrt_actuators[i][j - 12],
                                _ => s.wrt_duration[i],
                            };
                            worst_jac = worst_jac.max((g - w).abs() / w.abs().max(1.0));
                        }
                    }
                }
            }
            eprintln!(
                "tol {tol:.0e} sec {sec}: end {worst_end:.2e} ({name}), jac {worst_jac:.2e}, steps {steps}, sens steps {steps_s}"
            );
        }
    }
}
