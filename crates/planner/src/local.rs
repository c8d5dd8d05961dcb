//! Local search: SQP on the multiple-shooting formulation of a candidate.
//!
//! Variables: every segment's start state `x0` (12), actuators `d` (4) and
//! duration `t` (1). Constraints: the first start equals the problem's
//! start; each segment's end `Φ(t, x0, d)` equals the next start; the last
//! end equals the goal (12 equations each); bounds on actuators, durations,
//! attitude and positions; and clearance `≥ margin` at sample points along
//! every segment (obstacles and the workspace bounds). Objective: `½ Σ t²`.
//!
//! Each iteration linearises the gaps with the simulator's exact
//! sensitivities and the clearances with the scene's distance and normal
//! (`∂clearance/∂z = nᵀ ∂p/∂z`), and solves one sparse QP:
//!
//! ```text
//! min  ½ Δᵀ(λI + w·E_t)Δ + w·tᵀΔt + ρ_e Σ(e⁺ + e⁻) + ρ_c Σ σ
//! s.t. J Δ + e⁺ − e⁻ = −c            (elastic gaps: always feasible)
//!      clearance + nᵀSΔ + σ ≥ margin (soft clearance)
//!      lo ≤ Δ ≤ hi                   (variable bounds ∩ trust region)
//!      e⁺, e⁻, σ ≥ 0
//! ```
//!
//! **Rows that see a passage.** A clearance row linearises the distance to
//! the nearest obstacle only, so a step can carry a sample in a window
//! into a side of its frame that the row does not see, and the search then
//! sits in a minimum of the penalty inside the wall. So each sample nearer
//! an obstacle than 0.3 m also gets up to three *witness* rows
//! (`eval::WITNESSES`): the clearance probed from six points around the
//! centre (along each axis, inside the free ball), linearised back to the
//! sample, one per face that differs from the nearest's. Distance to a
//! convex obstacle is convex, so each is a lower bound of that obstacle's
//! clearance. A witness below the nearest's clearance or below what the
//! sample needs is left out, so every witness row holds at zero step (the
//! merit knows only the nearest) and only keeps the step from its
//! obstacle. And every segment gets twice the
//! samples while some segment's centre moves farther between two samples
//! than the body's inscribed radius plus the margin: between two clear
//! samples the centre then stays half that from every obstacle, so no
//! step flies it through a wall between samples. Neither applies where the
//! scene has moving obstacles: there the QPs couple the segments and go to
//! Clarabel, whose cost grows with every row, and the waits, not the rows,
//! get a plan past what moves.
//!
//! The QP is solved on its structure first (`kkt`): each segment's
//! variables enter only the gaps before and after it and its own rows, so
//! with the gaps and a working set of active rows held as equalities the
//! system `R H⁻¹ Rᵀ` is block tridiagonal and a block Cholesky solves it in
//! time linear in the segments; an active-set loop over the clearance rows
//! and bounds finds the working set. Its step is taken only when it meets
//! the whole QP's optimality conditions with zero slack (every row
//! feasible, multipliers of the right sign and below their penalty);
//! otherwise (slack needed, dependent or ill-conditioned rows) Clarabel
//! solves the QP above.
//!
//! The step is accepted by backtracking on the exact-penalty merit
//! `w·½Σt² + ρ(‖c‖₁ + Σ max(0, margin − clearance))`; the trust region
//! grows after full steps and shrinks when no step is accepted. The time
//! term `w` acts while the largest gap is above [`LocalSettings::polish_below`];
//! below it `w = 0` and the steps are minimum-norm Gauss–Newton steps,
//! which close the gaps quadratically.
//!
//! **Splitting rule.** Long segments make the gaps hard to close: the
//! open-loop dynamics are unstable and sensitivities grow fast with the
//! duration. Before the first iteration, and after every accepted step, a
//! segment is split in two (at its simulated midpoint, so the chain stays
//! exactly joined) when its duration exceeds
//! [`LocalSettings::max_segment_duration`] or its largest sensitivity
//! `max |∂Φ/∂x0|` exceeds [`LocalSettings::max_sensitivity`], up to
//! [`LocalSettings::max_segments`] segments.

use quadplan_core::event::Violations;
use quadplan_core::table_planner::{CrossCheck, at_most};
use quadplan_core::{Plan, Problem, Segment, Simulator, Termination};

mod dense;
mod eval;
mod hessian;
mod ipm;
mod kkt;
mod qp;
mod search;
mod split;

pub use qp::QpSolves;
pub use search::{REFINE_TIME_ITERATIONS, SearchFrom, local_search_observed};

quadplan_core::settings_table! {
    /// Settings of the local search, one field per parameter: a table
    /// nested (without a prefix) in the settings of both planners that run
    /// it, [`GlobalLocalSettings`](crate::GlobalLocalSettings) and
    /// [`RrtSqpSettings`](crate::RrtSqpSettings), so each parameter has the
    /// same name, default and range in both. The clearance margin is the
    /// planner's (an argument of [`local_search`]), and so is the time: the
    /// search stops when the caller's [`Termination`] fires.
    #[derive(Clone, Debug, PartialEq)]
    pub struct LocalSettings {
        pub tolerance: f64 {
            default: 1e-6, range: [1e-12, 1.0],
            about: "Largest allowed gap at start, joints and goal (max over the 12 state variables).",
        },
        pub max_iterations: usize {
            name: sqp_max_iterations, default: 60, range: [1, 10_000],
            about: "SQP iterations of one local search at most.",
        },
        pub max_segment_duration: f64 {
            default: 0.4, range: [0.01, 10.0], unit: "s",
            about: "Segments longer than this are split in the local search.",
        },
        pub duration_weight: f64 {
            default: 20.0, range: [0.0, 1e3],
            about: "Weight of the time objective ½Σt² in the local search.",
        },
        pub moving_duration_weight: f64 {
            default: 2.0, range: [0.0, 1e3],
            about: "Weight of the time objective ½Σt² in the local search where the scene has moving obstacles (lower, so the waits a candidate was given hold while the plan is found; improve shortens the flight after).",
        },
        pub polish_below: f64 {
            default: 0.05, range: [0.0, 1.0],
            about: "Below this largest gap the local search drops the time term (Gauss–Newton steps).",
        },
        pub max_sensitivity: f64 {
            default: 50.0, range: [1.0, 1e12],
            about: "Segments whose largest sensitivity max |∂Φ/∂x0| exceeds this are split in the local search.",
        },
        pub max_segments: usize {
            default: 80, range: [1, 100_000],
            about: "The local search splits no further than this many segments.",
        },
        pub min_duration: f64 {
            name: sqp_min_duration, default: 0.01, range: [1e-4, 10.0], unit: "s",
            about: "Shortest segment duration in the local search (a segment is split only when longer than twice this).",
        },
        pub max_duration: f64 {
            name: sqp_max_duration, default: 1.0, range: [1e-3, 100.0], unit: "s",
            about: "Longest segment duration in the local search's steps.",
        },
        /// Widened to the start's and goal's own tilt where they exceed it.
        pub max_tilt: f64 {
            name: sqp_max_tilt, default: 1.2, range: [0.01, 1.5], unit: "rad",
            about: "Largest |roll| and |pitch| of the segment starts in the local search.",
        },
        pub activation_distance: f64 {
            default: 1.0, range: [0.0, 100.0], unit: "m",
            about: "Clearance samples nearer an obstacle than this get a linearised constraint in the local search.",
        },
        pub quasi_newton: bool {
            default: false,
            about: "The local search's QP Hessian learns the dynamics' curvature (partitioned damped BFGS): shorter flights, more iterations. Improvement (global-local's improve) always uses it.",
        },
        pub samples_per_segment: usize {
            default: 6, range: [1, 48],
            about: "Clearance samples per segment of the local search at first (doubled, up to 48, when the certified check fails).",
        },
    }
}

impl LocalSettings {
    /// The time objective's weight for `problem`: `duration_weight`, or
    /// `moving_duration_weight` where its scene has moving obstacles.
    pub(crate) fn time_weight(&self, problem: &Problem) -> f64 {
        if problem.scene.moving().is_empty() {
            self.duration_weight
        } else {
            self.moving_duration_weight
        }
    }

    /// Checks that go beyond each parameter's range
    /// (`sqp_min_duration ≤ sqp_max_duration`), every failed one.
    pub(crate) fn cross_check(&self) -> Vec<CrossCheck> {
        at_most(
            ("sqp_min_duration", self.min_duration),
            ("sqp_max_duration", self.max_duration),
        )
        .into_iter()
        .collect()
    }
}

/// How a local search ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LocalStatus {
    /// Gaps within tolerance and the plan passes the fine collision check.
    Converged,
    /// Iteration limit reached.
    IterationLimit,
    /// The deadline passed.
    TimeLimit,
    /// Cancelled.
    Cancelled,
    /// No step could be accepted (trust region collapsed) or the QP failed.
    Stalled,
    /// A simulation failed (diverged).
    SimulationFailed,
}

/// What a local search returns.
#[derive(Clone, Debug)]
pub struct LocalResult {
    /// The final segments.
    pub segments: Vec<Segment>,
    /// Their gaps.
    pub violations: Violations,
    /// SQP iterations done.
    pub iterations: usize,
    /// How it ended.
    pub status: LocalStatus,
    /// Smallest clearance at the sample points, m.
    pub min_clearance: f64,
    /// Time spent simulating with sensitivities, s.
    pub sensitivity_secs: f64,
    /// Time spent in QP solves, s.
    pub qp_secs: f64,
    /// How many QPs each solver solved.
    pub qp_solves: QpSolves,
}

pub use quadplan_core::validity::clearance;

/// The largest |roll| and |pitch| a planner allows: `max_tilt`, or the
/// start's or goal's own tilt where larger (a start almost upside down must
/// be allowed as it is). Shared by the local search and the sampling
/// planners.
pub(crate) fn tilt_limits(problem: &Problem, max_tilt: f64) -> [f64; 2] {
    let (a, b) = (problem.start.rotation, problem.goal.rotation);
    [
        max_tilt.max(a.x.abs()).max(b.x.abs()),
        max_tilt.max(a.y.abs()).max(b.y.abs()),
    ]
}

/// One SQP iterate, as [`local_search_observed`] reports it.
#[derive(Clone, Copy, Debug)]
pub struct SqpIterate<'a> {
    /// SQP iterations done before this iterate (0: the candidate as given,
    /// after splitting).
    pub iteration: usize,
    /// The iterate's segments.
    pub segments: &'a [Segment],
    /// Its largest gap (max norm), the start, joint and goal gaps being in
    /// [`Self::violations`].
    pub largest_gap: f64,
    /// Its gaps.
    pub violations: &'a Violations,
    /// Smallest clearance at the sample points, m.
    pub min_clearance: f64,
    /// The trust-region radius the next step is solved with.
    pub trust_radius: f64,
}

impl LocalResult {
    /// The `local_search` step event of this result; `round` (from 1)
    /// names the local search in the description.
    pub fn event(&self, elapsed_secs: f64, round: usize) -> quadplan_core::StepEvent {
        let plan = Plan::from_segments(self.segments.clone());
        let mut e = quadplan_core::StepEvent::note(
            quadplan_core::StepKind::LocalSearch,
            elapsed_secs,
            format!(
                "round {round}: local search {:?} after {} SQP iterations; largest gap {:.3e}, {} segments, min clearance {:.3} m",
                self.status,
                self.iterations,
                self.violations.max(),
                self.segments.len(),
                self.min_clearance
            ),
        );
        e.iterations = Some(self.iterations);
        e.violations = Some(self.violations.clone());
        e.plan_duration_secs = Some(plan.duration_secs());
        e.within_tolerance = self.status == LocalStatus::Converged;
        e.plan = Some(plan);
        e.min_clearance_m = Some(self.min_clearance);
        e
    }
}

/// The `sqp_iteration` step event of an iterate; `round` (from 1) names the
/// local search in the description, `tolerance` decides `within_tolerance`.
pub fn sqp_iteration_event(
    it: &SqpIterate<'_>,
    elapsed_secs: f64,
    round: usize,
    tolerance: f64,
) -> quadplan_core::StepEvent {
    let plan = Plan::from_segments(it.segments.to_vec());
    let mut e = quadplan_core::StepEvent::note(
        quadplan_core::StepKind::SqpIteration,
        elapsed_secs,
        format!(
            "round {round}: SQP iteration {}: largest gap {:.3e}, min clearance {:.3} m, {} segments, {:.3} s, trust radius {:.3}",
            it.iteration,
            it.largest_gap,
            it.min_clearance,
            it.segments.len(),
            plan.duration_secs(),
            it.trust_radius
        ),
    );
    e.iterations = Some(it.iteration);
    e.violations = Some(it.violations.clone());
    e.plan_duration_secs = Some(plan.duration_secs());
    e.within_tolerance =
        it.largest_gap <= tolerance && quadplan_core::validity::is_clear(it.min_clearance);
    e.min_clearance_m = Some(it.min_clearance);
    e.trust_radius = Some(it.trust_radius);
    e.plan = Some(plan);
    e
}

/// Runs the local search from `segments` (a chain from near the start to
/// near the goal), keeping `clearance_margin` from obstacles and the bounds
/// (ramped down near the start and goal by the
/// [clearance rule](quadplan_core::validity)), until it converges, a limit
/// of `s` is reached or `stop` fires.
pub fn local_search(
    problem: &Problem,
    sim: &dyn Simulator,
    segments: Vec<Segment>,
    s: &LocalSettings,
    clearance_margin: f64,
    stop: &Termination,
) -> LocalResult {
    local_search_observed(
        problem,
        sim,
        segments,
        s,
        clearance_margin,
        stop,
        SearchFrom::Candidate,
        &mut |_| {},
    )
}

#[cfg(test)]
mod tests {
    use super::eval::{evaluate, segment_sensitivities};
    use super::*;
    use quadplan_core::{Actuators, Sensitivities, State};
    use quadplan_sim::Rk45Simulator;
    use std::path::Path;

    #[test]
    fn chained_sample_sensitivities_match_integration_from_the_start() {
        let problem = Problem::from_toml_str(
            "[start]\nposition = [0.0, 0.0, 0.5]\n[goal]\nposition = [2.0, 0.0, 0.5]\n\
             [scene]\nboxes = [ { min = [-1.0, -1.0, -0.2], max = [3.0, 1.0, 0.0] } ]\n",
            Path::new("chain.toml"),
        )
        .expect("a valid problem");
        let sim = Rk45Simulator::default();
        let quad = problem.quadrotor;
        let hover = quad.hover_actuator();
        let g = Segment {
            start: State::from_array([
                0.1, 0.2, 0.5, 0.05, -0.1, 0.3, 0.5, -0.2, 0.1, 0.4, -0.3, 0.2,
            ]),
            actuators: Actuators([hover * 1.02, hover * 0.99, hover * 1.01, hover * 0.98]),
            duration: 0.35,
        };
        let m = 6;
        let rule = quadplan_core::ValidityRule::new(&problem, 0.05);
        let e = evaluate(&problem, &rule, &sim, &g, 0.0, m, 1.0).expect("simulates");
        let (end, inner) = segment_sensitivities(&sim, &quad, &g, &e).expect("simulates");
        let (_, direct_end) = sim
            .end_state_with_sensitivities(&quad, &g)
            .expect("simulates");
        let close = |a: &Sensitivities, b: &Sensitivities, what: &str| {
            let pairs = a
                .wrt_start
                .iter()
                .flatten()
                .zip(b.wrt_start.iter().flatten())
                .chain(
                    a.wrt_actuators
                        .iter()
                        .flatten()
                        .zip(b.wrt_actuators.iter().flatten()),
                )
                .chain(a.wrt_duration.iter().zip(&b.wrt_duration));
            for (x, y) in pairs {
                assert!(
                    (x - y).abs() <= 1e-6 * (1.0 + y.abs()),
                    "{what}: {x} against {y}"
                );
            }
        };
        close(&end, &direct_end, "end");
        assert!(inner[0].is_none(), "the start needs none");
        let mut checked = 0;
        for (j, s) in inner.iter().enumerate().skip(1) {
            let frac = e.samples[j].0;
            let sub = Segment {
                duration: g.duration * frac,
                ..g
            };
            let (_, mut direct) = sim
                .end_state_with_sensitivities(&quad, &sub)
                .expect("simulates");
            for v in direct.wrt_duration.iter_mut() {
                *v *= frac;
            }
            close(
                s.as_ref().expect("every sample is near the floor"),
                &direct,
                "sample",
            );
            checked += 1;
        }
        assert_eq!(checked, m - 1);
    }
}
