//! The QP of one SQP iteration: where its variables and rows sit
//! ([`QpLayout`]), its data ([`build_qp`]) and its solution ([`QpSolver`]:
//! on its structure first, on Clarabel where that cannot).

use super::dense::NV;
use super::eval::{Eval, LIMIT_ACTIVATION, SegmentSensitivities, row_limit};
use super::hessian::Hessian;
use super::ipm;
use super::kkt;
use quadplan_core::{Problem, Segment, Termination, ValidityRule};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Where everything sits in the QP of `segments` segments with `samples`
/// clearance samples each and `limits` limited quantities.
///
/// Variables, in this order: each segment's step Δz (`NV` = 17: its start
/// state's 12, its 4 actuators, its duration), then the elastic slacks
/// `e⁺` and `e⁻` of the gap rows, then one clearance slack `σ` per sample.
/// Rows of the general (Clarabel) form: the gap equalities (12 for the
/// start, then 12 for each segment's end: to the next start, the last to
/// the goal), then `e, σ ≥ 0`, then the sample rows (segment by segment,
/// sample by sample: its clearance row, then one row per limited quantity,
/// each with its slack `σ`), then two bounds per Δz variable. Invariant:
/// the pattern depends only on `(segments, samples, limits)`, so a solver
/// set up for one
/// iteration takes the next one's data when the sizes are the same.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct QpLayout {
    /// Segments `k`.
    pub(super) segments: usize,
    /// Clearance samples per segment.
    pub(super) samples: usize,
    /// Witness rows per sample ([`WITNESSES`](super::eval::WITNESSES), or none where the rows
    /// couple the segments: the general form holds every row, witnesses
    /// or not, and grows with them).
    pub(super) witnesses: usize,
    /// Limited quantities (rows per sample besides the clearance row).
    pub(super) limits: usize,
    /// Whether the scene has moving obstacles: then each clearance row
    /// also depends on every earlier segment's duration (they decide when
    /// its sample is flown), and the general form holds those entries.
    pub(super) timed: bool,
}

impl QpLayout {
    /// Step variables Δz: `NV` per segment.
    pub(super) fn steps(&self) -> usize {
        NV * self.segments
    }

    /// Gap rows: 12 for the start and 12 per segment end.
    pub(super) fn gap_rows(&self) -> usize {
        12 * (self.segments + 1)
    }

    /// Sample rows: per sample, one for clearance and one per limited
    /// quantity.
    pub(super) fn clearance_rows(&self) -> usize {
        self.segments * self.samples * (1 + self.witnesses + self.limits)
    }

    /// All variables: steps, both elastic slacks, clearance slacks.
    pub(super) fn variables(&self) -> usize {
        self.steps() + 2 * self.gap_rows() + self.clearance_rows()
    }

    /// Variable `v` (0..NV) of segment `i`.
    pub(super) fn step(&self, i: usize, v: usize) -> usize {
        NV * i + v
    }

    /// `e⁺` of gap row `r`.
    pub(super) fn positive_slack(&self, r: usize) -> usize {
        self.steps() + r
    }

    /// `e⁻` of gap row `r`.
    pub(super) fn negative_slack(&self, r: usize) -> usize {
        self.steps() + self.gap_rows() + r
    }

    /// `σ` of clearance row `r`.
    pub(super) fn clearance_slack(&self, r: usize) -> usize {
        self.steps() + 2 * self.gap_rows() + r
    }
}

/// Per-variable scale of the trust region: position m, angle rad, velocity
/// m/s, rate rad/s, actuator, duration s.
pub(super) fn tr_scale(k: usize, hover: f64) -> f64 {
    match k {
        0..=2 => 2.0,
        3..=5 => 1.0,
        6..=8 => 4.0,
        9..=11 => 4.0,
        12..=15 => hover,
        _ => 0.5,
    }
}

/// What bounds a step besides the rows: the trust region and the limits
/// of the variables.
pub(super) struct StepLimits {
    /// Trust-region radius, in units of [`tr_scale`].
    pub(super) trust: f64,
    /// The hover actuator value (the actuators' trust scale).
    pub(super) hover: f64,
    /// Largest actuator value of one rotor.
    pub(super) max_actuator: f64,
    /// Largest |roll| and |pitch|.
    pub(super) tilt: [f64; 2],
    /// Shortest and longest segment duration, s.
    pub(super) duration: (f64, f64),
}

/// The QP of one iteration (see the module docs of `local`):
/// `min ½ΔᵀHΔ + gᵀΔ + ρ Σ(e⁺ + e⁻ + σ)` subject to the elastic gap rows,
/// the soft clearance rows and the step's box.
pub(super) struct Qp<'a> {
    /// Where everything sits.
    pub(super) layout: QpLayout,
    /// `H` over Δz: one block per segment.
    hess: &'a Hessian,
    /// `g` over Δz: the time term's gradient.
    lin: Vec<f64>,
    /// Each segment's Jacobian of its end state in its variables.
    jac: &'a [kkt::SegmentJacobian],
    /// The gaps (start, each joint, goal): the gap rows are `JΔ + e⁺ − e⁻ = −c`.
    gaps: &'a [[f64; 12]],
    /// Per sample, its clearance row, then one row per limited quantity:
    /// (segment, the row's gradient in the segment's variables, its value:
    /// clearance less required, or the quantity's margin below its limit).
    clear_rows: Vec<SampleRow>,
    /// Per row of `clear_rows`: its gradient in the duration of each
    /// segment before its own (how fast its clearance changes with plan
    /// time, the moving obstacles' doing; 0 for limit rows and without
    /// moving obstacles).
    time_rates: Vec<f64>,
    /// The step's box per Δz variable: the variable bounds ∩ trust region.
    boxes: Vec<(f64, f64)>,
    /// The penalty `ρ` of every slack.
    rho: f64,
}

/// A sample row: its segment, its gradient in the segment's variables, its
/// value.
type SampleRow = (usize, [f64; NV], f64);

/// The QP at the iterate `segs` (simulated as `evals`, with gaps `gaps`,
/// sensitivities `sens` and their end Jacobians `jac`, from
/// [`end_jacobians`]), with Hessian `hess`, time weight `w`, penalty
/// `rho`, the clearance capped at `cap` and the step bounded by `limits`.
pub(super) fn build_qp<'a>(
    problem: &Problem,
    rule: &ValidityRule,
    segs: &[Segment],
    evals: &[Eval],
    sens: &[SegmentSensitivities],
    jac: &'a [kkt::SegmentJacobian],
    gaps: &'a [[f64; 12]],
    hess: &'a Hessian,
    layout: QpLayout,
    w: f64,
    rho: f64,
    cap: f64,
    limits: &StepLimits,
) -> Qp<'a> {
    let (clear_rows, time_rates) = sample_rows(rule, evals, sens, layout, cap);
    Qp {
        layout,
        hess,
        lin: time_gradient(segs, w),
        jac,
        gaps,
        clear_rows,
        time_rates,
        boxes: step_boxes(problem, segs, limits),
        rho,
    }
}

/// The time term's gradient over Δz.
fn time_gradient(segs: &[Segment], w: f64) -> Vec<f64> {
    let mut lin = vec![0.0; NV * segs.len()];
    for (i, g) in segs.iter().enumerate() {
        lin[NV * i + 16] = w * g.duration;
    }
    lin
}

/// A sensitivity's row `r` in the segment variables' order.
fn sensitivity_entry(se: &quadplan_core::Sensitivities, r: usize, col: usize) -> f64 {
    match col {
        0..=11 => se.wrt_start[r][col],
        12..=15 => se.wrt_actuators[r][col - 12],
        _ => se.wrt_duration[r],
    }
}

/// Each segment's Jacobian of its end state in its variables.
pub(super) fn end_jacobians(sens: &[SegmentSensitivities]) -> Vec<kkt::SegmentJacobian> {
    sens.iter()
        .map(|(se, _)| {
            std::array::from_fn(|v| std::array::from_fn(|col| sensitivity_entry(se, v, col)))
        })
        .collect()
}

/// A gradient `g` in the first `g.len()` state variables of a sample at
/// fraction `frac` of its segment, in the segment's variables: directly at
/// its start, through the sample's sensitivities `se` elsewhere (zero where
/// it has none).
fn in_segment_variables(
    g: &[f64],
    frac: f64,
    se: Option<&quadplan_core::Sensitivities>,
) -> [f64; NV] {
    if frac == 0.0 {
        let mut out = [0.0; NV];
        out[..g.len()].copy_from_slice(g);
        out
    } else if let Some(se) = se {
        std::array::from_fn(|col| {
            (0..g.len())
                .map(|r| g[r] * sensitivity_entry(se, r, col))
                .sum()
        })
    } else {
        [0.0; NV]
    }
}

/// The sample rows: the clearance rows `gᵀSΔ + σ ≥ required − d`, g the
/// distance's gradient in position and attitude, S the state's
/// sensitivities, and after each the limit rows `mᵀSΔ + σ ≥ −m`, `m` a
/// limited quantity's smooth margin below its limit
/// ([`Limited::row`](quadplan_core::Limited::row), at the limit less
/// [`LIMIT_MARGIN`](super::eval::LIMIT_MARGIN)); (segment, gradient in its
/// variables, value). A limit row far from its limit is constant. With
/// moving obstacles a clearance row's sample is flown at plan time
/// `T_i + frac·t_i`, so its clearance's rate `r` with time enters its own
/// duration as `frac·r` and every earlier duration as `r` (the second
/// list, per row).
fn sample_rows(
    rule: &ValidityRule,
    evals: &[Eval],
    sens: &[SegmentSensitivities],
    layout: QpLayout,
    cap: f64,
) -> (Vec<SampleRow>, Vec<f64>) {
    let mut rows = Vec::with_capacity(layout.clearance_rows());
    let mut rates = Vec::with_capacity(layout.clearance_rows());
    for i in 0..layout.segments {
        for j in 0..layout.samples {
            let (frac, x, d, nrm) = evals[i].samples[j];
            // The gradient of (distance − required) in the segment's
            // variables: the distance's in position and attitude (the
            // whole turned body), less the required clearance's in
            // position (it ramps with the distance from the endpoints),
            // chained through the state's sensitivities.
            let (req, req_grad) = rule.required_with_gradient(&x.pos_in_world);
            let g: [f64; 6] =
                std::array::from_fn(|r| nrm[r] - if r < 3 { req_grad[r] } else { 0.0 });
            let se = sens[i].1[j].as_ref();
            let mut row = in_segment_variables(&g, frac, se);
            let rate = if d < cap && (frac == 0.0 || se.is_some()) {
                evals[i].time_rates[j]
            } else {
                0.0
            };
            row[16] += frac * rate;
            rows.push((i, row, d.min(cap) - req));
            rates.push(rate);
            for k in 0..layout.witnesses {
                let (value, wg) = &evals[i].witnesses.get(j).map_or((cap, [0.0; 6]), |w| w[k]);
                rates.push(0.0);
                // A witness's model is a lower bound of its obstacle's
                // clearance, which is at least the nearest's: one below
                // that, or below what the sample needs, is a poor model
                // (an edge seen from the probe) and is left out, so that
                // every witness row holds at no step, as the merit (which
                // knows only the nearest) has it, and only keeps the step
                // from its obstacle.
                if *value >= cap || *value < d || *value < req || (frac > 0.0 && se.is_none()) {
                    rows.push((i, [0.0; NV], cap - req));
                } else {
                    let g: [f64; 6] =
                        std::array::from_fn(|r| wg[r] - if r < 3 { req_grad[r] } else { 0.0 });
                    rows.push((i, in_segment_variables(&g, frac, se), value - req));
                }
            }
            for (q, l) in rule.limits.active() {
                rates.push(0.0);
                let (m, g) = q.row(&x, row_limit(l, i == 0 && j == 0));
                if m >= LIMIT_ACTIVATION * l {
                    rows.push((i, [0.0; NV], LIMIT_ACTIVATION * l));
                } else {
                    rows.push((i, in_segment_variables(&g, frac, se), m));
                }
            }
        }
    }
    (rows, rates)
}

/// The step's box `lo ≤ Δ ≤ hi` per Δz variable: the variable bounds
/// (positions in the workspace, roll and pitch within the tilt limits,
/// actuators within the rotors' range, durations within their range)
/// intersected with the trust region.
fn step_boxes(problem: &Problem, segs: &[Segment], limits: &StepLimits) -> Vec<(f64, f64)> {
    let bounds = &problem.bounds;
    let (min_duration, max_duration) = limits.duration;
    let mut boxes = Vec::with_capacity(NV * segs.len());
    for g in segs {
        let x = g.start.to_array();
        for v in 0..NV {
            // A duration moves by at most its own length per unit of trust
            // (and `tr_scale`'s 0.5 s): a candidate's short segments are
            // not collapsed in one step.
            let r = if v == 16 {
                limits.trust * tr_scale(v, limits.hover).min(g.duration)
            } else {
                limits.trust * tr_scale(v, limits.hover)
            };
            let (cur_v, lo, hi) = match v {
                0..=2 => (x[v], bounds.min[v], bounds.max[v]),
                3 | 4 => (x[v], -limits.tilt[v - 3], limits.tilt[v - 3]),
                5..=11 => (x[v], f64::NEG_INFINITY, f64::INFINITY),
                12..=15 => (g.actuators.0[v - 12], 0.0, limits.max_actuator),
                _ => (g.duration, min_duration, max_duration),
            };
            let hi_d = (hi - cur_v).min(r).max(0.0);
            let lo_d = (lo - cur_v).max(-r).min(0.0);
            boxes.push((lo_d, hi_d));
        }
    }
    boxes
}

impl Qp<'_> {
    /// Whether a row depends on an earlier segment's duration (a clearance
    /// row near a moving obstacle, after the first segment).
    fn couples_segments(&self) -> bool {
        self.layout.timed
            && self
                .clear_rows
                .iter()
                .zip(&self.time_rates)
                .any(|((i, ..), r)| *i > 0 && *r != 0.0)
    }

    /// The rows the structured solver holds as inequalities `aᵀΔz + b ≥ 0`:
    /// the clearance rows (their multipliers below `ρ`, else slack is
    /// cheaper), then each finite side of each step's box.
    fn inequalities(&self) -> Vec<kkt::Inequality> {
        let mut ineq = Vec::with_capacity(self.clear_rows.len() + 2 * self.boxes.len());
        for (i, row, value) in &self.clear_rows {
            ineq.push(kkt::Inequality {
                segment: *i,
                row: *row,
                value: *value,
                max_multiplier: self.rho,
            });
        }
        for (col, (lo_d, hi_d)) in self.boxes.iter().enumerate() {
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
        ineq
    }

    /// The objective of the general form: `P` (its upper triangle: block
    /// diagonal, every entry of each block's, so the pattern is the same
    /// from one iteration to the next) and `q` over all variables.
    fn clarabel_objective(&self) -> (CscMatrix<f64>, Vec<f64>) {
        let l = self.layout;
        let (nz, n) = (l.steps(), l.variables());
        let mut p = Triplets::new();
        let mut q = vec![0.0; n];
        for (i, b) in self.hess.blocks().iter().enumerate() {
            for c in 0..NV {
                for r in 0..=c {
                    p.push(NV * i + r, NV * i + c, b[r][c]);
                }
            }
        }
        q[..nz].copy_from_slice(&self.lin);
        for qv in q.iter_mut().skip(nz).take(2 * l.gap_rows()) {
            *qv = self.rho;
        }
        for qv in q.iter_mut().skip(nz + 2 * l.gap_rows()) {
            *qv = self.rho;
        }
        (p.into_csc(n, n), q)
    }

    /// The constraints of the general form `A x + s = b`, `s` in the cones:
    /// the gap equalities (zero cone), then the inequalities (nonnegative
    /// cone), in the order of [`QpLayout`].
    fn clarabel_constraints(&self) -> (CscMatrix<f64>, Vec<f64>, [SupportedConeT<f64>; 2]) {
        let l = self.layout;
        let (k, nz, me) = (l.segments, l.steps(), l.gap_rows());
        let c = self.gaps;
        let mut a = Triplets::new();
        let mut b = Vec::new();
        let mut row = 0;
        // start: Δx0_1 + e⁺ − e⁻ = −c0
        for v in 0..12 {
            a.push(row, l.step(0, v), 1.0);
            a.push(row, l.positive_slack(row), 1.0);
            a.push(row, l.negative_slack(row), -1.0);
            b.push(-c[0][v]);
            row += 1;
        }
        // each end: J_i Δz_i − Δx0_{i+1} + e⁺ − e⁻ = −c_{i+1}
        for (i, ji) in self.jac.iter().enumerate() {
            for v in 0..12 {
                for (col, jv) in ji[v].iter().enumerate() {
                    a.push(row, l.step(i, col), *jv);
                }
                if i + 1 < k {
                    a.push(row, l.step(i + 1, v), -1.0);
                }
                a.push(row, l.positive_slack(row), 1.0);
                a.push(row, l.negative_slack(row), -1.0);
                b.push(-c[i + 1][v]);
                row += 1;
            }
        }
        debug_assert_eq!(row, me);
        // e ≥ 0, σ ≥ 0
        for r in 0..2 * me + l.clearance_rows() {
            a.push(row, nz + r, -1.0);
            b.push(0.0);
            row += 1;
        }
        // clearance: −gᵀSΔ − σ ≤ d − required
        for (r, (i, grad, rhs)) in self.clear_rows.iter().enumerate() {
            if l.timed {
                // Every earlier duration, zero or not, so the pattern
                // depends on the layout alone.
                for before in 0..*i {
                    a.push(row, l.step(before, 16), -self.time_rates[r]);
                }
            }
            for (col, gv) in grad.iter().enumerate() {
                a.push(row, l.step(*i, col), -gv);
            }
            a.push(row, l.clearance_slack(r), -1.0);
            b.push(*rhs);
            row += 1;
        }
        // Variable bounds ∩ trust region: Δ ≤ hi, −Δ ≤ −lo.
        for (col, (lo_d, hi_d)) in self.boxes.iter().enumerate() {
            a.push(row, col, 1.0);
            b.push(*hi_d);
            row += 1;
            a.push(row, col, -1.0);
            b.push(-lo_d);
            row += 1;
        }
        let cones = [
            SupportedConeT::ZeroConeT(me),
            SupportedConeT::NonnegativeConeT(row - me),
        ];
        (a.into_csc(row, l.variables()), b, cones)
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

/// A QP's solution: the step and the gap rows' multipliers (start, then the
/// gap after each segment), in the convention of the Lagrangian
/// `½ΔᵀHΔ + gᵀΔ + λᵀ(JΔ + c)`.
pub(super) struct QpStep {
    pub(super) delta: Vec<f64>,
    pub(super) gap_multipliers: Vec<[f64; 12]>,
}

/// Clarabel could not be set up for a QP (its data is malformed): the
/// search cannot go on.
pub(super) struct SetupFailed;

/// Rounds the active set may take before the QP goes to the
/// interior-point method: a warm-started solve settles in a few; one that
/// has not in this many is usually one whose slack is in use at many rows.
const ACTIVE_SET_ROUNDS: usize = 30;

/// Rounds the active set may take right after a QP the interior point
/// solved: warm-started from that solution's active rows it settles at
/// once where the slack is no longer needed, and where it still is, the
/// interior point is the better use of the time.
const ROUNDS_AFTER_INTERIOR: usize = 4;

/// How many of a local search's QPs each solver solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct QpSolves {
    /// On their structure, by the active-set solver.
    pub structured: usize,
    /// Of those, QPs whose solution uses slack (a gap left open or a
    /// clearance row broken: the elastic QPs).
    pub elastic: usize,
    /// On their structure by the interior-point method, where the active
    /// set did not settle.
    pub interior: usize,
    /// On Clarabel, where both structured solvers failed.
    pub clarabel: usize,
}

impl QpSolves {
    /// As the `Finished` event's counts: `qp_active_set`, `qp_elastic`,
    /// `qp_interior`, `qp_clarabel`.
    pub fn counts(&self) -> Vec<(&'static str, u64)> {
        vec![
            ("qp_active_set", self.structured as u64),
            ("qp_elastic", self.elastic as u64),
            ("qp_interior", self.interior as u64),
            ("qp_clarabel", self.clarabel as u64),
        ]
    }
}

impl std::ops::AddAssign for QpSolves {
    fn add_assign(&mut self, o: Self) {
        self.structured += o.structured;
        self.elastic += o.elastic;
        self.interior += o.interior;
        self.clarabel += o.clarabel;
    }
}

/// Solves the iterations' QPs, keeping what one solve leaves for the
/// next: the structured solver's working set (for the sizes it belongs
/// to) and Clarabel's factorised solver (for its pattern).
pub(super) struct QpSolver {
    /// Clarabel's solver, for the layout it was set up for.
    clarabel: Option<(QpLayout, DefaultSolver<f64>)>,
    /// The structured solver's last working set, for its layout.
    active: Vec<usize>,
    active_key: Option<QpLayout>,
    /// The last QP went to the interior point.
    after_interior: bool,
    stop: Termination,
    solves: QpSolves,
}

impl QpSolver {
    /// A solver whose Clarabel runs stop when `stop` fires.
    pub(super) fn new(stop: Termination) -> Self {
        Self {
            clarabel: None,
            active: Vec::new(),
            active_key: None,
            after_interior: false,
            stop,
            solves: QpSolves::default(),
        }
    }

    /// Forgets Clarabel's solver: the chain or its sampling changed.
    pub(super) fn forget_clarabel(&mut self) {
        self.clarabel = None;
    }

    /// The step Δz of `qp` with the gap rows' multipliers, or `None` when
    /// neither solver found one. The structured solver solves the elastic
    /// QP whole (its slack included); Clarabel solves it where that one
    /// refuses (dependent rows it cannot resolve, or a working set that
    /// does not settle).
    pub(super) fn solve(&mut self, qp: &Qp<'_>) -> Result<Option<QpStep>, SetupFailed> {
        if qp.couples_segments() {
            // Rows in earlier segments' durations: not the block-banded
            // structure the structured solvers need.
            self.solves.clarabel += 1;
            return self.clarabel(qp);
        }
        if let Some(delta) = self.structured(qp) {
            return Ok(Some(delta));
        }
        if let Some(step) = self.interior(qp) {
            return Ok(Some(step));
        }
        self.solves.clarabel += 1;
        self.clarabel(qp)
    }

    /// The QP on its structure by the interior-point method, where the
    /// active set did not settle; its active rows warm-start the next
    /// active-set solve.
    fn interior(&mut self, qp: &Qp<'_>) -> Option<QpStep> {
        let ineq = qp.inequalities();
        let sol = ipm::solve(qp.hess.blocks(), &qp.lin, qp.jac, qp.gaps, &ineq, qp.rho)?;
        self.solves.interior += 1;
        self.after_interior = true;
        self.active = sol.active;
        self.active_key = Some(qp.layout);
        Some(QpStep {
            delta: sol.delta,
            gap_multipliers: sol.gap_multipliers,
        })
    }

    /// How many QPs each solver has solved so far.
    pub(super) fn solves(&self) -> QpSolves {
        self.solves
    }

    /// The QP solved on its block-banded structure by an active-set loop
    /// over the clearance rows and the bounds, warm-started from the last
    /// iteration's active rows.
    fn structured(&mut self, qp: &Qp<'_>) -> Option<QpStep> {
        let key = qp.layout;
        if self.active_key != Some(key) {
            self.active.clear();
        }
        let ineq = qp.inequalities();
        let hinv = qp.hess.inverses()?;
        let sol = kkt::solve_qp(
            &hinv,
            &qp.lin,
            qp.jac,
            qp.gaps,
            &ineq,
            qp.rho,
            &self.active,
            if self.after_interior {
                ROUNDS_AFTER_INTERIOR
            } else {
                ACTIVE_SET_ROUNDS
            },
        )
        .ok()?;
        self.after_interior = false;
        self.solves.structured += 1;
        if sol.released_gaps + sol.released_rows > 0 {
            self.solves.elastic += 1;
        }
        self.active = sol.working;
        self.active_key = Some(key);
        Some(QpStep {
            delta: sol.delta,
            gap_multipliers: sol.gap_multipliers,
        })
    }

    /// The QP in its general form on Clarabel, reusing the solver while the
    /// pattern is the same.
    fn clarabel(&mut self, qp: &Qp<'_>) -> Result<Option<QpStep>, SetupFailed> {
        let (pm, q) = qp.clarabel_objective();
        let (am, b, cones) = qp.clarabel_constraints();
        let key = qp.layout;
        if let Some((kk, solver)) = self.clarabel.as_mut()
            && *kk == key
            && solver.update_data(&pm, &q, &am, &b).is_err()
        {
            self.clarabel = None;
        }
        if !matches!(&self.clarabel, Some((kk, _)) if *kk == key) {
            let settings = DefaultSettings {
                verbose: false,
                presolve_enable: false,
                max_iter: 200,
                // Refinement to 1e-8 (not Clarabel's 1e-13): the step only
                // needs the accuracy the next simulation checks, and the
                // refinement was a third of the solve.
                iterative_refinement_reltol: 1e-8,
                iterative_refinement_abstol: 1e-8,
                ..DefaultSettings::default()
            };
            let mut sv =
                DefaultSolver::new(&pm, &q, &am, &b, &cones, settings).map_err(|_| SetupFailed)?;
            let stop = self.stop.clone();
            sv.set_termination_callback(move |_| stop.should_stop());
            self.clarabel = Some((key, sv));
        }
        let (_, solver) = self.clarabel.as_mut().expect("set above");
        solver.solve();
        let st = solver.solution.status;
        // Clarabel's duals z of `A x + s = b` enter its Lagrangian as
        // `zᵀ(A x − b)`; for the gap rows `A x − b = JΔ + e + c`, the
        // structured solver's convention.
        let z = &solver.solution.z;
        Ok(
            matches!(st, SolverStatus::Solved | SolverStatus::AlmostSolved).then(|| QpStep {
                delta: solver.solution.x[..qp.layout.steps()].to_vec(),
                gap_multipliers: z[..qp.layout.gap_rows()]
                    .chunks(12)
                    .map(|c| std::array::from_fn(|q| c[q]))
                    .collect(),
            }),
        )
    }
}
