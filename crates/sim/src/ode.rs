//! The vocabulary the integrators share: an autonomous ODE over fixed-size
//! arrays ([`OdeSystem`]) and the two systems of the model ([`StateSystem`]
//! on the 12 states, [`VariationalSystem`] on the states and their
//! sensitivities), the step-size [`Control`] of the adaptive pairs, what an
//! integration returns ([`Solution`], [`Stats`], [`IntegrationError`]) and
//! the sampling limit of the simulators ([`MAX_SAMPLES`]). The integrators
//! ([`rk45`](crate::rk45), [`dop853`](crate::dop853), [`rk4`](crate::rk4))
//! and their driver ([`adaptive`](crate::adaptive)) build on it; it names
//! none of them.

use crate::model::{ActuatorVec, Dynamics, SENS_COLS, STATE_DIM, SensMatrix, StateVec};

/// Most samples one call of
/// [`Simulator::sample`](quadplan_core::Simulator::sample) returns; a
/// smaller step is refused as invalid input.
pub const MAX_SAMPLES: usize = 10_000_000;

/// Length of the augmented state: 12 states and the 12 × 16 sensitivities,
/// row-major after them.
pub const AUGMENTED_DIM: usize = STATE_DIM + STATE_DIM * SENS_COLS;

/// An autonomous ODE `y' = F(y)` on `[f64; N]`.
pub trait OdeSystem<const N: usize> {
    /// Writes `F(y)` into `dy`.
    fn eval(&self, y: &[f64; N], dy: &mut [f64; N]);

    /// Whether `y` is a state where the system is defined (see
    /// [`Dynamics::is_admissible`]). Default: always.
    fn is_admissible(&self, _y: &[f64; N]) -> bool {
        true
    }
}

/// The state equations `x' = f(x, d)` of a [`Dynamics`] with constant `d`.
#[derive(Clone, Copy, Debug)]
pub struct StateSystem<'a, D> {
    /// The model.
    pub dynamics: &'a D,
    /// The constant actuators.
    pub actuators: ActuatorVec,
}

impl<D: Dynamics> OdeSystem<STATE_DIM> for StateSystem<'_, D> {
    #[inline]
    fn eval(&self, y: &StateVec, dy: &mut StateVec) {
        *dy = self.dynamics.rhs(y, &self.actuators);
    }

    fn is_admissible(&self, y: &StateVec) -> bool {
        self.dynamics.is_admissible(y)
    }
}

/// The state with its variational equations:
/// `x' = f(x, d)`, `S' = A(x, d)·S + [0 | B(x, d)]`.
#[derive(Clone, Copy, Debug)]
pub struct VariationalSystem<'a, D> {
    /// The model.
    pub dynamics: &'a D,
    /// The constant actuators.
    pub actuators: ActuatorVec,
}

/// Splits an augmented vector into the state and `S`.
fn split(y: &[f64; AUGMENTED_DIM]) -> (&StateVec, &SensMatrix) {
    let (x, rest) = y
        .split_first_chunk::<STATE_DIM>()
        .expect("AUGMENTED_DIM > STATE_DIM");
    let s = rest
        .as_chunks::<SENS_COLS>()
        .0
        .try_into()
        .expect("12 rows of 16 follow the state");
    (x, s)
}

/// Splits an augmented vector into the state and `S`, mutably.
fn split_mut(y: &mut [f64; AUGMENTED_DIM]) -> (&mut StateVec, &mut SensMatrix) {
    let (x, rest) = y
        .split_first_chunk_mut::<STATE_DIM>()
        .expect("AUGMENTED_DIM > STATE_DIM");
    let s = rest
        .as_chunks_mut::<SENS_COLS>()
        .0
        .try_into()
        .expect("12 rows of 16 follow the state");
    (x, s)
}

impl<D: Dynamics> OdeSystem<AUGMENTED_DIM> for VariationalSystem<'_, D> {
    #[inline]
    fn eval(&self, y: &[f64; AUGMENTED_DIM], dy: &mut [f64; AUGMENTED_DIM]) {
        let (x, s) = split(y);
        let (dx, ds) = split_mut(dy);
        *dx = self.dynamics.variational_rhs(x, &self.actuators, s, ds);
    }

    fn is_admissible(&self, y: &[f64; AUGMENTED_DIM]) -> bool {
        let (x, s) = split(y);
        self.dynamics.is_admissible(x) && s.iter().flatten().all(|v| v.is_finite())
    }
}

/// `[x0, I | 0]`: the augmented start of the variational equations.
pub fn augmented_start(x0: &StateVec) -> [f64; AUGMENTED_DIM] {
    let mut y = [0.0; AUGMENTED_DIM];
    let (x, s) = split_mut(&mut y);
    *x = *x0;
    for (i, row) in s.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    y
}

/// The state and `S` of an augmented vector.
pub fn split_augmented(y: &[f64; AUGMENTED_DIM]) -> (StateVec, SensMatrix) {
    let (x, s) = split(y);
    (*x, *s)
}

/// Step-size control of the adaptive pairs
/// ([`adaptive::integrate`](crate::adaptive::integrate)); see
/// [`Rk45Settings`](crate::Rk45Settings) for the meaning and defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// Relative tolerance.
    pub rel_tol: f64,
    /// Absolute tolerance.
    pub abs_tol: f64,
    /// Most steps (accepted and rejected) before giving up.
    pub max_steps: u64,
    /// Smallest step, s.
    pub min_step: f64,
    /// Largest step, s (`f64::INFINITY`: none).
    pub max_step: f64,
    /// First step, s (`0`: chosen automatically).
    pub initial_step: f64,
    /// Safety factor.
    pub safety: f64,
    /// Smallest step-size ratio.
    pub min_factor: f64,
    /// Largest step-size ratio.
    pub max_factor: f64,
    /// Step-size stabilisation exponent β.
    pub beta: f64,
    /// Number of leading components of `y` in the error norm.
    pub error_dim: usize,
}

/// Why an integration stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegrationError {
    /// The system left its admissible states at this time, s.
    Diverged(f64),
    /// The step size fell below the minimum at this time, s.
    StepUnderflow(f64),
    /// `max_steps` were taken by this time, s.
    TooManySteps(f64),
}

/// Counters of one integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Evaluations of the right-hand side.
    pub evaluations: u64,
}

/// The result of an integration.
#[derive(Clone, Copy, Debug)]
pub struct Solution<const N: usize> {
    /// `y(t_end)`.
    pub y: [f64; N],
    /// `F(y(t_end))` (the FSAL stage of the last step, or `F(y0)`).
    pub dy: [f64; N],
    /// Counters.
    pub stats: Stats,
}
