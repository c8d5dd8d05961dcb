//! Kinodynamic RRT (registry name `rrt`) in the style of OMPL's
//! `control::RRT`, and the settings of every sampling planner
//! ([`SamplingSettings`]); the tree machinery it shares with
//! [`sst`](crate::sst) and [`rrt+sqp`](crate::rrt_sqp) is in
//! module `tree`.
//!
//! Each iteration samples a state in the state space (positions uniform in
//! the workspace bounds, attitude, velocity and body rate uniform within
//! [`SamplingSettings::sample_tilt`], [`SamplingSettings::sample_speed`],
//! [`SamplingSettings::sample_rate`]; the goal itself with probability
//! [`SamplingSettings::goal_bias`]), finds the nearest tree node by a
//! weighted state distance (position 1 per m, attitude and velocity 1,
//! body rate 0.3 by default; see [`SamplingSettings::attitude_weight`] for
//! why not the weights of [`global`](crate::global)'s metric), and
//! propagates it with a random actuator vector around hover (collective,
//! roll, pitch and yaw changes, see [`SamplingSettings::actuator_variation`])
//! held for a random duration; towards the goal, the best of
//! [`SamplingSettings::goal_controls`] random controls. The new segment is
//! kept when every sample along it, sampled exactly as
//! [`check_plan`](quadplan_core::check::check_plan) samples it, keeps the
//! body clear of obstacles (by [`SamplingSettings::clearance_margin`]),
//! inside the bounds and below [`SamplingSettings::max_tilt`]. The run stops
//! when a sample along a new segment lies in the goal region (the segment is
//! cut there).
//!
//! **Nearest nodes.** A k-d tree over the scaled states, rebuilt as the
//! tree grows ([`kdtree`](crate::kdtree)), searched with at most
//! [`SamplingSettings::nearest_checks`] distance evaluations. Measured on
//! `clear.toml` (10 s runs, test profile): a linear scan took 84% of the run
//! at 40 000 nodes; an exact k-d tree search, which in 12 dimensions and for
//! a random target far from every node visits most of them, still 78%; the
//! bounded search 15%, with 2.5 × the iterations.
//!
//! **Measured** (release, one thread, 5 seeds, 10 s limit, default
//! parameters): the goal region of `wall.toml` reached on 3 seeds (0.47,
//! 1.1, 2.8 s), of `clear.toml` (which climbs 2 m) on 1 (4.1 s).
//!
//! **Exact joins.** A node's state is the last sample of its segment's
//! simulation from its parent's state, the very state `check_plan`
//! computes, so a plan's joint gaps are exactly 0 and its start gap is 0.
//! Its goal error is whatever the goal region allows; the plan's metrics
//! carry it (`goal_gap`, max norm over the 12 variables).
//!
//! **Determinism.** The run is single-threaded and every random number comes
//! from one stream seeded by `seed`: the same seed gives the same tree and
//! plan, unless the time limit cuts the run short.

use crate::outcome::finished_plan;
use crate::tree::{Space, attaching, finish, grow_rrt, prepare, start_in_goal_region};
use quadplan_core::{
    CancelToken, Capabilities, EventSink, ParamDescriptor, ParamValues, Plan, PlanOutcome, Planner,
    PlannerError, Problem, Simulator, State, Termination,
};
use std::time::Instant;

/// The goal region: a ball of positions, a ball of body velocities and a
/// box of attitudes around the goal state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalRegion {
    /// Largest distance of the position from the goal's, m (default: `0.5`).
    pub radius: f64,
    /// Largest Euclidean difference of the body velocity from the goal's,
    /// m/s (default: `1.0`).
    pub velocity_tolerance: f64,
    /// Largest difference of roll, pitch and yaw each from the goal's, rad
    /// (default: `0.5`).
    pub attitude_tolerance: f64,
}

impl GoalRegion {
    /// Whether `s` lies in the region around `goal`.
    pub fn contains(&self, goal: &State, s: &State) -> bool {
        (s.pos_in_world - goal.pos_in_world).norm() <= self.radius
            && (s.vel_in_body - goal.vel_in_body).norm() <= self.velocity_tolerance
            && (s.rotation - goal.rotation).amax() <= self.attitude_tolerance
    }
}

/// Settings shared by the sampling planners: the run, the goal region, the
/// state sampler and the propagation. One field per parameter, same name.
#[derive(Clone, Debug, PartialEq)]
pub struct SamplingSettings {
    /// Seed of the random stream (default: `0`).
    pub seed: u64,
    /// Wall-clock limit of the run, s (default: `10`).
    pub time_limit: f64,
    /// The goal region (parameters `goal_radius`, `goal_velocity_tolerance`,
    /// `goal_attitude_tolerance`).
    pub goal: GoalRegion,
    /// Probability of sampling the goal state itself (default: `0.05`).
    pub goal_bias: f64,
    /// Shortest propagation, s (default: `0.1`).
    pub min_duration: f64,
    /// Longest propagation, s (default: `0.5`).
    pub max_duration: f64,
    /// Collective variation: all four rotors get hover × (1 + c), c uniform
    /// in ± this (default: `0.05`). Collective, roll, pitch and yaw changes
    /// are mixed as `d = hover × (1 + c + (−p + y, −r − y, p + y, r − y))`.
    pub actuator_variation: f64,
    /// Roll and pitch variation: the opposite rotors of each axis get
    /// ∓ hover × r, r uniform in ± this (default: `0.02`).
    pub tilt_variation: f64,
    /// Yaw variation: rotors 1, 3 get + hover × y and 2, 4 get − hover × y,
    /// y uniform in ± this (default: `0.0005`; with the default model the
    /// yaw torque coefficient `k2` is about 7 × the roll lever `l·k1`, and
    /// larger values spin the tree's states in yaw).
    pub yaw_variation: f64,
    /// Random controls tried per extension; the one ending nearest the
    /// sampled state is kept (OMPL's `SimpleDirectedControlSampler`)
    /// (default: `1`).
    pub controls_per_extension: usize,
    /// Random controls tried when the sampled state is the goal (goal
    /// bias); the one ending nearest the goal is kept (default: `10`).
    pub goal_controls: usize,
    /// Clearance kept from obstacles at every sample, m (default: `0.05`).
    pub clearance_margin: f64,
    /// States with |roll| or |pitch| above this are invalid, rad
    /// (default: `0.8`).
    pub max_tilt: f64,
    /// Sampled roll and pitch are uniform in ± this, and yaw in the start's
    /// and goal's yaw range widened by it, rad (default: `0.3`).
    pub sample_tilt: f64,
    /// Sampled body velocity components are uniform in ± this, m/s
    /// (default: `1.5`).
    pub sample_speed: f64,
    /// Sampled body rate components are uniform in ± this, rad/s
    /// (default: `1.0`).
    pub sample_rate: f64,
    /// Weight of attitude in the state distance, per rad (position: 1 per
    /// m) (default: `1.0`). The metric of [`global`](crate::global)
    /// ([`METRIC_WEIGHTS`](crate::global::METRIC_WEIGHTS): 0.3, 0.3, 0.1) suits a local search that closes
    /// velocity and attitude gaps itself; a tree must reach the goal region
    /// in every variable. With those weights the node of `rrt` nearest the
    /// goal of `clear.toml` after 10 s was 1.2–3.5 off in the weighted
    /// distance on the seeds tried, with these 0.4–0.9.
    pub attitude_weight: f64,
    /// Weight of body velocity in the state distance, per m/s (default:
    /// `1.0`).
    pub velocity_weight: f64,
    /// Weight of body rate in the state distance, per rad/s (default:
    /// `0.3`).
    pub rate_weight: f64,
    /// Distance evaluations of one nearest-node search at most; `0` for an
    /// exact search (default: `256`). See module `nn`.
    pub nearest_checks: usize,
    /// Most tree nodes; the run ends at this size (default: `1000000`).
    pub max_nodes: usize,
    /// A `Progress` event every this many iterations (default: `2000`).
    pub progress_every: usize,
}

impl Default for SamplingSettings {
    fn default() -> Self {
        Self::from_params(&ParamValues::default())
    }
}

impl SamplingSettings {
    /// The parameter descriptors.
    pub fn parameters() -> Vec<ParamDescriptor> {
        use ParamDescriptor as P;
        vec![
            P::integer(
                "seed",
                "Seed of the random stream; the same seed gives the same tree and plan.",
                0,
                0,
                u64::from(u32::MAX),
            ),
            P::real(
                "time_limit",
                "Wall-clock limit of the run.",
                "s",
                10.0,
                0.001,
                1e6,
            ),
            P::real(
                "goal_radius",
                "Goal region: largest distance of the position from the goal's.",
                "m",
                0.5,
                1e-6,
                100.0,
            ),
            P::real(
                "goal_velocity_tolerance",
                "Goal region: largest difference of the body velocity from the goal's (Euclidean).",
                "m/s",
                1.0,
                1e-6,
                100.0,
            ),
            P::real(
                "goal_attitude_tolerance",
                "Goal region: largest difference of roll, pitch and yaw each from the goal's.",
                "rad",
                0.5,
                1e-6,
                10.0,
            ),
            P::real(
                "goal_bias",
                "Probability of sampling the goal state instead of a random state.",
                "",
                0.05,
                0.0,
                1.0,
            ),
            P::real(
                "min_duration",
                "Shortest random propagation.",
                "s",
                0.1,
                0.001,
                10.0,
            ),
            P::real(
                "max_duration",
                "Longest random propagation.",
                "s",
                0.5,
                0.001,
                10.0,
            ),
            P::real(
                "actuator_variation",
                "Collective variation: all rotors get hover × (1 + c), c uniform in ± this.",
                "",
                0.05,
                0.0,
                1.0,
            ),
            P::real(
                "tilt_variation",
                "Roll and pitch variation: opposite rotors of each axis differ by 2 × hover × r, r uniform in ± this.",
                "",
                0.02,
                0.0,
                1.0,
            ),
            P::real(
                "yaw_variation",
                "Yaw variation: rotors 1 and 3 get + hover × y, 2 and 4 get − hover × y, y uniform in ± this.",
                "",
                0.0005,
                0.0,
                1.0,
            ),
            P::integer(
                "controls_per_extension",
                "Random controls tried per extension; the one ending nearest the sampled state is kept.",
                1,
                1,
                100,
            ),
            P::integer(
                "goal_controls",
                "Random controls tried when the sampled state is the goal; the one ending nearest the goal is kept.",
                10,
                1,
                1000,
            ),
            P::real(
                "clearance_margin",
                "Clearance kept from obstacles at every sample along a segment.",
                "m",
                0.05,
                0.0,
                1.0,
            ),
            P::real(
                "max_tilt",
                "States with |roll| or |pitch| above this are invalid.",
                "rad",
                0.8,
                0.01,
                1.5,
            ),
            P::real(
                "sample_tilt",
                "Sampled roll and pitch are uniform in ± this; yaw in the start's and goal's range widened by it.",
                "rad",
                0.3,
                0.0,
                1.5,
            ),
            P::real(
                "sample_speed",
                "Sampled body velocity components are uniform in ± this.",
                "m/s",
                1.5,
                0.0,
                100.0,
            ),
            P::real(
                "sample_rate",
                "Sampled body rate components are uniform in ± this.",
                "rad/s",
                1.0,
                0.0,
                100.0,
            ),
            P::real(
                "attitude_weight",
                "Weight of attitude in the state distance (position: 1 per m).",
                "1/rad",
                1.0,
                0.0,
                100.0,
            ),
            P::real(
                "velocity_weight",
                "Weight of body velocity in the state distance (position: 1 per m).",
                "s/m",
                1.0,
                0.0,
                100.0,
            ),
            P::real(
                "rate_weight",
                "Weight of body rate in the state distance (position: 1 per m).",
                "s/rad",
                0.3,
                0.0,
                100.0,
            ),
            P::integer(
                "nearest_checks",
                "Distance evaluations of one nearest-node search at most (approximate beyond); 0 for an exact search.",
                256,
                0,
                100_000_000,
            ),
            P::integer(
                "max_nodes",
                "Most tree nodes; the run ends at this size.",
                1_000_000,
                2,
                100_000_000,
            ),
            P::integer(
                "progress_every",
                "A progress event every this many iterations.",
                2000,
                1,
                100_000_000,
            ),
        ]
    }

    /// Settings from (validated) values; missing ones take defaults.
    pub fn from_params(v: &ParamValues) -> Self {
        let d = Self::parameters();
        let g = |n: &str| v.get(&d, n);
        Self {
            seed: g("seed") as u64,
            time_limit: g("time_limit"),
            goal: GoalRegion {
                radius: g("goal_radius"),
                velocity_tolerance: g("goal_velocity_tolerance"),
                attitude_tolerance: g("goal_attitude_tolerance"),
            },
            goal_bias: g("goal_bias"),
            min_duration: g("min_duration"),
            max_duration: g("max_duration"),
            actuator_variation: g("actuator_variation"),
            tilt_variation: g("tilt_variation"),
            yaw_variation: g("yaw_variation"),
            controls_per_extension: g("controls_per_extension") as usize,
            goal_controls: g("goal_controls") as usize,
            clearance_margin: g("clearance_margin"),
            max_tilt: g("max_tilt"),
            sample_tilt: g("sample_tilt"),
            sample_speed: g("sample_speed"),
            sample_rate: g("sample_rate"),
            attitude_weight: g("attitude_weight"),
            velocity_weight: g("velocity_weight"),
            rate_weight: g("rate_weight"),
            nearest_checks: g("nearest_checks") as usize,
            max_nodes: g("max_nodes") as usize,
            progress_every: g("progress_every") as usize,
        }
    }

    /// The budget of a nearest-node search (`usize::MAX`: exact).
    pub fn nearest_budget(&self) -> usize {
        if self.nearest_checks == 0 {
            usize::MAX
        } else {
            self.nearest_checks
        }
    }

    /// Checks that go beyond each parameter's range (e.g. `min_duration ≤
    /// max_duration`), every error at once.
    pub fn cross_check(&self) -> Vec<quadplan_core::ParamError> {
        let mut errors = Vec::new();
        if self.min_duration > self.max_duration {
            errors.push(quadplan_core::ParamError {
                name: "min_duration".into(),
                message: format!(
                    "min_duration = {} is above max_duration = {}",
                    self.min_duration, self.max_duration
                ),
            });
        }
        errors
    }
}

/// Validates `params` against `descriptors` and the cross-checks of the
/// sampling settings, returning every error at once.
pub(crate) fn validate_params(
    params: &ParamValues,
    descriptors: &[ParamDescriptor],
) -> Result<(), PlannerError> {
    let mut errors = params.validate(descriptors).err().unwrap_or_default();
    let cross = SamplingSettings::from_params(params).cross_check();
    // A cross-check on a value that is already wrong would repeat it.
    let wrong = ["min_duration", "max_duration"];
    if !errors.iter().any(|e| wrong.contains(&e.name.as_str())) {
        errors.extend(cross);
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(PlannerError::Params(errors))
    }
}

/// How far a plan's end is from the goal, by the goal region's measures.
pub(crate) fn miss(problem: &Problem, plan: &Plan) -> String {
    let Some(end) = plan.samples.last().map(|s| s.state) else {
        return "not simulated".into();
    };
    let g = &problem.goal;
    format!(
        "position {:.3} m, velocity {:.3} m/s, attitude {:.3} rad away (roll {:.3}, pitch {:.3}, yaw {:.3}; rate {:.3} rad/s)",
        (end.pos_in_world - g.pos_in_world).norm(),
        (end.vel_in_body - g.vel_in_body).norm(),
        (end.rotation - g.rotation).amax(),
        end.rotation.x - g.rotation.x,
        end.rotation.y - g.rotation.y,
        end.rotation.z - g.rotation.z,
        (end.ang_vel_in_body - g.ang_vel_in_body).norm(),
    )
}

/// Kinodynamic RRT (registry name `rrt`); see the [module docs](self).
#[derive(Clone, Copy, Debug, Default)]
pub struct Rrt;

impl Rrt {
    /// Runs with settings.
    pub fn solve_with(
        &self,
        problem: &Problem,
        sim: &dyn Simulator,
        s: &SamplingSettings,
        cancel: &CancelToken,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError> {
        let t_start = Instant::now();
        let at_goal =
            |ev: &mut dyn EventSink| start_in_goal_region(problem, sim, self.name(), s, ev);
        let hover = match prepare(problem, sim, t_start, events, at_goal)? {
            Ok(h) => h,
            Err(done) => return Ok(done),
        };
        let space = Space::new(problem, sim, s, hover);
        let stop = Termination::with_time_limit(cancel.clone(), s.time_limit);
        let r = grow_rrt(&space, 0, &stop, t_start, events);
        let total = t_start.elapsed().as_secs_f64();
        let plan = (!r.segments.is_empty())
            // A region plan is not within tolerance of the goal state.
            .then(|| finished_plan(problem, sim, r.segments, self.name(), s.seed, false, &stop));
        let description = format!(
            "finished: {:?} in {total:.3} s after {} iterations, tree of {} nodes{}",
            r.status,
            r.iterations,
            r.nodes,
            plan.as_ref().map_or(String::new(), |p| format!(
                "; plan of {} segments, {:.3} s, goal error {:.3e}{}",
                p.segments.len(),
                p.duration_secs(),
                p.metrics.goal_gap.unwrap_or(f64::NAN),
                if r.reached {
                    String::new()
                } else {
                    format!(
                        " (nearest node to the goal, outside the goal region: {})",
                        miss(problem, p)
                    )
                }
            )),
        );
        Ok(finish(
            &mut attaching(events, r.tail),
            t_start,
            r.status,
            plan,
            description,
            &[("nearest", r.nearest_secs), ("total", total)],
        ))
    }
}

impl Planner for Rrt {
    fn name(&self) -> &str {
        "rrt"
    }

    fn description(&self) -> &str {
        "Kinodynamic RRT in the style of OMPL's control::RRT: sample a state (with a goal bias), take the nearest tree node by the weighted state distance, propagate a random actuator vector around hover for a random duration, keep it when the body stays clear and in bounds; stop when a node reaches the goal region (position radius, velocity and attitude tolerances). Plans join exactly; their goal error is what the region allows."
    }

    fn parameters(&self) -> Vec<ParamDescriptor> {
        SamplingSettings::parameters()
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            exact_goal: false,
            approximate_solutions: true,
            optimizing: false,
            multithreaded: false,
        }
    }

    fn solve(
        &self,
        problem: &Problem,
        simulator: &dyn Simulator,
        params: &ParamValues,
        cancel: &CancelToken,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError> {
        validate_params(params, &self.parameters())?;
        let s = SamplingSettings::from_params(params);
        self.solve_with(problem, simulator, &s, cancel, events)
    }
}

/// Tests of the pieces; the planner is tested end to end in
/// `tests/sampling.rs`.
#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::math::Vec3;

    #[test]
    fn goal_region_checks_position_velocity_and_attitude() {
        let region = GoalRegion {
            radius: 0.3,
            velocity_tolerance: 0.5,
            attitude_tolerance: 0.3,
        };
        let goal = State::at_rest(Vec3::new(1.0, 1.0, 1.0));
        let mut x = State::at_rest(Vec3::new(1.2, 1.0, 1.1));
        assert!(region.contains(&goal, &x));
        x.vel_in_body = Vec3::new(0.4, 0.35, 0.0);
        assert!(!region.contains(&goal, &x));
        x.vel_in_body = Vec3::zeros();
        x.rotation.z = 0.35;
        assert!(!region.contains(&goal, &x));
    }
}
