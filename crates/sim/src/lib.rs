//! Simulators of the quadrotor model (SPEC, "The model").
//!
//! * [`model`]: the right-hand side and its analytic Jacobians, behind the
//!   [`Dynamics`] trait.
//! * [`ode`]: what the integrators share: the ODE systems, the step-size
//!   control, solutions and errors.
//! * [`adaptive`]: the stepping driver of the adaptive pairs (initial
//!   step, step-size control, landing on the end time, errors), generic
//!   over a [`RungeKuttaPair`](adaptive::RungeKuttaPair).
//! * [`rk45`]: adaptive Dormand–Prince 5(4) with dense output and the
//!   variational equations, generic over any [`Dynamics`].
//! * [`dop853`]: adaptive Dormand–Prince 8(5,3) with dense output over the
//!   same systems.
//! * [`packed`]: the variational equations of the quadrotor model on the
//!   entries of the sensitivity matrix that can be nonzero.
//! * [`Rk45Simulator`]: the [`Simulator`] of the registry (name `"rk45"`,
//!   kept for problem files and scripts), configured by [`Rk45Settings`]:
//!   the 8(5,3) pair by default (its `dop853` flag on), the 5(4) pair with
//!   the flag off.
//! * [`rk4`]: fixed-step classical Runge–Kutta, [`Rk4Simulator`] (name
//!   `"rk4"`), with the sensitivities of the discrete map.
//!
//! Frames, units and the state order are the
//! [core conventions](quadplan_core#conventions).

#![warn(missing_docs)]

pub mod adaptive;
pub mod dop853;
pub mod model;
pub mod ode;
pub mod packed;
pub mod rk4;
pub mod rk45;
pub mod settings;

pub use model::{Dynamics, QuadrotorModel};
pub use ode::{MAX_SAMPLES, Stats};
pub use rk4::{Rk4Settings, Rk4Simulator};
pub use settings::{Method, Rk45Settings};

use dop853::Dop853Step;
use ode::{Control, IntegrationError, OdeSystem, Solution, StateSystem};
use packed::PackedVariationalSystem;
use quadplan_core::registry::SimulatorFactory;
use quadplan_core::simulator::check_segment;
use quadplan_core::{
    ModuleInfo, ParamDescriptor, ParamError, ParamValues, PlanSample, Quadrotor, Segment,
    Sensitivities, SimError, Simulator, State,
};
use rk45::DenseStep;
use std::sync::Arc;

/// Registry name of [`Rk45Simulator`].
pub const NAME: &str = "rk45";

/// The model integrated by an adaptive Dormand–Prince pair (8(5,3) by
/// default, 5(4) by [`Rk45Settings::method`]), with the sensitivities from
/// the variational equations in the same steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rk45Simulator {
    settings: Rk45Settings,
}

/// Everything one integration of a segment can give at once.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// The end state `Φ(duration, start, actuators)`.
    pub end: State,
    /// Its sensitivities, when asked for.
    pub sensitivities: Option<Sensitivities>,
    /// Samples at `0, step, 2·step, …` and `duration`, when asked for
    /// (times relative to the segment start, `segment` 0).
    pub samples: Vec<PlanSample>,
    /// Step and evaluation counts.
    pub stats: Stats,
}

impl Rk45Simulator {
    /// A simulator with these settings, if they are valid.
    pub fn new(settings: Rk45Settings) -> Result<Self, Vec<ParamError>> {
        settings.validate()?;
        Ok(Self { settings })
    }

    /// A simulator from parameter values (see [`Rk45Settings::parameters`]).
    pub fn from_params(values: &ParamValues) -> Result<Self, Vec<ParamError>> {
        Rk45Settings::from_params(values).map(|settings| Self { settings })
    }

    /// The settings.
    pub fn settings(&self) -> &Rk45Settings {
        &self.settings
    }

    /// Integrates `segment` once, returning the end state, the
    /// sensitivities if `with_sensitivities`, and samples every
    /// `sample_step_secs` if given (dense output, no shorter steps).
    pub fn simulate(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
        with_sensitivities: bool,
        sample_step_secs: Option<f64>,
    ) -> Result<Trajectory, SimError> {
        check_segment(segment)?;
        if let Err(errors) = quad.validate() {
            return Err(SimError::InvalidInput(errors.join("; ")));
        }
        let mut sampler = match sample_step_secs {
            Some(step) => Some(Sampler::new(segment, step)?),
            None => None,
        };
        let model = QuadrotorModel::new(quad);
        let x0 = segment.start.to_array();
        let d = segment.actuators.0;
        let control = self.settings.control(with_sensitivities);
        let method = self.settings.method;
        let t_end = segment.duration;
        let (end, sensitivities, stats) = if with_sensitivities {
            let sys = PackedVariationalSystem {
                model: &model,
                actuators: d,
            };
            let sol = run(
                &sys,
                &packed::packed_start(&x0),
                t_end,
                &control,
                method,
                sampler.as_mut(),
            )?;
            let dx = sol.dy.first_chunk().expect("the state leads");
            let (x, sens) = packed::unpack(&model, &sol.y, &x0, dx);
            (x, Some(sens), sol.stats)
        } else {
            let sys = StateSystem {
                dynamics: &model,
                actuators: d,
            };
            let sol = run(&sys, &x0, t_end, &control, method, sampler.as_mut())?;
            (sol.y, None, sol.stats)
        };
        let end = State::from_array(end);
        let samples = sampler.map(|s| s.finish(end)).unwrap_or_default();
        Ok(Trajectory {
            end,
            sensitivities,
            samples,
            stats,
        })
    }
}

/// Runs the integrator of this `method`,
/// feeding the sampler, and maps its errors.
fn run<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    y0: &[f64; N],
    t_end: f64,
    control: &Control,
    method: Method,
    sampler: Option<&mut Sampler>,
) -> Result<Solution<N>, SimError> {
    let result = match (method, sampler) {
        (Method::Dopri5, Some(sampler)) => {
            rk45::integrate(sys, y0, t_end, control, |step| sampler.observe_dopri5(step))
        }
        (Method::Dopri5, None) => rk45::integrate(sys, y0, t_end, control, |_| {}),
        (Method::Dop853, Some(sampler)) => {
            dop853::integrate(sys, y0, t_end, control, |step| sampler.observe_dop853(step))
        }
        (Method::Dop853, None) => dop853::integrate(sys, y0, t_end, control, |_| {}),
    };
    result.map_err(|e| match e {
        IntegrationError::Diverged(time_secs) => SimError::Diverged { time_secs },
        IntegrationError::StepUnderflow(time_secs) => SimError::StepUnderflow { time_secs },
        IntegrationError::TooManySteps(time_secs) => SimError::TooManySteps {
            time_secs,
            steps: control.max_steps,
        },
    })
}

/// Collects dense-output samples at `k·step` while the integrator runs.
struct Sampler {
    step: f64,
    duration: f64,
    next: usize,
    /// Regular samples are the `k·step` below this (so that none lands a
    /// rounding error before `duration`, which comes last anyway).
    cutoff: f64,
    actuators: quadplan_core::Actuators,
    samples: Vec<PlanSample>,
}

impl Sampler {
    fn new(segment: &Segment, step: f64) -> Result<Self, SimError> {
        if !step.is_finite() || step <= 0.0 {
            return Err(SimError::InvalidInput(format!(
                "sample step {step} is not a finite number > 0"
            )));
        }
        let count = segment.duration / step + 2.0;
        if count > MAX_SAMPLES as f64 {
            return Err(SimError::InvalidInput(format!(
                "sample step {step} s gives more than {MAX_SAMPLES} samples over {} s",
                segment.duration
            )));
        }
        let mut samples = Vec::with_capacity(count as usize);
        samples.push(PlanSample {
            time_secs: 0.0,
            segment: 0,
            state: segment.start,
            actuators: segment.actuators,
        });
        Ok(Self {
            step,
            duration: segment.duration,
            next: 1,
            cutoff: segment.duration - 1e-9 * step,
            actuators: segment.actuators,
            samples,
        })
    }

    fn time(&self, k: usize) -> f64 {
        k as f64 * self.step
    }

    /// Whether a regular sample falls in the step `[t0, t0 + h]`.
    fn wants(&self, t0: f64, h: f64) -> bool {
        let t = self.time(self.next);
        t < self.cutoff && t <= t0 + h
    }

    /// Takes the regular samples of the step `[t0, t0 + h]` from its
    /// interpolant `at(θ)`.
    fn take(&mut self, t0: f64, h: f64, at: impl Fn(f64) -> model::StateVec) {
        while self.wants(t0, h) {
            let t = self.time(self.next);
            let theta = ((t - t0) / h).clamp(0.0, 1.0);
            self.samples.push(PlanSample {
                time_secs: t,
                segment: 0,
                state: State::from_array(at(theta)),
                actuators: self.actuators,
            });
            self.next += 1;
        }
    }

    fn observe_dopri5<const N: usize>(&mut self, s: &DenseStep<'_, N>) {
        self.take(s.t0, s.h, |theta| {
            s.interpolate::<{ model::STATE_DIM }>(theta)
        });
    }

    /// The dense output costs three evaluations: only for steps with a
    /// sample in them.
    fn observe_dop853<const N: usize, S: OdeSystem<N>>(&mut self, s: &Dop853Step<'_, N, S>) {
        if self.wants(s.t0, s.h) {
            let dense = s.dense::<{ model::STATE_DIM }>();
            self.take(s.t0, s.h, |theta| dense.at(theta));
        }
    }

    fn finish(mut self, end: State) -> Vec<PlanSample> {
        if self.duration > 0.0 {
            self.samples.push(PlanSample {
                time_secs: self.duration,
                segment: 0,
                state: end,
                actuators: self.actuators,
            });
        }
        self.samples
    }
}

impl Simulator for Rk45Simulator {
    fn name(&self) -> &str {
        NAME
    }

    fn end_state(&self, quad: &Quadrotor, segment: &Segment) -> Result<State, SimError> {
        self.simulate(quad, segment, false, None).map(|t| t.end)
    }

    fn sample(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
        step_secs: f64,
    ) -> Result<Vec<PlanSample>, SimError> {
        self.simulate(quad, segment, false, Some(step_secs))
            .map(|t| t.samples)
    }

    fn end_state_with_sensitivities(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
    ) -> Result<(State, Sensitivities), SimError> {
        let t = self.simulate(quad, segment, true, None)?;
        let sens = t
            .sensitivities
            .ok_or_else(|| SimError::InvalidInput("sensitivities were not computed".into()))?;
        Ok((t.end, sens))
    }

    fn parameters(&self) -> Vec<ParamDescriptor> {
        self.settings.described()
    }
}

/// Name, description and parameters of [`Rk45Simulator`] for the registry.
pub fn module_info() -> ModuleInfo {
    ModuleInfo {
        name: NAME.into(),
        description: "Adaptive Dormand–Prince integration of the quadrotor model (the 8(5,3) pair, or \
                      the 5(4) pair with `dop853` off), with dense output for sampling and the \
                      variational equations integrated in the same steps for exact sensitivities of the \
                      end state to the start state, the actuators and the duration."
            .into(),
        parameters: Rk45Settings::parameters(),
    }
}

/// Builds an [`Rk45Simulator`] from parameter values the registry has
/// validated (values that still fail validation fall back to the defaults).
pub fn factory() -> SimulatorFactory {
    Arc::new(|values: &ParamValues| -> Box<dyn Simulator> {
        Box::new(Rk45Simulator::from_params(values).unwrap_or_default())
    })
}
/// Adds this crate's simulators to `registry`: `rk45` (the adaptive one,
/// first, the default of every front end) and `rk4`.
pub fn register(registry: &mut quadplan_core::Registry) {
    registry.add_simulator(module_info(), factory());
    registry.add_simulator(rk4::module_info(), rk4::factory());
}
