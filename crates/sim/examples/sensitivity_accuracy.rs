//! How accurate the default simulator's sensitivities are, with and without
//! `sensitivity_error_control`, for both pairs: 300 random segments near
//! hover (the distribution of `tests/sensitivities.rs`), each against the
//! same simulator at tolerance 1e-13; the worst entry, scaled by
//! `max(1, |entry|)`, and the steps taken.
//!
//! `cargo run --release -p quadplan-sim --example sensitivity_accuracy`

use quadplan_core::{Actuators, Quadrotor, Segment, Simulator, State};
use quadplan_sim::{Method, Rk45Settings, Rk45Simulator};

fn main() {
    let quad = Quadrotor::default();
    let hover = quad.hover_actuator();
    let mut seed: u64 = 12345;
    let mut uniform = move |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let segments: Vec<Segment> = (0..300)
        .map(|_| {
            let start: [f64; 12] = std::array::from_fn(|i| match i {
                0..3 => uniform(-5.0, 5.0),
                3..6 => uniform(-0.6, 0.6),
                6..9 => uniform(-1.5, 1.5),
                _ => uniform(-1.0, 1.0),
            });
            Segment {
                start: State::from_array(start),
                actuators: Actuators(std::array::from_fn(|_| hover * uniform(0.95, 1.05))),
                duration: uniform(0.1, 1.5),
            }
        })
        .collect();
    for method in [Method::Dop853, Method::Dopri5] {
        let make = |settings: Rk45Settings| {
            Rk45Simulator::new(Rk45Settings { method, ..settings }).expect("valid settings")
        };
        let tight = make(Rk45Settings {
            rel_tol: 1e-13,
            abs_tol: 1e-13,
            ..Rk45Settings::default()
        });
        for control in [false, true] {
            let sim = make(Rk45Settings {
                sensitivity_error_control: control,
                ..Rk45Settings::default()
            });
            let (mut worst, mut steps) = (0.0f64, 0);
            for s in &segments {
                let run = sim
                    .simulate(&quad, s, true, None)
                    .expect("segment simulates");
                let got = run.sensitivities.expect("asked for");
                let (_, want) = tight
                    .end_state_with_sensitivities(&quad, s)
                    .expect("segment simulates");
                let scaled = |a: f64, b: f64| (a - b).abs() / b.abs().max(1.0);
                for i in 0..12 {
                    for j in 0..12 {
                        worst = worst.max(scaled(got.wrt_start[i][j], want.wrt_start[i][j]));
                    }
                    for j in 0..4 {
                        worst =
                            worst.max(scaled(got.wrt_actuators[i][j], want.wrt_actuators[i][j]));
                    }
                }
                steps += run.stats.accepted + run.stats.rejected;
            }
            println!(
                "{method:?}, sensitivity_error_control {control}: worst scaled error {worst:.1e}, {steps} steps"
            );
        }
    }
}
