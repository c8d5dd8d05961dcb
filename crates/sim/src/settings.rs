//! Settings of the RK45 simulator, described to front ends as parameters.

use crate::model::STATE_DIM;
use crate::ode::Control;
use crate::packed::PACKED_DIM;
use quadplan_core::ParamError;

quadplan_core::settings_table! {
    /// Settings of [`Rk45Simulator`](crate::Rk45Simulator). Each field is one
    /// parameter of [`Rk45Settings::parameters`], under the same name (but
    /// [`Rk45Settings::method`], parameter `dop853`).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Rk45Settings {
        /// Dimensionless. At the default, end states are within 3.1e-9 of
        /// the reference vectors with the 8(5,3) pair, within about 1.5e-8
        /// with the 5(4) pair, in the hardest case a 1.5 s segment spinning
        /// at 37 rad/s.
        pub rel_tol: f64 {
            default: 3e-10, range: [1e-14, 1e-2],
            about: "Relative tolerance of the local error per step.",
        },
        /// In the units of each state variable (m, rad, m/s, rad/s).
        pub abs_tol: f64 {
            default: 3e-10, range: [1e-16, 1.0],
            about: "Absolute tolerance of the local error per step, in each state variable's unit.",
        },
        pub max_steps: u64 {
            default: 100_000, range: [1, 100_000_000],
            about: "Most steps (accepted and rejected) per segment before giving up.",
        },
        /// The failure is
        /// [`SimError::StepUnderflow`](quadplan_core::SimError::StepUnderflow).
        pub min_step_secs: f64 {
            default: 1e-12, range: [0.0, 1.0], unit: "s",
            about: "Smallest step before the simulation fails with a step underflow.",
        },
        pub max_step_secs: f64 {
            default: 0.0, range: [0.0, 1e6], unit: "s",
            about: "Largest step; 0 for no limit.",
        },
        pub initial_step_secs: f64 {
            default: 0.0, range: [0.0, 1e6], unit: "s",
            about: "First step; 0 to choose it from the start state.",
        },
        /// Dimensionless.
        pub safety: f64 {
            default: 0.9, range: [0.1, 1.0],
            about: "Safety factor of the step-size controller.",
        },
        /// Dimensionless.
        pub min_factor: f64 {
            default: 0.2, range: [0.01, 0.99],
            about: "Smallest ratio of a new step to the last.",
        },
        /// Dimensionless.
        pub max_factor: f64 {
            default: 10.0, range: [1.01, 100.0],
            about: "Largest ratio of a new step to the last.",
        },
        /// β (Lund), dimensionless; the default is that of Hairer's `dopri5`.
        pub beta: f64 {
            default: 0.04, range: [0.0, 0.2],
            about: "Step-size stabilisation exponent (0: plain controller).",
        },
        /// When the sensitivities are integrated. Off, the steps are those of
        /// the state alone, so `end_state` and `end_state_with_sensitivities`
        /// give the same end state bit for bit, and the sensitivities are
        /// accurate to about 5e-7 relative at the default tolerances (worst
        /// of 300 random segments near hover, 8(5,3) pair; 3e-7 with the 5(4)
        /// pair); on, to about 3e-8 for 14% more steps
        /// (`examples/sensitivity_accuracy.rs` measures both).
        pub sensitivity_error_control: bool {
            default: false,
            about: "Whether the sensitivities, not only the state, enter the error norm.",
        },
        /// The embedded Runge–Kutta pair: the flag on for [`Method::Dop853`],
        /// off for [`Method::Dopri5`].
        pub method: Method {
            name: dop853,
            via: bool,
            from: |on| if on { Method::Dop853 } else { Method::Dopri5 },
            to: |method| method == Method::Dop853,
            default: true,
            about: "Whether to integrate with the Dormand–Prince 8(5,3) pair (on) or the 5(4) pair (off).",
        },
    }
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

impl Rk45Settings {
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
    use quadplan_core::ParamValues;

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
