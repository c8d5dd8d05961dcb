//! The [`Simulator`] trait: integrates the model over a [`Segment`].

use crate::params::ParamDescriptor;
use crate::plan::{PlanSample, Segment};
use crate::quadrotor::Quadrotor;
use crate::state::State;

/// Sensitivities of a segment's end state `Φ(t, x0, d)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitivities {
    /// `∂Φ/∂x0`, row `i` = end variable `i`, column `j` = start variable `j`.
    pub wrt_start: [[f64; 12]; 12],
    /// `∂Φ/∂d`, 12 rows × 4 actuators.
    pub wrt_actuators: [[f64; 4]; 12],
    /// `∂Φ/∂t`: the model's right-hand side at the end state.
    pub wrt_duration: [f64; 12],
}

/// Why a simulation failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The input held a NaN or an infinity, or a negative duration.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// The state blew up (attitude at pitch ±90°, or overflow).
    #[error("the state diverged at t = {time_secs} s")]
    Diverged {
        /// Time at which it diverged, s.
        time_secs: f64,
    },
    /// The step size fell below the smallest allowed.
    #[error("step size underflow at t = {time_secs} s")]
    StepUnderflow {
        /// Time at which it happened, s.
        time_secs: f64,
    },
    /// The integrator took its largest number of steps before the end.
    #[error("too many steps: the integrator took its limit of {steps} steps by t = {time_secs} s")]
    TooManySteps {
        /// Time reached, s.
        time_secs: f64,
        /// The step limit.
        steps: u64,
    },
}

/// A simulator of the quadrotor model. Object-safe; `Send + Sync` so
/// planners can share one across threads.
pub trait Simulator: Send + Sync {
    /// Registry name, e.g. `"rk45"`.
    fn name(&self) -> &str;

    /// The segment's end state `Φ(duration, start, actuators)`.
    fn end_state(&self, quad: &Quadrotor, segment: &Segment) -> Result<State, SimError>;

    /// States along the segment at `t = 0, step, 2·step, …` and exactly at
    /// `t = duration` (the last sample). Times are relative to the segment
    /// start.
    fn sample(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
        step_secs: f64,
    ) -> Result<Vec<PlanSample>, SimError>;

    /// The end state with its sensitivities to start, actuators and duration.
    fn end_state_with_sensitivities(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
    ) -> Result<(State, Sensitivities), SimError>;

    /// Parameters this simulator was built with (for display).
    fn parameters(&self) -> Vec<ParamDescriptor> {
        Vec::new()
    }
}

/// Checks a segment's numbers before simulating; shared by simulators.
pub fn check_segment(segment: &Segment) -> Result<(), SimError> {
    if !segment.start.is_finite() {
        return Err(SimError::InvalidInput("start state is not finite".into()));
    }
    if segment.actuators.0.iter().any(|d| !d.is_finite()) {
        return Err(SimError::InvalidInput("actuators are not finite".into()));
    }
    if !segment.duration.is_finite() || segment.duration < 0.0 {
        return Err(SimError::InvalidInput(format!(
            "duration {} is not a finite number >= 0",
            segment.duration
        )));
    }
    Ok(())
}
