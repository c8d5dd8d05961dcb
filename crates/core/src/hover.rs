//! SPEC planner step 1 for any [`Simulator`]: the hover actuator value by
//! bisection.

use crate::{Actuators, Quadrotor, Segment, SimError, Simulator, State};

/// The actuator value `d` (all four rotors equal) at which the quadrotor,
/// starting at rest, level, at the origin, is back at `z = 0` after 1 s,
/// found by bisection with `sim`. Needs no knowledge of the model; with
/// SPEC's model it agrees with [`Quadrotor::hover_actuator`].
///
/// Returns `0` when `d = 0` already does not sink (no gravity), and
/// [`SimError::InvalidInput`] when no `d` up to `1e12` climbs.
pub fn hover_actuator_by_bisection(sim: &dyn Simulator, quad: &Quadrotor) -> Result<f64, SimError> {
    let height_after_one_second = |d: f64| {
        let segment = Segment {
            start: State::default(),
            actuators: Actuators::uniform(d),
            duration: 1.0,
        };
        sim.end_state(quad, &segment).map(|s| s.pos_in_world.z)
    };
    let mut lo = 0.0;
    if height_after_one_second(lo)? >= 0.0 {
        return Ok(lo);
    }
    let mut hi = 1.0;
    while height_after_one_second(hi)? <= 0.0 {
        lo = hi;
        hi *= 2.0;
        if hi > 1e12 {
            return Err(SimError::InvalidInput(
                "no actuator value up to 1e12 lifts the quadrotor".into(),
            ));
        }
    }
    // Halve until lo and hi are neighbouring floats (at most ~1100 rounds).
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return Ok(mid);
        }
        if height_after_one_second(mid)? > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
}
