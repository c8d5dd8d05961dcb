//! The 12-variable quadrotor state; see the [crate conventions](crate#conventions).

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Number of state variables.
pub const STATE_DIM: usize = 12;

/// Names of the state variables in [`State::to_array`] order.
pub const STATE_NAMES: [&str; STATE_DIM] = [
    "x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r",
];

/// Largest pitch magnitude at which the Euler-angle model is defined, rad:
/// `π/2 − 1e-9` (the Euler-rate matrix divides by `cos θ`). Problem
/// validation accepts a start or goal only below it, and the simulators
/// report divergence at it, so the two always agree.
pub const MAX_ABS_PITCH: f64 = std::f64::consts::FRAC_PI_2 - 1e-9;

/// The quadrotor's state. Serialised as an array of 12 numbers in the order
/// of [`STATE_NAMES`].
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(from = "[f64; 12]", into = "[f64; 12]")]
pub struct State {
    /// Position of the centre in the world frame, m.
    pub pos_in_world: Vec3,
    /// Roll, pitch, yaw, rad.
    pub rotation: Vec3,
    /// Velocity in the body frame (u, v, w), m/s.
    pub vel_in_body: Vec3,
    /// Angular rate in the body frame (p, q, r), rad/s.
    pub ang_vel_in_body: Vec3,
}

impl State {
    /// At rest, level, yaw 0, at `pos_in_world`.
    pub fn at_rest(pos_in_world: Vec3) -> Self {
        Self {
            pos_in_world,
            ..Self::default()
        }
    }

    /// The 12 numbers in SPEC order.
    pub fn to_array(&self) -> [f64; STATE_DIM] {
        let mut a = [0.0; STATE_DIM];
        for (i, v) in [
            &self.pos_in_world,
            &self.rotation,
            &self.vel_in_body,
            &self.ang_vel_in_body,
        ]
        .into_iter()
        .enumerate()
        {
            a[3 * i..3 * i + 3].copy_from_slice(v.as_slice());
        }
        a
    }

    /// From 12 numbers in SPEC order.
    pub fn from_array(a: [f64; STATE_DIM]) -> Self {
        let v = |i: usize| Vec3::new(a[i], a[i + 1], a[i + 2]);
        Self {
            pos_in_world: v(0),
            rotation: v(3),
            vel_in_body: v(6),
            ang_vel_in_body: v(9),
        }
    }

    /// Whether every variable is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// Largest absolute difference over the 12 variables (max norm). NaN
    /// when any difference is NaN: a gap that cannot be measured never
    /// passes a tolerance.
    pub fn max_abs_diff(&self, other: &State) -> f64 {
        let (a, b) = (self.to_array(), other.to_array());
        a.iter()
            .zip(b.iter())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, crate::math::max_or_nan)
    }
}

impl From<[f64; STATE_DIM]> for State {
    fn from(a: [f64; STATE_DIM]) -> Self {
        Self::from_array(a)
    }
}

impl From<State> for [f64; STATE_DIM] {
    fn from(s: State) -> Self {
        s.to_array()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_round_trip_keeps_spec_order() {
        let a: [f64; 12] = std::array::from_fn(|i| i as f64);
        let s = State::from_array(a);
        assert_eq!(s.rotation, Vec3::new(3.0, 4.0, 5.0));
        assert_eq!(s.ang_vel_in_body.z, 11.0);
        assert_eq!(s.to_array(), a);
    }

    #[test]
    fn a_nan_difference_is_nan_not_zero() {
        let a = State::default();
        let mut b = State::default();
        b.vel_in_body.y = f64::NAN;
        assert!(a.max_abs_diff(&b).is_nan());
        assert!(b.max_abs_diff(&a).is_nan());
        // A NaN before a larger gap and after it: still NaN.
        b.pos_in_world.x = 5.0;
        assert!(a.max_abs_diff(&b).is_nan());
        b.vel_in_body.y = 0.0;
        assert_eq!(a.max_abs_diff(&b), 5.0);
    }

    #[test]
    fn serialises_as_twelve_numbers() {
        let s = State::from_array(std::array::from_fn(|i| i as f64 * 0.5));
        let j = serde_json::to_string(&s).unwrap();
        assert!(j.starts_with('[') && j.matches(',').count() == 11, "{j}");
        let back: State = serde_json::from_str(&j).unwrap();
        assert_eq!(back, s);
    }
}
