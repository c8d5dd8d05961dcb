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
//! **Moving obstacles.** The tree plans in space and time: a node's plan
//! time is the sum of the durations from the root (the tree node's
//! `cost`), every sample of a new segment is checked at its plan time with
//! the moving obstacles where they are then, and a sample in the goal
//! region ends the run only when the hover at the goal stays clear from
//! then on (`goal_hover_conflict`). Waiting is a move: a random control is
//! the hover actuators with probability [`SamplingSettings::wait_bias`];
//! the nearest-node search weighs plan time by
//! [`SamplingSettings::time_weight`] against a target at a random time up
//! to the tree's horizon. Without moving obstacles the run is the untimed
//! one, number for number (module `tree::space`).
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
//! plan, unless the caller's time limit cuts the run short.

pub use crate::tree::{GoalRegion, SamplingSettings};
use crate::tree::{Space, grow_rrt, start_in_goal_region};
use quadplan_core::outcome::{Ending, Started, finished_plan};
use quadplan_core::{Capabilities, EventSink, Plan, PlannerError, Problem, Simulator, Termination};
use quadplan_core::{CrossCheck, TablePlanner};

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

impl TablePlanner for Rrt {
    type Settings = SamplingSettings;

    const NAME: &'static str = "rrt";

    const DESCRIPTION: &'static str = "Kinodynamic RRT in the style of OMPL's control::RRT: sample a state (with a goal bias), take the nearest tree node by the weighted state distance, propagate a random actuator vector around hover for a random duration, keep it when the body stays clear and in bounds; stop when a node reaches the goal region (position radius, velocity and attitude tolerances). Plans join exactly; their goal error is what the region allows.";

    const CAPABILITIES: Capabilities = Capabilities {
        approximate_solutions: true,
        ..Capabilities::NONE
    };

    fn cross_check(s: &SamplingSettings) -> Vec<CrossCheck> {
        s.cross_check()
    }

    fn at_goal(
        &self,
        problem: &Problem,
        sim: &dyn Simulator,
        s: &SamplingSettings,
    ) -> Option<Ending> {
        start_in_goal_region(problem, sim, Self::NAME, s)
    }

    /// Runs with settings until a node reaches the goal region, the tree
    /// is full or `stop` fires.
    fn solve_with(
        &self,
        problem: &Problem,
        sim: &dyn Simulator,
        s: &SamplingSettings,
        started: Started,
        stop: &Termination,
        events: &mut dyn EventSink,
    ) -> Result<Ending, PlannerError> {
        let t_start = started.t_start;
        let space = Space::new(problem, sim, s, started.hover);
        let r = grow_rrt(&space, 0, stop, t_start, events);
        let total = t_start.elapsed().as_secs_f64();
        let plan = (!r.segments.is_empty())
            // A region plan is not within tolerance of the goal state.
            .then(|| finished_plan(problem, sim, r.segments, Self::NAME, s.seed, false, stop));
        let summary = format!(
            " in {total:.3} s after {} iterations, tree of {} nodes{}",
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
        Ok(Ending {
            status: r.status,
            plan,
            reason: None,
            summary,
            timings: vec![("nearest", r.nearest_secs), ("total", total)],
            counts: Vec::new(),
            exploration: Some(r.tail),
        })
    }
}

/// Tests of the pieces; the planner is tested end to end in
/// `tests/sampling.rs`.
#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::State;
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
