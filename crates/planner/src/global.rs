//! Global search: random short segments around hover, and the graph whose
//! cheapest path from start to goal is the candidate.
//!
//! Nodes are compared by [`Metric::GLOBAL`]; the k-d tree holds the scaled
//! states.

use crate::kdtree::{KdTree, Layout};
use crate::metric::Metric;
use crate::rng::Rng;
use quadplan_core::math::Vec3;
use quadplan_core::{Actuators, ClearanceRule, Problem, Segment, Simulator, State, Termination};
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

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
    rule: &ClearanceRule,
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
    rule: &ClearanceRule,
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

/// Roll or pitch (rad) or their rate (rad/s) beyond which a start is far
/// from hover: the pool's level, resting segments start nowhere near it,
/// so [`righting`] adds a first move from it.
pub const FAR_FROM_HOVER: [f64; 2] = [0.35, 1.0];

/// Peak roll and pitch rate of [`righting`], rad/s, or 98% of a rate
/// limit (`angular_velocity`, `diagonal_rate`) where that is lower. A
/// turn at the limit leaves the local search no room: on dynobench's
/// recovery (whose X-frame limit allows a roll at 11.3 rad/s) a first
/// move at 11 rad/s took 35 SQP iterations, at 6 rad/s 12 (10 seeds).
const RIGHTING_RATE: f64 = 6.0;

/// Longest segment of [`righting`]'s coasting, s: its thrust follows the
/// turning attitude piece by piece.
const RIGHTING_PIECE: f64 = 0.1;

/// Per rotor, the thrust that brings the vertical speed of `s` towards 0
/// at 2/s (gravity compensated through the tilt), within the rotors'
/// range; none while the body is tilted beyond 87° (its thrust would push
/// down or sideways).
fn collective(q: &quadplan_core::Quadrotor, s: &State, hover: f64) -> f64 {
    let r = quadplan_core::math::world_from_body(&s.rotation);
    let up = r.column(2).z;
    if up < 0.05 {
        return 0.0;
    }
    let vz = (r * s.vel_in_body).z;
    let g = q.gravity;
    (hover * (g - 2.0 * vz) / g / up).clamp(0.0, q.actuator_limit())
}

/// The time-optimal turn of one axis through `x ≥ 0` rad, from rate `v0`
/// (towards the turn when positive) to rest, at angular acceleration
/// `alpha` and peak rate `vmax`: the seconds of (accelerating, coasting,
/// braking). When it cannot brake in time it only brakes (and overshoots;
/// the local search mends that).
fn turn_phases(x: f64, v0: f64, alpha: f64, vmax: f64) -> [f64; 3] {
    let peak2 = alpha * x + 0.5 * v0 * v0;
    if v0 > 0.0 && v0 * v0 > peak2 {
        return [0.0, 0.0, v0 / alpha];
    }
    let peak = peak2.sqrt().min(vmax).max(v0.max(0.0));
    let covered = (peak * peak - v0 * v0) / (2.0 * alpha) + peak * peak / (2.0 * alpha);
    let coast = if peak > 0.0 {
        ((x - covered) / peak).max(0.0)
    } else {
        0.0
    };
    [((peak - v0) / alpha).max(0.0), coast, peak / alpha]
}

/// A first move from a start far from hover ([`FAR_FROM_HOVER`]: tilted,
/// upside down, or turning fast in roll or pitch): the roll and the pitch
/// turned back to level and their rates stopped, each axis by its pair of
/// opposite rotors at full differential about a common base thrust
/// (bang–coast–bang, the peak rate within the problem's rate limits), as
/// a chain of segments from the start. The chain is cut before its first
/// segment that is not clear; empty for a start near hover. Its segments
/// join the pool like any other (their nodes are the chain's states), and
/// global-local makes every candidate begin with its first
/// ([`Graph::begin_with_segment`]) instead of a straight connector the
/// local search would have to bend into a turn.
pub fn righting(
    problem: &Problem,
    sim: &dyn Simulator,
    hover: f64,
    max_segment: f64,
    rule: &ClearanceRule,
) -> Vec<PoolSegment> {
    let q = &problem.quadrotor;
    let start = problem.start;
    let angle = [start.rotation.x, start.rotation.y];
    let rate = [start.ang_vel_in_body.x, start.ang_vel_in_body.y];
    let far = |a: usize| angle[a].abs() > FAR_FROM_HOVER[0] || rate[a].abs() > FAR_FROM_HOVER[1];
    if !(far(0) || far(1)) {
        return Vec::new();
    }
    // Base thrust per rotor and the differential: one rotor of a pair at 0,
    // the other at twice the base (within the rotors' range).
    let base = hover.min(0.5 * q.actuator_limit());
    let inertia = q.inertia();
    let limit = problem.limits.angular_velocity;
    // The diagonal rates (p ± q)/√2 bound one axis turning alone at
    // d·√2, both at once at d/√2 each.
    let both = far(0) && far(1);
    let diagonal = problem.limits.diagonal_rate.map(|d| {
        if both {
            d * std::f64::consts::FRAC_1_SQRT_2
        } else {
            d * std::f64::consts::SQRT_2
        }
    });
    // Per axis (roll by rotors 4 − 2, pitch by 3 − 1): the turn's
    // direction and its phases' ends.
    let plans: Vec<(f64, [f64; 3])> = (0..2)
        .map(|a| {
            if !far(a) {
                return (0.0, [0.0; 3]);
            }
            let alpha = q.arm_length * q.k1 * 2.0 * base / inertia[a];
            let limited = 0.98
                * limit
                    .map_or(f64::INFINITY, |l| l[a])
                    .min(diagonal.unwrap_or(f64::INFINITY));
            let vmax = RIGHTING_RATE.min(limited);
            let e = -angle[a];
            let dir = if e.abs() > 1e-9 {
                e.signum()
            } else {
                -rate[a].signum()
            };
            let [t1, t2, t3] = turn_phases(e.abs(), dir * rate[a], alpha, vmax);
            (dir, [t1, t1 + t2, t1 + t2 + t3])
        })
        .collect();
    // The torque sign of axis `a` at time `t`.
    let sign = |a: usize, t: f64| {
        let (dir, [e1, e2, e3]) = plans[a];
        if t < e1 {
            dir
        } else if t < e2 || t >= e3 {
            0.0
        } else {
            -dir
        }
    };
    let mut cuts: Vec<f64> = plans.iter().flat_map(|(_, e)| *e).collect();
    cuts.push(0.0);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|b, a| (*b - *a).abs() < 1e-3);
    let piece = max_segment.min(RIGHTING_PIECE);
    let mut out = Vec::new();
    let mut state = start;
    for w in cuts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let mid = 0.5 * (t0 + t1);
        let (roll, pitch) = (sign(0, mid), sign(1, mid));
        let turning = roll != 0.0 || pitch != 0.0;
        let pieces = if turning {
            1.0
        } else {
            ((t1 - t0) / piece).ceil().max(1.0)
        };
        for _ in 0..pieces as usize {
            // Turning: the pairs about the base; coasting: all four at the
            // thrust that brings the vertical speed towards 0 (none while
            // the thrust points down).
            let c = if turning {
                base
            } else {
                collective(q, &state, hover)
            };
            let segment = Segment {
                start: state,
                actuators: Actuators([
                    c * (1.0 - pitch),
                    c * (1.0 - roll),
                    c * (1.0 + pitch),
                    c * (1.0 + roll),
                ]),
                duration: (t1 - t0) / pieces,
            };
            let Some(clear) = clear_segment(problem, sim, rule, segment) else {
                return out;
            };
            state = clear.end;
            out.push(clear);
        }
    }
    out
}

/// The graph of SPEC step 3: nodes are the start (0), the goal (1) and each
/// pool segment's start (`2 + 2j`) and end (`3 + 2j`); a segment is a
/// directed edge of weight 0; other edges join each node to its `k` nearest
/// neighbours (both ways), weighted by [`Metric::GLOBAL`].
pub struct Graph {
    nodes: Vec<State>,
    /// Adjacency: `(to, weight, is_segment)`.
    adj: Vec<Vec<(usize, f64, bool)>>,
}

/// A step of a path through the graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathStep {
    /// Follow pool segment `j`.
    Segment(usize),
    /// Jump (a gap for the local search to close) from node `a` to node `b`.
    Gap(usize, usize),
}

impl Graph {
    /// Builds the graph. Once `stop` fires, the remaining nodes get no
    /// neighbour edges (the caller then stops).
    pub fn new(problem: &Problem, pool: &[PoolSegment], k: usize, stop: &Termination) -> Self {
        let mut nodes = vec![problem.start, problem.goal];
        for p in pool {
            nodes.push(p.segment.start);
            nodes.push(p.end);
        }
        let tree = KdTree::from_points(
            nodes.iter().map(|n| Metric::GLOBAL.scaled(n)).collect(),
            Layout::Cycling,
        );
        let neighbours: Vec<Vec<(usize, f64)>> = nodes
            .par_iter()
            .map(|s| {
                if stop.should_stop() {
                    Vec::new()
                } else {
                    tree.k_nearest(&Metric::GLOBAL.scaled(s), k + 1)
                }
            })
            .collect();
        let mut adj = vec![Vec::new(); nodes.len()];
        for (a, list) in neighbours.iter().enumerate() {
            for &(b, d2) in list {
                if a != b {
                    adj[a].push((b, d2.sqrt(), false));
                    adj[b].push((a, d2.sqrt(), false));
                }
            }
        }
        for j in 0..pool.len() {
            adj[2 + 2 * j].push((3 + 2 * j, 0.0, true));
        }
        for list in &mut adj {
            list.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
            list.dedup_by_key(|x| (x.0, x.2));
        }
        Self { nodes, adj }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.adj.iter().map(Vec::len).sum()
    }

    /// The state of node `i`.
    pub fn node(&self, i: usize) -> &State {
        &self.nodes[i]
    }

    /// Multiplies the weight of the gap edge `a`–`b` (both ways) by `factor`
    /// (`f64::INFINITY` removes it).
    pub fn penalise(&mut self, a: usize, b: usize, factor: f64) {
        for (x, y) in [(a, b), (b, a)] {
            for e in self.adj[x].iter_mut().filter(|e| e.0 == y && !e.2) {
                e.1 *= factor;
            }
        }
    }

    /// Adds a gap edge between nodes `a` and `b` (both ways), weighted by
    /// their [`Metric::GLOBAL`] distance: the passage corridor's chain, joined whether or
    /// not the nodes are each other's nearest neighbours.
    pub fn join(&mut self, a: usize, b: usize) {
        let w = Metric::GLOBAL.distance(&self.nodes[a], &self.nodes[b]);
        for (x, y) in [(a, b), (b, a)] {
            if !self.adj[x].iter().any(|e| e.0 == y && !e.2) {
                self.adj[x].push((y, w, false));
            }
        }
    }

    /// Makes every path begin with pool segment `j` (which starts at the
    /// start state: a righting move): the start's only edge leads to the
    /// segment's start, whose only edge is the segment.
    pub fn begin_with_segment(&mut self, j: usize) {
        let to = 2 + 2 * j;
        self.adj[0] = vec![(to, 0.0, false)];
        self.adj[to].retain(|e| e.2);
        for (a, list) in self.adj.iter_mut().enumerate().skip(1) {
            if a != to {
                list.retain(|e| e.0 != 0 && e.0 != to);
            }
        }
    }

    /// Dijkstra's cheapest path from the start to the goal.
    pub fn shortest_path(&self) -> Option<(Vec<PathStep>, f64)> {
        let n = self.nodes.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut prev: Vec<Option<(usize, bool)>> = vec![None; n];
        let mut heap = BinaryHeap::new();
        dist[0] = 0.0;
        heap.push(Reverse((OrdF64(0.0), 0usize)));
        while let Some(Reverse((OrdF64(d), u))) = heap.pop() {
            if u == 1 {
                break;
            }
            if d > dist[u] {
                continue;
            }
            for &(v, w, seg) in &self.adj[u] {
                let nd = d + w;
                if nd < dist[v] {
                    dist[v] = nd;
                    prev[v] = Some((u, seg));
                    heap.push(Reverse((OrdF64(nd), v)));
                }
            }
        }
        if !dist[1].is_finite() {
            return None;
        }
        let mut steps = Vec::new();
        let mut v = 1;
        while let Some((u, seg)) = prev[v] {
            steps.push(if seg {
                PathStep::Segment((u - 2) / 2)
            } else {
                PathStep::Gap(u, v)
            });
            v = u;
        }
        steps.reverse();
        Some((steps, dist[1]))
    }
}

/// An `f64` ordered by `total_cmp`, for heaps.
#[derive(Clone, Copy, PartialEq)]
pub(crate) struct OrdF64(pub(crate) f64);
impl Eq for OrdF64 {}
impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrdF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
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
