//! Global search: random short segments around hover (the pool, here),
//! the righting move from a start far from hover ([`righting()`]), and the
//! graph whose cheapest path from start to goal is the candidate
//! ([`Graph`]).
//!
//! Nodes are compared by [`Metric::GLOBAL`](crate::metric::Metric::GLOBAL);
//! the k-d tree holds the scaled states.

mod graph;
mod righting;
mod waits;

pub(crate) use graph::OrdF64;
pub use graph::{Graph, PathStep};
pub use righting::{FAR_FROM_HOVER, righting};
pub use waits::{WAITS, with_waits};

use crate::rng::Rng;
use quadplan_core::math::Vec3;
use quadplan_core::{Actuators, Problem, Segment, Simulator, State, Termination, ValidityRule};
use rayon::prelude::*;

/// A generated segment that stayed clear, with its end state.
#[derive(Clone, Copy, Debug)]
pub struct PoolSegment {
    /// The segment.
    pub segment: Segment,
    /// Its simulated end.
    pub end: State,
}

/// The six actuator patterns around hover: all high, all low, and each pair
/// of neighbouring rotors high (front+right, right+back, back+left,
/// left+front) with the others at hover.
pub fn pattern(index: usize, hover: f64, variation: f64) -> Actuators {
    let hi = hover * (1.0 + variation);
    let lo = hover * (1.0 - variation);
    let h = hover;
    Actuators(match index % 6 {
        0 => [hi; 4],
        1 => [lo; 4],
        2 => [hi, hi, h, h],
        3 => [h, hi, hi, h],
        4 => [h, h, hi, hi],
        _ => [hi, h, h, hi],
    })
}

/// The yaw of a pool segment from a uniform draw `u` in [0, 1): the
/// start's yaw plus one of the eight multiples of 45°. A square airframe
/// is as narrow as it gets at the start's yaw and every quarter turn from
/// it (at 45° its diagonal is 1.41 times its side), so half the pool fits
/// a door the start is square to; the other half turns the pair patterns'
/// pushes into the four directions between, eight in all. (Uniform random
/// yaws, as before 2026-12-21, left few segments square to a door:
/// docs/evaluation.md, the doors tables.)
pub fn pool_yaw(start_yaw: f64, u: f64) -> f64 {
    let k = (u * 8.0).floor().clamp(0.0, 7.0);
    let y = start_yaw + k * std::f64::consts::FRAC_PI_4;
    if y > std::f64::consts::PI {
        y - std::f64::consts::TAU
    } else {
        y
    }
}

/// Generates segments `first..first + count` of the run seeded `seed`:
/// random start positions in the bounds, at rest, level, the yaw of
/// [`pool_yaw`]; one of
/// the six patterns; `duration` seconds. Drops those that `rule` finds
/// invalid at a sample (too close to an obstacle, outside the bounds) or
/// that diverge. Item `i` depends only
/// on `(seed, i)`, so the pool does not depend on the number of threads.
pub fn generate(
    problem: &Problem,
    sim: &dyn Simulator,
    hover: f64,
    variation: f64,
    duration: f64,
    rule: &ValidityRule,
    seed: u64,
    first: usize,
    count: usize,
    stop: &Termination,
) -> Vec<PoolSegment> {
    let b = problem.bounds;
    (first..first + count)
        .into_par_iter()
        .filter_map(|i| {
            if stop.should_stop() {
                return None;
            }
            let mut rng = Rng::for_item(seed, 1, i as u64);
            let p = Vec3::new(
                rng.range(b.min[0], b.max[0]),
                rng.range(b.min[1], b.max[1]),
                rng.range(b.min[2], b.max[2]),
            );
            let mut start = State::at_rest(p);
            start.rotation.z = pool_yaw(problem.start.rotation.z, rng.range(0.0, 1.0));
            let segment = Segment {
                start,
                actuators: Actuators(
                    pattern(rng.below(6), hover, variation)
                        .0
                        .map(|d| d.min(problem.quadrotor.actuator_limit())),
                ),
                duration,
            };
            clear_segment(problem, sim, rule, segment)
        })
        .collect()
}

/// `segment` with its simulated end when it diverges nowhere and `rule`
/// finds it valid at every sample (20 per segment, at most 0.01 s apart).
pub(crate) fn clear_segment(
    problem: &Problem,
    sim: &dyn Simulator,
    rule: &ValidityRule,
    segment: Segment,
) -> Option<PoolSegment> {
    let samples = sim
        .sample(
            &problem.quadrotor,
            &segment,
            (segment.duration / 20.0).max(0.01),
        )
        .ok()?;
    let clear = samples.iter().all(|s| rule.is_valid(problem, &s.state));
    clear.then(|| PoolSegment {
        segment,
        end: samples.last().expect("sample ends at duration").state,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_4, PI};

    #[test]
    fn pool_yaws_are_the_starts_and_its_eight_multiples_of_45_degrees() {
        for start in [0.0, 0.3, -2.9, PI] {
            let mut seen = Vec::new();
            for i in 0..800 {
                let y = pool_yaw(start, i as f64 / 800.0);
                assert!(y > -PI - 1e-12 && y <= PI + 1e-12, "{y}");
                let k = (y - start) / FRAC_PI_4;
                assert!((k - k.round()).abs() < 1e-9, "start {start}: {y}");
                let k = k.round().rem_euclid(8.0) as usize;
                if !seen.contains(&k) {
                    seen.push(k);
                }
            }
            seen.sort();
            assert_eq!(seen, (0..8).collect::<Vec<_>>(), "start {start}");
        }
    }
}
