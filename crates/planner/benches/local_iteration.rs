//! Time of one local-search (SQP) iteration against the candidate's number
//! of segments: 20, 40, 80 and 160.
//!
//! The candidate is a straight chain of 0.1 s segments at hover, 0.12 m
//! apart, 0.6 m above a floor (so every clearance sample is active and
//! needs its sensitivities), from the start to the goal of an open scene:
//! the first iteration's work of a real candidate. One measured call is a
//! local search limited to one SQP iteration: it evaluates the candidate,
//! computes its sensitivities, solves the QP and evaluates the line
//! search's trials. Throughput is one element per segment, so a time
//! linear in the number of segments shows as the same `elem/s` in every
//! row.
//!
//! `cargo bench -p quadplan-planner --bench local_iteration -- --warm-up-time 1 --measurement-time 3`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use quadplan_core::{Actuators, Problem, Segment, State, Termination};
use quadplan_planner::local::{LocalSettings, LocalStatus, local_search};
use quadplan_sim::Rk45Simulator;
use std::hint::black_box;
use std::path::Path;

/// Distance between the candidate's segment starts, m.
const SPACING: f64 = 0.12;
/// Duration of each segment, s.
const DURATION: f64 = 0.1;
/// Clearance the local search keeps, m (the planners' default).
const MARGIN: f64 = 0.05;

/// An open scene with a floor, start and goal `segments · SPACING` apart.
fn problem(segments: usize) -> Problem {
    let length = segments as f64 * SPACING;
    let text = format!(
        r#"
name = "straight {segments}"
[start]
position = [0.0, 0.0, 0.6]
[goal]
position = [{length}, 0.0, 0.6]
[scene]
boxes = [ {{ min = [-1.0, -2.0, -0.2], max = [{far}, 2.0, 0.0] }} ]
bounds = {{ min = [-1.0, -2.0, -0.2], max = [{far}, 2.0, 3.0] }}
"#,
        far = length + 1.0
    );
    Problem::from_toml_str(&text, Path::new("local_iteration.toml")).expect("a valid problem")
}

/// Start states interpolated from the start to the goal, at hover.
fn candidate(problem: &Problem, segments: usize) -> Vec<Segment> {
    let (a, b) = (problem.start.to_array(), problem.goal.to_array());
    let hover = problem.quadrotor.hover_actuator();
    (0..segments)
        .map(|k| {
            let f = k as f64 / segments as f64;
            Segment {
                start: State::from_array(std::array::from_fn(|i| a[i] + f * (b[i] - a[i]))),
                actuators: Actuators::uniform(hover),
                duration: DURATION,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let sim = Rk45Simulator::default();
    let stop = Termination::never();
    let mut group = c.benchmark_group("local-search iteration");
    group.sample_size(10);
    for segments in [20, 40, 80, 160] {
        let problem = problem(segments);
        let guess = candidate(&problem, segments);
        let settings = LocalSettings {
            max_iterations: 1,
            max_segments: 4 * segments,
            ..LocalSettings::default()
        };
        // The measured call does what it should: one iteration, no split.
        let r = local_search(&problem, &sim, guess.clone(), &settings, MARGIN, &stop);
        assert_eq!(r.iterations, 1, "{segments} segments");
        assert_eq!(r.status, LocalStatus::IterationLimit, "{segments} segments");
        assert_eq!(
            r.segments.len(),
            segments,
            "{segments} segments: none split"
        );
        group.throughput(Throughput::Elements(segments as u64));
        group.bench_with_input(BenchmarkId::from_parameter(segments), &guess, |b, guess| {
            b.iter(|| {
                black_box(local_search(
                    &problem,
                    &sim,
                    guess.clone(),
                    &settings,
                    MARGIN,
                    &stop,
                ))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
