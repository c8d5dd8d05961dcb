//! Re-simulating a plan against a problem: gaps, goal error, collisions.
//! Shared by `quadplan-cli check`, the planners' final verification and the
//! bench, so all three judge a plan the same way.

use crate::event::Violations;
use crate::plan::{Plan, PlanSample};
use crate::problem::Problem;
use crate::simulator::{SimError, Simulator};
use crate::state::State;

/// Longest time between collision samples, s.
pub const CHECK_STEP_SECS: f64 = 0.005;
/// Longest distance the centre moves between collision samples, m. With the
/// body 2l = 0.3 m wide, a 0.1 m wall crossed at any speed is overlapped by
/// at least 8 samples.
pub const CHECK_STEP_METRES: f64 = 0.05;

/// Relative slack on the actuator limits `[0, max_actuator]` (rounding).
pub const ACTUATOR_TOLERANCE: f64 = 1e-9;

/// What re-simulating a plan found.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanCheck {
    /// Gaps: start, each joint, goal (max norm over the 12 variables).
    pub violations: Violations,
    /// Each segment's simulated end state.
    pub segment_ends: Vec<State>,
    /// Sampled states where the body penetrates an obstacle deeper than
    /// [`CONTACT_TOLERANCE`](crate::validity::CONTACT_TOLERANCE) (the
    /// clearance rule at margin 0: resting contact is allowed).
    pub touching_samples: usize,
    /// Segments whose actuators leave `[0, max_actuator]` (see
    /// [`Quadrotor::actuator_limit`](crate::Quadrotor::actuator_limit)).
    pub actuator_violations: usize,
    /// Sampled states whose position leaves the bounds.
    pub outside_samples: usize,
    /// Samples checked.
    pub samples_checked: usize,
    /// Total duration, s.
    pub duration_secs: f64,
    /// The samples, with times from the plan's start.
    pub samples: Vec<PlanSample>,
}

impl PlanCheck {
    /// Whether every gap is within `tolerance`, no sample penetrates an
    /// obstacle or leaves the bounds, and every actuator is within its limits.
    pub fn passes(&self, tolerance: f64) -> bool {
        self.violations.max() <= tolerance
            && self.touching_samples == 0
            && self.outside_samples == 0
            && self.actuator_violations == 0
    }
}

/// Samples every segment from its own start state (times from the plan's
/// start), finely enough for collision checks.
pub fn sample_plan(
    problem: &Problem,
    simulator: &dyn Simulator,
    plan: &Plan,
) -> Result<(Vec<PlanSample>, Vec<State>), SimError> {
    let mut samples = Vec::new();
    let mut ends = Vec::with_capacity(plan.segments.len());
    let mut t0 = 0.0;
    for (i, seg) in plan.segments.iter().enumerate() {
        let mut step = CHECK_STEP_SECS;
        let mut seg_samples = simulator.sample(&problem.quadrotor, seg, step)?;
        let speed = seg_samples
            .iter()
            .map(|s| s.state.vel_in_body.norm())
            .fold(0.0, f64::max);
        if speed * step > CHECK_STEP_METRES {
            step = CHECK_STEP_METRES / speed;
            seg_samples = simulator.sample(&problem.quadrotor, seg, step)?;
        }
        ends.push(seg_samples.last().map_or(seg.start, |s| s.state));
        samples.extend(seg_samples.into_iter().map(|mut s| {
            s.time_secs += t0;
            s.segment = i;
            s
        }));
        t0 += seg.duration;
    }
    Ok((samples, ends))
}

/// The gaps of a chain of segments whose simulated ends are `ends`.
pub fn violations(problem: &Problem, plan: &Plan, ends: &[State]) -> Violations {
    let Some(first) = plan.segments.first() else {
        return Violations {
            start: 0.0,
            joints: Vec::new(),
            goal: problem.start.max_abs_diff(&problem.goal),
        };
    };
    Violations {
        start: first.start.max_abs_diff(&problem.start),
        joints: ends
            .iter()
            .zip(plan.segments.iter().skip(1))
            .map(|(e, next)| e.max_abs_diff(&next.start))
            .collect(),
        goal: ends
            .last()
            .map_or(f64::INFINITY, |e| e.max_abs_diff(&problem.goal)),
    }
}

/// Re-simulates `plan` against `problem`.
pub fn check_plan(
    problem: &Problem,
    simulator: &dyn Simulator,
    plan: &Plan,
) -> Result<PlanCheck, SimError> {
    let (samples, segment_ends) = sample_plan(problem, simulator, plan)?;
    let touching_samples = samples
        .iter()
        .filter(|s| crate::validity::penetrates(problem, &s.state))
        .count();
    let limit = problem.quadrotor.actuator_limit();
    let slack = ACTUATOR_TOLERANCE * limit;
    let actuator_violations = plan
        .segments
        .iter()
        .filter(|g| {
            g.actuators
                .0
                .iter()
                .any(|&d| !(-slack..=limit + slack).contains(&d))
        })
        .count();
    let outside_samples = samples
        .iter()
        .filter(|s| !problem.bounds.contains(&s.state.pos_in_world))
        .count();
    Ok(PlanCheck {
        violations: violations(problem, plan, &segment_ends),
        samples_checked: samples.len(),
        touching_samples,
        actuator_violations,
        outside_samples,
        duration_secs: plan.duration_secs(),
        segment_ends,
        samples,
    })
}
