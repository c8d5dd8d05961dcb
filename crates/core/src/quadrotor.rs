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

/// The collision body of the quadrotor, in the body frame, centred on the
/// position. Written in problem files as `collision = { sphere = 0.25 }` or
/// `collision = { box = [0.3, 0.3, 0.1] }` (full side lengths along body x,
/// y, z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum CollisionShape {
    /// A ball of this radius, m.
    Sphere(f64),
    /// A box of these side lengths along body x, y, z, m, turned with the
    /// attitude.
    Box([f64; 3]),
}

impl CollisionShape {
    /// Distance from the centre to the farthest point of the body, m.
    pub fn radius(&self) -> f64 {
        match *self {
            CollisionShape::Sphere(r) => r,
            CollisionShape::Box([x, y, z]) => 0.5 * (x * x + y * y + z * z).sqrt(),
        }
    }

    /// Radius of the largest ball about the centre inside the body, turned
    /// any way: the sphere's radius, or the box's smallest half side, m.
    pub fn inscribed_radius(&self) -> f64 {
        match *self {
            CollisionShape::Sphere(r) => r,
            CollisionShape::Box([x, y, z]) => 0.5 * x.min(y).min(z),
        }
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
    /// Principal moments of inertia `[Jx, Jy, Jz]`, kg·m², overriding the
    /// ones derived from the masses (default: derived, see [`Self::inertia`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia: Option<[f64; 3]>,
    /// Largest actuator value of one rotor (default: 2 × hover, see
    /// [`Self::actuator_limit`]). Every planner, the local search's bounds and
    /// `check` respect it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_actuator: Option<f64>,
    /// The collision body (default: the turned `2l × 2l × h` box, see
    /// [`Self::collision_shape`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collision: Option<CollisionShape>,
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
            inertia: None,
            max_actuator: None,
            collision: None,
        }
    }
}

impl Quadrotor {
    /// The optional keys of the `[quadrotor]` table (not numbers, so not in
    /// [`Self::KEYS`]).
    pub const OPTIONAL_KEYS: [&'static str; 3] = ["inertia", "max_actuator", "collision"];

    /// Keys of the `[quadrotor]` table that hold one number, in declaration order.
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

    /// Principal moments of inertia `(Jx, Jy, Jz)`, kg·m²: the `inertia`
    /// key when given, else SPEC's `Jx = Jy = 2MR²/5 + 2l²m`,
    /// `Jz = 2MR²/5 + 4l²m`.
    pub fn inertia(&self) -> [f64; 3] {
        self.inertia.unwrap_or_else(|| self.derived_inertia())
    }

    /// The moments of inertia SPEC's formula derives from the masses.
    pub fn derived_inertia(&self) -> [f64; 3] {
        let sphere = 0.4 * self.center_mass * self.center_radius.powi(2);
        let l2m = self.arm_length.powi(2) * self.rotor_mass;
        [sphere + 2.0 * l2m, sphere + 2.0 * l2m, sphere + 4.0 * l2m]
    }

    /// The actuator value at which all four rotors together hold the
    /// quadrotor still: `mt·g / (4·k1)`.
    pub fn hover_actuator(&self) -> f64 {
        self.total_mass() * self.gravity / (4.0 * self.k1)
    }

    /// Largest actuator value of one rotor: the `max_actuator` key when
    /// given, else twice the hover value.
    pub fn actuator_limit(&self) -> f64 {
        self.max_actuator
            .unwrap_or_else(|| 2.0 * self.hover_actuator())
    }

    /// The collision body: the `collision` key when given, else SPEC's box
    /// `2l × 2l × h`.
    pub fn collision_shape(&self) -> CollisionShape {
        self.collision.unwrap_or(CollisionShape::Box([
            2.0 * self.arm_length,
            2.0 * self.arm_length,
            self.height,
        ]))
    }

    /// Smallest gravitational acceleration a problem may have, m/s². Every
    /// planner flies around the hover thrust, which gravity sets (the local
    /// search scales its actuator steps by it, the global search and the
    /// sampling planners vary the actuators around it); with no gravity
    /// there is no hover thrust to fly around. 0.1 m/s² is well below any
    /// moon a quadcopter flies on (Titan 1.35, the Moon 1.62).
    pub const MIN_GRAVITY: f64 = 0.1;

    /// Every problem with the properties at once: non-finite numbers,
    /// non-positive masses, lengths and coefficients (gravity may be zero,
    /// rotor mass may be zero). This is what a simulator needs; a problem
    /// needs [`Self::planning_errors`] too.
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
        // The hover value is only meaningful with valid masses and k1.
        let hover_known = errors.is_empty();
        let hover = self.hover_actuator();
        if let Some(j) = self.inertia {
            if j.iter().any(|v| !v.is_finite() || *v <= 0.0) {
                errors.push(format!(
                    "quadrotor.inertia {j:?}: each moment must be a finite number > 0"
                ));
            } else if (0..3).any(|i| j[i] > j[(i + 1) % 3] + j[(i + 2) % 3]) {
                errors.push(format!(
                    "quadrotor.inertia {j:?}: no rigid body has one moment larger than the sum of the other two"
                ));
            }
        }
        if let Some(d) = self.max_actuator {
            if !d.is_finite() || d <= 0.0 {
                errors.push(format!(
                    "quadrotor.max_actuator is {d}; it must be a finite number > 0"
                ));
            } else if hover_known && d <= hover {
                errors.push(format!(
                    "quadrotor.max_actuator is {d}, not above the hover value {hover:.6}: the rotors cannot lift the quadrotor"
                ));
            }
        }
        match self.collision {
            Some(CollisionShape::Sphere(r)) if !r.is_finite() || r <= 0.0 => errors.push(format!(
                "quadrotor.collision: sphere radius is {r}; it must be a finite number > 0"
            )),
            Some(CollisionShape::Box(b)) if b.iter().any(|v| !v.is_finite() || *v <= 0.0) => errors
                .push(format!(
                    "quadrotor.collision: box sides {b:?} must be finite numbers > 0"
                )),
            _ => {}
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    /// What planning needs beyond [`Self::validate`] (empty when it is
    /// fine or when `validate` already fails): gravity of at least
    /// [`Self::MIN_GRAVITY`], and a hover value the planners can scale by
    /// (the local search divides by its square).
    pub fn planning_errors(&self) -> Vec<String> {
        if self.validate().is_err() {
            return Vec::new();
        }
        if self.gravity < Self::MIN_GRAVITY {
            return vec![format!(
                "quadrotor.gravity is {}; planning needs at least {} m/s² (the planners fly around the hover thrust, which gravity sets)",
                self.gravity,
                Self::MIN_GRAVITY
            )];
        }
        let hover = self.hover_actuator();
        if !(1e-100..1e100).contains(&hover) {
            return vec![format!(
                "quadrotor: the hover actuator value mt·g/(4·k1) = {hover:e} is out of range (1e-100 to 1e100): check center_mass, rotor_mass, gravity and k1"
            )];
        }
        Vec::new()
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
    fn physical_keys_override_the_derived_values() {
        let q = Quadrotor {
            inertia: Some([1.657171e-5, 1.6655602e-5, 2.9261652e-5]),
            max_actuator: Some(0.1084005),
            collision: Some(CollisionShape::Sphere(0.25)),
            ..Quadrotor::default()
        };
        assert_eq!(q.inertia(), [1.657171e-5, 1.6655602e-5, 2.9261652e-5]);
        assert_eq!(q.actuator_limit(), 0.1084005);
        assert_eq!(q.collision_shape().radius(), 0.25);
        let d = Quadrotor::default();
        assert_eq!(d.inertia(), d.derived_inertia());
        assert!((d.actuator_limit() - 2.0 * 2.20725).abs() < 1e-12);
        assert_eq!(d.collision_shape(), CollisionShape::Box([0.3, 0.3, 0.1]));
    }

    #[test]
    fn physical_keys_are_validated() {
        let q = Quadrotor {
            inertia: Some([1.0, 1.0, 3.0]),
            max_actuator: Some(1.0),
            collision: Some(CollisionShape::Sphere(-0.1)),
            ..Quadrotor::default()
        };
        let errors = q.validate().unwrap_err();
        assert_eq!(errors.len(), 3, "{errors:?}");
        assert!(errors[0].contains("inertia"), "{errors:?}");
        assert!(errors[1].contains("cannot lift"), "{errors:?}");
        assert!(errors[2].contains("sphere radius"), "{errors:?}");
        let nan = Quadrotor {
            inertia: Some([f64::NAN, 1.0, 1.0]),
            collision: Some(CollisionShape::Box([0.3, 0.0, 0.1])),
            ..Quadrotor::default()
        };
        assert_eq!(nan.validate().unwrap_err().len(), 2);
    }

    #[test]
    fn a_hover_value_out_of_floating_point_range_is_rejected() {
        let feather = Quadrotor {
            center_mass: 1e-200,
            rotor_mass: 0.0,
            ..Quadrotor::default()
        };
        assert!(feather.validate().is_ok());
        let errors = feather.planning_errors();
        assert!(errors[0].contains("hover actuator value"), "{errors:?}");
        // No gravity: a simulator can fly it, a planner cannot.
        let weightless = Quadrotor {
            gravity: 0.0,
            ..Quadrotor::default()
        };
        assert!(weightless.validate().is_ok());
        let errors = weightless.planning_errors();
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert!(
            errors[0].starts_with("quadrotor.gravity is 0;"),
            "{errors:?}"
        );
        assert!(Quadrotor::default().planning_errors().is_empty());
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
