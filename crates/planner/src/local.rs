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

use quadplan_core::check::check_plan_with;
use quadplan_core::event::Violations;
use quadplan_core::{
    CancelToken, ClearanceRule, Plan, Problem, Segment, Sensitivities, Simulator, State,
};
use quadplan_core::{Stop, Termination};
use rayon::prelude::*;
use std::time::Instant;

mod kkt;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Variables per segment: start state, actuators, duration.
const NV: usize = 17;

/// Settings of the local search.
#[derive(Clone, Debug)]
pub struct LocalSettings {
    /// Largest allowed gap, max norm over the 12 state variables (default: `1e-6`).
    pub tolerance: f64,
    /// SQP iterations at most (default: `60`).
    pub max_iterations: usize,
    /// Stop at this instant.
    pub deadline: Instant,
    /// Clearance kept from obstacles and the bounds at sample points, m
    /// (default: `0.05`); it ramps down near the start and goal by the
    /// [clearance rule](quadplan_core::validity).
    pub clearance_margin: f64,
    /// Samples with clearance below this get a linearised constraint, m (default: `1.0`).
    pub activation_distance: f64,
    /// Sample points per segment for clearance (default: `6`).
    pub samples_per_segment: usize,
    /// Shortest segment duration, s (default: `0.01`).
    pub min_duration: f64,
    /// Longest segment duration in the QP, s (default: `1.0`).
    pub max_duration: f64,
    /// Largest |roll| and |pitch| of segment starts, rad (default: `1.2`);
    /// widened to the start's and goal's own tilt where they exceed it.
    pub max_tilt: f64,
    /// Weight `w` of `½ Σ t²` (default: `1.0`).
    pub duration_weight: f64,
    /// Below this largest gap, the time term is dropped (default: `1e-3`).
    pub polish_below: f64,
    /// Split segments longer than this, s (default: `0.4`).
    pub max_segment_duration: f64,
    /// Split segments whose `max |∂Φ/∂x0|` exceeds this (default: `50`).
    pub max_sensitivity: f64,
    /// Never split beyond this many segments (default: `80`).
    pub max_segments: usize,
}

impl LocalSettings {
    /// Defaults, stopping at `deadline`. The actuator bounds are the
    /// problem's (`max_actuator`), not a setting.
    pub fn new(deadline: Instant) -> Self {
        Self {
            tolerance: 1e-6,
            max_iterations: 60,
            deadline,
            clearance_margin: 0.05,
            activation_distance: 1.0,
            samples_per_segment: 6,
            min_duration: 0.01,
            max_duration: 1.0,
            max_tilt: 1.2,
            duration_weight: 1.0,
            polish_below: 1e-3,
            max_segment_duration: 0.4,
            max_sensitivity: 50.0,
            max_segments: 80,
        }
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
}

/// One segment evaluated: end state and clearance samples.
struct Eval {
    end: State,
    /// `(fraction of duration, state, clearance, its gradient with respect
    /// to position and attitude)` for j = 0..M.
    samples: Vec<(f64, State, f64, [f64; 6])>,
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

fn evaluate(
    problem: &Problem,
    sim: &dyn Simulator,
    seg: &Segment,
    m: usize,
    cap: f64,
) -> Option<Eval> {
    let step = (seg.duration / m as f64).max(1e-9);
    let samples = sim.sample(&problem.quadrotor, seg, step).ok()?;
    let end = samples.last()?.state;
    let mut out = Vec::with_capacity(m);
    for (j, s) in samples.iter().take(m).enumerate() {
        let c = clearance(problem, &s.state, cap);
        let r = c.rotation_gradient(&s.state.rotation);
        let grad = [c.normal.x, c.normal.y, c.normal.z, r[0], r[1], r[2]];
        out.push((j as f64 / m as f64, s.state, c.distance, grad));
    }
    Some(Eval { end, samples: out })
}

fn gaps(problem: &Problem, segs: &[Segment], evals: &[Eval]) -> Vec<[f64; 12]> {
    let k = segs.len();
    let mut c = Vec::with_capacity(k + 1);
    let diff = |a: &State, b: &State| -> [f64; 12] {
        let (a, b) = (a.to_array(), b.to_array());
        std::array::from_fn(|i| a[i] - b[i])
    };
    c.push(diff(&segs[0].start, &problem.start));
    for i in 0..k - 1 {
        c.push(diff(&evals[i].end, &segs[i + 1].start));
    }
    c.push(diff(&evals[k - 1].end, &problem.goal));
    c
}

fn violations_of(c: &[[f64; 12]]) -> Violations {
    let norm = |r: &[f64; 12]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Violations {
        start: norm(&c[0]),
        joints: c[1..c.len() - 1].iter().map(norm).collect(),
        goal: norm(&c[c.len() - 1]),
    }
}

struct Merit {
    value: f64,
    theta: f64,
    min_clearance: f64,
}

fn merit(
    segs: &[Segment],
    c: &[[f64; 12]],
    evals: &[Eval],
    rule: &ClearanceRule,
    w: f64,
    rho: f64,
) -> Merit {
    let l1: f64 = c.iter().flatten().map(|v| v.abs()).sum();
    let mut pen = 0.0;
    let mut min_clearance = f64::INFINITY;
    for e in evals {
        for (_, x, d, _) in &e.samples {
            pen += (rule.required(&x.pos_in_world) - d).max(0.0);
            min_clearance = min_clearance.min(*d);
        }
    }
    let time: f64 = segs.iter().map(|g| 0.5 * g.duration * g.duration).sum();
    Merit {
        value: w * time + rho * (l1 + pen),
        theta: c.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())),
        min_clearance,
    }
}

/// Sensitivities of a segment's end and of its samples with clearance
/// below `cap` (the others and the one at the start are `None`). Where a
/// sample needs them, the segment is integrated piece by piece from each
/// sample's state to the next (and the last to the end) and the pieces'
/// sensitivities are chained, `∂x_{j+1} = A_j ∂x_j` and
/// `∂x_{j+1}/∂d = A_j ∂x_j/∂d + B_j`, so the whole segment is integrated
/// once rather than once per sample; `∂/∂t` of the sample at fraction `τ`
/// is `τ·f` there.
fn segment_sensitivities(
    sim: &dyn Simulator,
    quad: &quadplan_core::Quadrotor,
    g: &Segment,
    e: &Eval,
    cap: f64,
) -> Option<(Sensitivities, Vec<Option<Sensitivities>>)> {
    let needed = |j: usize| e.samples[j].0 > 0.0 && e.samples[j].2 < cap;
    let n = e.samples.len();
    if !(0..n).any(needed) || e.samples[0].0 != 0.0 {
        let (_, end) = sim.end_state_with_sensitivities(quad, g).ok()?;
        return Some((end, vec![None; n]));
    }
    let mut sx: [[f64; 12]; 12] =
        std::array::from_fn(|r| std::array::from_fn(|c| f64::from(r == c)));
    let mut sd = [[0.0; 4]; 12];
    let mut inner = vec![None; n];
    for j in 0..n {
        let (from, state, ..) = e.samples[j];
        let to = if j + 1 < n { e.samples[j + 1].0 } else { 1.0 };
        let piece = Segment {
            start: state,
            actuators: g.actuators,
            duration: g.duration * (to - from),
        };
        let (_, ps) = sim.end_state_with_sensitivities(quad, &piece).ok()?;
        let a = &ps.wrt_start;
        sx = std::array::from_fn(|r| {
            std::array::from_fn(|c| (0..12).map(|q| a[r][q] * sx[q][c]).sum())
        });
        sd = std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                ps.wrt_actuators[r][c] + (0..12).map(|q| a[r][q] * sd[q][c]).sum::<f64>()
            })
        });
        let at = |frac: f64| Sensitivities {
            wrt_start: sx,
            wrt_actuators: sd,
            wrt_duration: ps.wrt_duration.map(|f| f * frac),
        };
        if j + 1 < n {
            if needed(j + 1) {
                inner[j + 1] = Some(at(to));
            }
        } else {
            return Some((at(1.0), inner));
        }
    }
    None
}

/// Splits segments per the splitting rule; returns whether any was split.
fn split_long(
    problem: &Problem,
    sim: &dyn Simulator,
    segs: &mut Vec<Segment>,
    sens: Option<&[Sensitivities]>,
    s: &LocalSettings,
) -> bool {
    let mut out = Vec::with_capacity(segs.len());
    let mut changed = false;
    for (i, seg) in segs.iter().enumerate() {
        let stiff = sens.is_some_and(|all| {
            all[i]
                .wrt_start
                .iter()
                .flatten()
                .fold(0.0f64, |m, v| m.max(v.abs()))
                > s.max_sensitivity
        });
        let long = seg.duration > s.max_segment_duration;
        if (long || stiff)
            && segs.len() + (out.len() - i) < s.max_segments
            && seg.duration > 2.0 * s.min_duration
        {
            let half = Segment {
                duration: seg.duration / 2.0,
                ..*seg
            };
            if let Ok(mid) = sim.end_state(&problem.quadrotor, &half) {
                out.push(half);
                out.push(Segment { start: mid, ..half });
                changed = true;
                continue;
            }
        }
        out.push(*seg);
    }
    *segs = out;
    changed
}

/// Per-variable scale of the trust region: position m, angle rad, velocity
/// m/s, rate rad/s, actuator, duration s.
fn tr_scale(k: usize, hover: f64) -> f64 {
    match k {
        0..=2 => 2.0,
        3..=5 => 1.0,
        6..=8 => 4.0,
        9..=11 => 4.0,
        12..=15 => hover,
        _ => 0.5,
    }
}

/// Sparse matrix built from triplets in a fixed order, so the pattern is
/// the same from one iteration to the next for the same sizes.
struct Triplets {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
}

impl Triplets {
    fn new() -> Self {
        Self {
            rows: Vec::new(),
            cols: Vec::new(),
            vals: Vec::new(),
        }
    }
    fn push(&mut self, r: usize, c: usize, v: f64) {
        self.rows.push(r);
        self.cols.push(c);
        self.vals.push(v);
    }
    fn into_csc(self, m: usize, n: usize) -> CscMatrix<f64> {
        CscMatrix::new_from_triplets(m, n, self.rows, self.cols, self.vals)
    }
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
    e.within_tolerance = it.largest_gap <= tolerance
        && it.min_clearance >= -quadplan_core::validity::CONTACT_TOLERANCE;
    e.min_clearance_m = Some(it.min_clearance);
    e.trust_radius = Some(it.trust_radius);
    e.plan = Some(plan);
    e
}

/// Runs the local search from `segments` (a chain from near the start to
/// near the goal).
pub fn local_search(
    problem: &Problem,
    sim: &dyn Simulator,
    segments: Vec<Segment>,
    s: &LocalSettings,
    cancel: &CancelToken,
) -> LocalResult {
    local_search_observed(problem, sim, segments, s, cancel, &mut |_| {})
}

/// [`local_search`], calling `observe` once per SQP iteration with the
/// iterate (the first call with the candidate as given, the last with the
/// final iterate).
pub fn local_search_observed(
    problem: &Problem,
    sim: &dyn Simulator,
    segments: Vec<Segment>,
    s: &LocalSettings,
    cancel: &CancelToken,
    observe: &mut dyn FnMut(&SqpIterate<'_>),
) -> LocalResult {
    let quad = problem.quadrotor;
    let hover = quad.hover_actuator();
    let max_actuator = quad.actuator_limit();
    let rule = ClearanceRule::new(problem, s.clearance_margin);
    // One stop condition for the iterations, the line search, the QP solver
    // and the final certified check.
    let stop = Termination::new(cancel.clone()).until(Some(s.deadline));
    let tilt_limit = tilt_limits(problem, s.max_tilt);
    let m = s.samples_per_segment.max(1);
    let cap = s.activation_distance.max(s.clearance_margin * 2.0);
    let rho = 100.0;
    let mut segs = segments;
    if segs.is_empty() {
        return finish(
            problem,
            segs,
            None,
            0,
            LocalStatus::Stalled,
            f64::NAN,
            0.0,
            0.0,
        );
    }
    split_long(problem, sim, &mut segs, None, s);
    let mut trust = 1.0;
    let mut sens_secs = 0.0;
    let mut qp_secs = 0.0;
    let mut iterations = 0;
    let mut observed = None;
    let mut solver_cache: Option<((usize, usize), DefaultSolver<f64>)> = None;
    // The structured QP's active rows, for the sizes they belong to.
    let mut active: Vec<usize> = Vec::new();
    let mut active_key: Option<(usize, usize)> = None;

    let eval_all = |segs: &[Segment], m: usize| -> Option<Vec<Eval>> {
        segs.par_iter()
            .map(|g| evaluate(problem, sim, g, m, cap))
            .collect()
    };
    let Some(mut evals) = eval_all(&segs, m) else {
        return finish(
            problem,
            segs,
            None,
            0,
            LocalStatus::SimulationFailed,
            f64::NAN,
            0.0,
            0.0,
        );
    };
    let mut samples_m = m;
    loop {
        let c = gaps(problem, &segs, &evals);
        let w_now = |theta: f64| {
            if theta > s.polish_below {
                s.duration_weight
            } else {
                0.0
            }
        };
        let viol = violations_of(&c);
        let cur = merit(&segs, &c, &evals, &rule, w_now(viol.max()), rho);
        if observed != Some(iterations) {
            observed = Some(iterations);
            observe(&SqpIterate {
                iteration: iterations,
                segments: &segs,
                largest_gap: cur.theta,
                violations: &viol,
                min_clearance: cur.min_clearance,
                trust_radius: trust,
            });
        }
        if cur.theta <= s.tolerance
            && cur.min_clearance >= -quadplan_core::validity::CONTACT_TOLERANCE
        {
            // Verify with the fine check; refine the sampling if it fails.
            let plan = Plan::from_segments(segs.clone());
            match check_plan_with(problem, sim, &plan, &stop, &mut |_| {}) {
                Ok(chk)
                    if chk.touching_samples == 0
                        && chk.outside_samples == 0
                        && chk.certificate.certified() =>
                {
                    return finish(
                        problem,
                        segs,
                        Some(&evals),
                        iterations,
                        LocalStatus::Converged,
                        cur.min_clearance,
                        sens_secs,
                        qp_secs,
                    );
                }
                _ if samples_m < 48 => {
                    samples_m *= 2;
                    solver_cache = None;
                    match eval_all(&segs, samples_m) {
                        Some(e) => evals = e,
                        None => {
                            return finish(
                                problem,
                                segs,
                                None,
                                iterations,
                                LocalStatus::SimulationFailed,
                                f64::NAN,
                                sens_secs,
                                qp_secs,
                            );
                        }
                    }
                    continue;
                }
                _ => {}
            }
        }
        let status = if let Some(why) = stop.stop() {
            Some(stopped_status(why))
        } else if iterations >= s.max_iterations {
            Some(LocalStatus::IterationLimit)
        } else {
            None
        };
        if let Some(st) = status {
            return finish(
                problem,
                segs,
                Some(&evals),
                iterations,
                st,
                cur.min_clearance,
                sens_secs,
                qp_secs,
            );
        }
        iterations += 1;
        let w = w_now(cur.theta);

        // Sensitivities: of each segment's end, and of active samples.
        let t0 = Instant::now();
        let sens: Option<Vec<(Sensitivities, Vec<Option<Sensitivities>>)>> = segs
            .par_iter()
            .zip(evals.par_iter())
            .map(|(g, e)| segment_sensitivities(sim, &quad, g, e, cap))
            .collect();
        sens_secs += t0.elapsed().as_secs_f64();
        let Some(sens) = sens else {
            return finish(
                problem,
                segs,
                Some(&evals),
                iterations,
                LocalStatus::SimulationFailed,
                cur.min_clearance,
                sens_secs,
                qp_secs,
            );
        };

        if let Some(why) = stop.stop() {
            // The sensitivities took the rest of the time.
            return finish(
                problem,
                segs,
                Some(&evals),
                iterations,
                stopped_status(why),
                cur.min_clearance,
                sens_secs,
                qp_secs,
            );
        }
        let k = segs.len();
        let nz = NV * k;
        let me = 12 * (k + 1);
        let mc = k * samples_m;
        let n = nz + 2 * me + mc;

        // The QP's data: a diagonal Hessian (the trust-region scales and
        // the time term) and the time term's gradient; each segment's
        // Jacobian of its end state; the clearance rows; the variable
        // bounds ∩ trust region.
        let mut hess = vec![0.0; nz];
        let mut lin = vec![0.0; nz];
        for i in 0..k {
            for v in 0..NV {
                let extra = if v == 16 { w } else { 0.0 };
                hess[NV * i + v] = 1.0 / tr_scale(v, hover).powi(2) + extra;
            }
            lin[NV * i + 16] = w * segs[i].duration;
        }
        let jac: Vec<kkt::SegmentJacobian> = sens
            .iter()
            .map(|(se, _)| {
                std::array::from_fn(|v| {
                    std::array::from_fn(|col| match col {
                        0..=11 => se.wrt_start[v][col],
                        12..=15 => se.wrt_actuators[v][col - 12],
                        _ => se.wrt_duration[v],
                    })
                })
            })
            .collect();
        // clearance: gᵀSΔ + σ ≥ required − d, g the distance's gradient
        // in position and attitude, S the state's sensitivities; one row
        // per sample, (segment, gradient in its variables, d − required).
        let mut clear_rows: Vec<(usize, [f64; NV], f64)> = Vec::with_capacity(mc);
        for i in 0..k {
            for j in 0..samples_m {
                let (frac, x, d, nrm) = evals[i].samples[j];
                // The gradient of (distance − required) in the segment's
                // variables: the distance's in position and attitude (the
                // whole turned body), less the required clearance's in
                // position (it ramps with the distance from the endpoints),
                // chained through the state's sensitivities.
                let (req, req_grad) = rule.required_with_gradient(&x.pos_in_world);
                let g: [f64; 6] =
                    std::array::from_fn(|r| nrm[r] - if r < 3 { req_grad[r] } else { 0.0 });
                let grad: [f64; NV] = if frac == 0.0 {
                    let mut out = [0.0; NV];
                    out[..6].copy_from_slice(&g);
                    out
                } else if let Some(se) = &sens[i].1[j] {
                    std::array::from_fn(|col| {
                        (0..6)
                            .map(|r| {
                                g[r] * match col {
                                    0..=11 => se.wrt_start[r][col],
                                    12..=15 => se.wrt_actuators[r][col - 12],
                                    _ => se.wrt_duration[r],
                                }
                            })
                            .sum()
                    })
                } else {
                    [0.0; NV]
                };
                clear_rows.push((i, grad, d.min(cap) - req));
            }
        }
        // Variable bounds ∩ trust region: lo ≤ Δ ≤ hi.
        let bounds = &problem.bounds;
        let mut boxes = Vec::with_capacity(nz);
        for i in 0..k {
            let x = segs[i].start.to_array();
            for v in 0..NV {
                let r = trust * tr_scale(v, hover);
                let (cur_v, lo, hi) = match v {
                    0..=2 => (x[v], bounds.min[v], bounds.max[v]),
                    3 | 4 => (x[v], -tilt_limit[v - 3], tilt_limit[v - 3]),
                    5..=11 => (x[v], f64::NEG_INFINITY, f64::INFINITY),
                    12..=15 => (segs[i].actuators.0[v - 12], 0.0, max_actuator),
                    _ => (segs[i].duration, s.min_duration, s.max_duration),
                };
                let hi_d = (hi - cur_v).min(r).max(0.0);
                let lo_d = (lo - cur_v).max(-r).min(0.0);
                boxes.push((lo_d, hi_d));
            }
        }

        let t1 = Instant::now();
        // The structured step first: the QP solved on its block-banded
        // structure by an active-set loop over the clearance rows and the
        // bounds, warm-started from the last iteration's active rows. It
        // answers only with the QP's solution (no slack needed, every
        // multiplier below its penalty); else Clarabel solves the QP.
        let mut ineq: Vec<kkt::Inequality> = Vec::with_capacity(clear_rows.len() + 2 * nz);
        for (i, row, value) in &clear_rows {
            ineq.push(kkt::Inequality {
                segment: *i,
                row: *row,
                value: *value,
                max_multiplier: rho,
            });
        }
        for (col, (lo_d, hi_d)) in boxes.iter().enumerate() {
            let mut unit = [0.0; NV];
            unit[col % NV] = 1.0;
            for (sign, value) in [(-1.0, *hi_d), (1.0, -lo_d)] {
                if value.is_finite() {
                    ineq.push(kkt::Inequality {
                        segment: col / NV,
                        row: unit.map(|u| sign * u),
                        value,
                        max_multiplier: f64::INFINITY,
                    });
                }
            }
        }
        if active_key != Some((k, samples_m)) {
            active.clear();
        }
        let direct = kkt::solve_qp(&hess, &lin, &jac, &c, &ineq, rho, &active, 30).map(
            |(delta, working)| {
                active = working;
                active_key = Some((k, samples_m));
                delta
            },
        );
        let direct = direct.ok();

        let solved = if direct.is_some() {
            direct
        } else {
            // Objective.
            let mut p = Triplets::new();
            let mut q = vec![0.0; n];
            for (col, hv) in hess.iter().enumerate() {
                p.push(col, col, *hv);
            }
            q[..nz].copy_from_slice(&lin);
            for qv in q.iter_mut().skip(nz).take(2 * me) {
                *qv = rho;
            }
            for qv in q.iter_mut().skip(nz + 2 * me) {
                *qv = rho;
            }

            // Constraints: equalities first (zero cone), then inequalities.
            let mut a = Triplets::new();
            let mut b = Vec::new();
            let mut row = 0;
            let ep = |r: usize| nz + r;
            let em = |r: usize| nz + me + r;
            // start: Δx0_1 + e⁺ − e⁻ = −c0
            for v in 0..12 {
                a.push(row, v, 1.0);
                a.push(row, ep(row), 1.0);
                a.push(row, em(row), -1.0);
                b.push(-c[0][v]);
                row += 1;
            }
            for (i, ji) in jac.iter().enumerate() {
                for v in 0..12 {
                    let base = NV * i;
                    for (col, jv) in ji[v].iter().enumerate() {
                        a.push(row, base + col, *jv);
                    }
                    if i + 1 < k {
                        a.push(row, NV * (i + 1) + v, -1.0);
                    }
                    a.push(row, ep(row), 1.0);
                    a.push(row, em(row), -1.0);
                    b.push(-c[i + 1][v]);
                    row += 1;
                }
            }
            debug_assert_eq!(row, me);
            // e ≥ 0, σ ≥ 0
            for r in 0..2 * me + mc {
                a.push(row, nz + r, -1.0);
                b.push(0.0);
                row += 1;
            }
            // clearance: −gᵀSΔ − σ ≤ d − required
            for (r, (i, grad, rhs)) in clear_rows.iter().enumerate() {
                let sigma = nz + 2 * me + r;
                for (col, gv) in grad.iter().enumerate() {
                    a.push(row, NV * i + col, -gv);
                }
                a.push(row, sigma, -1.0);
                b.push(*rhs);
                row += 1;
            }
            // Variable bounds ∩ trust region: Δ ≤ hi, −Δ ≤ −lo.
            for (col, (lo_d, hi_d)) in boxes.iter().enumerate() {
                a.push(row, col, 1.0);
                b.push(*hi_d);
                row += 1;
                a.push(row, col, -1.0);
                b.push(-lo_d);
                row += 1;
            }
            let rows = row;
            let pm = p.into_csc(n, n);
            let am = a.into_csc(rows, n);
            let cones = [
                SupportedConeT::ZeroConeT(me),
                SupportedConeT::NonnegativeConeT(rows - me),
            ];

            let key = (k, samples_m);
            {
                let reuse = matches!(&solver_cache, Some((kk, _)) if *kk == key);
                if reuse {
                    let (_, solver) = solver_cache.as_mut().expect("checked");
                    if solver.update_data(&pm, &q, &am, &b).is_err() {
                        solver_cache = None;
                    }
                }
                if solver_cache.is_none() {
                    let settings = DefaultSettings {
                        verbose: false,
                        presolve_enable: false,
                        max_iter: 200,
                        ..DefaultSettings::default()
                    };
                    match DefaultSolver::new(&pm, &q, &am, &b, &cones, settings) {
                        Ok(mut sv) => {
                            let stop = stop.clone();
                            sv.set_termination_callback(move |_| stop.should_stop());
                            solver_cache = Some((key, sv));
                        }
                        Err(_) => {
                            return finish(
                                problem,
                                segs,
                                Some(&evals),
                                iterations,
                                LocalStatus::Stalled,
                                cur.min_clearance,
                                sens_secs,
                                qp_secs,
                            );
                        }
                    }
                }
                let (_, solver) = solver_cache.as_mut().expect("set above");
                solver.solve();
                let st = solver.solution.status;
                matches!(st, SolverStatus::Solved | SolverStatus::AlmostSolved)
                    .then(|| solver.solution.x[..nz].to_vec())
            }
        };
        qp_secs += t1.elapsed().as_secs_f64();
        let Some(delta) = solved else {
            trust *= 0.25;
            if trust < 1e-8 {
                return finish(
                    problem,
                    segs,
                    Some(&evals),
                    iterations,
                    LocalStatus::Stalled,
                    cur.min_clearance,
                    sens_secs,
                    qp_secs,
                );
            }
            continue;
        };

        // Backtracking on the merit.
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..8 {
            if stop.should_stop() {
                break;
            }
            let trial: Vec<Segment> = segs
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    let dz = &delta[NV * i..NV * (i + 1)];
                    let x = g.start.to_array();
                    Segment {
                        start: State::from_array(std::array::from_fn(|v| x[v] + alpha * dz[v])),
                        actuators: quadplan_core::Actuators(std::array::from_fn(|j| {
                            (g.actuators.0[j] + alpha * dz[12 + j]).clamp(0.0, max_actuator)
                        })),
                        duration: (g.duration + alpha * dz[16])
                            .clamp(s.min_duration, s.max_duration),
                    }
                })
                .collect();
            if let Some(te) = eval_all(&trial, samples_m) {
                let tc = gaps(problem, &trial, &te);
                let tm = merit(&trial, &tc, &te, &rule, w, rho);
                if tm.value < cur.value {
                    accepted = Some((trial, te));
                    break;
                }
            }
            alpha *= 0.5;
        }
        match accepted {
            Some((trial, te)) => {
                if alpha == 1.0 {
                    trust = (trust * 2.0).min(4.0);
                } else if alpha < 0.25 {
                    trust *= 0.5;
                }
                segs = trial;
                evals = te;
                let all: Vec<Sensitivities> = sens.iter().map(|x| x.0.clone()).collect();
                // Splitting uses the old sensitivities only as an indicator.
                if segs.len() == all.len() && split_long(problem, sim, &mut segs, Some(&all), s) {
                    solver_cache = None;
                    match eval_all(&segs, samples_m) {
                        Some(e) => evals = e,
                        None => {
                            return finish(
                                problem,
                                segs,
                                None,
                                iterations,
                                LocalStatus::SimulationFailed,
                                f64::NAN,
                                sens_secs,
                                qp_secs,
                            );
                        }
                    }
                }
            }
            None => {
                trust *= 0.25;
                if trust < 1e-8 {
                    return finish(
                        problem,
                        segs,
                        Some(&evals),
                        iterations,
                        LocalStatus::Stalled,
                        cur.min_clearance,
                        sens_secs,
                        qp_secs,
                    );
                }
            }
        }
    }
}

/// The local search's status when its termination fired.
fn stopped_status(why: Stop) -> LocalStatus {
    match why {
        Stop::Cancelled => LocalStatus::Cancelled,
        Stop::TimeLimit => LocalStatus::TimeLimit,
    }
}

fn finish(
    problem: &Problem,
    segs: Vec<Segment>,
    evals: Option<&[Eval]>,
    iterations: usize,
    status: LocalStatus,
    min_clearance: f64,
    sensitivity_secs: f64,
    qp_secs: f64,
) -> LocalResult {
    let violations = match evals {
        Some(e) => violations_of(&gaps(problem, &segs, e)),
        None => Violations {
            start: f64::INFINITY,
            joints: Vec::new(),
            goal: f64::INFINITY,
        },
    };
    LocalResult {
        segments: segs,
        violations,
        iterations,
        status,
        min_clearance,
        sensitivity_secs,
        qp_secs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::Actuators;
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
        let e = evaluate(&problem, &sim, &g, m, 1.0).expect("simulates");
        let (end, inner) = segment_sensitivities(&sim, &quad, &g, &e, 1.0).expect("simulates");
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
