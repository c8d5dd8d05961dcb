mod common;
use common::segment;
use quadplan_core::{Quadrotor, Sensitivities, Simulator, State};
use quadplan_sim::{Rk45Settings, Rk45Simulator};
fn flat(s: &Sensitivities) -> Vec<[f64; 17]> {
    (0..12)
        .map(|i| {
            std::array::from_fn(|j| match j {
                0..12 => s.wrt_start[i][j],
                12..16 => s.wrt_actuators[i][j - 12],
                _ => s.wrt_duration[i],
            })
        })
        .collect()
}
fn cmp(a: &[[f64; 17]], b: &[[f64; 17]]) -> f64 {
    let mut w: f64 = 0.0;
    for i in 0..12 {
        for j in 0..17 {
            w = w.max((a[i][j] - b[i][j]).abs() / b[i][j].abs().max(1.0));
        }
    }
    w
}
fn fd(
    sim: &Rk45Simulator,
    quad: &Quadrotor,
    seg: &quadplan_core::Segment,
    delta: f64,
) -> Vec<[f64; 17]> {
    let cd = |j: usize, delta: f64| -> [f64; 12] {
        let sh = |sign: f64| {
            let mut s = *seg;
            match j {
                0..12 => {
                    let mut x = s.start.to_array();
                    x[j] += sign * delta;
                    s.start = State::from_array(x);
                }
                12..16 => s.actuators.0[j - 12] += sign * delta,
                _ => s.duration += sign * delta,
            };
            sim.end_state(quad, &s).unwrap().to_array()
        };
        let (p, m) = (sh(1.0), sh(-1.0));
        std::array::from_fn(|i| (p[i] - m[i]) / (2.0 * delta))
    };
    let cols: Vec<[f64; 12]> = (0..17)
        .map(|j| {
            let c = cd(j, delta);
            let f = cd(j, delta / 2.0);
            std::array::from_fn(|i| (4.0 * f[i] - c[i]) / 3.0)
        })
        .collect();
    (0..12)
        .map(|i| std::array::from_fn(|j| cols[j][i]))
        .collect()
}
#[test]
fn probe() {
    let quad = Quadrotor::default();
    let mut seed: u64 = 12345;
    let mut rnd = move |a: f64, b: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        a + (b - a) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let tight = Rk45Simulator::new(Rk45Settings {
        rel_tol: 1e-13,
        abs_tol: 1e-13,
        ..Default::default()
    })
    .unwrap();
    let mut worst = [0.0f64; 2];
    for _ in 0..300 {
        let x: [f64; 12] = std::array::from_fn(|i| match i {
            0..3 => rnd(-5., 5.),
            3..6 => rnd(-0.6, 0.6),
            6..9 => rnd(-1.5, 1.5),
            _ => rnd(-1., 1.),
        });
        let h = quad.hover_actuator();
        let d: [f64; 4] = std::array::from_fn(|_| h * rnd(0.95, 1.05));
        let seg = segment(State::from_array(x), d, rnd(0.1, 1.5));
        let vt = flat(&tight.end_state_with_sensitivities(&quad, &seg).unwrap().1);
        let f3 = fd(&tight, &quad, &seg, 2e-4);
        worst[0] = worst[0].max(cmp(&vt, &f3));
        if cmp(&vt, &f3) > 1e-7 {
            let f1 = fd(&tight, &quad, &seg, 1e-4);
            let f4 = fd(&tight, &quad, &seg, 4e-4);
            eprintln!(
                "T case T={:.2} fd1e-4 {:.1e} fd2e-4 {:.1e} fd4e-4 {:.1e}",
                seg.duration,
                cmp(&vt, &f1),
                cmp(&vt, &f3),
                cmp(&vt, &f4)
            );
        }
        for tol in [3e-10] {
            for sec in [false] {
                let sim = Rk45Simulator::new(Rk45Settings {
                    rel_tol: tol,
                    abs_tol: tol,
                    sensitivity_error_control: sec,
                    ..Default::default()
                })
                .unwrap();
                let t = sim.simulate(&quad, &seg, true, None).unwrap();
                let v = flat(&t.sensitivities.unwrap());
                worst[1] = worst[1].max(cmp(&v, &vt));
                let _ = t.stats;
            }
        }
    }
    eprintln!("T worst fd {:.2e} default {:.2e}", worst[0], worst[1]);
}
