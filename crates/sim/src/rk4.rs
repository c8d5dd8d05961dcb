//! Fixed-step classical Runge–Kutta (RK4) integration of the quadrotor
//! model: the second simulator of the registry (name `"rk4"`), the scheme
//! of OMPL's quadrotor demo.
//!
//! * Every step is [`Rk4Settings::step_secs`] long except the last, which
//!   is shortened so that the segment ends exactly at its duration (a
//!   duration that is a multiple of the step, up to rounding of `1e-9`
//!   steps, takes whole steps only).
//! * **Sensitivities** integrate the same variational equations as
//!   [`rk45`](crate::rk45) ([`VariationalSystem`]) with the same RK4 steps.
//!   RK4 on the augmented system computes its state stages exactly as RK4
//!   on the state alone, and its sensitivity stages are the chain rule
//!   applied to those stages, so `∂Φ/∂x0` and `∂Φ/∂d` are the **exact
//!   derivatives of the discrete RK4 map** (to rounding), whatever the step;
//!   they differ from the derivatives of the ODE's flow by `O(step⁴)`.
//!   `∂Φ/∂t` is `f(Φ)`, the right-hand side at the end state (the core's
//!   convention): the derivative of the ODE's flow, which differs from the
//!   derivative of the discrete map by `O(step⁴)`.
//! * The end state of [`Simulator::end_state`] and of
//!   [`Simulator::end_state_with_sensitivities`] agree bit for bit.
//! * **Samples** between steps come from cubic Hermite interpolation of the
//!   step's end states and slopes (third order); the last sample is the end
//!   state itself.
//!
//! Global error is fourth order in the step: halving it divides the error
//! of the end state by about 16 (`tests/rk4.rs` checks this).

use crate::model::{self, QuadrotorModel, STATE_DIM};
use crate::ode::{self, OdeSystem, StateSystem, VariationalSystem};
use quadplan_core::registry::SimulatorFactory;
use quadplan_core::simulator::check_segment;
use quadplan_core::{
    Actuators, ModuleInfo, ParamDescriptor, ParamError, ParamValues, PlanSample, Quadrotor,
    Segment, Sensitivities, SimError, Simulator, State,
};
use std::sync::Arc;

/// Registry name of [`Rk4Simulator`].
pub const NAME: &str = "rk4";

/// Most steps one segment may take; a longer segment (or a smaller sample
/// step, against [`crate::ode::MAX_SAMPLES`]) is refused as invalid input.
pub const MAX_STEPS: f64 = 1e8;

quadplan_core::settings_table! {
    /// Settings of [`Rk4Simulator`], one field per parameter.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Rk4Settings {
        /// At the default the end states of the reference cases are within
        /// about 1e-4 of the adaptive simulator's.
        pub step_secs: f64 {
            name: step, default: 0.01, range: [1e-5, 0.5], unit: "s",
            about: "Integration step; the last step of a segment is shortened to end exactly at its duration.",
        },
    }
}

impl Rk4Settings {
    /// Checks every field against its parameter's range.
    pub fn validate(&self) -> Result<(), Vec<ParamError>> {
        self.to_params().validate(&Self::parameters())
    }
}

/// The model integrated by fixed-step RK4, with the sensitivities from the
/// variational equations in the same steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rk4Simulator {
    settings: Rk4Settings,
}

impl Rk4Simulator {
    /// A simulator with these settings, if they are valid.
    pub fn new(settings: Rk4Settings) -> Result<Self, Vec<ParamError>> {
        settings.validate()?;
        Ok(Self { settings })
    }

    /// A simulator from parameter values (see [`Rk4Settings::parameters`]).
    pub fn from_params(values: &ParamValues) -> Result<Self, Vec<ParamError>> {
        Rk4Settings::from_params(values).map(|settings| Self { settings })
    }

    /// The settings.
    pub fn settings(&self) -> &Rk4Settings {
        &self.settings
    }

    fn prepare(&self, quad: &Quadrotor, segment: &Segment) -> Result<QuadrotorModel, SimError> {
        check_segment(segment)?;
        if let Err(errors) = quad.validate() {
            return Err(SimError::InvalidInput(errors.join("; ")));
        }
        if segment.duration / self.settings.step_secs > MAX_STEPS {
            return Err(SimError::InvalidInput(format!(
                "duration {} s needs more than {MAX_STEPS} steps of {} s",
                segment.duration, self.settings.step_secs
            )));
        }
        Ok(QuadrotorModel::new(quad))
    }
}

/// The steps of a segment of `duration` s: `n` steps, all `step` long but
/// the last, which ends exactly at `duration`.
fn step_count(duration: f64, step: f64) -> usize {
    if duration <= 0.0 {
        0
    } else {
        // Validated: duration / step ≤ MAX_STEPS.
        ((duration / step - 1e-9).ceil() as usize).max(1)
    }
}

/// One RK4 step from `y` (with `f0 = F(y)`) of size `h`.
#[inline]
fn rk4_step<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    y: &[f64; N],
    f0: &[f64; N],
    h: f64,
) -> [f64; N] {
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let stage = |k: &[f64; N], c: f64| -> [f64; N] { std::array::from_fn(|i| y[i] + c * h * k[i]) };
    sys.eval(&stage(f0, 0.5), &mut k2);
    sys.eval(&stage(&k2, 0.5), &mut k3);
    sys.eval(&stage(&k3, 1.0), &mut k4);
    std::array::from_fn(|i| y[i] + h / 6.0 * (f0[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// One step as the observer sees it: `y0, f0` at `t0`, `y1, f1` at `t0 + h`.
struct Step<'a, const N: usize> {
    t0: f64,
    h: f64,
    y0: &'a [f64; N],
    f0: &'a [f64; N],
    y1: &'a [f64; N],
    f1: &'a [f64; N],
}

impl<const N: usize> Step<'_, N> {
    /// Cubic Hermite interpolation at `t0 + θ·h` of the first `M` components.
    fn interpolate<const M: usize>(&self, theta: f64) -> [f64; M] {
        const { assert!(M <= N, "interpolate at most N components") };
        let (t2, t3) = (theta * theta, theta * theta * theta);
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + theta;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        std::array::from_fn(|i| {
            h00 * self.y0[i]
                + h10 * self.h * self.f0[i]
                + h01 * self.y1[i]
                + h11 * self.h * self.f1[i]
        })
    }
}

/// Integrates `sys` from `y0` over `duration` s in steps of `step`;
/// returns `y(duration)` and `F(y(duration))`.
fn integrate<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    y0: &[f64; N],
    duration: f64,
    step: f64,
    mut observe: impl FnMut(&Step<'_, N>),
) -> Result<([f64; N], [f64; N]), SimError> {
    let mut y = *y0;
    let mut f = [0.0; N];
    sys.eval(&y, &mut f);
    let n = step_count(duration, step);
    for i in 0..n {
        let t0 = i as f64 * step;
        let h = if i + 1 == n { duration - t0 } else { step };
        let y1 = rk4_step(sys, &y, &f, h);
        let mut f1 = [0.0; N];
        if sys.is_admissible(&y1) {
            sys.eval(&y1, &mut f1);
        }
        if !sys.is_admissible(&y1) || f1.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Diverged { time_secs: t0 + h });
        }
        observe(&Step {
            t0,
            h,
            y0: &y,
            f0: &f,
            y1: &y1,
            f1: &f1,
        });
        y = y1;
        f = f1;
    }
    Ok((y, f))
}

impl Simulator for Rk4Simulator {
    fn name(&self) -> &str {
        NAME
    }

    fn end_state(&self, quad: &Quadrotor, segment: &Segment) -> Result<State, SimError> {
        let model = self.prepare(quad, segment)?;
        let sys = StateSystem {
            dynamics: &model,
            actuators: segment.actuators.0,
        };
        let (y, _) = integrate(
            &sys,
            &segment.start.to_array(),
            segment.duration,
            self.settings.step_secs,
            |_| {},
        )?;
        Ok(State::from_array(y))
    }

    fn sample(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
        step_secs: f64,
    ) -> Result<Vec<PlanSample>, SimError> {
        let model = self.prepare(quad, segment)?;
        if !step_secs.is_finite() || step_secs <= 0.0 {
            return Err(SimError::InvalidInput(format!(
                "sample step {step_secs} is not a finite number > 0"
            )));
        }
        let count = segment.duration / step_secs + 2.0;
        if count > crate::ode::MAX_SAMPLES as f64 {
            return Err(SimError::InvalidInput(format!(
                "sample step {step_secs} s gives more than {} samples over {} s",
                crate::ode::MAX_SAMPLES,
                segment.duration
            )));
        }
        let actuators: Actuators = segment.actuators;
        let sample = |time_secs: f64, state: State| PlanSample {
            time_secs,
            segment: 0,
            state,
            actuators,
        };
        let mut samples = Vec::with_capacity(count as usize);
        samples.push(sample(0.0, segment.start));
        // Regular samples lie below this, so none lands a rounding error
        // before the duration, which comes last anyway.
        let cutoff = segment.duration - 1e-9 * step_secs;
        let mut next = 1usize;
        let sys = StateSystem {
            dynamics: &model,
            actuators: segment.actuators.0,
        };
        let (end, _) = integrate(
            &sys,
            &segment.start.to_array(),
            segment.duration,
            self.settings.step_secs,
            |s| {
                let t1 = s.t0 + s.h;
                loop {
                    let t = next as f64 * step_secs;
                    if t >= cutoff || t > t1 {
                        break;
                    }
                    let theta = ((t - s.t0) / s.h).clamp(0.0, 1.0);
                    samples.push(sample(
                        t,
                        State::from_array(s.interpolate::<STATE_DIM>(theta)),
                    ));
                    next += 1;
                }
            },
        )?;
        if segment.duration > 0.0 {
            samples.push(sample(segment.duration, State::from_array(end)));
        }
        Ok(samples)
    }

    fn end_state_with_sensitivities(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
    ) -> Result<(State, Sensitivities), SimError> {
        let model = self.prepare(quad, segment)?;
        let sys = VariationalSystem {
            dynamics: &model,
            actuators: segment.actuators.0,
        };
        let (y, dy) = integrate(
            &sys,
            &ode::augmented_start(&segment.start.to_array()),
            segment.duration,
            self.settings.step_secs,
            |_| {},
        )?;
        let (x, s) = ode::split_augmented(&y);
        let sens = Sensitivities {
            wrt_start: std::array::from_fn(|i| std::array::from_fn(|j| s[i][j])),
            wrt_actuators: std::array::from_fn(|i| {
                std::array::from_fn(|j| s[i][model::STATE_DIM + j])
            }),
            wrt_duration: std::array::from_fn(|i| dy[i]),
        };
        Ok((State::from_array(x), sens))
    }

    fn parameters(&self) -> Vec<ParamDescriptor> {
        self.settings.described()
    }
}

/// Name, description and parameters of [`Rk4Simulator`] for the registry.
pub fn module_info() -> ModuleInfo {
    ModuleInfo {
        name: NAME.into(),
        description: "Fixed-step classical Runge–Kutta (RK4) integration of the quadrotor model, as in \
                      OMPL's quadrotor demo: every step `step` seconds but the last, which ends exactly at \
                      the segment's duration. Sensitivities integrate the variational equations in the same \
                      steps: exact derivatives of the discrete map with respect to the start state and the \
                      actuators; the derivative by the duration is the right-hand side at the end state."
            .into(),
        parameters: Rk4Settings::parameters(),
    }
}

/// Builds an [`Rk4Simulator`] from parameter values the registry has
/// validated (values that still fail validation fall back to the defaults).
pub fn factory() -> SimulatorFactory {
    Arc::new(|values: &ParamValues| -> Box<dyn Simulator> {
        Box::new(Rk4Simulator::from_params(values).unwrap_or_default())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_count_ends_exactly_at_the_duration() {
        assert_eq!(step_count(0.0, 0.01), 0);
        assert_eq!(step_count(0.3, 0.01), 30);
        assert_eq!(step_count(0.305, 0.01), 31);
        assert_eq!(step_count(0.001, 0.01), 1);
        for &(t, h) in &[(0.3, 0.01), (0.305, 0.01), (1.0 / 3.0, 0.01), (2.0, 0.1)] {
            let n = step_count(t, h);
            let last = t - (n - 1) as f64 * h;
            assert!(last > 0.0 && last <= h * (1.0 + 1e-8), "{t} {h} {last}");
        }
    }

    #[test]
    fn bad_step_is_refused_with_its_name() {
        let mut v = ParamValues::default();
        v.set("step", 0.0).set("stp", 0.1);
        let errors = Rk4Settings::from_params(&v).unwrap_err();
        assert_eq!(errors.len(), 2, "{errors:?}");
        assert!(
            errors
                .iter()
                .all(|e| e.message.contains("step") || e.message.contains("stp"))
        );
    }
}
