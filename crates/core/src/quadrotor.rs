//! Physical properties of the quadrotor and its actuators.

use serde::{Deserialize, Serialize};

/// Rotor commands `d1..d4` (front, right, back, left), dimensionless, `>= 0`.
/// Serialised as an array of 4 numbers.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Actuators(pub [f64; 4]);

impl Actuators {
    /// All four rotors at `d`.
    pub fn uniform(d: f64) -> Self {
        Self([d; 4])
    }
}

/// Physical properties of the quadrotor. The field names are the keys of the
/// `[quadrotor]` table in problem files.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Quadrotor {
    /// Distance from the centre to each rotor, m (default: `0.15`).
    pub arm_length: f64,
    /// Height of the collision box, m (default: `0.1`).
    pub height: f64,
    /// Radius of the central sphere, m (default: `0.15`).
    pub center_radius: f64,
    /// Mass of the central sphere, kg (default: `0.5`).
    pub center_mass: f64,
    /// Mass of each rotor, kg (default: `0.1`).
    pub rotor_mass: f64,
    /// Thrust coefficient: thrust = `k1 · d`, N per unit command (default: `1.0`).
    pub k1: f64,
    /// Yaw-torque coefficient: torque = `k2 · d`, N·m per unit command (default: `1.0`).
    pub k2: f64,
    /// Gravitational acceleration, m/s² (default: `9.81`).
    pub gravity: f64,
}

impl Default for Quadrotor {
    fn default() -> Self {
        Self {
            arm_length: 0.15,
            height: 0.1,
            center_radius: 0.15,
            center_mass: 0.5,
            rotor_mass: 0.1,
            k1: 1.0,
            k2: 1.0,
            gravity: 9.81,
        }
    }
}

impl Quadrotor {
    /// Keys of the `[quadrotor]` table, in declaration order.
    pub const KEYS: [&'static str; 8] = [
        "arm_length",
        "height",
        "center_radius",
        "center_mass",
        "rotor_mass",
        "k1",
        "k2",
        "gravity",
    ];

    /// The properties with their keys, in [`Self::KEYS`] order.
    pub fn values(&self) -> [f64; 8] {
        [
            self.arm_length,
            self.height,
            self.center_radius,
            self.center_mass,
            self.rotor_mass,
            self.k1,
            self.k2,
            self.gravity,
        ]
    }

    /// Mutable access by key, for generic editors.
    pub fn value_mut(&mut self, key: &str) -> Option<&mut f64> {
        Some(match key {
            "arm_length" => &mut self.arm_length,
            "height" => &mut self.height,
            "center_radius" => &mut self.center_radius,
            "center_mass" => &mut self.center_mass,
            "rotor_mass" => &mut self.rotor_mass,
            "k1" => &mut self.k1,
            "k2" => &mut self.k2,
            "gravity" => &mut self.gravity,
            _ => return None,
        })
    }

    /// Total mass `M + 4m`, kg.
    pub fn total_mass(&self) -> f64 {
        self.center_mass + 4.0 * self.rotor_mass
    }

    /// Principal moments of inertia `(Jx, Jy, Jz)`, kg·m²:
    /// `Jx = Jy = 2MR²/5 + 2l²m`, `Jz = 2MR²/5 + 4l²m`.
    pub fn inertia(&self) -> [f64; 3] {
        let sphere = 0.4 * self.center_mass * self.center_radius.powi(2);
        let l2m = self.arm_length.powi(2) * self.rotor_mass;
        [sphere + 2.0 * l2m, sphere + 2.0 * l2m, sphere + 4.0 * l2m]
    }

    /// The actuator value at which all four rotors together hold the
    /// quadrotor still: `mt·g / (4·k1)`.
    pub fn hover_actuator(&self) -> f64 {
        self.total_mass() * self.gravity / (4.0 * self.k1)
    }

    /// Every problem with the properties at once: non-finite numbers,
    /// non-positive masses, lengths and coefficients (gravity may be zero,
    /// rotor mass may be zero).
    pub fn validate(&self) -> Result<(), Vec<String>> {
        let mut errors = Vec::new();
        for (key, v) in Self::KEYS.iter().zip(self.values()) {
            let allow_zero = matches!(*key, "gravity" | "rotor_mass");
            if !v.is_finite() {
                errors.push(format!("quadrotor.{key} is {v}, not a finite number"));
            } else if v < 0.0 || (v == 0.0 && !allow_zero) {
                let need = if allow_zero { ">= 0" } else { "> 0" };
                errors.push(format!("quadrotor.{key} is {v}; it must be {need}"));
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_uses_total_mass_not_rotor_mass() {
        // The earlier tool divided by one rotor's mass and hovered at 0.245.
        let q = Quadrotor::default();
        assert!((q.hover_actuator() - 2.20725).abs() < 1e-12);
    }

    #[test]
    fn inertia_matches_spec_formula() {
        let [jx, jy, jz] = Quadrotor::default().inertia();
        assert!((jx - (0.4 * 0.5 * 0.0225 + 2.0 * 0.0225 * 0.1)).abs() < 1e-15);
        assert_eq!(jx, jy);
        assert!(jz > jx);
    }

    #[test]
    fn validation_lists_every_error() {
        let q = Quadrotor {
            center_mass: -1.0,
            k1: f64::NAN,
            arm_length: 0.0,
            ..Quadrotor::default()
        };
        let errors = q.validate().unwrap_err();
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(
            errors
                .iter()
                .any(|e| e.contains("k1") && e.contains("finite"))
        );
    }
}
