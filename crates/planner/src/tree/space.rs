//! The state space of the sampling planners: the weighted state distance
//! ([`Metric`] with the planner's weights),
//! the state sampler, the random controls around hover and the validated
//! propagation that cuts a segment where it enters the goal region.
//!
//! **Space and time.** A segment starts at its node's plan time (the sum of
//! the durations from the root) and every sample along it is checked at
//! its own plan time, the moving obstacles where they are then; a sample in
//! the goal region counts as the goal only when the hover there stays clear
//! from that time on ([`goal_hover_conflict`]). With moving obstacles the
//! trees' points ([`Point`]) carry the plan time as a 13th coordinate
//! (weight [`SamplingSettings::time_weight`]), targets get a random time up
//! to the tree's horizon, and a random control is the hover actuators (a
//! wait) with probability [`SamplingSettings::wait_bias`]. Without moving
//! obstacles the 13th coordinate is 0, no random number is drawn for it or
//! for a wait, and the timed checks are the untimed ones: the same trees
//! and plans as an untimed planner.

use super::SamplingSettings;
use crate::metric::{Metric, squared_distance};
use crate::rng::Rng;
use quadplan_core::check::sample_plan;
use quadplan_core::math::Vec3;
use quadplan_core::moving::goal_hover_conflict;
use quadplan_core::{Actuators, Plan, Problem, Segment, Simulator, State, ValidityRule};

/// A point of a tree: the scaled state, then `time_weight × plan time`
/// (0 without moving obstacles).
pub(crate) type Point = [f64; 13];

/// The squared Euclidean distance between two points.
pub(crate) fn point_distance2(a: &Point, b: &Point) -> f64 {
    let mut d = 0.0;
    for i in 0..13 {
        let e = a[i] - b[i];
        d += e * e;
    }
    d
}

/// What the sampling planners need of a problem, computed once.
pub(crate) struct Space<'a> {
    pub problem: &'a Problem,
    pub sim: &'a dyn Simulator,
    pub s: &'a SamplingSettings,
    pub hover: f64,
    yaw_range: (f64, f64),
    metric: Metric,
    rule: ValidityRule<'a>,
    /// Largest |roll| and |pitch|.
    tilt_limit: [f64; 2],
    /// Whether the scene has moving obstacles.
    timed: bool,
    /// Weight of plan time in a [`Point`], 1/s (0 without moving obstacles).
    time_weight: f64,
}

/// A propagation that stayed valid.
pub(crate) struct Extension {
    pub segment: Segment,
    pub end: State,
    /// Whether `end` lies in the goal region (the segment was cut at the
    /// first sample that does).
    pub reaches_goal: bool,
}

impl<'a> Space<'a> {
    pub fn new(
        problem: &'a Problem,
        sim: &'a dyn Simulator,
        s: &'a SamplingSettings,
        hover: f64,
    ) -> Self {
        let (ys, yg) = (problem.start.rotation.z, problem.goal.rotation.z);
        let timed = !problem.scene.moving().is_empty();
        Self {
            timed,
            time_weight: if timed { s.time_weight } else { 0.0 },
            rule: ValidityRule::new(problem, s.clearance_margin),
            tilt_limit: crate::local::tilt_limits(problem, s.max_tilt),
            problem,
            sim,
            s,
            hover,
            yaw_range: (ys.min(yg) - s.sample_tilt, ys.max(yg) + s.sample_tilt),
            metric: Metric::new(s.attitude_weight, s.velocity_weight, s.rate_weight),
        }
    }

    /// A state scaled by the weights of the state distance.
    pub fn scaled(&self, x: &State) -> [f64; 12] {
        self.metric.scaled(x)
    }

    /// The tree's point of state `x` at plan time `t`.
    pub fn point(&self, x: &State, t: f64) -> Point {
        let a = self.scaled(x);
        std::array::from_fn(|i| if i < 12 { a[i] } else { t * self.time_weight })
    }

    /// The point of a sampled state: with moving obstacles, the goal at
    /// `goal_time` (the plan time of the node nearest the goal, so that the
    /// goal bias pulls on the nodes nearest it whatever their time), any
    /// other state at a random plan time in `[0, horizon]`; without them at
    /// 0 (no random number drawn).
    pub fn target(&self, x: &State, horizon: f64, goal_time: f64, rng: &mut Rng) -> Point {
        let t = if !self.timed {
            0.0
        } else if *x == self.problem.goal {
            goal_time
        } else {
            rng.range(0.0, horizon.max(0.0))
        };
        self.point(x, t)
    }

    /// Whether the hover at the goal from plan time `arrival` on stays clear
    /// of the moving obstacles (always, without them).
    pub fn goal_hover_clear(&self, arrival: f64) -> bool {
        let p = self.problem;
        goal_hover_conflict(&p.quadrotor, &p.goal, p.scene.moving(), arrival).is_none()
    }

    /// The weighted distance from `x` to the goal.
    pub fn goal_distance(&self, x: &State) -> f64 {
        squared_distance(&self.scaled(x), &self.scaled(&self.problem.goal)).sqrt()
    }

    /// A random state of the state space, or the goal with the goal bias;
    /// with the number of controls to try towards it.
    pub fn sample_state(&self, rng: &mut Rng) -> (State, usize) {
        if rng.unit() < self.s.goal_bias {
            return (self.problem.goal, self.s.goal_controls);
        }
        let b = self.problem.bounds;
        let (t, v, w) = (self.s.sample_tilt, self.s.sample_speed, self.s.sample_rate);
        let mut sym = |r: f64| rng.range(-r, r);
        let rotation = Vec3::new(sym(t), sym(t), 0.0);
        let vel_in_body = Vec3::new(sym(v), sym(v), sym(v));
        let ang_vel_in_body = Vec3::new(sym(w), sym(w), sym(w));
        let pos_in_world = Vec3::new(
            rng.range(b.min[0], b.max[0]),
            rng.range(b.min[1], b.max[1]),
            rng.range(b.min[2], b.max[2]),
        );
        let yaw = rng.range(self.yaw_range.0, self.yaw_range.1);
        let x = State {
            pos_in_world,
            rotation: Vec3::new(rotation.x, rotation.y, yaw),
            vel_in_body,
            ang_vel_in_body,
        };
        (x, self.s.controls_per_extension)
    }

    /// A random actuator vector around hover and a random duration: a
    /// collective change `c`, roll `r`, pitch `p` and yaw `y` changes, each
    /// uniform within its variation, mixed as
    /// `d = hover × (1 + c + (−p + y, −r − y, p + y, r − y))`
    /// (rotors front, right, back, left), clamped to `[0, max_actuator]`. Independent rotor
    /// changes would make yaw torques dominate (`k2 ≫ l·k1`).
    /// With moving obstacles, with probability
    /// [`SamplingSettings::wait_bias`], the hover actuators instead (a wait
    /// for a level state at rest).
    pub fn sample_control(&self, rng: &mut Rng) -> (Actuators, f64) {
        if self.timed && rng.unit() < self.s.wait_bias {
            let hover = Actuators::uniform(self.hover);
            return (hover, rng.range(self.s.min_duration, self.s.max_duration));
        }
        let mut sym = |r: f64| if r > 0.0 { rng.range(-r, r) } else { 0.0 };
        let c = sym(self.s.actuator_variation);
        let r = sym(self.s.tilt_variation);
        let p = sym(self.s.tilt_variation);
        let y = sym(self.s.yaw_variation);
        let h = self.hover;
        let limit = self.problem.quadrotor.actuator_limit();
        let d = Actuators(
            [-p + y, -r - y, p + y, r - y].map(|m| (h * (1.0 + c + m)).clamp(0.0, limit)),
        );
        (d, rng.range(self.s.min_duration, self.s.max_duration))
    }

    /// Whether a sampled state is valid at plan time `t`: clear by the
    /// clearance rule (the margin, ramped near the start and goal) of the
    /// static scene and of the moving obstacles where they are at `t`,
    /// inside the bounds, not tilted beyond the limit (or beyond the
    /// start's or goal's own tilt).
    pub fn is_valid_at(&self, x: &State, t: f64) -> bool {
        x.rotation.x.abs() <= self.tilt_limit[0]
            && x.rotation.y.abs() <= self.tilt_limit[1]
            && self.rule.is_valid_at(self.problem, x, t)
    }

    /// Samples `segment` exactly as `check_plan` does; its samples and end
    /// state, or `None` when the simulation fails.
    fn samples(&self, segment: &Segment) -> Option<(Vec<quadplan_core::PlanSample>, State)> {
        let plan = Plan::from_segments(vec![*segment]);
        let (samples, ends) = sample_plan(self.problem, self.sim, &plan).ok()?;
        Some((samples, *ends.first()?))
    }

    /// Propagates `from`, at plan time `t0`, with `control` and validates
    /// the segment, each sample at its plan time; cuts it at the first
    /// sample in the goal region where the hover stays clear.
    pub fn propagate(
        &self,
        from: &State,
        t0: f64,
        d: Actuators,
        duration: f64,
    ) -> Option<Extension> {
        let segment = Segment {
            start: *from,
            actuators: d,
            duration,
        };
        let (samples, end) = self.samples(&segment)?;
        let goal = &self.problem.goal;
        let mut cut = None;
        for s in samples.iter().skip(1) {
            if !self.is_valid_at(&s.state, t0 + s.time_secs) {
                return None;
            }
            if cut.is_none()
                && self.s.goal.contains(goal, &s.state)
                && self.goal_hover_clear(t0 + s.time_secs)
            {
                cut = Some(s.time_secs);
            }
        }
        if let Some(t) = cut.filter(|&t| t < duration) {
            let short = Segment {
                duration: t,
                ..segment
            };
            if let Some((_, e)) = self.samples(&short)
                && self.s.goal.contains(goal, &e)
            {
                return Some(Extension {
                    segment: short,
                    end: e,
                    reaches_goal: true,
                });
            }
        }
        let reaches_goal = self.s.goal.contains(goal, &end) && self.goal_hover_clear(t0 + duration);
        Some(Extension {
            segment,
            end,
            reaches_goal,
        })
    }

    /// Extends `from`, at plan time `t0`, towards `target`: the best of
    /// `controls` random controls by the end point's distance to `target`,
    /// then validated.
    pub fn extend(
        &self,
        from: &State,
        t0: f64,
        target: &Point,
        controls: usize,
        rng: &mut Rng,
    ) -> Option<Extension> {
        let k = controls.max(1);
        if k == 1 {
            let (d, t) = self.sample_control(rng);
            return self.propagate(from, t0, d, t);
        }
        let quad = &self.problem.quadrotor;
        let mut best: Option<(f64, Actuators, f64)> = None;
        for _ in 0..k {
            let (d, t) = self.sample_control(rng);
            let Ok(end) = self.sim.end_state(
                quad,
                &Segment {
                    start: *from,
                    actuators: d,
                    duration: t,
                },
            ) else {
                continue;
            };
            let dist = point_distance2(&self.point(&end, t0 + t), target);
            if best.is_none_or(|b| dist < b.0) {
                best = Some((dist, d, t));
            }
        }
        let (_, d, t) = best?;
        self.propagate(from, t0, d, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_sim::Rk45Simulator;
    use std::path::Path;

    /// A 4 m room, start and goal 0.2 m apart (the start in the goal
    /// region), and `moving` (TOML) added to the scene.
    fn room(moving: &str) -> Problem {
        let text = format!(
            "[start]\nposition = [2.0, 0.0, 1.0]\n[goal]\nposition = [2.2, 0.0, 1.0]\n\
             [scene]\nbounds = {{ min = [0.0, -2.0, 0.0], max = [4.0, 2.0, 2.0] }}\n{moving}"
        );
        Problem::from_toml_str(&text, Path::new("room.toml")).unwrap()
    }

    /// The hover actuator by the simulator (a level state at rest stays put).
    fn hover_of(p: &Problem, sim: &Rk45Simulator) -> f64 {
        quadplan_core::hover::hover_actuator_by_bisection(sim, &p.quadrotor).unwrap()
    }

    /// A box that slides through the goal (on it at `t = 2` s) and away
    /// for good by `t = 4` s.
    const THROUGH_GOAL: &str = "[[scene.moving]]\nbox = { size = [0.5, 0.5, 0.5] }\n\
        path = [ { t = 0.0, position = [3.5, 0.0, 1.0] }, { t = 2.0, position = [2.2, 0.0, 1.0] }, \
        { t = 4.0, position = [2.2, 1.8, 1.0] } ]\n";

    #[test]
    fn the_goal_counts_only_where_the_hover_stays_clear_after_arrival() {
        let s = SamplingSettings::default();
        let sim = Rk45Simulator::default();
        let hover = |p: &Problem| hover_of(p, &sim);
        let free = room("");
        let space = Space::new(&free, &sim, &s, hover(&free));
        let d = Actuators::uniform(space.hover);
        let ext = space.propagate(&free.start, 0.0, d, 0.2).unwrap();
        assert!(ext.reaches_goal, "no obstacle: the goal region is the goal");
        // Through the goal and away for good: no goal before it has left.
        let passing = room(THROUGH_GOAL);
        let space = Space::new(&passing, &sim, &s, hover(&passing));
        let ext = space.propagate(&passing.start, 0.0, d, 0.2).unwrap();
        assert!(!ext.reaches_goal, "the box is still to come");
        assert!(!space.goal_hover_clear(0.2));
        let ext = space.propagate(&passing.start, 5.0, d, 0.2).unwrap();
        assert!(ext.reaches_goal, "the box has gone");
        assert!(space.goal_hover_clear(5.0), "it has gone");
    }

    #[test]
    fn samples_are_checked_where_the_obstacles_are_at_their_plan_time() {
        let s = SamplingSettings::default();
        let sim = Rk45Simulator::default();
        let p = room(THROUGH_GOAL);
        let space = Space::new(&p, &sim, &s, hover_of(&p, &sim));
        let d = Actuators::uniform(space.hover);
        // At 0 s the box is 1.5 m from the start; at 2 s it covers the
        // start's body (its face at x = 2.2 − 0.25 m); by 4 s it has gone.
        assert!(space.propagate(&p.start, 0.0, d, 0.3).is_some());
        assert!(space.propagate(&p.start, 1.8, d, 0.3).is_none());
        assert!(space.propagate(&p.start, 4.0, d, 0.3).is_some());
        assert!(space.is_valid_at(&p.start, 0.0));
        assert!(!space.is_valid_at(&p.start, 2.0));
        assert!(space.is_valid_at(&p.start, 5.0));
    }

    #[test]
    fn waits_are_drawn_only_with_moving_obstacles_and_hold_a_level_state_at_rest() {
        let s = SamplingSettings::default();
        let sim = Rk45Simulator::default();
        let waits = |p: &Problem| {
            let space = Space::new(p, &sim, &s, hover_of(p, &sim));
            let mut rng = Rng::for_item(7, 0, 0);
            let hover = Actuators::uniform(space.hover);
            (0..2000)
                .filter(|_| space.sample_control(&mut rng).0 == hover)
                .count()
        };
        assert_eq!(waits(&room("")), 0);
        let n = waits(&room(THROUGH_GOAL));
        assert!((120..=280).contains(&n), "{n} waits of 2000 at bias 0.1");
        let p = room(THROUGH_GOAL);
        let space = Space::new(&p, &sim, &s, hover_of(&p, &sim));
        let ext = space
            .propagate(&p.start, 0.0, Actuators::uniform(space.hover), 0.5)
            .unwrap();
        let moved = (ext.end.pos_in_world - p.start.pos_in_world).norm();
        assert!(moved < 1e-9, "moved {moved} m while waiting");
        // The wait is another point of the tree: 0.5 s later, 0.5 away.
        let gap = point_distance2(&space.point(&ext.end, 0.5), &space.point(&p.start, 0.0));
        assert!((gap.sqrt() - 0.5 * s.time_weight).abs() < 1e-6, "{gap}");
    }
}
