//! The righting move: a first move from a start far from hover, the roll
//! and the pitch turned back to level and their rates stopped.

use super::{PoolSegment, clear_segment};
use quadplan_core::{Actuators, Problem, Segment, Simulator, State, ValidityRule};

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
/// ([`Graph::begin_with_segment`](super::Graph::begin_with_segment)) instead of a straight connector the
/// local search would have to bend into a turn.
pub fn righting(
    problem: &Problem,
    sim: &dyn Simulator,
    hover: f64,
    max_segment: f64,
    rule: &ValidityRule,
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
    let limit = rule.limits.angular_velocity;
    // The diagonal rates (p ± q)/√2 bound one axis turning alone at
    // d·√2, both at once at d/√2 each.
    let both = far(0) && far(1);
    let diagonal = rule.limits.diagonal_rate.map(|d| {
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
