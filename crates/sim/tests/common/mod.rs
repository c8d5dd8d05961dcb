//! Helpers shared by the integration tests.

#![allow(dead_code)] // Each test binary uses a different subset.

use quadplan_core::{Actuators, Quadrotor, Segment, State};
use serde::Deserialize;

/// One case of `tests/data/dynamics.json`.
#[derive(Debug, Deserialize)]
pub struct Case {
    pub name: String,
    pub quadrotor: Quadrotor,
    pub start: [f64; 12],
    pub actuators: [f64; 4],
    pub duration: f64,
    pub end: [f64; 12],
    /// 12 rows (end state) × 17 columns (12 start, 4 actuators, duration).
    pub jacobian_rows_state_cols_start_actuators_duration: Option<Vec<Vec<f64>>>,
}

impl Case {
    pub fn segment(&self) -> Segment {
        Segment {
            start: State::from_array(self.start),
            actuators: Actuators(self.actuators),
            duration: self.duration,
        }
    }
}

#[derive(Debug, Deserialize)]
struct Vectors {
    cases: Vec<Case>,
}

/// The reference cases, copied from `shared/vectors/dynamics.json`.
pub fn reference_cases() -> Vec<Case> {
    let text = include_str!("../data/dynamics.json");
    serde_json::from_str::<Vectors>(text)
        .expect("tests/data/dynamics.json parses")
        .cases
}

/// At rest, level, at the origin.
pub fn at_rest() -> State {
    State::default()
}

/// A segment from `start` with `actuators` for `duration` s.
pub fn segment(start: State, actuators: [f64; 4], duration: f64) -> Segment {
    Segment {
        start,
        actuators: Actuators(actuators),
        duration,
    }
}
