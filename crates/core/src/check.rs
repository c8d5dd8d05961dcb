//! Re-simulating a plan against a problem: gaps, goal error, collisions.
//! Shared by `quadplan-cli check`, the planners' final verification and the
//! bench, so all three judge a plan the same way.

use crate::event::Violations;
use crate::limits::Limited;
use crate::motion::{Certificate, MotionValidator, Unproved, UnprovedInterval};
use crate::plan::{Plan, PlanSample};
use crate::problem::Problem;
use crate::scene::moving::goal_hover_conflict;
use crate::simulator::{SAMPLE_CHUNK, SimError, Simulator};
use crate::state::State;
use crate::termination::Termination;

pub use crate::motion::CHECK_STEP_SECS;
/// Longest distance the centre moves between the samples of
/// [`sample_plan`] (what planners' sampled motion checks and viewers use),
/// m. [`check_plan`] needs no such rule: its certificate covers the time
/// between its samples.
pub const CHECK_STEP_METRES: f64 = 0.05;

/// Relative slack on the actuator limits `[0, max_actuator]` (rounding).
pub const ACTUATOR_TOLERANCE: f64 = 1e-9;

/// Most samples [`sample_plan`] returns; a longer plan is sampled more
/// coarsely (what a viewer shows). [`check_plan`] streams its samples and has
/// no such limit.
pub const MAX_PLAN_SAMPLES: usize = 1_000_000;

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
    /// Sampled states beyond a limit of the problem's `[limits]`.
    pub limit_samples: usize,
    /// Each limited quantity's largest value over the samples, with its
    /// limit (in [`Limited::ALL`](crate::Limited::ALL)'s order; empty
    /// when the problem has no limits).
    pub limit_peaks: Vec<LimitPeak>,
    /// Samples checked.
    pub samples_checked: usize,
    /// Total duration, s.
    pub duration_secs: f64,
    /// The continuous-time verdict between the samples (see
    /// [`motion`](crate::motion)): `certified()` when every interval is
    /// proved free of penetration, inside the bounds and within every
    /// limit.
    pub certificate: Certificate,
}

/// A limited quantity's largest value over a plan's samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitPeak {
    /// The quantity.
    pub quantity: Limited,
    /// Its largest sampled value.
    pub largest: f64,
    /// Its limit.
    pub limit: f64,
}

impl PlanCheck {
    /// Whether every gap is within `tolerance`, the body provably stays out
    /// of every obstacle, inside the bounds and within every limit between
    /// the samples as well as at them, and every actuator is within its
    /// limits.
    pub fn passes(&self, tolerance: f64) -> bool {
        self.violations.max() <= tolerance
            && self.touching_samples == 0
            && self.outside_samples == 0
            && self.limit_samples == 0
            && self.actuator_violations == 0
            && self.certificate.certified()
    }
}

/// Samples every segment from its own start state (times from the plan's
/// start), finely enough for collision checks: every [`CHECK_STEP_SECS`],
/// closer where the centre moves more than [`CHECK_STEP_METRES`] in that
/// time, coarser only where the plan would otherwise exceed
/// [`MAX_PLAN_SAMPLES`].
pub fn sample_plan(
    problem: &Problem,
    simulator: &dyn Simulator,
    plan: &Plan,
) -> Result<(Vec<PlanSample>, Vec<State>), SimError> {
    let total = plan.duration_secs();
    let floor = if total.is_finite() {
        total / MAX_PLAN_SAMPLES as f64
    } else {
        CHECK_STEP_SECS
    };
    let mut samples = Vec::new();
    let mut ends = Vec::with_capacity(plan.segments.len());
    let mut t0 = 0.0;
    for (i, seg) in plan.segments.iter().enumerate() {
        let mut step = CHECK_STEP_SECS.max(floor);
        let mut seg_samples = simulator.sample(&problem.quadrotor, seg, step)?;
        let speed = seg_samples
            .iter()
            .map(|s| s.state.vel_in_body.norm())
            .fold(0.0, f64::max);
        if speed * step > CHECK_STEP_METRES && floor < CHECK_STEP_METRES / speed {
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

/// Re-simulates `plan` against `problem` and certifies it (see
/// [`check_plan_with`]).
pub fn check_plan(
    problem: &Problem,
    simulator: &dyn Simulator,
    plan: &Plan,
) -> Result<PlanCheck, SimError> {
    check_plan_with(problem, simulator, plan, &Termination::never(), &mut |_| {})
}

/// Re-simulates `plan` against `problem`: the gaps, each sample every
/// [`CHECK_STEP_SECS`] (penetration, bounds), the actuator limits, and the
/// continuous-time certificate between the samples. Streams: memory does not
/// grow with the plan's duration; each sample (times from the plan's start)
/// goes to `on_sample` as it is made. Stops early when `termination` fires;
/// the certificate then records it and the check does not pass.
pub fn check_plan_with(
    problem: &Problem,
    simulator: &dyn Simulator,
    plan: &Plan,
    termination: &Termination,
    on_sample: &mut dyn FnMut(&PlanSample),
) -> Result<PlanCheck, SimError> {
    let validator = MotionValidator::new(problem, simulator, 0.0);
    let mut certificate = Certificate::default();
    let mut segment_ends = Vec::with_capacity(plan.segments.len());
    let (mut touching_samples, mut outside_samples, mut samples_checked) = (0, 0, 0);
    let mut limit_samples = 0;
    let mut limit_peaks: Vec<LimitPeak> = problem
        .limits
        .active()
        .map(|(quantity, limit)| LimitPeak {
            quantity,
            largest: 0.0,
            limit,
        })
        .collect();
    let mut t0 = 0.0;
    for (i, seg) in plan.segments.iter().enumerate() {
        if let Some(stop) = termination.stop() {
            certificate.stopped = Some(stop);
            break;
        }
        let mut last = seg.start;
        let cert = validator.certify_with(seg, i, t0, termination, &mut |s| {
            samples_checked += 1;
            touching_samples += usize::from(crate::validity::penetrates_at(
                problem,
                &s.state,
                t0 + s.time_secs,
            ));
            outside_samples += usize::from(!problem.bounds.contains(&s.state.pos_in_world));
            limit_samples += usize::from(!problem.limits.holds(&s.state));
            for peak in &mut limit_peaks {
                peak.largest = crate::math::max_or_nan(peak.largest, peak.quantity.value(&s.state));
            }
            last = s.state;
            let mut s = *s;
            s.time_secs += t0;
            s.segment = i;
            on_sample(&s);
        })?;
        let chunked = seg.duration > CHECK_STEP_SECS * SAMPLE_CHUNK as f64;
        let stopped = cert.stopped.is_some();
        certificate.absorb(cert);
        if stopped {
            break;
        }
        // One integration gives the end state: a segment sampled in pieces
        // may differ from it by the integrator's tolerance.
        segment_ends.push(if chunked {
            simulator.end_state(&problem.quadrotor, seg)?
        } else {
            last
        });
        t0 += seg.duration;
    }
    let moving = problem.scene.moving();
    if !moving.is_empty()
        && certificate.stopped.is_none()
        && segment_ends.len() == plan.segments.len()
        && let Some((obstacle, at)) =
            goal_hover_conflict(&problem.quadrotor, &problem.goal, moving, t0)
    {
        certificate.add_unproved(UnprovedInterval {
            segment: plan.segments.len().saturating_sub(1),
            from_secs: t0,
            to_secs: at,
            why: Unproved::GoalHit { obstacle },
        });
    }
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
    let mut violations = violations(problem, plan, &segment_ends);
    if segment_ends.len() < plan.segments.len() {
        // Cut short: what was not simulated is not known to join.
        violations.goal = f64::INFINITY;
    }
    Ok(PlanCheck {
        violations,
        samples_checked,
        touching_samples,
        actuator_violations,
        outside_samples,
        limit_samples,
        limit_peaks,
        duration_secs: plan.duration_secs(),
        segment_ends,
        certificate,
    })
}
