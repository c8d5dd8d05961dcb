//! The limits a real drone flies within: world-frame velocity, speed, body
//! rates and tilt (a problem's `[limits]` table).
//!
//! Each limit bounds one or more *limited quantities* ([`Limited`]), each a
//! function of the state alone:
//!
//! | key | quantity | of the state |
//! |---|---|---|
//! | `velocity` | `|ẋ|`, `|ẏ|`, `|ż|` | `R·(u, v, w)`, each component |
//! | `speed` | `|(ẋ, ẏ, ż)|` | `|(u, v, w)|` (a rotation keeps the norm) |
//! | `angular_velocity` | `|p|`, `|q|`, `|r|` | the body rates |
//! | `tilt` | angle of body z from world z | `acos(cos φ · cos θ)` |
//! | `diagonal_rate` | `|p + q|/√2`, `|p − q|/√2` | the body rates about the two horizontal diagonals between the rotors |
//!
//! `diagonal_rate` is an X-frame drone's own roll and pitch rate limit:
//! its body x and y axes are our `+` frame's diagonals (turned 45° about
//! z), so its rates are `(p ± q)/√2` of ours; a Crazyflie's or
//! dynobench's `max_angular_vel` is this, exactly.
//!
//! A plan holds a limit when the quantity stays at or below it at every
//! moment of the flight, not only at samples: [`check`](crate::check)
//! proves that between its samples (see [`motion`](crate::motion)), the
//! planners' state validity rule ([`ValidityRule::is_valid`](crate::ValidityRule::is_valid))
//! rejects states beyond a limit, and the local search constrains every
//! limited quantity at its samples ([`Limited::row`]).

use crate::math::{Vec3, world_from_body, world_from_body_derivatives};
use crate::state::State;
use serde::{Deserialize, Serialize};

/// Relative slack on a limit, for rounding: a quantity within
/// `limit · (1 + LIMIT_TOLERANCE)` holds it.
pub const LIMIT_TOLERANCE: f64 = 1e-9;

/// The limits of a problem; every one optional (`None`: not limited).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Each world-frame velocity component `|ẋ|, |ẏ|, |ż|`, m/s.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "one_or_three"
    )]
    pub velocity: Option<[f64; 3]>,
    /// The norm of the world-frame velocity, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Each body rate `|p|, |q|, |r|`, rad/s.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "one_or_three"
    )]
    pub angular_velocity: Option<[f64; 3]>,
    /// The angle between the body's z axis and the world's, rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt: Option<f64>,
    /// Each body rate about a horizontal diagonal between the rotors,
    /// `|p + q|/√2` and `|p − q|/√2`, rad/s (an X frame's roll and pitch
    /// rates).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagonal_rate: Option<f64>,
}

/// One number for all three components, or three.
fn one_or_three<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrThree {
        One(f64),
        Three([f64; 3]),
    }
    match OneOrThree::deserialize(d) {
        Ok(OneOrThree::One(v)) => Ok(Some([v; 3])),
        Ok(OneOrThree::Three(v)) => Ok(Some(v)),
        Err(_) => Err(serde::de::Error::custom(
            "expected one number or a list of three numbers",
        )),
    }
}

crate::enum_with_all! {
    /// One limited quantity of the state (see the module docs). `ALL`
    /// lists them in the order [`Limits::active`] does, and `q as usize`
    /// indexes per-quantity arrays by it.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Limited {
        /// `|ẋ|`, m/s.
        VelocityX,
        /// `|ẏ|`, m/s.
        VelocityY,
        /// `|ż|`, m/s.
        VelocityZ,
        /// The world-frame velocity's norm, m/s.
        Speed,
        /// `|p|`, rad/s.
        RollRate,
        /// `|q|`, rad/s.
        PitchRate,
        /// `|r|`, rad/s.
        YawRate,
        /// The angle between the body's z axis and the world's, rad.
        Tilt,
        /// `|p + q|/√2`, rad/s: the rate about the diagonal between the front
        /// and the left rotor.
        DiagonalRatePlus,
        /// `|p − q|/√2`, rad/s: the rate about the diagonal between the front
        /// and the right rotor.
        DiagonalRateMinus,
    }
}

/// What the certificate bounds a limited quantity's rate of change by;
/// see [`Limited::rate_kind`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RateKind {
    /// A velocity: changes at most as fast as the world acceleration.
    Acceleration,
    /// A body rate: changes at most as fast as the angular acceleration.
    AngularAcceleration,
    /// An angle: changes at most as fast as the angular rate.
    AngularRate,
}

impl Limited {
    /// The quantity's name, as messages, `check` and the app print it
    /// (ASCII only, so whatever font the app has draws it).
    pub fn name(self) -> &'static str {
        match self {
            Limited::VelocityX => "world velocity |vx|",
            Limited::VelocityY => "world velocity |vy|",
            Limited::VelocityZ => "world velocity |vz|",
            Limited::Speed => "speed",
            Limited::RollRate => "roll rate |p|",
            Limited::PitchRate => "pitch rate |q|",
            Limited::YawRate => "yaw rate |r|",
            Limited::Tilt => "tilt",
            Limited::DiagonalRatePlus => "diagonal rate |p+q|/sqrt(2)",
            Limited::DiagonalRateMinus => "diagonal rate |p-q|/sqrt(2)",
        }
    }

    /// The `[limits]` key that bounds it, with its component.
    pub fn key(self) -> &'static str {
        match self {
            Limited::VelocityX => "limits.velocity[0]",
            Limited::VelocityY => "limits.velocity[1]",
            Limited::VelocityZ => "limits.velocity[2]",
            Limited::Speed => "limits.speed",
            Limited::RollRate => "limits.angular_velocity[0]",
            Limited::PitchRate => "limits.angular_velocity[1]",
            Limited::YawRate => "limits.angular_velocity[2]",
            Limited::Tilt => "limits.tilt",
            Limited::DiagonalRatePlus | Limited::DiagonalRateMinus => "limits.diagonal_rate",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Limited::VelocityX | Limited::VelocityY | Limited::VelocityZ | Limited::Speed => "m/s",
            Limited::RollRate
            | Limited::PitchRate
            | Limited::YawRate
            | Limited::DiagonalRatePlus
            | Limited::DiagonalRateMinus => "rad/s",
            Limited::Tilt => "rad",
        }
    }

    /// What bounds how fast it changes.
    pub fn rate_kind(self) -> RateKind {
        match self {
            Limited::VelocityX | Limited::VelocityY | Limited::VelocityZ | Limited::Speed => {
                RateKind::Acceleration
            }
            // A diagonal rate is ω's component along a unit vector: it
            // changes no faster than |ω̇|, which the certificate bounds.
            Limited::RollRate
            | Limited::PitchRate
            | Limited::YawRate
            | Limited::DiagonalRatePlus
            | Limited::DiagonalRateMinus => RateKind::AngularAcceleration,
            Limited::Tilt => RateKind::AngularRate,
        }
    }

    /// Its value at `s` (never negative).
    pub fn value(self, s: &State) -> f64 {
        let world = |k: usize| (world_from_body(&s.rotation) * s.vel_in_body)[k].abs();
        match self {
            Limited::VelocityX => world(0),
            Limited::VelocityY => world(1),
            Limited::VelocityZ => world(2),
            Limited::Speed => s.vel_in_body.norm(),
            Limited::RollRate => s.ang_vel_in_body.x.abs(),
            Limited::PitchRate => s.ang_vel_in_body.y.abs(),
            Limited::YawRate => s.ang_vel_in_body.z.abs(),
            Limited::Tilt => (s.rotation.x.cos() * s.rotation.y.cos())
                .clamp(-1.0, 1.0)
                .acos(),
            Limited::DiagonalRatePlus | Limited::DiagonalRateMinus => diagonal_rate(self, s).abs(),
        }
    }

    /// The axis (0, 1, 2 for x, y, z) of a velocity component or a body
    /// rate, which [`Limited::row`] indexes the state by; 0 for the others.
    /// (Not `self as usize`: the variants' order is `Limited::ALL`'s.)
    fn axis(self) -> usize {
        match self {
            Limited::VelocityX | Limited::RollRate => 0,
            Limited::VelocityY | Limited::PitchRate => 1,
            Limited::VelocityZ | Limited::YawRate => 2,
            Limited::Speed
            | Limited::Tilt
            | Limited::DiagonalRatePlus
            | Limited::DiagonalRateMinus => 0,
        }
    }

    /// A smooth margin `m(s)` that is positive exactly where the quantity
    /// is below `limit`, in the quantity's units near the limit, and its
    /// gradient in the 12 state variables: what the local search
    /// linearises. Components and rates use the current sign
    /// (`limit − sign·value`); speed `(limit² − |v|²)/(2·limit)`; tilt
    /// `(cos φ cos θ − cos limit)/sin limit` (smooth at level, where the
    /// angle itself is not).
    pub fn row(self, s: &State, limit: f64) -> (f64, [f64; 12]) {
        let mut grad = [0.0; 12];
        let v = s.vel_in_body;
        let value = match self {
            Limited::VelocityX | Limited::VelocityY | Limited::VelocityZ => {
                let k = self.axis();
                let r = world_from_body(&s.rotation);
                let vk = (r * v)[k];
                let sign = if vk < 0.0 { -1.0 } else { 1.0 };
                let d = world_from_body_derivatives(&s.rotation);
                for a in 0..3 {
                    grad[3 + a] = -sign * (d[a] * v)[k];
                    grad[6 + a] = -sign * r[(k, a)];
                }
                limit - sign * vk
            }
            Limited::Speed => {
                for a in 0..3 {
                    grad[6 + a] = -v[a] / limit;
                }
                (limit * limit - v.norm_squared()) / (2.0 * limit)
            }
            Limited::RollRate | Limited::PitchRate | Limited::YawRate => {
                let k = self.axis();
                let w = s.ang_vel_in_body[k];
                let sign = if w < 0.0 { -1.0 } else { 1.0 };
                grad[9 + k] = -sign;
                limit - sign * w
            }
            Limited::Tilt => {
                let (sf, cf) = s.rotation.x.sin_cos();
                let (st, ct) = s.rotation.y.sin_cos();
                let sl = limit.sin().max(1e-3);
                grad[3] = -sf * ct / sl;
                grad[4] = -cf * st / sl;
                (cf * ct - limit.cos()) / sl
            }
            Limited::DiagonalRatePlus | Limited::DiagonalRateMinus => {
                let w = diagonal_rate(self, s);
                let sign = if w < 0.0 { -1.0 } else { 1.0 };
                grad[9] = -sign * std::f64::consts::FRAC_1_SQRT_2;
                grad[10] = -sign * diagonal_q_sign(self) * std::f64::consts::FRAC_1_SQRT_2;
                limit - sign * w
            }
        };
        (value, grad)
    }
}

impl Limits {
    /// No limit at all.
    pub fn is_empty(&self) -> bool {
        self.active().next().is_none()
    }

    /// The limit on `q`, if any.
    pub fn bound(&self, q: Limited) -> Option<f64> {
        match q {
            Limited::VelocityX => self.velocity.map(|v| v[0]),
            Limited::VelocityY => self.velocity.map(|v| v[1]),
            Limited::VelocityZ => self.velocity.map(|v| v[2]),
            Limited::Speed => self.speed,
            Limited::RollRate => self.angular_velocity.map(|v| v[0]),
            Limited::PitchRate => self.angular_velocity.map(|v| v[1]),
            Limited::YawRate => self.angular_velocity.map(|v| v[2]),
            Limited::Tilt => self.tilt,
            Limited::DiagonalRatePlus | Limited::DiagonalRateMinus => self.diagonal_rate,
        }
    }

    /// Every limited quantity with its limit, in [`Limited::ALL`]'s order.
    /// A tilt limit of π or more bounds nothing and is left out.
    pub fn active(&self) -> impl Iterator<Item = (Limited, f64)> + '_ {
        Limited::ALL.into_iter().filter_map(|q| {
            let b = self.bound(q)?;
            (q != Limited::Tilt || b < std::f64::consts::PI).then_some((q, b))
        })
    }

    /// How many quantities are limited.
    pub fn count(&self) -> usize {
        self.active().count()
    }

    /// The first quantity of `s` beyond its limit (beyond
    /// [`LIMIT_TOLERANCE`]), with its value and limit.
    pub fn first_violation(&self, s: &State) -> Option<(Limited, f64, f64)> {
        self.active().find_map(|(q, b)| {
            let v = q.value(s);
            (!within(v, b)).then_some((q, v, b))
        })
    }

    /// Whether `s` holds every limit.
    pub fn holds(&self, s: &State) -> bool {
        self.first_violation(s).is_none()
    }

    /// Every problem with the values: each must be finite and positive.
    /// Messages name the key.
    pub fn validate(&self) -> Vec<String> {
        let mut errors = Vec::new();
        let mut one = |key: &str, v: f64, unit: &str| {
            if !(v.is_finite() && v > 0.0) {
                errors.push(format!(
                    "{key} = {v} must be a positive finite number ({unit})"
                ));
            }
        };
        for (key, list, unit) in [
            ("limits.velocity", self.velocity, "m/s"),
            ("limits.angular_velocity", self.angular_velocity, "rad/s"),
        ] {
            if let Some(list) = list {
                for (i, v) in list.iter().enumerate() {
                    one(&format!("{key}[{i}]"), *v, unit);
                }
            }
        }
        if let Some(v) = self.speed {
            one("limits.speed", v, "m/s");
        }
        if let Some(v) = self.tilt {
            one("limits.tilt", v, "rad");
        }
        if let Some(v) = self.diagonal_rate {
            one("limits.diagonal_rate", v, "rad/s");
        }
        errors
    }

    /// Why `s` (named `which`, "start" or "goal") is beyond a limit, one
    /// message per quantity: the key, the state and the value.
    pub fn state_errors(&self, which: &str, s: &State) -> Vec<String> {
        self.active()
            .filter_map(|(q, b)| {
                let v = q.value(s);
                (!within(v, b)).then(|| {
                    format!(
                        "{which} is beyond {}: its {} is {v:.6} {}, the limit {b}",
                        q.key(),
                        q.name(),
                        q.unit()
                    )
                })
            })
            .collect()
    }
}

/// The sign of `q` in a diagonal-rate quantity `(p ± q)/√2`.
fn diagonal_q_sign(q: Limited) -> f64 {
    if q == Limited::DiagonalRatePlus {
        1.0
    } else {
        -1.0
    }
}

/// The signed rate `(p ± q)/√2` of a diagonal-rate quantity.
pub(crate) fn diagonal_rate(q: Limited, s: &State) -> f64 {
    let w = s.ang_vel_in_body;
    (w.x + diagonal_q_sign(q) * w.y) * std::f64::consts::FRAC_1_SQRT_2
}

/// Whether a value `v` holds the limit `b` (within [`LIMIT_TOLERANCE`]);
/// NaN never does.
pub fn within(v: f64, b: f64) -> bool {
    v <= b * (1.0 + LIMIT_TOLERANCE)
}

/// The world-frame velocity of `s`.
pub fn world_velocity(s: &State) -> Vec3 {
    world_from_body(&s.rotation) * s.vel_in_body
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(a: [f64; 12]) -> State {
        State::from_array(a)
    }

    #[test]
    fn all_lists_every_quantity_once_in_declaration_order() {
        // `q as usize` indexes per-quantity arrays (the certificate's
        // slack) by ALL's position; the names tell the quantities apart.
        for (i, q) in Limited::ALL.into_iter().enumerate() {
            assert_eq!(q as usize, i, "{q:?}");
        }
        let names: std::collections::HashSet<_> = Limited::ALL.map(Limited::name).into();
        assert_eq!(names.len(), Limited::ALL.len());
    }

    #[test]
    fn values_match_their_definitions() {
        // Pitched 0.3 and rolled 0.4, moving forward in the body at 2 m/s.
        let s = state([0.0, 0.0, 1.0, 0.4, 0.3, 0.2, 2.0, 0.0, 0.0, -1.5, 0.7, 3.0]);
        let wv = world_velocity(&s);
        assert!((Limited::VelocityX.value(&s) - wv.x.abs()).abs() < 1e-15);
        assert!((Limited::VelocityZ.value(&s) - 2.0 * 0.3f64.sin()).abs() < 1e-12);
        assert!((Limited::Speed.value(&s) - 2.0).abs() < 1e-15);
        assert_eq!(Limited::RollRate.value(&s), 1.5);
        assert_eq!(Limited::YawRate.value(&s), 3.0);
        // The body z axis in world is R's third column; its angle from z.
        let z = world_from_body(&s.rotation).column(2).into_owned();
        assert!((Limited::Tilt.value(&s) - z.z.acos()).abs() < 1e-12);
    }

    #[test]
    fn rows_vanish_at_the_limit_and_their_gradients_match_finite_differences() {
        let s = state([
            0.5, -0.2, 1.0, 0.4, -0.3, 0.9, 1.2, -0.7, 0.4, -1.5, 0.7, 3.0,
        ]);
        for q in Limited::ALL {
            let limit = q.value(&s);
            let (m, grad) = q.row(&s, limit);
            assert!(m.abs() < 1e-12, "{q:?}: margin {m} at its own value");
            let (m2, _) = q.row(&s, limit * 1.1);
            assert!(m2 > 0.0, "{q:?} below a larger limit");
            let x = s.to_array();
            for k in 0..12 {
                let h = 1e-6;
                let mut xp = x;
                xp[k] += h;
                let mut xm = x;
                xm[k] -= h;
                let fd = (q.row(&state(xp), limit).0 - q.row(&state(xm), limit).0) / (2.0 * h);
                assert!(
                    (fd - grad[k]).abs() < 1e-6,
                    "{q:?} ∂/∂x{k}: {} against {fd}",
                    grad[k]
                );
            }
        }
    }

    #[test]
    fn holds_and_names_what_breaks_a_limit() {
        let limits = Limits {
            angular_velocity: Some([8.0; 3]),
            tilt: Some(0.5),
            ..Limits::default()
        };
        let fine = state([0.0, 0.0, 1.0, 0.3, 0.0, 0.0, 9.0, 0.0, 0.0, 7.9, -8.0, 0.0]);
        assert!(limits.holds(&fine));
        let spinning = state([0.0, 0.0, 1.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -8.5, 0.0]);
        assert_eq!(
            limits.first_violation(&spinning),
            Some((Limited::PitchRate, 8.5, 8.0))
        );
        let errors = limits.state_errors("start", &spinning);
        assert_eq!(errors.len(), 1);
        assert!(errors[0].contains("limits.angular_velocity[1]") && errors[0].contains("8.5"));
        assert_eq!(limits.count(), 4);
    }

    #[test]
    fn the_diagonal_rate_bounds_an_x_frames_roll_and_pitch_rates() {
        let limits = Limits {
            diagonal_rate: Some(8.0),
            ..Limits::default()
        };
        assert_eq!(limits.count(), 2);
        let rates =
            |p: f64, q: f64| state([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p, q, 0.0]);
        // Rolling alone at 11 rad/s is 7.8 about each diagonal: allowed
        // (a + frame's |p| ≤ 8/√2 would refuse it) ...
        assert!(limits.holds(&rates(11.0, 0.0)));
        // ... and p = q = 5.7 is 8.06 about one diagonal: refused, named.
        let (q, v, b) = limits.first_violation(&rates(5.7, 5.7)).expect("beyond");
        assert_eq!((q, b), (Limited::DiagonalRatePlus, 8.0));
        assert!((v - 5.7 * 2f64.sqrt()).abs() < 1e-12);
        let (q, _, _) = limits.first_violation(&rates(5.7, -5.7)).expect("beyond");
        assert_eq!(q, Limited::DiagonalRateMinus);
        let errors = limits.state_errors("goal", &rates(5.7, -5.7));
        assert!(errors[0].contains("limits.diagonal_rate"), "{errors:?}");
        let bad = Limits {
            diagonal_rate: Some(-1.0),
            ..Limits::default()
        };
        assert!(bad.validate()[0].contains("limits.diagonal_rate = -1"));
    }

    #[test]
    fn bad_values_are_named_by_key() {
        let limits = Limits {
            velocity: Some([4.0, -1.0, f64::NAN]),
            speed: Some(0.0),
            angular_velocity: None,
            tilt: Some(f64::INFINITY),
            diagonal_rate: None,
        };
        let errors = limits.validate();
        assert_eq!(errors.len(), 4, "{errors:?}");
        for key in [
            "limits.velocity[1]",
            "limits.velocity[2]",
            "limits.speed",
            "limits.tilt",
        ] {
            assert!(errors.iter().any(|e| e.contains(key)), "{key}: {errors:?}");
        }
    }
}
