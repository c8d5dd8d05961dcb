//! The one clearance rule every planner, `check` and the app use.
//!
//! **The rule.** A state is valid when its position lies inside the
//! problem's bounds and the body (the quadrotor's collision shape, turned
//! with the attitude) grown by the *required clearance* does not penetrate
//! an obstacle by more than [`CONTACT_TOLERANCE`]. Away from the start and
//! the goal the required clearance is the planner's margin (`clearance_margin`,
//! 0.05 m by default). Near them it ramps: at an endpoint it is what the
//! endpoint itself has (capped at the margin, at least 0), and it grows by
//! [`ENDPOINT_RAMP_SLOPE`] metres per metre of distance from the endpoint's
//! position, up to the margin:
//!
//! ```text
//! required(p) = min(margin, min over e in {start, goal} of c_e + slope · |p − p_e|)
//! ```
//!
//! So a quadrotor resting on a floor (clearance 0) takes off, and one 2 cm
//! from a wall leaves it, as long as it moves away at least as fast as the
//! ramp rises. The body may touch, never penetrate: with margin 0 (what
//! [`check`](crate::check) uses) the rule is exactly "no penetration deeper
//! than [`CONTACT_TOLERANCE`]".
//!
//! Planners ask [`ClearanceRule::is_valid`] (a yes/no test with the grown
//! body, conservative at box corners); the local search constrains
//! [`clearance`] (the exact distance) to at least [`ClearanceRule::required`].
//! The exact distance is never smaller than the largest margin the yes/no
//! test accepts, so a plan either of them accepts passes `check`.

use crate::math::Vec3;
use crate::problem::Problem;
use crate::state::State;

/// Penetration up to this depth counts as resting contact, not collision, m.
/// It absorbs the plan tolerance: a landing within 1e-6 of a goal that
/// touches a surface may sink that far into it.
pub const CONTACT_TOLERANCE: f64 = 1e-5;

/// How fast the required clearance rises with distance from an endpoint,
/// m per m.
pub const ENDPOINT_RAMP_SLOPE: f64 = 0.5;

/// The required clearance of a problem at a margin; see the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClearanceRule {
    /// Clearance required away from the endpoints, m.
    pub margin: f64,
    /// Each endpoint's position and the clearance it has (capped at the
    /// margin), m: start, then goal.
    pub endpoints: [(Vec3, f64); 2],
}

impl ClearanceRule {
    /// The rule of `problem` at `margin` (≥ 0; a negative one counts as 0).
    pub fn new(problem: &Problem, margin: f64) -> Self {
        let margin = margin.max(0.0);
        let end = |s: &State| (s.pos_in_world, endpoint_clearance(problem, s, margin));
        Self {
            margin,
            endpoints: [end(&problem.start), end(&problem.goal)],
        }
    }

    /// The clearance required of the body at position `p`, m.
    pub fn required(&self, p: &Vec3) -> f64 {
        self.endpoints
            .iter()
            .map(|(e, c)| c + ENDPOINT_RAMP_SLOPE * (p - e).norm())
            .fold(self.margin, f64::min)
    }

    /// Whether the body at `state`, grown by the required clearance, stays
    /// out of every obstacle (within [`CONTACT_TOLERANCE`]); bounds are not
    /// looked at.
    pub fn is_clear(&self, problem: &Problem, state: &State) -> bool {
        let grow = self.required(&state.pos_in_world) - CONTACT_TOLERANCE;
        !problem.scene.touches(&problem.quadrotor, state, grow)
    }

    /// Whether `state` is valid: inside the bounds and clear.
    pub fn is_valid(&self, problem: &Problem, state: &State) -> bool {
        problem.bounds.contains(&state.pos_in_world) && self.is_clear(problem, state)
    }
}

/// Whether the body at `state` penetrates an obstacle deeper than
/// [`CONTACT_TOLERANCE`]: the rule at margin 0, as `check` and problem
/// validation apply it.
pub fn penetrates(problem: &Problem, state: &State) -> bool {
    problem
        .scene
        .touches(&problem.quadrotor, state, -CONTACT_TOLERANCE)
}

/// The largest clearance up to `margin` that the body at `s` keeps by the
/// yes/no test of [`ClearanceRule::is_clear`] (the grown body), and from the
/// bounds' faces; found by bisection, so the endpoint itself passes the test
/// that its own clearance defines.
fn endpoint_clearance(problem: &Problem, s: &State, margin: f64) -> f64 {
    let p = s.pos_in_world;
    let b = &problem.bounds;
    let faces = (0..3)
        .map(|k| (p[k] - b.min[k]).min(b.max[k] - p[k]))
        .fold(margin, f64::min)
        .max(0.0);
    let clear_at = |m: f64| {
        !problem
            .scene
            .touches(&problem.quadrotor, s, m - CONTACT_TOLERANCE)
    };
    if clear_at(faces) {
        return faces;
    }
    // `clear_at(m)` grows the body by `m − CONTACT_TOLERANCE`; what the
    // endpoint has is that much less than the largest `m` it passes at.
    let (mut lo, mut hi) = (0.0, faces);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if clear_at(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo - CONTACT_TOLERANCE).max(0.0)
}

/// Clearance of the body at `state` from obstacles (the exact distance,
/// negative inside) and of its centre from the bounds' faces, with the unit
/// direction that increases it; `(cap, 0)` when nothing is nearer than `cap`.
/// The local search constrains this to at least [`ClearanceRule::required`].
pub fn clearance(problem: &Problem, state: &State, cap: f64) -> (f64, Vec3) {
    let p = state.pos_in_world;
    let b = &problem.bounds;
    let mut best = (cap, Vec3::zeros());
    for k in 0..3 {
        let lo = p[k] - b.min[k];
        let hi = b.max[k] - p[k];
        if lo < best.0 {
            let mut e = Vec3::zeros();
            e[k] = 1.0;
            best = (lo, e);
        }
        if hi < best.0 {
            let mut e = Vec3::zeros();
            e[k] = -1.0;
            best = (hi, e);
        }
    }
    if let Some(c) = problem.scene.clearance(&problem.quadrotor, state, 0.0, cap)
        && c.distance < best.0
    {
        best = (c.distance, c.normal);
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
        let rule = ClearanceRule::new(&p, 0.05);
        let c0 = rule.endpoints[0].1;
        assert!((c0 - 0.001).abs() < 1e-6, "{c0}");
        assert!((rule.required(&start) - c0).abs() < 1e-12);
        assert!(rule.is_valid(&p, &p.start));
        // Straight up by 4 cm: the floor is 4.1 cm away, 2.1 cm required.
        let up = Vec3::new(1.0, 1.0, 0.091);
        assert!((rule.required(&up) - (c0 + 0.02)).abs() < 1e-9);
        assert!(rule.is_valid(&p, &State::at_rest(up)));
        // Sliding 10 cm along the floor at the same height is not: 5 cm required.
        let slide = Vec3::new(1.1, 1.0, 0.051);
        assert_eq!(rule.required(&slide), 0.05);
        assert!(!rule.is_valid(&p, &State::at_rest(slide)));
        // Far from both endpoints, the full margin.
        assert_eq!(rule.required(&Vec3::new(5.0, 1.0, 2.5)), 0.05);
    }

    #[test]
    fn close_to_a_wall_is_valid_and_margin_zero_means_no_penetration() {
        // Arms 0.15 m: centre 0.17 m from the wall face is 2 cm from it.
        let start = Vec3::new(3.83, 1.0, 1.0);
        let p = problem(start, Vec3::new(1.0, 1.0, 1.0));
        let rule = ClearanceRule::new(&p, 0.05);
        assert!((rule.endpoints[0].1 - 0.02).abs() < 1e-6);
        assert!(rule.is_valid(&p, &p.start));
        // The same spot as a point in the middle of a plan is not.
        let far = ClearanceRule {
            endpoints: [(Vec3::new(-1.0, 1.0, 1.0), 0.05); 2],
            ..rule
        };
        assert!(!far.is_valid(&p, &p.start));
        // Touching (to the micrometre) does not penetrate; 1 mm in does.
        let touch = State::at_rest(Vec3::new(3.85 - 1e-6, 1.0, 1.0));
        let into = State::at_rest(Vec3::new(3.851, 1.0, 1.0));
        assert!(!penetrates(&p, &touch));
        assert!(penetrates(&p, &into));
        assert!(ClearanceRule::new(&p, 0.0).is_clear(&p, &touch));
    }

    #[test]
    fn exact_clearance_sees_obstacles_and_bounds_faces() {
        let p = problem(Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.0, 1.0, 1.0));
        // 1 m above the floor: the body's bottom is 0.95 m from it; the
        // bounds' face at y = 3 is 2 m away.
        let (d, n) = clearance(&p, &p.start, 5.0);
        assert!((d - 0.95).abs() < 1e-9, "{d}");
        assert!((n - Vec3::z()).norm() < 1e-9);
        let near_face = State::at_rest(Vec3::new(1.0, 2.9, 1.0));
        let (d, n) = clearance(&p, &near_face, 5.0);
        assert!((d - 0.1).abs() < 1e-9 && (n + Vec3::y()).norm() < 1e-9);
        assert_eq!(clearance(&p, &p.start, 0.5).0, 0.5);
    }
}
