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

    /// The samples of [`Self::sample`], handed to `sink` one by one in
    /// order, in memory that does not grow with the segment's duration.
    ///
    /// The default integrates a segment longer than
    /// [`SAMPLE_CHUNK`] samples in pieces, each from the previous piece's
    /// end state, so the samples may differ from one integration by the
    /// integrator's tolerance; callers that need the segment's end state
    /// take it from [`Self::end_state`].
    fn sample_each(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
        step_secs: f64,
        sink: &mut dyn FnMut(&PlanSample),
    ) -> Result<(), SimError> {
        check_segment(segment)?;
        if !step_secs.is_finite() || step_secs <= 0.0 {
            return Err(SimError::InvalidInput(format!(
                "sample step {step_secs} is not a finite number > 0"
            )));
        }
        let chunk = step_secs * SAMPLE_CHUNK as f64;
        if segment.duration <= chunk {
            for s in self.sample(quad, segment, step_secs)? {
                sink(&s);
            }
            return Ok(());
        }
        let pieces = (segment.duration / chunk).ceil();
        let mut start = segment.start;
        let mut k = 0.0;
        while k < pieces {
            let t0 = k * chunk;
            let duration = (segment.duration - t0).min(chunk);
            let piece = Segment {
                start,
                actuators: segment.actuators,
                duration,
            };
            let samples = self.sample(quad, &piece, step_secs)?;
            let last = k + 1.0 >= pieces;
            // A piece's last sample is the next piece's first; it is
            // handed on once, as that.
            let keep = if last {
                samples.len()
            } else {
                samples.len().saturating_sub(1)
            };
            for s in &samples[..keep] {
                let mut s = *s;
                s.time_secs += t0;
                sink(&s);
            }
            if let Some(s) = samples.last() {
                start = s.state;
            }
            k += 1.0;
        }
        Ok(())
    }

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

/// Most samples [`Simulator::sample_each`]'s default asks [`Simulator::sample`]
/// for at once.
pub const SAMPLE_CHUNK: usize = 4096;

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
