//! The adaptive stepping driver shared by the embedded Runge–Kutta pairs
//! ([`rk45`](crate::rk45)'s 5(4) pair, [`dop853`](crate::dop853)'s 8(5,3)
//! pair): the initial step, the step-size control, landing on the final
//! time, the error handling and the hand-off of each accepted step to the
//! observer (for dense output).
//!
//! A pair is a [`RungeKuttaPair`]: it owns its stages and computes one
//! attempted step and its error norm; [`integrate`] owns everything between
//! steps. The control is that of Hairer, Nørsett & Wanner, *Solving
//! Ordinary Differential Equations I*, §II.4 (`dopri5`) and §II.10
//! (`dop853`): `h_new = h · clamp(safety · err^(−α) · err_old^β,
//! min_factor, max_factor)` after an accepted step (no growth right after
//! a rejection), `h · clamp(safety · err^(−α), min_factor, 1)` after a
//! rejected one (`min_factor` when the error is not finite), and their
//! initial step for the pair's order.

use crate::ode::{Control, IntegrationError, OdeSystem, Solution, Stats};

/// An embedded Runge–Kutta pair with FSAL (the last stage of a step is
/// `F` at its end, the first stage of the next), stepped by [`integrate`].
///
/// The value is the pair's workspace: its stages, which after an accepted
/// step hold what the pair's dense output needs.
pub trait RungeKuttaPair<const N: usize> {
    /// `1 / q` for the order `q` of Hairer's initial step for this pair
    /// (`h^q · max(‖y'‖, ‖y''‖) ≈ 0.01`).
    const INITIAL_STEP_EXPONENT: f64;

    /// Zeroed stages.
    fn new() -> Self;

    /// The step-size exponent `α` for the stabilisation exponent `β`.
    fn alpha(beta: f64) -> f64;

    /// The first stage, `F` at the step's start.
    fn first_stage(&self) -> &[f64; N];

    /// The first stage, to write `F(y0)` into before the first step.
    fn first_stage_mut(&mut self) -> &mut [f64; N];

    /// Attempts a step of size `h` from `y` (whose `F` is in the first
    /// stage): writes the solution at `t + h` into `y_new`, counts the
    /// evaluations it made and returns the error norm (`≤ 1`: accept; NaN
    /// or infinite when a stage left the model's domain).
    fn attempt<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        y: &[f64; N],
        h: f64,
        y_new: &mut [f64; N],
        c: &Control,
        stats: &mut Stats,
    ) -> f64;

    /// Completes an accepted step at the admissible `y_new`: the last
    /// stage holds `F(y_new)` afterwards (evaluated here if `attempt` did
    /// not), with its evaluation counted.
    fn complete<S: OdeSystem<N>>(&mut self, sys: &S, y_new: &[f64; N], stats: &mut Stats);

    /// Moves the last stage to the first, for the next step.
    fn advance(&mut self);
}

/// One accepted step as [`integrate`] hands it to its observer.
pub struct Accepted<'a, const N: usize, P> {
    /// Start time of the step, s.
    pub t0: f64,
    /// Step size, s (`t0 + h` is the end, exactly the final time on the
    /// last step).
    pub h: f64,
    /// State at `t0`.
    pub y0: &'a [f64; N],
    /// State at `t0 + h`.
    pub y1: &'a [f64; N],
    /// The pair's stages of the step, `F(y1)` last.
    pub stages: &'a P,
}

/// `Σ_k (v_k / sk_k)²` over the first `error_dim` components, with `sk`
/// from `y0`.
#[inline]
fn weighted_sum_sq<const N: usize>(v: &[f64; N], y0: &[f64; N], c: &Control) -> f64 {
    let mut sum = 0.0;
    for (vi, yi) in v.iter().zip(y0).take(c.error_dim) {
        let sk = c.abs_tol + c.rel_tol * yi.abs();
        sum += (vi / sk).powi(2);
    }
    sum
}

/// Hairer's initial step: from the sizes of `y0`, `F(y0)` and an estimate
/// of the second derivative, `h` with `h^q · max(‖y'‖, ‖y''‖) ≈ 0.01`,
/// `exponent = 1 / q`.
fn initial_step<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    y0: &[f64; N],
    f0: &[f64; N],
    t_end: f64,
    c: &Control,
    exponent: f64,
    stats: &mut Stats,
) -> f64 {
    let n = c.error_dim.min(N) as f64;
    let dnf = weighted_sum_sq(f0, y0, c) / n;
    let dny = weighted_sum_sq(y0, y0, c) / n;
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(c.max_step).min(t_end);
    let mut y1 = [0.0; N];
    for ((y1, y0), f0) in y1.iter_mut().zip(y0).zip(f0) {
        *y1 = y0 + h * f0;
    }
    let mut f1 = [0.0; N];
    sys.eval(&y1, &mut f1);
    stats.evaluations += 1;
    let mut diff = [0.0; N];
    for ((d, f1), f0) in diff.iter_mut().zip(&f1).zip(f0) {
        *d = f1 - f0;
    }
    let der2 = (weighted_sum_sq(&diff, y0, c) / n).sqrt() / h;
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 || !der12.is_finite() {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(exponent)
    };
    (100.0 * h).min(h1).min(c.max_step)
}

/// The step-size controller between steps: `α`, the last accepted error
/// and whether the last attempt was rejected.
struct StepSize<'c> {
    c: &'c Control,
    alpha: f64,
    err_old: f64,
    rejected_last: bool,
}

impl<'c> StepSize<'c> {
    fn new(c: &'c Control, alpha: f64) -> Self {
        Self {
            c,
            alpha,
            err_old: 1e-4,
            rejected_last: false,
        }
    }

    /// The next step after accepting a step `h` with error `err`.
    fn after_accept(&mut self, h: f64, err: f64) -> f64 {
        let c = self.c;
        let mut factor = c.safety * err.max(1e-300).powf(-self.alpha) * self.err_old.powf(c.beta);
        factor = factor.clamp(c.min_factor, c.max_factor);
        if self.rejected_last {
            factor = factor.min(1.0);
        }
        self.err_old = err.max(1e-4);
        self.rejected_last = false;
        (h * factor).min(c.max_step)
    }

    /// The retry after rejecting a step `h` with error `err`.
    fn after_reject(&mut self, h: f64, err: f64) -> f64 {
        let c = self.c;
        // NaN or inf error (a stage left the model's domain): shrink hard.
        let factor = if err.is_finite() {
            (c.safety * err.powf(-self.alpha)).clamp(c.min_factor, 1.0)
        } else {
            c.min_factor
        };
        self.rejected_last = true;
        h * factor
    }
}

/// Whether `h` at time `t` is below the smallest step.
#[inline]
fn underflows(h: f64, t: f64, c: &Control) -> bool {
    h < c.min_step.max(16.0 * f64::EPSILON * t)
}

/// The first step: `c.initial_step` if set, else Hairer's choice (one
/// more evaluation), and a small positive step where either is unusable.
fn first_step<const N: usize, P: RungeKuttaPair<N>, S: OdeSystem<N>>(
    sys: &S,
    y: &[f64; N],
    pair: &P,
    t_end: f64,
    c: &Control,
    stats: &mut Stats,
) -> f64 {
    let h = if c.initial_step > 0.0 {
        c.initial_step.min(c.max_step)
    } else {
        let exponent = P::INITIAL_STEP_EXPONENT;
        initial_step(sys, y, pair.first_stage(), t_end, c, exponent, stats)
    };
    if h.is_nan() || h <= 0.0 {
        c.min_step.max(1e-6 * t_end)
    } else {
        h
    }
}

/// Integrates `y' = F(y)` from `y(0) = y0` to `t_end ≥ 0` with the pair
/// `P`, landing exactly on `t_end`. `observer` sees every accepted step.
///
/// The caller checks `y0`, `t_end` and `control` for sanity; this returns
/// an error, never panics, if the integration itself fails.
pub fn integrate<const N: usize, P, S, O>(
    sys: &S,
    y0: &[f64; N],
    t_end: f64,
    c: &Control,
    mut observer: O,
) -> Result<Solution<N>, IntegrationError>
where
    P: RungeKuttaPair<N>,
    S: OdeSystem<N>,
    O: FnMut(&Accepted<'_, N, P>),
{
    let mut stats = Stats::default();
    if !sys.is_admissible(y0) {
        return Err(IntegrationError::Diverged(0.0));
    }
    let mut y = *y0;
    let mut pair = P::new();
    sys.eval(&y, pair.first_stage_mut());
    stats.evaluations += 1;
    if t_end <= 0.0 {
        let dy = *pair.first_stage();
        return Ok(Solution { y, dy, stats });
    }
    let mut h = first_step(sys, &y, &pair, t_end, c, &mut stats);
    let mut control = StepSize::new(c, P::alpha(c.beta));
    let mut t = 0.0;
    let mut y_new = [0.0; N];
    loop {
        if stats.accepted + stats.rejected >= c.max_steps {
            return Err(IntegrationError::TooManySteps(t));
        }
        let remaining = t_end - t;
        // Stretch the step by up to 1% rather than leave a sliver at the end.
        let last = 1.01 * h >= remaining;
        if last {
            h = remaining;
        } else if underflows(h, t, c) {
            return Err(IntegrationError::StepUnderflow(t));
        }
        let err = pair.attempt(sys, &y, h, &mut y_new, c, &mut stats);
        if err <= 1.0 {
            if !sys.is_admissible(&y_new) {
                return Err(IntegrationError::Diverged(t + h));
            }
            pair.complete(sys, &y_new, &mut stats);
            stats.accepted += 1;
            observer(&Accepted {
                t0: t,
                h,
                y0: &y,
                y1: &y_new,
                stages: &pair,
            });
            y = y_new;
            pair.advance();
            if last {
                let dy = *pair.first_stage();
                return Ok(Solution { y, dy, stats });
            }
            t += h;
            h = control.after_accept(h, err);
        } else {
            stats.rejected += 1;
            h = control.after_reject(h, err);
            if underflows(h, t, c) {
                return Err(IntegrationError::StepUnderflow(t));
            }
        }
    }
}
