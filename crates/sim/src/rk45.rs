//! Adaptive Dormand–Prince 5(4) (DOPRI5) with FSAL, dense output and the
//! variational equations.
//!
//! The pair is [`Dopri5`], a [`RungeKuttaPair`] stepped by the shared
//! driver [`adaptive::integrate`]; [`integrate`] is that driver with this
//! pair. It is written once against [`OdeSystem`] over fixed-size arrays
//! `[f64; N]` (the [`ode`](crate::ode) vocabulary): [`StateSystem`] adapts
//! any [`Dynamics`] to the 12 states, [`VariationalSystem`] to the 12 states
//! plus the 12×16 sensitivity matrix `S = [∂x/∂x0 | ∂x/∂d]`
//! (N = [`AUGMENTED_DIM`](crate::ode::AUGMENTED_DIM)), so
//! the sensitivities are integrated in the same adaptive steps as the state.
//! Nothing allocates per step.
//!
//!
//! [`StateSystem`]: crate::ode::StateSystem
//! [`VariationalSystem`]: crate::ode::VariationalSystem
//! [`Dynamics`]: crate::Dynamics
//!
//! Step-size control follows Hairer, Nørsett & Wanner, *Solving Ordinary
//! Differential Equations I*, §II.4 and their `dopri5` code (see
//! [`adaptive`]): mixed absolute/relative RMS error norm, `h_new = h ·
//! clamp(safety · err^(−α) · err_old^β, min_factor, max_factor)` with
//! `α = 1/5 − 0.75 β`, and their initial step selection.

use crate::adaptive::{self, RungeKuttaPair};
use crate::ode::{Control, IntegrationError, OdeSystem, Solution, Stats};

/// One accepted step, with what dense output needs.
#[derive(Debug)]
pub struct DenseStep<'a, const N: usize> {
    /// Start time of the step, s.
    pub t0: f64,
    /// Step size, s (`t0 + h` is the end, exactly the final time on the
    /// last step).
    pub h: f64,
    /// State at `t0`.
    pub y0: &'a [f64; N],
    /// State at `t0 + h`.
    pub y1: &'a [f64; N],
    k: &'a [[f64; N]; 7],
}

impl<const N: usize> DenseStep<'_, N> {
    /// The 4th-order continuous extension of DOPRI5 at `t0 + θ·h`,
    /// `θ ∈ [0, 1]`, for the first `M` components (`M ≤ N`).
    pub fn interpolate<const M: usize>(&self, theta: f64) -> [f64; M] {
        const { assert!(M <= N, "interpolate at most N components") };
        let (k, h) = (self.k, self.h);
        let th1 = 1.0 - theta;
        std::array::from_fn(|i| {
            let y0 = self.y0[i];
            let dy = self.y1[i] - y0;
            let bspl = h * k[0][i] - dy;
            let c4 = dy - h * k[6][i] - bspl;
            let c5 = h
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
            y0 + theta * (dy + th1 * (bspl + theta * (c4 + th1 * c5)))
        })
    }
}

// Dormand–Prince 5(4) coefficients (the nodes c_i are not needed: the
// systems are autonomous).
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error estimate: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's dopri5 `d` coefficients).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The stages of the 5(4) pair: `k[0]` is `F` at the step's start, `k[6]`
/// at its end (FSAL).
pub struct Dopri5<const N: usize> {
    k: [[f64; N]; 7],
    /// The state at the current stage.
    yt: [f64; N],
}

impl<const N: usize> RungeKuttaPair<N> for Dopri5<N> {
    const INITIAL_STEP_EXPONENT: f64 = 0.2;

    fn new() -> Self {
        Self {
            k: [[0.0; N]; 7],
            yt: [0.0; N],
        }
    }

    fn alpha(beta: f64) -> f64 {
        0.2 - 0.75 * beta
    }

    fn first_stage(&self) -> &[f64; N] {
        &self.k[0]
    }

    fn first_stage_mut(&mut self) -> &mut [f64; N] {
        &mut self.k[0]
    }

    /// Six evaluations, the last at `y_new`; the error is
    /// `‖h · Σ E_i k_i‖` in the RMS norm over `error_dim` components.
    #[allow(clippy::needless_range_loop)] // Index loops over several arrays of length N read as the formulas and vectorise.
    fn attempt<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        y: &[f64; N],
        h: f64,
        y_new: &mut [f64; N],
        c: &Control,
        stats: &mut Stats,
    ) -> f64 {
        let Self { k, yt } = self;
        let [k1, k2, k3, k4, k5, k6, k7] = k;
        for i in 0..N {
            yt[i] = y[i] + h * A21 * k1[i];
        }
        sys.eval(yt, k2);
        for i in 0..N {
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.eval(yt, k3);
        for i in 0..N {
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.eval(yt, k4);
        for i in 0..N {
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.eval(yt, k5);
        for i in 0..N {
            yt[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.eval(yt, k6);
        for i in 0..N {
            y_new[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.eval(y_new, k7);
        stats.evaluations += 6;

        let mut sum = 0.0;
        for i in 0..c.error_dim.min(N) {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sk = c.abs_tol + c.rel_tol * y[i].abs().max(y_new[i].abs());
            sum += (e / sk).powi(2);
        }
        (sum / c.error_dim as f64).sqrt()
    }

    /// Nothing to do: `attempt` evaluated `F(y_new)` for the error.
    fn complete<S: OdeSystem<N>>(&mut self, _sys: &S, _y_new: &[f64; N], _stats: &mut Stats) {}

    fn advance(&mut self) {
        self.k[0] = self.k[6];
    }
}

/// Integrates `y' = F(y)` from `y(0) = y0` to `t_end ≥ 0` with the 5(4)
/// pair, landing exactly on `t_end`. `observer` sees every accepted step
/// (for dense output).
///
/// The caller checks `y0`, `t_end` and `control` for sanity; this returns
/// an error, never panics, if the integration itself fails.
pub fn integrate<const N: usize, S, O>(
    sys: &S,
    y0: &[f64; N],
    t_end: f64,
    c: &Control,
    mut observer: O,
) -> Result<Solution<N>, IntegrationError>
where
    S: OdeSystem<N>,
    O: FnMut(&DenseStep<'_, N>),
{
    adaptive::integrate::<N, Dopri5<N>, S, _>(sys, y0, t_end, c, |step| {
        observer(&DenseStep {
            t0: step.t0,
            h: step.h,
            y0: step.y0,
            y1: step.y1,
            k: &step.stages.k,
        })
    })
}

/// The control of the unit tests: `tol` for both tolerances, the error
/// norm over `error_dim` components, Hairer's defaults otherwise.
#[cfg(test)]
pub(crate) fn test_control(tol: f64, error_dim: usize) -> Control {
    Control {
        rel_tol: tol,
        abs_tol: tol,
        max_steps: 100_000,
        min_step: 1e-12,
        max_step: f64::INFINITY,
        initial_step: 0.0,
        safety: 0.9,
        min_factor: 0.2,
        max_factor: 10.0,
        beta: 0.04,
        error_dim,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `y' = λ y` in two components with different rates.
    struct Exp;
    impl OdeSystem<2> for Exp {
        fn eval(&self, y: &[f64; 2], dy: &mut [f64; 2]) {
            *dy = [-y[0], 2.0 * y[1]];
        }
    }

    fn control(tol: f64) -> Control {
        test_control(tol, 2)
    }

    /// Global error of an exponential shrinks with the tolerance.
    #[test]
    fn exponential_is_accurate_to_tolerance() {
        let sol = integrate(&Exp, &[1.0, 1.0], 2.0, &control(1e-10), |_| {}).unwrap();
        assert!((sol.y[0] - (-2.0f64).exp()).abs() < 1e-9);
        assert!((sol.y[1] / 4.0f64.exp() - 1.0).abs() < 1e-9);
        assert_eq!(sol.dy, [-sol.y[0], 2.0 * sol.y[1]]);
    }

    /// The dense output is 4th order: midpoints agree to about the tolerance.
    #[test]
    fn dense_output_between_steps_is_accurate() {
        let mut worst: f64 = 0.0;
        let mut last_end = 0.0;
        integrate(&Exp, &[1.0, 1.0], 2.0, &control(1e-10), |s| {
            for theta in [0.0, 0.25, 0.5, 0.9, 1.0] {
                let t = s.t0 + theta * s.h;
                let y: [f64; 2] = s.interpolate(theta);
                worst = worst.max((y[0] - (-t).exp()).abs());
            }
            last_end = s.t0 + s.h;
        })
        .unwrap();
        assert!(worst < 1e-8, "{worst}");
        assert_eq!(last_end, 2.0);
    }

    /// Hitting the step limit is an error, not a hang.
    #[test]
    fn too_many_steps_is_reported() {
        let c = Control {
            max_steps: 3,
            ..control(1e-12)
        };
        assert!(matches!(
            integrate(&Exp, &[1.0, 1.0], 10.0, &c, |_| {}),
            Err(IntegrationError::TooManySteps(_))
        ));
    }
}
