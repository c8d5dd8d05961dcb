//! The state space of the sampling planners: the weighted state distance
//! ([`Metric`] with the planner's weights),
//! the state sampler, the random controls around hover and the validated
//! propagation that cuts a segment where it enters the goal region.

use super::SamplingSettings;
use crate::metric::{Metric, squared_distance};
use crate::rng::Rng;
use quadplan_core::check::sample_plan;
use quadplan_core::math::Vec3;
use quadplan_core::{Actuators, Plan, Problem, Segment, Simulator, State, ValidityRule};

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
        Self {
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
    pub fn sample_control(&self, rng: &mut Rng) -> (Actuators, f64) {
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

    /// Whether a sampled state is valid: clear by the clearance rule (the
    /// margin, ramped near the start and goal), inside the bounds, not
    /// tilted beyond the limit (or beyond the start's or goal's own tilt).
    pub fn is_valid(&self, x: &State) -> bool {
        x.rotation.x.abs() <= self.tilt_limit[0]
            && x.rotation.y.abs() <= self.tilt_limit[1]
            && self.rule.is_valid(self.problem, x)
    }

    /// Samples `segment` exactly as `check_plan` does; its samples and end
    /// state, or `None` when the simulation fails.
    fn samples(&self, segment: &Segment) -> Option<(Vec<quadplan_core::PlanSample>, State)> {
        let plan = Plan::from_segments(vec![*segment]);
        let (samples, ends) = sample_plan(self.problem, self.sim, &plan).ok()?;
        Some((samples, *ends.first()?))
    }

    /// Propagates `from` with `control` and validates the segment; cuts it at
    /// the first sample in the goal region.
    pub fn propagate(&self, from: &State, d: Actuators, duration: f64) -> Option<Extension> {
        let segment = Segment {
            start: *from,
            actuators: d,
            duration,
        };
        let (samples, end) = self.samples(&segment)?;
        let goal = &self.problem.goal;
        let mut cut = None;
        for s in samples.iter().skip(1) {
            if !self.is_valid(&s.state) {
                return None;
            }
            if cut.is_none() && self.s.goal.contains(goal, &s.state) {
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
        let reaches_goal = self.s.goal.contains(goal, &end);
        Some(Extension {
            segment,
            end,
            reaches_goal,
        })
    }

    /// Extends `from` towards `target`: the best of
    /// `controls` random controls by the end state's distance to `target`,
    /// then validated.
    pub fn extend(
        &self,
        from: &State,
        target: &[f64; 12],
        controls: usize,
        rng: &mut Rng,
    ) -> Option<Extension> {
        let k = controls.max(1);
        if k == 1 {
            let (d, t) = self.sample_control(rng);
            return self.propagate(from, d, t);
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
            let dist = squared_distance(&self.scaled(&end), target);
            if best.is_none_or(|b| dist < b.0) {
                best = Some((dist, d, t));
            }
        }
        let (_, d, t) = best?;
        self.propagate(from, d, t)
    }
}
