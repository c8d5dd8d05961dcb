//! Settings of the RK45 simulator, described to front ends as parameters.

use crate::model::STATE_DIM;
use crate::packed::PACKED_DIM;
use crate::rk45::Control;
use quadplan_core::{ParamDescriptor, ParamError, ParamValues};

/// Settings of [`Rk45Simulator`](crate::Rk45Simulator). Each field is one
/// parameter of [`Rk45Settings::parameters`], under the same name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk45Settings {
    /// Relative tolerance of the local error per step, dimensionless
    /// (default: `3e-10`: end states within 3.1e-9 of the reference vectors
    /// with the 8(5,3) pair, within about 1.5e-8 with the 5(4) pair, in the
    /// hardest case a 1.5 s segment spinning at 37 rad/s).
    pub rel_tol: f64,
    /// Absolute tolerance of the local error per step, in the units of each
    /// state variable (m, rad, m/s, rad/s) (default: `3e-10`).
    pub abs_tol: f64,
    /// Most steps, accepted and rejected, per segment (default: `100000`).
    pub max_steps: u64,
    /// Smallest step before the simulation fails with
    /// [`SimError::StepUnderflow`](quadplan_core::SimError::StepUnderflow), s
    /// (default: `1e-12`).
    pub min_step_secs: f64,
    /// Largest step, s; `0` for no limit (default: `0`).
    pub max_step_secs: f64,
    /// First step, s; `0` to choose it from the start state (default: `0`).
    pub initial_step_secs: f64,
    /// Safety factor of the step-size controller, dimensionless
    /// (default: `0.9`).
    pub safety: f64,
    /// Smallest ratio of a new step to the last, dimensionless
    /// (default: `0.2`).
    pub min_factor: f64,
    /// Largest ratio of a new step to the last, dimensionless
    /// (default: `10`).
    pub max_factor: f64,
    /// Step-size stabilisation exponent β (Lund), dimensionless; `0` is the
    /// plain controller (default: `0.04`, as in Hairer's `dopri5`).
    pub beta: f64,
    /// Whether the sensitivities, not only the state, enter the error norm
    /// when they are integrated (default: `false`). Off, the steps are
    /// those of the state alone, so `end_state` and
    /// `end_state_with_sensitivities` give the same end state bit for bit,
    /// and the sensitivities are accurate to about 5e-7 relative at the
    /// default tolerances (worst of 300 random segments near hover, 8(5,3)
    /// pair; 3e-7 with the 5(4) pair); on, to about 3e-8 for 14% more steps
    /// (`examples/sensitivity_accuracy.rs` measures both).
    pub sensitivity_error_control: bool,
    /// The embedded Runge–Kutta pair; parameter `dop853`, a flag, on for
    /// [`Method::Dop853`] (default: [`Method::Dop853`]).
    pub method: Method,
}

/// The embedded Runge–Kutta pair of [`Rk45Settings::method`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Dormand–Prince 5(4) with its 4th-order dense output (Hairer's
    /// `dopri5`; [`crate::rk45`]).
    Dopri5,
    /// Dormand–Prince 8(5,3) with its 7th-order dense output (Hairer's
    /// `dop853`; [`crate::dop853`]): at the default tolerance about a
    /// quarter of the steps and half the evaluations of the 5(4) pair.
    #[default]
    Dop853,
}

impl Default for Rk45Settings {
    fn default() -> Self {
        Self {
            rel_tol: 3e-10,
            abs_tol: 3e-10,
            max_steps: 100_000,
            min_step_secs: 1e-12,
            max_step_secs: 0.0,
            initial_step_secs: 0.0,
            safety: 0.9,
            min_factor: 0.2,
            max_factor: 10.0,
            beta: 0.04,
            sensitivity_error_control: false,
            method: Method::Dop853,
        }
    }
}

impl Rk45Settings {
    /// The parameters, with the defaults of [`Rk45Settings::default`].
    pub fn parameters() -> Vec<ParamDescriptor> {
        Self::default().described()
    }

    /// The parameters with these settings as their defaults (for display).
    pub fn described(&self) -> Vec<ParamDescriptor> {
        vec![
            ParamDescriptor::real(
                "rel_tol",
                "Relative tolerance of the local error per step.",
                "",
                self.rel_tol,
                1e-14,
                1e-2,
            ),
            ParamDescriptor::real(
                "abs_tol",
                "Absolute tolerance of the local error per step, in each state variable's unit.",
                "",
                self.abs_tol,
                1e-16,
                1.0,
            ),
            ParamDescriptor::integer(
                "max_steps",
                "Most steps (accepted and rejected) per segment before giving up.",
                self.max_steps,
                1,
                100_000_000,
            ),
            ParamDescriptor::real(
                "min_step_secs",
                "Smallest step before the simulation fails with a step underflow.",
                "s",
                self.min_step_secs,
                0.0,
                1.0,
            ),
            ParamDescriptor::real(
                "max_step_secs",
                "Largest step; 0 for no limit.",
                "s",
                self.max_step_secs,
                0.0,
                1e6,
            ),
            ParamDescriptor::real(
                "initial_step_secs",
                "First step; 0 to choose it from the start state.",
                "s",
                self.initial_step_secs,
                0.0,
                1e6,
            ),
            ParamDescriptor::real(
                "safety",
                "Safety factor of the step-size controller.",
                "",
                self.safety,
                0.1,
                1.0,
            ),
            ParamDescriptor::real(
                "min_factor",
                "Smallest ratio of a new step to the last.",
                "",
                self.min_factor,
                0.01,
                0.99,
            ),
            ParamDescriptor::real(
                "max_factor",
                "Largest ratio of a new step to the last.",
                "",
                self.max_factor,
                1.01,
                100.0,
            ),
            ParamDescriptor::real(
                "beta",
                "Step-size stabilisation exponent (0: plain controller).",
                "",
                self.beta,
                0.0,
                0.2,
            ),
            ParamDescriptor::flag(
                "sensitivity_error_control",
                "Whether the sensitivities, not only the state, enter the error norm.",
                self.sensitivity_error_control,
            ),
            ParamDescriptor::flag(
                "dop853",
                "Whether to integrate with the Dormand–Prince 8(5,3) pair (on) or the 5(4) pair (off).",
                self.method == Method::Dop853,
            ),
        ]
    }

    /// Settings from parameter values (missing names take their defaults);
    /// every invalid value is reported at once.
    pub fn from_params(values: &ParamValues) -> Result<Self, Vec<ParamError>> {
        let descriptors = Self::parameters();
        values.validate(&descriptors)?;
        let get = |name: &str| values.get(&descriptors, name);
        Ok(Self {
            rel_tol: get("rel_tol"),
            abs_tol: get("abs_tol"),
            // Validated: a whole number in [1, 1e8].
            max_steps: get("max_steps") as u64,
            min_step_secs: get("min_step_secs"),
            max_step_secs: get("max_step_secs"),
            initial_step_secs: get("initial_step_secs"),
            safety: get("safety"),
            min_factor: get("min_factor"),
            max_factor: get("max_factor"),
            beta: get("beta"),
            sensitivity_error_control: get("sensitivity_error_control") != 0.0,
            method: if get("dop853") != 0.0 {
                Method::Dop853
            } else {
                Method::Dopri5
            },
        })
    }

    /// These settings as parameter values.
    pub fn to_params(&self) -> ParamValues {
        ParamValues::defaults(&self.described())
    }

    /// Checks every field against its parameter's range.
    pub fn validate(&self) -> Result<(), Vec<ParamError>> {
        self.to_params().validate(&Self::parameters())
    }

    /// The integrator's control for a plain (`sensitivities = false`) or
    /// augmented run.
    pub(crate) fn control(&self, sensitivities: bool) -> Control {
        let error_dim = if sensitivities && self.sensitivity_error_control {
            PACKED_DIM
        } else {
            STATE_DIM
        };
        Control {
            rel_tol: self.rel_tol,
            abs_tol: self.abs_tol,
            max_steps: self.max_steps,
            min_step: self.min_step_secs,
            max_step: if self.max_step_secs > 0.0 {
                self.max_step_secs
            } else {
                f64::INFINITY
            },
            initial_step: self.initial_step_secs,
            safety: self.safety,
            min_factor: self.min_factor,
            max_factor: self.max_factor,
            beta: self.beta,
            error_dim,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip_through_params() {
        let s = Rk45Settings::default();
        assert!(s.validate().is_ok());
        assert_eq!(
            Rk45Settings::from_params(&ParamValues::default()).unwrap(),
            s
        );
        let mut v = ParamValues::default();
        v.set("rel_tol", 1e-8).set("sensitivity_error_control", 1.0);
        let t = Rk45Settings::from_params(&v).unwrap();
        assert_eq!(t.rel_tol, 1e-8);
        assert!(t.sensitivity_error_control);
        assert_eq!(Rk45Settings::from_params(&t.to_params()).unwrap(), t);
    }

    #[test]
    fn every_bad_value_is_reported() {
        let mut v = ParamValues::default();
        v.set("rel_tol", -1.0)
            .set("abs_tol", f64::NAN)
            .set("rel_tl", 1e-6);
        let errors = Rk45Settings::from_params(&v).unwrap_err();
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(
            errors
                .iter()
                .any(|e| e.message.contains("did you mean \"rel_tol\""))
        );
    }
}
