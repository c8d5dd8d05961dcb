//! The one clearance rule every planner, `check` and the app use.
//!
//! **The rule.** A state is valid when its position lies inside the
//! problem's bounds and the body (the quadrotor's collision shape, turned
//! with the attitude) grown by the *required clearance* does not penetrate
//! an obstacle by more than [`CONTACT_TOLERANCE`]. Away from the start and
//! the goal the required clearance is the planner's margin (`clearance_margin`,
//! 0.05 m by default). Near them it ramps: at an endpoint it is 0 (the body
//! may touch, never penetrate), and it grows by [`ENDPOINT_RAMP_SLOPE`]
//! metres per metre of distance from the endpoint's position, up to the
//! margin:
//!
//! ```text
//! required(p) = min(margin, min over e in {start, goal} of slope · ramp(|p − p_e|))
//! ramp(r)     = sqrt(r² + ε²) − ε     (≈ r beyond a few ε; smooth at the endpoint)
//! ```
//!
//! with `ε` = [`RAMP_SMOOTHING`], so the local search can linearise it. With
//! the defaults the full margin applies from about 11 cm away from the start
//! and the goal.
//!
//! So a quadrotor resting on a floor takes off, and one 2 cm from a wall
//! tilts (which swings the body's edge towards the wall) and leaves it; a
//! landing goal on a table is approached the same way. Ramping from 0 rather
//! than from the endpoint's own clearance matters: a quadrotor can only move
//! sideways by tilting, and tilting in place brings part of the body closer
//! to a surface beside it. With margin 0 (what [`check`](crate::check) uses)
//! the rule is exactly "no penetration deeper than [`CONTACT_TOLERANCE`]".
//!
//! Planners ask [`ValidityRule::is_valid`] (a yes/no test with the grown
//! body, conservative at box corners); the local search constrains
//! [`clearance`] (the exact distance) to at least [`ValidityRule::required`].
//! The exact distance is never smaller than the largest margin the yes/no
//! test accepts, so a plan either of them accepts passes `check`.

use crate::limits::Limits;
use crate::math::{Vec3, world_from_body, world_from_body_derivatives};
use crate::problem::Problem;
use crate::state::State;

pub use crate::scene::CONTACT_TOLERANCE;

/// Whether a plan whose least clearance over its flight is `min_clearance`
/// (m; negative: penetration) is clear: it may touch an obstacle by at most
/// [`CONTACT_TOLERANCE`], the resting contact `check` allows. Every
/// planner's "is the flight clear" is this predicate.
pub fn is_clear(min_clearance: f64) -> bool {
    min_clearance >= -CONTACT_TOLERANCE
}

/// How fast the required clearance rises with distance from an endpoint,
/// m per m.
pub const ENDPOINT_RAMP_SLOPE: f64 = 0.5;

/// Smoothing length of the ramp at an endpoint, m.
pub const RAMP_SMOOTHING: f64 = 0.01;

/// The endpoint ramp at squared distance `dist_sq` from an endpoint (see
/// the module docs), and `sqrt(dist² + ε²)`, the root its gradient divides
/// by.
fn ramp(dist_sq: f64) -> (f64, f64) {
    let root = (dist_sq + RAMP_SMOOTHING * RAMP_SMOOTHING).sqrt();
    (ENDPOINT_RAMP_SLOPE * (root - RAMP_SMOOTHING), root)
}

/// The state-validity rule of a problem at a clearance margin (OMPL's
/// state validity checker): the required clearance, the bounds and the
/// problem's limits; see the module docs. It borrows the problem's limits
/// (the one copy: [`ValidityRule::limits`] is `problem.limits`, not a
/// copy that could part from it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidityRule<'p> {
    /// Clearance required away from the endpoints, m.
    pub margin: f64,
    /// The endpoints' positions: start, then goal.
    pub endpoints: [Vec3; 2],
    /// The problem's limits, which a valid state holds (see
    /// [`limits`](crate::limits)).
    pub limits: &'p Limits,
}

impl<'p> ValidityRule<'p> {
    /// The rule of `problem` at `margin` (≥ 0; a negative one counts as 0).
    pub fn new(problem: &'p Problem, margin: f64) -> Self {
        Self {
            margin: margin.max(0.0),
            endpoints: [problem.start.pos_in_world, problem.goal.pos_in_world],
            limits: &problem.limits,
        }
    }

    /// The clearance required of the body at position `p`, m.
    pub fn required(&self, p: &Vec3) -> f64 {
        self.required_with_gradient(p).0
    }

    /// [`Self::required`] and its gradient with respect to `p`.
    pub fn required_with_gradient(&self, p: &Vec3) -> (f64, Vec3) {
        let mut best = (self.margin, Vec3::zeros());
        for e in &self.endpoints {
            let d = p - e;
            let (value, root) = ramp(d.norm_squared());
            if value < best.0 {
                best = (value, d * (ENDPOINT_RAMP_SLOPE / root));
            }
        }
        best
    }

    /// The least clearance required anywhere in the closed ball of radius
    /// `r` around `p`: the ramp at each endpoint's nearest possible
    /// distance (the ramp grows with distance). The passage analysis bounds
    /// a whole grid cell by it.
    pub fn required_within(&self, p: &Vec3, r: f64) -> f64 {
        self.endpoints
            .iter()
            .map(|e| ramp(((p - e).norm() - r).max(0.0).powi(2)).0)
            .fold(self.margin, f64::min)
    }

    /// Whether the body at `state`, grown by the required clearance, stays
    /// out of every obstacle (within [`CONTACT_TOLERANCE`]); bounds are not
    /// looked at.
    pub fn is_clear(&self, problem: &Problem, state: &State) -> bool {
        let grow = self.required(&state.pos_in_world) - CONTACT_TOLERANCE;
        !problem.scene.touches(&problem.quadrotor, state, grow)
    }

    /// Whether `state` is valid: inside the bounds, within every limit of
    /// the problem's `[limits]`, and clear of the obstacles that stand
    /// still ([`Self::is_valid_at`] adds the moving ones).
    pub fn is_valid(&self, problem: &Problem, state: &State) -> bool {
        problem.bounds.contains(&state.pos_in_world)
            && self.limits.holds(state)
            && self.is_clear(problem, state)
    }

    /// [`Self::is_clear`] at plan time `t`, the moving obstacles where they
    /// are then included.
    pub fn is_clear_at(&self, problem: &Problem, state: &State, t: f64) -> bool {
        let grow = self.required(&state.pos_in_world) - CONTACT_TOLERANCE;
        !problem.scene.touches_at(&problem.quadrotor, state, grow, t)
    }

    /// [`Self::is_valid`] at plan time `t`, the moving obstacles where they
    /// are then included.
    pub fn is_valid_at(&self, problem: &Problem, state: &State, t: f64) -> bool {
        problem.bounds.contains(&state.pos_in_world)
            && self.limits.holds(state)
            && self.is_clear_at(problem, state, t)
    }

    /// Whether the straight move of the body from `a` to `b` (at rest and
    /// level, sampled every `step` metres, both ends included) is valid:
    /// the global search's edges between hover points.
    pub fn straight_is_valid(&self, problem: &Problem, a: &Vec3, b: &Vec3, step: f64) -> bool {
        let n = ((b - a).norm() / step.max(1e-6)).ceil().max(1.0);
        if !n.is_finite() || n > 1e7 {
            return false;
        }
        let n = n as usize;
        (0..=n).all(|k| {
            let p = a + (b - a) * (k as f64 / n as f64);
            self.is_valid(problem, &State::at_rest(p))
        })
    }
}

/// Whether the body at `state` penetrates an obstacle deeper than
/// [`CONTACT_TOLERANCE`]: the rule at margin 0, as `check` and problem
/// validation apply it.
pub fn penetrates(problem: &Problem, state: &State) -> bool {
    problem.scene.penetrates(&problem.quadrotor, state)
}

/// [`penetrates`] at plan time `t`, the moving obstacles where they are
/// then included.
pub fn penetrates_at(problem: &Problem, state: &State, t: f64) -> bool {
    problem.scene.penetrates_at(&problem.quadrotor, state, t)
}

/// What [`clearance`] finds: the nearest obstacle or bounds face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    /// The distance, m (negative inside an obstacle); the cap when nothing
    /// is nearer.
    pub distance: f64,
    /// Unit direction, in world, in which moving the body increases it
    /// (zero when nothing is nearer than the cap).
    pub normal: Vec3,
    /// From the body's centre to its point nearest the obstacle, in world
    /// (zero for a bounds face, which bounds the centre).
    pub lever: Vec3,
}

impl Nearest {
    /// The gradient of the distance with respect to the body's roll, pitch
    /// and yaw at `rotation`: turning the body moves its nearest point by
    /// `∂R/∂angle · Rᵀ · lever`.
    pub fn rotation_gradient(&self, rotation: &Vec3) -> [f64; 3] {
        if self.lever == Vec3::zeros() {
            return [0.0; 3];
        }
        let in_body = world_from_body(rotation).transpose() * self.lever;
        let d = world_from_body_derivatives(rotation);
        std::array::from_fn(|k| self.normal.dot(&(d[k] * in_body)))
    }
}

/// Clearance of the body at `state` from obstacles (the exact distance,
/// negative inside) and of its centre from the bounds' faces; nothing
/// nearer than `cap` reads as `cap`. The local search constrains this to at
/// least [`ValidityRule::required`], linearised with the normal and the
/// lever of the body's nearest point (so a turn that swings an arm towards
/// an obstacle is seen).
///
/// Moving obstacles are not looked at; [`clearance_at`] adds them.
pub fn clearance(problem: &Problem, state: &State, cap: f64) -> Nearest {
    nearest(problem, state, cap, None)
}

/// [`clearance`] at plan time `t`: the moving obstacles (see
/// [`moving`](crate::scene::moving)) where they are then, as well.
pub fn clearance_at(problem: &Problem, state: &State, t: f64, cap: f64) -> Nearest {
    nearest(problem, state, cap, Some(t))
}

fn nearest(problem: &Problem, state: &State, cap: f64, t: Option<f64>) -> Nearest {
    let p = state.pos_in_world;
    let b = &problem.bounds;
    let mut best = Nearest {
        distance: cap,
        normal: Vec3::zeros(),
        lever: Vec3::zeros(),
    };
    for k in 0..3 {
        for (gap, sign) in [(p[k] - b.min[k], 1.0), (b.max[k] - p[k], -1.0)] {
            if gap < best.distance {
                let mut e = Vec3::zeros();
                e[k] = sign;
                best = Nearest {
                    distance: gap,
                    normal: e,
                    lever: Vec3::zeros(),
                };
            }
        }
    }
    let scene = &problem.scene;
    let found = match t {
        Some(t) => scene.clearance_at(&problem.quadrotor, state, 0.0, cap, t),
        None => scene.clearance(&problem.quadrotor, state, 0.0, cap),
    };
    if let Some(c) = found
        && c.distance < best.distance
    {
        best = Nearest {
            distance: c.distance,
            normal: c.normal,
            lever: c.point_on_body - p,
        };
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrotor::Quadrotor;
    use crate::scene::Bounds;

    /// A floor (top face at z = 0) and a wall (face at x = 4).
    fn problem(start: Vec3, goal: Vec3) -> Problem {
        Problem::new(
            "floor",
            Quadrotor::default(),
            State::at_rest(start),
            State::at_rest(goal),
            vec![
                Bounds {
                    min: [-1.0, -1.0, -0.1],
                    max: [6.0, 3.0, 0.0],
                },
                Bounds {
                    min: [4.0, -1.0, 0.0],
                    max: [4.1, 3.0, 2.0],
                },
            ],
            Some(Bounds {
                min: [-1.0, -1.0, -0.1],
                max: [6.0, 3.0, 3.0],
            }),
        )
        .unwrap()
    }

    #[test]
    fn resting_on_the_floor_ramps_from_zero_to_the_margin() {
        // Body half height 0.05: centre 1 mm above that rests on the floor.
        let start = Vec3::new(1.0, 1.0, 0.051);
        let p = problem(start, Vec3::new(2.0, 1.0, 1.0));
        let rule = ValidityRule::new(&p, 0.05);
        assert_eq!(rule.required(&start), 0.0);
        assert!(rule.is_valid(&p, &p.start));
        // Straight up by 4 cm: the floor is 4.1 cm away, about 1.6 cm
        // required (the ramp is smoothed over 1 cm at the endpoint).
        let up = Vec3::new(1.0, 1.0, 0.091);
        let ramp = (0.04f64.powi(2) + 0.01f64.powi(2)).sqrt() - 0.01;
        assert!((rule.required(&up) - 0.5 * ramp).abs() < 1e-12);
        assert!(rule.is_valid(&p, &State::at_rest(up)));
        let (_, g) = rule.required_with_gradient(&up);
        let h = 1e-7;
        let fd = (rule.required(&(up + Vec3::z() * h)) - rule.required(&(up - Vec3::z() * h)))
            / (2.0 * h);
        assert!((g.z - fd).abs() < 1e-6 && g.z > 0.4, "{g} vs {fd}");
        // Sliding 20 cm along the floor at the same height is not valid:
        // the full 5 cm is required there.
        let slide = Vec3::new(1.2, 1.0, 0.051);
        assert_eq!(rule.required(&slide), 0.05);
        assert!(!rule.is_valid(&p, &State::at_rest(slide)));
        // Far from both endpoints, the full margin; near the goal it ramps too.
        assert_eq!(rule.required(&Vec3::new(5.0, 1.0, 2.5)), 0.05);
        assert!(rule.required(&Vec3::new(2.0, 1.0, 1.02)) < 0.01);
    }

    #[test]
    fn close_to_a_wall_is_valid_and_margin_zero_means_no_penetration() {
        // Arms 0.15 m: centre 0.17 m from the wall face is 2 cm from it.
        let start = Vec3::new(3.83, 1.0, 1.0);
        let p = problem(start, Vec3::new(1.0, 1.0, 1.0));
        let rule = ValidityRule::new(&p, 0.05);
        assert!(rule.is_valid(&p, &p.start));
        // The same spot as a point in the middle of a plan is not.
        let far = ValidityRule {
            endpoints: [Vec3::new(-1.0, 1.0, 1.0); 2],
            ..rule
        };
        assert!(!far.is_valid(&p, &p.start));
        // Touching (to the micrometre) does not penetrate; 1 mm in does.
        let touch = State::at_rest(Vec3::new(3.85 - 1e-6, 1.0, 1.0));
        let into = State::at_rest(Vec3::new(3.851, 1.0, 1.0));
        assert!(!penetrates(&p, &touch));
        assert!(penetrates(&p, &into));
        assert!(ValidityRule::new(&p, 0.0).is_clear(&p, &touch));
        assert!(!ValidityRule::new(&p, 0.0).is_clear(&p, &into));
    }

    #[test]
    fn exact_clearance_sees_obstacles_and_bounds_faces() {
        let p = problem(Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.0, 1.0, 1.0));
        // 1 m above the floor: the body's bottom is 0.95 m from it; the
        // bounds' face at y = 3 is 2 m away.
        let c = clearance(&p, &p.start, 5.0);
        assert!((c.distance - 0.95).abs() < 1e-9, "{c:?}");
        assert!((c.normal - Vec3::z()).norm() < 1e-9);
        let near_face = State::at_rest(Vec3::new(1.0, 2.9, 1.0));
        let c = clearance(&p, &near_face, 5.0);
        assert!((c.distance - 0.1).abs() < 1e-9 && (c.normal + Vec3::y()).norm() < 1e-9);
        assert_eq!(c.lever, Vec3::zeros());
        assert_eq!(clearance(&p, &p.start, 0.5).distance, 0.5);
    }

    #[test]
    fn the_rotation_gradient_sees_an_arm_swing_towards_a_wall() {
        // 0.2 m from the wall face (x = 4), turned 0.3 rad in yaw: the
        // box corner is nearest; turning further changes the distance as
        // finite differences of the exact clearance say.
        let p = problem(Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.0, 1.0, 1.0));
        let mut s = State::at_rest(Vec3::new(3.6, 1.0, 1.0));
        s.rotation = Vec3::new(0.05, -0.1, 0.3);
        let c = clearance(&p, &s, 5.0);
        let g = c.rotation_gradient(&s.rotation);
        for k in 0..3 {
            let (mut a, mut b) = (s, s);
            a.rotation[k] += 1e-6;
            b.rotation[k] -= 1e-6;
            let fd = (clearance(&p, &a, 5.0).distance - clearance(&p, &b, 5.0).distance) / 2e-6;
            assert!((fd - g[k]).abs() < 1e-5, "angle {k}: {fd} vs {}", g[k]);
        }
        assert!(g[2].abs() > 0.05, "yaw moves the corner: {g:?}");
    }

    #[test]
    fn required_within_a_ball_is_the_least_required_clearance_in_it() {
        // The ramp starts at the start (the goal is far from every ball
        // here). The bound is below every point of the ball (the passage
        // analysis's proof rests on it), reached at the ball's point
        // nearest the start, and the margin far from both endpoints.
        let (start, goal) = (Vec3::new(0.5, 0.5, 1.0), Vec3::new(3.0, 1.0, 1.0));
        let p = problem(start, goal);
        let rule = ValidityRule::new(&p, 0.05);
        let mut unit = crate::math::test_unit_stream(7);
        for _ in 0..200 {
            let c = start + Vec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5) * 0.6;
            let r = unit() * 0.1;
            let lo = rule.required_within(&c, r);
            for _ in 0..20 {
                let d = Vec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5);
                let q = c + d * (r * unit() / d.norm().max(1e-9));
                assert!(
                    lo <= rule.required(&q) + 1e-12,
                    "{c:?} r {r}: {lo} above {q:?}"
                );
            }
            let nearest = if (c - start).norm() > r {
                c - (c - start) * (r / (c - start).norm())
            } else {
                start
            };
            assert!((lo - rule.required(&nearest)).abs() < 1e-9);
        }
        assert_eq!(rule.required_within(&Vec3::new(1.5, 2.0, 2.5), 0.1), 0.05);
    }
}
