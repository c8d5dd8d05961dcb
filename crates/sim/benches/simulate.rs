//! Segments per second on one thread: one-second segments from random-ish
//! states near hover with actuators near hover, the planner's workload.
//!
//! Throughput is one element per segment, so criterion prints
//! "segments per second" as `elem/s`.
//!
//! Each case runs for both pairs of the simulator: `dop853` (the default)
//! and `dopri5` (the 5(4) pair, the default before), so one run gives the
//! before and after.
//!
//! `cargo bench -p quadplan-sim -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use quadplan_core::{Actuators, Quadrotor, Segment, Simulator, State};
use quadplan_sim::{Method, Rk45Settings, Rk45Simulator};
use std::hint::black_box;

/// A fixed set of segments (an LCG, so every run measures the same work).
fn segments(count: usize) -> Vec<Segment> {
    let hover = Quadrotor::default().hover_actuator();
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut uniform = move |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    (0..count)
        .map(|_| {
            let start: [f64; 12] = std::array::from_fn(|i| match i {
                0..3 => uniform(-5.0, 5.0),
                3..5 => uniform(-0.2, 0.2),
                5 => uniform(-3.0, 3.0),
                6..9 => uniform(-1.0, 1.0),
                _ => uniform(-0.5, 0.5),
            });
            Segment {
                start: State::from_array(start),
                actuators: Actuators(std::array::from_fn(|_| hover * uniform(0.98, 1.02))),
                duration: 1.0,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    for (label, method) in [("dop853", Method::Dop853), ("dopri5", Method::Dopri5)] {
        bench_method(c, label, method);
    }
}

/// The default simulator with the pair `method`; `dop853` is the default,
/// `dopri5` the 5(4) pair it replaced, measured in the same run.
fn bench_method(c: &mut Criterion, label: &str, method: Method) {
    let sim = Rk45Simulator::new(Rk45Settings {
        method,
        ..Rk45Settings::default()
    })
    .expect("default settings with either pair are valid");
    let quad = Quadrotor::default();
    let segs = segments(64);
    let mut group = c.benchmark_group(format!("one-second segment, {label}"));
    group.throughput(Throughput::Elements(1));
    let mut i = 0;
    group.bench_function("end_state", |b| {
        b.iter(|| {
            i = (i + 1) % segs.len();
            black_box(sim.end_state(black_box(&quad), black_box(&segs[i])).ok())
        })
    });
    group.bench_function("end_state_with_sensitivities", |b| {
        b.iter(|| {
            i = (i + 1) % segs.len();
            black_box(
                sim.end_state_with_sensitivities(black_box(&quad), black_box(&segs[i]))
                    .ok(),
            )
        })
    });
    group.bench_function("sample every 0.05 s", |b| {
        b.iter(|| {
            i = (i + 1) % segs.len();
            black_box(sim.sample(black_box(&quad), black_box(&segs[i]), 0.05).ok())
        })
    });
    group.finish();

    let (mut steps, mut rejected, mut evaluations) = (0, 0, 0);
    for s in &segs {
        if let Ok(t) = sim.simulate(&quad, s, false, None) {
            steps += t.stats.accepted + t.stats.rejected;
            rejected += t.stats.rejected;
            evaluations += t.stats.evaluations;
        }
    }
    let n = segs.len() as f64;
    println!(
        "{label}: per one-second segment {:.1} steps ({:.2} rejected), {:.1} evaluations",
        steps as f64 / n,
        rejected as f64 / n,
        evaluations as f64 / n
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
