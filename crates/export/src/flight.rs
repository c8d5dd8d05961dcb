//! The re-simulated flight every exporter samples: each segment simulated
//! from its own start state (as `check` does), sampled on one grid of the
//! plan's time.

use crate::error::{ExportError, Result};
use quadplan_core::math::world_from_body;
use quadplan_core::{Actuators, Plan, Problem, Segment, Simulator, State};

/// Two times closer than this are the same grid point, s.
const SAME_TIME: f64 = 1e-9;

/// One sample of the flight.
#[derive(Clone, Copy, Debug)]
pub struct FlightSample {
    /// Time from the plan's start, s.
    pub time_secs: f64,
    /// The state (SPEC order).
    pub state: State,
    /// The actuators of the segment flying at this time (at a join, the
    /// later segment's; after the plan, hover's).
    pub actuators: Actuators,
}

/// What follows the plan's end on the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tail {
    /// The grid's points before the end, then the end state at the plan's
    /// duration exactly (the last step is shorter than the others unless
    /// the duration is a multiple of the step).
    End,
    /// The grid up to its first point at or after the end; the points after
    /// the end hover from the end state (a resting, level goal stays put).
    Hover,
}

/// The flight of `plan` sampled every `step_secs` from time 0.
pub fn sample(
    problem: &Problem,
    sim: &dyn Simulator,
    plan: &Plan,
    step_secs: f64,
    tail: Tail,
) -> Result<Vec<FlightSample>> {
    let quad = &problem.quadrotor;
    let mut segments = plan.segments.clone();
    let total = plan.duration_secs();
    if tail == Tail::Hover {
        let last = segments
            .last()
            .ok_or_else(|| ExportError::NothingToFly("the plan has no segments".into()))?;
        let end = sim
            .end_state(quad, last)
            .map_err(|e| ExportError::Simulation(e.to_string()))?;
        let n = (total / step_secs - SAME_TIME).ceil().max(0.0);
        let extra = n * step_secs - total;
        if extra > SAME_TIME {
            segments.push(Segment {
                start: end,
                actuators: Actuators::uniform(quad.hover_actuator()),
                duration: extra,
            });
        }
    }
    let mut out = Vec::new();
    let mut t0 = 0.0;
    let count = segments.len();
    for (i, seg) in segments.iter().enumerate() {
        let last = i + 1 == count;
        // The first grid point at or after this segment's start.
        let k = (t0 / step_secs - SAME_TIME).ceil().max(0.0);
        let offset = (k * step_secs - t0).max(0.0);
        let rest = seg.duration - offset;
        if rest < -SAME_TIME || (rest < SAME_TIME && !last) {
            // No grid point inside this segment (it is shorter than a step);
            // the plan's end is still a sample.
            if last && tail == Tail::End {
                let end = sim
                    .end_state(quad, seg)
                    .map_err(|e| ExportError::Simulation(e.to_string()))?;
                push(&mut out, t0 + seg.duration, end, seg.actuators);
            }
            t0 += seg.duration;
            continue;
        }
        let start = if offset > SAME_TIME {
            let head = Segment {
                duration: offset,
                ..*seg
            };
            sim.end_state(quad, &head)
                .map_err(|e| ExportError::Simulation(e.to_string()))?
        } else {
            seg.start
        };
        let piece = Segment {
            start,
            actuators: seg.actuators,
            duration: rest.max(0.0),
        };
        let mut failed = None;
        sim.sample_each(quad, &piece, step_secs, &mut |s| {
            let local = s.time_secs;
            // The segment's end belongs to the next segment's first sample,
            // except at the plan's end.
            let on_grid = ((local / step_secs).round() * step_secs - local).abs() < SAME_TIME;
            let at_end = (piece.duration - local).abs() < SAME_TIME;
            if at_end && !last {
                return;
            }
            if at_end && !on_grid && tail == Tail::Hover {
                return;
            }
            if !s.state.is_finite() {
                failed = Some(local);
            }
            push(&mut out, t0 + offset + local, s.state, seg.actuators);
        })
        .map_err(|e| ExportError::Simulation(format!("segment {i}: {e}")))?;
        if let Some(t) = failed {
            return Err(ExportError::Simulation(format!(
                "segment {i}: the state is not finite at {t} s"
            )));
        }
        t0 += seg.duration;
    }
    Ok(out)
}

/// Appends a sample; one at the time of the previous replaces it (the
/// simulator's exact end beside a grid point a rounding error away).
fn push(out: &mut Vec<FlightSample>, time_secs: f64, state: State, actuators: Actuators) {
    let s = FlightSample {
        time_secs,
        state,
        actuators,
    };
    match out.last_mut() {
        Some(prev) if (prev.time_secs - time_secs).abs() < SAME_TIME => *prev = s,
        _ => out.push(s),
    }
}

/// The world-frame velocity of `s`, m/s.
pub fn world_velocity(s: &State) -> [f64; 3] {
    let v = world_from_body(&s.rotation) * s.vel_in_body;
    [v.x, v.y, v.z]
}

/// The world-frame acceleration the model gives `s` under `d`:
/// `R·(0, 0, k1 Σd / mt) − (0, 0, g)`, m/s².
pub fn world_acceleration(problem: &Problem, s: &State, d: &Actuators) -> [f64; 3] {
    let q = &problem.quadrotor;
    let thrust = q.k1 * d.0.iter().sum::<f64>() / q.total_mass();
    let r = world_from_body(&s.rotation);
    [
        r[(0, 2)] * thrust,
        r[(1, 2)] * thrust,
        r[(2, 2)] * thrust - q.gravity,
    ]
}

/// The rate of the yaw angle ψ: `(sin φ · q + cos φ · r) / cos θ`, rad/s.
pub fn yaw_rate(s: &State) -> f64 {
    let (phi, theta) = (s.rotation.x, s.rotation.y);
    let w = &s.ang_vel_in_body;
    (phi.sin() * w.y + phi.cos() * w.z) / theta.cos()
}

/// The body angular acceleration the model gives `s` under `d`, rad/s²:
/// `ω̇ = J⁻¹(τ − ω × Jω)` with `τ = (l·k1·(d4 − d2), l·k1·(d3 − d1),
/// k2·(d1 − d2 + d3 − d4))` (SPEC's rotor layout: 1 front, 2 right, 3
/// back, 4 left).
pub fn body_angular_acceleration(problem: &Problem, s: &State, d: &Actuators) -> [f64; 3] {
    let q = &problem.quadrotor;
    let [jx, jy, jz] = q.inertia();
    let l_k1 = q.arm_length * q.k1;
    let [d1, d2, d3, d4] = d.0;
    let w = &s.ang_vel_in_body;
    [
        (l_k1 * (d4 - d2) + (jy - jz) * w.y * w.z) / jx,
        (l_k1 * (d3 - d1) + (jz - jx) * w.z * w.x) / jy,
        (q.k2 * (d1 - d2 + d3 - d4) + (jx - jy) * w.x * w.y) / jz,
    ]
}
