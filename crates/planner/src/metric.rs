//! The state metric every planner of this crate compares states by: a
//! weighted Euclidean distance over the 12 state variables, with one weight
//! per part of the state (position, attitude, velocity, body rate).
//!
//! The global search uses [`Metric::GLOBAL`]: 1 per metre of position, 0.3
//! per radian of attitude, 0.3 per m/s of velocity, 0.1 per rad/s of body
//! rate. Position dominates because a position gap costs flight time, while
//! the local search closes attitude and velocity gaps almost for free; the
//! other weights keep wildly spinning or fast states from looking near a
//! resting one. The sampling planners take their attitude, velocity and
//! rate weights as parameters ([`Metric::new`]). k-d trees hold the scaled
//! states ([`Metric::scaled`]), so a tree's Euclidean distance is this one.

use quadplan_core::State;

/// A weighted Euclidean distance between states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metric {
    weights: [f64; 12],
}

impl Metric {
    /// The global search's metric (see the module docs).
    pub const GLOBAL: Metric = Metric::new(0.3, 0.3, 0.1);

    /// Weights 1 per metre of position and `attitude`, `velocity`, `rate`
    /// per unit of the other parts, in the state's order.
    pub const fn new(attitude: f64, velocity: f64, rate: f64) -> Self {
        let mut weights = [1.0; 12];
        let mut i = 3;
        while i < 12 {
            weights[i] = match i {
                3..6 => attitude,
                6..9 => velocity,
                _ => rate,
            };
            i += 1;
        }
        Self { weights }
    }

    /// The weights, in the state's order.
    pub fn weights(&self) -> [f64; 12] {
        self.weights
    }

    /// `x` scaled by the weights: Euclidean distances between scaled
    /// states are this metric's.
    pub fn scaled(&self, x: &State) -> [f64; 12] {
        let a = x.to_array();
        std::array::from_fn(|i| a[i] * self.weights[i])
    }

    /// The weighted distance between `a` and `b`.
    pub fn distance(&self, a: &State, b: &State) -> f64 {
        squared_distance(&self.scaled(a), &self.scaled(b)).sqrt()
    }
}

/// The squared Euclidean distance between two scaled states.
pub fn squared_distance(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    let mut d = 0.0;
    for i in 0..12 {
        let e = a[i] - b[i];
        d += e * e;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_global_metric_weighs_position_attitude_velocity_and_rate_as_documented() {
        assert_eq!(
            Metric::GLOBAL.weights(),
            [1.0, 1.0, 1.0, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.1, 0.1, 0.1]
        );
        let mut a = State::default();
        let mut b = State::default();
        a.pos_in_world.x = 3.0;
        b.ang_vel_in_body.z = 40.0; // 40 rad/s weighs as 4 m
        assert_eq!(Metric::GLOBAL.distance(&a, &b), 5.0);
    }
}
