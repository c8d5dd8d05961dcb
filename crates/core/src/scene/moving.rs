//! Obstacles that move on known paths (`[[scene.moving]]`).
//!
//! A moving obstacle is an axis-aligned box or a sphere whose centre moves
//! through waypoints `(t_i, p_i)`, `t` strictly increasing and at least 0,
//! in seconds from the plan's start. The rules, exactly (SPEC, "Moving
//! obstacles"):
//!
//! * Before the first waypoint's time the centre is at `p_0`.
//! * Between two waypoints it moves linearly: at `t` in `[t_i, t_{i+1}]`
//!   it is at `p_i + (t − t_i)/(t_{i+1} − t_i)·(p_{i+1} − p_i)`.
//! * After the last waypoint, with `T = t_n − t_0`:
//!   - `hold` (the default): it stays at `p_n`;
//!   - `loop` (needs `p_n = p_0`): it is where it was at
//!     `t_0 + ((t − t_0) mod T)`;
//!   - `reverse`: with `τ = (t − t_0) mod 2T`, where it was at `t_0 + τ`
//!     for `τ ≤ T` and at `t_0 + 2T − τ` after (back and forth).
//!
//! Its velocity is piecewise constant, known exactly; [`MovingObstacle::max_speed_over`]
//! bounds it over an interval, which is what the certificate of
//! [`motion`](crate::motion) adds to the body's own speed bound.
//!
//! **The goal after arrival.** A plan ends hovering at the goal, so it is
//! valid only if the body at the goal stays clear from its arrival on:
//! forever under `hold` (up to the last waypoint, then at its position), for
//! one full period (`T` for `loop`, `2T` for `reverse`) otherwise.
//! [`goal_hover_conflict`] decides this exactly (up to parry's tolerance)
//! by casting the obstacle's shape along each linear piece.

use super::{Bounds, CONTACT_TOLERANCE, MAX_COORDINATE, body_shape};
use crate::math::{Vec3, to_parry};
use crate::quadrotor::Quadrotor;
use crate::state::State;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{self, ShapeCastOptions};
use parry3d_f64::shape::{Ball, Cuboid, Shape};
use serde::{Deserialize, Serialize};

/// A moving obstacle's shape (axis-aligned, translating only).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MovingShape {
    /// A box of these full side lengths (x, y, z), m, centred on the path.
    Box {
        /// Side lengths, m.
        size: [f64; 3],
    },
    /// A sphere of this radius, m, centred on the path.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
}

/// What a moving obstacle does after its last waypoint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Repeat {
    /// Stays at the last waypoint.
    #[default]
    Hold,
    /// Starts again from the first (which must equal the last).
    Loop,
    /// Runs the path back, then forth again, for ever.
    Reverse,
}

impl Repeat {
    /// Its name in the file.
    pub fn name(self) -> &'static str {
        match self {
            Repeat::Hold => "hold",
            Repeat::Loop => "loop",
            Repeat::Reverse => "reverse",
        }
    }
}

/// One waypoint of a path: where the centre is at time `t`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time from the plan's start, s.
    pub t: f64,
    /// The centre there, m.
    pub position: [f64; 3],
}

/// An obstacle moving on a known path; see the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct MovingObstacle {
    /// Where it came from, e.g. `"scene.moving[0]"`.
    pub name: String,
    /// Its shape.
    pub shape: MovingShape,
    /// Its waypoints, at least one, times strictly increasing.
    pub path: Vec<Waypoint>,
    /// What it does after the last waypoint.
    pub repeat: Repeat,
}

/// Largest speed a moving obstacle may have on a piece of its path, m/s
/// (a typo's 1e9 is refused rather than certified against).
pub const MAX_OBSTACLE_SPEED: f64 = 1e3;

/// Latest time a waypoint may have, s.
pub const MAX_WAYPOINT_TIME: f64 = 1e6;

/// One linear piece of an obstacle's motion: over `[from, to]` (plan time)
/// its centre goes from `a` to `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    /// Start, s.
    pub from: f64,
    /// End, s (may be infinite for a final hold).
    pub to: f64,
    /// The centre at `from`.
    pub a: Vec3,
    /// The centre at `to` (`a` where `to` is infinite).
    pub b: Vec3,
}

impl Piece {
    /// The centre's velocity over the piece, m/s.
    pub fn velocity(&self) -> Vec3 {
        if self.to.is_finite() && self.to > self.from {
            (self.b - self.a) / (self.to - self.from)
        } else {
            Vec3::zeros()
        }
    }
}

impl MovingObstacle {
    /// A moving obstacle, or what is wrong with it (one message per
    /// problem, each naming the value: `"path[2].t ..."`).
    pub fn new(
        name: impl Into<String>,
        shape: MovingShape,
        path: Vec<Waypoint>,
        repeat: Repeat,
    ) -> Result<Self, Vec<String>> {
        let o = Self {
            name: name.into(),
            shape,
            path,
            repeat,
        };
        let errors = o.errors();
        if errors.is_empty() {
            Ok(o)
        } else {
            Err(errors)
        }
    }

    /// Everything wrong with it, each message starting with the key it is
    /// about (`box.size`, `sphere`, `path`, `path[i].t`, `path[i].position`,
    /// `repeat`).
    pub fn errors(&self) -> Vec<String> {
        let mut errors = Vec::new();
        let good = |v: f64| v.is_finite() && v > 0.0 && v <= MAX_COORDINATE;
        match self.shape {
            MovingShape::Box { size } if !size.iter().all(|&v| good(v)) => errors.push(format!(
                "box.size {size:?} must be three positive finite side lengths, m"
            )),
            MovingShape::Sphere { radius } if !good(radius) => errors.push(format!(
                "sphere {radius} must be a positive finite radius, m"
            )),
            _ => {}
        }
        if self.path.is_empty() {
            errors.push("path has no waypoint: give at least one { t, position }".into());
        }
        for (i, w) in self.path.iter().enumerate() {
            if !(w.t.is_finite() && (0.0..=MAX_WAYPOINT_TIME).contains(&w.t)) {
                errors.push(format!(
                    "path[{i}].t {} must be a finite time from 0 to {MAX_WAYPOINT_TIME:e} s",
                    w.t
                ));
            } else if i > 0 && w.t <= self.path[i - 1].t {
                errors.push(format!(
                    "path[{i}].t {} must be later than path[{}].t {} (times strictly increase)",
                    w.t,
                    i - 1,
                    self.path[i - 1].t
                ));
            }
            if !w
                .position
                .iter()
                .all(|v| v.is_finite() && v.abs() <= MAX_COORDINATE)
            {
                errors.push(format!(
                    "path[{i}].position {:?} must be finite, within ±{MAX_COORDINATE:e} m",
                    w.position
                ));
            }
        }
        if !errors.is_empty() {
            return errors;
        }
        for (i, pair) in self.path.windows(2).enumerate() {
            let d = (Vec3::from(pair[1].position) - Vec3::from(pair[0].position)).norm();
            let speed = d / (pair[1].t - pair[0].t);
            if speed.is_nan() || speed > MAX_OBSTACLE_SPEED {
                errors.push(format!(
                    "path[{}] to path[{}]: {speed:.4e} m/s is faster than {MAX_OBSTACLE_SPEED} m/s",
                    i,
                    i + 1
                ));
            }
        }
        if self.repeat != Repeat::Hold && self.path.len() < 2 {
            errors.push(format!(
                "repeat = \"{}\" needs at least two waypoints",
                self.repeat.name()
            ));
        }
        if self.repeat == Repeat::Loop
            && let (Some(first), Some(last)) = (self.path.first(), self.path.last())
            && first.position != last.position
        {
            errors.push(format!(
                "repeat = \"loop\" needs the last waypoint's position {:?} to equal the first's {:?} (else use \"reverse\")",
                last.position, first.position
            ));
        }
        errors
    }

    /// The time of its first waypoint, s.
    fn t0(&self) -> f64 {
        self.path.first().map_or(0.0, |w| w.t)
    }

    /// Length of its path in time, `T = t_n − t_0`, s.
    fn span(&self) -> f64 {
        self.path.last().map_or(0.0, |w| w.t) - self.t0()
    }

    /// How long one repetition takes: `T` for `loop`, `2T` for `reverse`,
    /// `None` for `hold`.
    pub fn period(&self) -> Option<f64> {
        match self.repeat {
            Repeat::Hold => None,
            Repeat::Loop => Some(self.span()),
            Repeat::Reverse => Some(2.0 * self.span()),
        }
    }

    /// The path's own time (in `[t_0, t_n]`) at plan time `t`: where the
    /// rules of the module docs say the centre is.
    fn path_time(&self, t: f64) -> f64 {
        let (t0, span) = (self.t0(), self.span());
        if t <= t0 || span <= 0.0 {
            return t0;
        }
        match self.repeat {
            Repeat::Hold => t.min(t0 + span),
            Repeat::Loop => t0 + (t - t0).rem_euclid(span),
            Repeat::Reverse => {
                let tau = (t - t0).rem_euclid(2.0 * span);
                if tau <= span {
                    t0 + tau
                } else {
                    t0 + 2.0 * span - tau
                }
            }
        }
    }

    /// The centre at path time `s` in `[t_0, t_n]`.
    fn at_path_time(&self, s: f64) -> Vec3 {
        let i = self.path.partition_point(|w| w.t <= s);
        if self.path.is_empty() {
            // Only an obstacle built in code past `new` has no waypoint.
            return Vec3::zeros();
        }
        if i == 0 {
            return self.path[0].position.into();
        }
        if i == self.path.len() {
            return self.path[i - 1].position.into();
        }
        let (a, b) = (&self.path[i - 1], &self.path[i]);
        let f = (s - a.t) / (b.t - a.t);
        Vec3::from(a.position) + (Vec3::from(b.position) - Vec3::from(a.position)) * f
    }

    /// Its centre at plan time `t`, s.
    pub fn position_at(&self, t: f64) -> Vec3 {
        self.at_path_time(self.path_time(t))
    }

    /// The linear pieces of its motion that cover `[from, to]` (plan time,
    /// `to` may be infinite), in time order, clipped to it.
    pub fn pieces(&self, from: f64, to: f64) -> Vec<Piece> {
        let mut out = Vec::new();
        // Breakpoints: the waypoints' times, repeated by the period.
        let mut t = from;
        let mut guard = 0usize;
        while t < to && guard < 1_000_000 {
            guard += 1;
            let next = self.next_break(t).min(to);
            let next = if next <= t { to } else { next };
            out.push(Piece {
                from: t,
                to: next,
                a: self.position_at(t),
                b: if next.is_finite() {
                    self.position_at(next)
                } else {
                    self.position_at(t)
                },
            });
            t = next;
        }
        if out.is_empty() {
            out.push(Piece {
                from,
                to: from,
                a: self.position_at(from),
                b: self.position_at(from),
            });
        }
        out
    }

    /// The first time after `t` where its velocity may change (infinite
    /// when it never does again).
    fn next_break(&self, t: f64) -> f64 {
        let (t0, span) = (self.t0(), self.span());
        if t < t0 {
            return t0;
        }
        if span <= 0.0 {
            return f64::INFINITY;
        }
        let times = || self.path.iter().map(|w| w.t - t0);
        match self.repeat {
            Repeat::Hold => self
                .path
                .iter()
                .map(|w| w.t)
                .find(|&w| w > t)
                .unwrap_or(f64::INFINITY),
            Repeat::Loop | Repeat::Reverse => {
                let period = self.period().unwrap_or(span);
                let k = ((t - t0) / period).floor();
                let base = t0 + k * period;
                let mut offsets: Vec<f64> = times().collect();
                if self.repeat == Repeat::Reverse {
                    offsets.extend(times().map(|o| 2.0 * span - o));
                }
                offsets
                    .into_iter()
                    .chain(std::iter::once(period))
                    .map(|o| base + o)
                    .filter(|&b| b > t)
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// The largest speed of its centre at any time in `[from, to]`, m/s.
    pub fn max_speed_over(&self, from: f64, to: f64) -> f64 {
        let (t0, span) = (self.t0(), self.span());
        if to <= t0 || span <= 0.0 {
            return 0.0;
        }
        if self.repeat == Repeat::Hold && from >= t0 + span {
            return 0.0;
        }
        // Short intervals: the pieces themselves; long ones: every piece.
        let covers_a_period = to - from >= self.period().unwrap_or(span);
        if covers_a_period {
            return self.max_speed();
        }
        self.pieces(from, to)
            .iter()
            .map(|p| p.velocity().norm())
            .fold(0.0, f64::max)
    }

    /// Its largest speed anywhere on its path, m/s.
    pub fn max_speed(&self) -> f64 {
        self.path
            .windows(2)
            .map(|w| {
                (Vec3::from(w[1].position) - Vec3::from(w[0].position)).norm() / (w[1].t - w[0].t)
            })
            .fold(0.0, f64::max)
    }

    /// Half its extent along each axis, m.
    pub fn half_extents(&self) -> [f64; 3] {
        match self.shape {
            MovingShape::Box { size } => size.map(|v| v / 2.0),
            MovingShape::Sphere { radius } => [radius; 3],
        }
    }

    /// Where it is at plan time `t`: its bounding box.
    pub fn bounds_at(&self, t: f64) -> Bounds {
        let c = self.position_at(t);
        let h = self.half_extents();
        Bounds {
            min: std::array::from_fn(|k| c[k] - h[k]),
            max: std::array::from_fn(|k| c[k] + h[k]),
        }
    }

    /// Everything it ever covers: the bounding box of its path, grown by
    /// its half extents.
    pub fn swept_bounds(&self) -> Bounds {
        let h = self.half_extents();
        let first = self.path.first().map_or([0.0; 3], |w| w.position);
        let mut b = Bounds {
            min: first,
            max: first,
        };
        for w in &self.path {
            b = b.union(&Bounds::point(&w.position.into()));
        }
        Bounds {
            min: std::array::from_fn(|k| b.min[k] - h[k]),
            max: std::array::from_fn(|k| b.max[k] + h[k]),
        }
    }

    /// Its parry shape (centred at the origin).
    pub(crate) fn parry_shape(&self) -> ObstacleGeometry {
        match self.shape {
            MovingShape::Box { size } => ObstacleGeometry::Cuboid(Cuboid::new(Vector::new(
                size[0] / 2.0,
                size[1] / 2.0,
                size[2] / 2.0,
            ))),
            MovingShape::Sphere { radius } => ObstacleGeometry::Ball(Ball::new(radius)),
        }
    }
}

/// A moving obstacle's parry shape.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ObstacleGeometry {
    /// A box.
    Cuboid(Cuboid),
    /// A sphere.
    Ball(Ball),
}

impl ObstacleGeometry {
    pub(crate) fn shape(&self) -> &dyn Shape {
        match self {
            ObstacleGeometry::Cuboid(c) => c,
            ObstacleGeometry::Ball(b) => b,
        }
    }
}

/// Whether the body at `state`, grown by `margin` (negative: shrunk),
/// touches obstacle `o` at some time in `[from, to]` (`to` may be
/// infinite) while the body stays where it is (a hover): the obstacle's
/// shape is cast along each linear piece of its motion. Returns the first
/// such time.
pub fn static_body_hit(
    quad: &Quadrotor,
    state: &State,
    margin: f64,
    o: &MovingObstacle,
    from: f64,
    to: f64,
) -> Option<f64> {
    let (body, pose) = body_shape(quad, state, margin);
    let geometry = o.parry_shape();
    for piece in o.pieces(from, to) {
        let at = Pose::from_translation(to_parry(&piece.a));
        let overlaps = query::intersection_test(&pose, body.shape(), &at, geometry.shape())
            .map_or(true, |r| r.intersecting);
        if overlaps {
            return Some(piece.from);
        }
        let velocity = piece.velocity();
        if velocity == Vec3::zeros() {
            continue;
        }
        let length = if piece.to.is_finite() {
            piece.to - piece.from
        } else {
            0.0
        };
        let mut options = ShapeCastOptions::with_max_time_of_impact(length);
        options.stop_at_penetration = true;
        let hit = query::cast_shapes(
            &pose,
            Vector::ZERO,
            body.shape(),
            &at,
            to_parry(&velocity),
            geometry.shape(),
            options,
        );
        match hit {
            Ok(Some(h)) => return Some(piece.from + h.time_of_impact),
            Ok(None) => {}
            // Unsupported pairs do not occur (boxes and balls); be safe.
            Err(_) => return Some(piece.from),
        }
    }
    None
}

/// When the hover at the goal from `arrival` on is in conflict with a
/// moving obstacle (see the module docs): the obstacle's index in `moving`
/// and the first time the body at `goal` penetrates it deeper than
/// [`CONTACT_TOLERANCE`]; `None` when the goal stays clear.
pub fn goal_hover_conflict(
    quad: &Quadrotor,
    goal: &State,
    moving: &[MovingObstacle],
    arrival: f64,
) -> Option<(usize, f64)> {
    moving.iter().enumerate().find_map(|(i, o)| {
        let until = match o.period() {
            Some(p) => arrival + p,
            None => f64::INFINITY,
        };
        static_body_hit(quad, goal, -CONTACT_TOLERANCE, o, arrival, until).map(|t| (i, t))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slider(repeat: Repeat) -> MovingObstacle {
        MovingObstacle::new(
            "m",
            MovingShape::Box {
                size: [0.4, 0.4, 2.0],
            },
            vec![
                Waypoint {
                    t: 1.0,
                    position: [2.0, -2.0, 1.0],
                },
                Waypoint {
                    t: 5.0,
                    position: [2.0, 2.0, 1.0],
                },
            ],
            repeat,
        )
        .unwrap()
    }

    #[test]
    fn the_centre_follows_the_rules_of_each_repeat() {
        let y = |o: &MovingObstacle, t: f64| o.position_at(t).y;
        for r in [Repeat::Hold, Repeat::Reverse] {
            let o = slider(r);
            assert_eq!(y(&o, 0.0), -2.0, "before the first waypoint: there");
            assert_eq!(y(&o, 1.0), -2.0);
            assert!((y(&o, 3.0) - 0.0).abs() < 1e-12);
            assert_eq!(y(&o, 5.0), 2.0);
        }
        assert_eq!(y(&slider(Repeat::Hold), 100.0), 2.0);
        let back = slider(Repeat::Reverse);
        assert!((y(&back, 7.0) - 0.0).abs() < 1e-12, "halfway back");
        assert!((y(&back, 9.0) + 2.0).abs() < 1e-12, "back at the start");
        assert!((y(&back, 10.0) + 1.0).abs() < 1e-12, "and forth again");
        let mut ring = slider(Repeat::Hold);
        ring.path.push(Waypoint {
            t: 9.0,
            position: [2.0, -2.0, 1.0],
        });
        ring.repeat = Repeat::Loop;
        assert!(ring.errors().is_empty());
        assert!((y(&ring, 11.0) - 0.0).abs() < 1e-12, "one period (8 s) on");
    }

    #[test]
    fn pieces_cover_an_interval_with_their_exact_velocities() {
        let o = slider(Repeat::Reverse);
        let p = o.pieces(0.0, 10.0);
        let times: Vec<(f64, f64)> = p.iter().map(|p| (p.from, p.to)).collect();
        assert_eq!(times, vec![(0.0, 1.0), (1.0, 5.0), (5.0, 9.0), (9.0, 10.0)]);
        let vy: Vec<f64> = p.iter().map(|p| p.velocity().y).collect();
        assert_eq!(vy, vec![0.0, 1.0, -1.0, 1.0]);
        assert_eq!(o.max_speed_over(0.0, 0.5), 0.0);
        assert_eq!(o.max_speed_over(0.5, 1.5), 1.0);
        let hold = slider(Repeat::Hold);
        assert_eq!(hold.max_speed_over(6.0, 1e9), 0.0);
        assert_eq!(hold.pieces(6.0, f64::INFINITY).len(), 1);
    }

    #[test]
    fn bad_paths_are_named() {
        let mut o = slider(Repeat::Hold);
        o.repeat = Repeat::Loop;
        let e = o.errors();
        assert!(
            e[0].contains("repeat = \"loop\" needs the last waypoint"),
            "{e:?}"
        );
        o.repeat = Repeat::Hold;
        o.path[1].t = 1.0;
        assert!(
            o.errors()[0].starts_with("path[1].t 1 must be later"),
            "{:?}",
            o.errors()
        );
        o.path[1].t = f64::NAN;
        assert!(o.errors()[0].starts_with("path[1].t NaN"));
        o.path[1].t = 1.0 + 1e-6;
        assert!(o.errors()[0].contains("faster than"), "{:?}", o.errors());
        o.path.clear();
        assert!(o.errors()[0].starts_with("path has no waypoint"));
        o.shape = MovingShape::Sphere { radius: -1.0 };
        assert!(o.errors()[0].starts_with("sphere -1"));
    }

    #[test]
    fn one_built_in_code_without_a_waypoint_answers_without_panicking() {
        let o = MovingObstacle {
            name: "bare".into(),
            shape: MovingShape::Sphere { radius: 0.2 },
            path: Vec::new(),
            repeat: Repeat::Reverse,
        };
        assert_eq!(o.position_at(3.0), Vec3::zeros());
        assert_eq!(o.max_speed_over(0.0, 10.0), 0.0);
        assert_eq!(o.pieces(0.0, 1.0).len(), 1);
        assert_eq!(o.swept_bounds().max, [0.2; 3]);
        assert!(o.errors()[0].starts_with("path has no waypoint"));
    }

    #[test]
    fn a_goal_in_a_moving_obstacles_way_is_seen_at_the_time_it_is_hit() {
        let quad = Quadrotor::default();
        let goal = State::at_rest(Vec3::new(2.0, 0.0, 1.0));
        let o = slider(Repeat::Hold);
        let (index, t) = goal_hover_conflict(&quad, &goal, std::slice::from_ref(&o), 0.0).unwrap();
        assert_eq!(index, 0);
        // The box's face (y + 0.2) meets the body's (−l) at y = −0.2 − l.
        let l = quad.arm_length;
        let expected = 1.0 + (2.0 - 0.2 - l + CONTACT_TOLERANCE) / 1.0;
        assert!((t - expected).abs() < 1e-6, "{t} vs {expected}");
        assert!(
            goal_hover_conflict(&quad, &goal, std::slice::from_ref(&o), 3.5).is_none(),
            "gone by then"
        );
        let mut parked = o.clone();
        parked.path[1].position = [2.0, 0.0, 1.0];
        assert!(
            goal_hover_conflict(&quad, &goal, &[parked], 100.0).is_some(),
            "it holds there"
        );
        let aside = State::at_rest(Vec3::new(3.0, 0.0, 1.0));
        assert!(goal_hover_conflict(&quad, &aside, &[o], 0.0).is_none());
        let back = slider(Repeat::Reverse);
        assert!(
            goal_hover_conflict(&quad, &goal, &[back], 100.0).is_some(),
            "it comes back"
        );
    }
}
