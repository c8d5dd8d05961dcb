//! What a sampling planner adds to the shared beginning of a run
//! ([`start`](quadplan_core::outcome::start)): the start already in the
//! goal region.

use super::SamplingSettings;
use quadplan_core::outcome::{Ending, already_at_goal};
use quadplan_core::{PlanStatus, Problem, Simulator};

/// Largest gap between start and goal at which a start in the goal region
/// counts as the exact goal state (the default tolerance of the exact-goal
/// planners).
const START_AT_GOAL_TOLERANCE: f64 = 1e-6;

/// [`already_at_goal`] for the sampling planners: the start lies in the
/// goal region.
pub(crate) fn start_in_goal_region(
    problem: &Problem,
    sim: &dyn Simulator,
    planner: &str,
    s: &SamplingSettings,
) -> Option<Ending> {
    let inside = s.goal.contains(&problem.goal, &problem.start);
    already_at_goal(
        problem,
        sim,
        planner,
        s.seed,
        inside,
        "in the goal region",
        // Exact only when the start is the goal state itself.
        if problem.start.max_abs_diff(&problem.goal) <= START_AT_GOAL_TOLERANCE {
            PlanStatus::Solved
        } else {
            PlanStatus::GoalRegion
        },
    )
}
