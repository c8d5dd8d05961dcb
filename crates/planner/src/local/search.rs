//! The SQP loop: verify, stop, step (sensitivities, QP, line search, trust
//! region), split; and the one way out that builds the result.

use super::eval::{
    Eval, Merit, Sampling, SegmentSensitivities, WITNESSES, add_witnesses, all_sensitivities,
    evaluate_all, gaps, merit, violations_of,
};
use super::hessian::Hessian;
use super::kkt::SegmentJacobian;
use super::qp::{
    QpLayout, QpSolver, QpSolves, QpStep, StepLimits, build_qp, end_jacobians, tr_scale,
};
use super::split::split_long;
use super::{LocalResult, LocalSettings, LocalStatus, SqpIterate, tilt_limits};
use quadplan_core::check::check_plan_with;
use quadplan_core::event::Violations;
use quadplan_core::validity::is_clear;
use quadplan_core::{
    Actuators, Plan, Problem, Segment, Simulator, State, Stop, Termination, ValidityRule,
};
use std::time::Instant;

use super::dense::NV;

/// The penalty `ρ` of the gaps and of clearance below the required, in
/// the merit and the QP.
const RHO: f64 = 100.0;

/// Line-search trials at most (the step halves each time).
const LINE_SEARCH_TRIALS: usize = 8;

/// Clearance samples per segment at most when the fine check asks for a
/// finer sampling.
const MAX_SAMPLES: usize = 48;

/// Why the search ends, and whether the evaluations still belong to the
/// segments (else the gaps are unknown and reported as infinite).
pub(super) struct Exit {
    status: LocalStatus,
    min_clearance: f64,
    evaluated: bool,
}

impl Exit {
    /// An end at the current iterate, whose evaluations are current.
    fn at(status: LocalStatus, min_clearance: f64) -> Self {
        Self {
            status,
            min_clearance,
            evaluated: true,
        }
    }

    /// A simulation failed while re-evaluating the segments.
    fn simulation_failed() -> Self {
        Self {
            status: LocalStatus::SimulationFailed,
            min_clearance: f64::NAN,
            evaluated: false,
        }
    }
}

/// The Hessian's first model of one segment: each variable's trust-region
/// scale `1/s²` on the diagonal, and the time weight `w` on the duration.
fn initial_diagonal(w: f64, hover: f64) -> [f64; NV] {
    std::array::from_fn(|v| 1.0 / tr_scale(v, hover).powi(2) + if v == 16 { w } else { 0.0 })
}

/// A segment's 17 variables: its start state, actuators and duration.
fn variables(g: &Segment) -> [f64; NV] {
    let x = g.start.to_array();
    std::array::from_fn(|v| match v {
        0..=11 => x[v],
        12..=15 => g.actuators.0[v - 12],
        _ => g.duration,
    })
}

/// The local search's status when its termination fired.
fn stopped_status(why: Stop) -> LocalStatus {
    match why {
        Stop::Cancelled => LocalStatus::Cancelled,
        Stop::TimeLimit => LocalStatus::TimeLimit,
    }
}

/// The one way out: the result of a search that ended with `exit` at
/// `segs` (evaluated as `evals` when the exit says they are current).
fn result(
    problem: &Problem,
    segs: Vec<Segment>,
    evals: &[Eval],
    exit: Exit,
    iterations: usize,
    sensitivity_secs: f64,
    qp_secs: f64,
    qp_solves: QpSolves,
) -> LocalResult {
    let violations = if exit.evaluated {
        violations_of(&gaps(problem, &segs, evals))
    } else {
        Violations {
            start: f64::INFINITY,
            joints: Vec::new(),
            goal: f64::INFINITY,
        }
    };
    LocalResult {
        segments: segs,
        violations,
        iterations,
        status: exit.status,
        min_clearance: exit.min_clearance,
        sensitivity_secs,
        qp_secs,
        qp_solves,
    }
}

/// What the fine check of a converged-looking iterate says.
enum Verdict {
    /// Not converged yet (gaps or clearance), or the check failed at the
    /// finest sampling: go on iterating.
    NotYet,
    /// The check failed; the sampling was refined and the iterate
    /// re-evaluated: look again.
    Refined,
}

/// A running local search.
struct Search<'a> {
    problem: &'a Problem,
    sim: &'a dyn Simulator,
    s: &'a LocalSettings,
    rule: ValidityRule<'a>,
    /// One stop condition for the iterations, the line search, the QP
    /// solver and the final certified check.
    stop: Termination,
    /// Clearance samples are capped at (and get rows below) this, m.
    cap: f64,
    /// The farthest the centre moves between two samples before they are
    /// doubled ([`Sampling::spacing`]), m.
    spacing: f64,
    hover: f64,
    max_actuator: f64,
    tilt_limit: [f64; 2],
    segs: Vec<Segment>,
    evals: Vec<Eval>,
    samples: usize,
    trust: f64,
    iterations: usize,
    sensitivity_secs: f64,
    qp_secs: f64,
    qp: QpSolver,
    /// The QP's Hessian, a quasi-Newton model of the Lagrangian's.
    hessian: Hessian,
    /// The last accepted step, for the Hessian's update at the next
    /// iterate (none after a split: the chain changed).
    last_step: Option<LastStep>,
    /// Iterations that keep the time term whatever the gaps, and before
    /// which the search does not end converged.
    time_iterations: usize,
}

/// An accepted step, as the Hessian's update needs it.
struct LastStep {
    /// Each segment's step, as taken (after the clamping).
    steps: Vec<[f64; NV]>,
    /// The segments' end Jacobians before it.
    jacobians: Vec<SegmentJacobian>,
    /// The QP's gap multipliers.
    gap_multipliers: Vec<[f64; 12]>,
}

/// What a local search starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SearchFrom {
    /// A candidate with gaps, to be joined into a plan.
    Candidate,
    /// An exact plan, to be shortened: its first
    /// [`REFINE_TIME_ITERATIONS`] iterations keep the time term whatever
    /// the gaps, and the search does not end at the plan it starts from.
    ExactPlan,
}

/// Iterations a search from an exact plan keeps the time term (and its
/// quasi-Newton model learns) before the gaps decide, as for a candidate.
pub const REFINE_TIME_ITERATIONS: usize = 5;

/// [`local_search`](super::local_search) from `from`, calling `observe`
/// once per SQP iteration with the iterate (the first call with the
/// candidate as given, the last with the final iterate).
pub fn local_search_observed(
    problem: &Problem,
    sim: &dyn Simulator,
    segments: Vec<Segment>,
    s: &LocalSettings,
    clearance_margin: f64,
    stop: &Termination,
    from: SearchFrom,
    observe: &mut dyn FnMut(&SqpIterate<'_>),
) -> LocalResult {
    let m = s.samples_per_segment.max(1);
    let cap = s.activation_distance.max(clearance_margin * 2.0);
    let mut segs = segments;
    if segs.is_empty() {
        let exit = Exit {
            status: LocalStatus::Stalled,
            ..Exit::simulation_failed()
        };
        return result(problem, segs, &[], exit, 0, 0.0, 0.0, QpSolves::default());
    }
    split_long(problem, sim, &mut segs, None, s);
    let rule = ValidityRule::new(problem, clearance_margin);
    // With moving obstacles the QPs couple the segments and go to Clarabel,
    // whose cost grows with every row: neither denser samples nor witness
    // rows there (the waits, not the rows, get a plan past what moves).
    let spacing = if problem.scene.moving().is_empty() {
        problem.quadrotor.collision_shape().inscribed_radius() + rule.margin
    } else {
        f64::INFINITY
    };
    let sampling = Sampling {
        per_segment: m,
        most: MAX_SAMPLES,
        spacing,
        cap,
    };
    let Some(evals) = evaluate_all(problem, &rule, sim, &segs, sampling) else {
        return result(
            problem,
            segs,
            &[],
            Exit::simulation_failed(),
            0,
            0.0,
            0.0,
            QpSolves::default(),
        );
    };
    let stop = stop.clone();
    let quad = problem.quadrotor;
    let hessian = Hessian::initial(
        segs.len(),
        &initial_diagonal(s.time_weight(problem), quad.hover_actuator()),
    );
    Search {
        problem,
        sim,
        s,
        rule,
        qp: QpSolver::new(stop.clone()),
        stop,
        cap,
        spacing,
        hover: quad.hover_actuator(),
        max_actuator: quad.actuator_limit(),
        tilt_limit: tilt_limits(problem, s.max_tilt),
        segs,
        evals,
        samples: m,
        trust: 1.0,
        iterations: 0,
        sensitivity_secs: 0.0,
        qp_secs: 0.0,
        hessian,
        last_step: None,
        time_iterations: match from {
            SearchFrom::Candidate => 0,
            SearchFrom::ExactPlan => REFINE_TIME_ITERATIONS,
        },
    }
    .iterate(observe)
}

impl Search<'_> {
    /// `segs` evaluated at the search's samples and cap, under its rule.
    fn evaluate(&self, segs: &[Segment]) -> Option<Vec<Eval>> {
        let sampling = Sampling {
            per_segment: self.samples,
            most: MAX_SAMPLES.max(self.samples),
            spacing: self.spacing,
            cap: self.cap,
        };
        evaluate_all(self.problem, &self.rule, self.sim, segs, sampling)
    }

    /// The time term's weight at largest gap `theta`: `duration_weight`
    /// (`moving_duration_weight` with moving obstacles),
    /// divided by `θ²` while the largest gap `θ` is above 1 (far from
    /// joined, as a candidate from an upside-down start is, the time term
    /// would shorten the flight the manoeuvre needs before the gaps close);
    /// dropped below `polish_below` (after the first `time_iterations`), so
    /// the last steps are Gauss–Newton steps.
    fn weight(&self, theta: f64) -> f64 {
        if theta > self.s.polish_below || self.iterations < self.time_iterations {
            self.s.time_weight(self.problem) / theta.max(1.0).powi(2)
        } else {
            0.0
        }
    }

    /// The loop: observe each iterate once, verify it, stop or step.
    fn iterate(mut self, observe: &mut dyn FnMut(&SqpIterate<'_>)) -> LocalResult {
        let mut observed = None;
        loop {
            let c = gaps(self.problem, &self.segs, &self.evals);
            let viol = violations_of(&c);
            let cur = merit(
                &self.segs,
                &c,
                &self.evals,
                &self.rule,
                self.weight(viol.max()),
                RHO,
            );
            if observed != Some(self.iterations) {
                observed = Some(self.iterations);
                observe(&SqpIterate {
                    iteration: self.iterations,
                    segments: &self.segs,
                    largest_gap: cur.theta,
                    violations: &viol,
                    min_clearance: cur.min_clearance,
                    trust_radius: self.trust,
                });
            }
            let next = self.verify(&cur).and_then(|verdict| match verdict {
                Verdict::Refined => Ok(()),
                Verdict::NotYet => self.step(&c, &cur),
            });
            if let Err(exit) = next {
                return self.finish(exit);
            }
        }
    }

    /// The one way out of a running search.
    fn finish(self, exit: Exit) -> LocalResult {
        result(
            self.problem,
            self.segs,
            &self.evals,
            exit,
            self.iterations,
            self.sensitivity_secs,
            self.qp_secs,
            self.qp.solves(),
        )
    }

    /// When the gaps are within tolerance and the samples clear, the fine
    /// check decides: certified ends the search `Converged`; else the
    /// clearance sampling is refined (up to [`MAX_SAMPLES`]) and the
    /// iterate looked at again.
    fn verify(&mut self, cur: &Merit) -> Result<Verdict, Exit> {
        if self.iterations < self.time_iterations
            || !(cur.theta <= self.s.tolerance && is_clear(cur.min_clearance) && !cur.beyond_limit)
        {
            return Ok(Verdict::NotYet);
        }
        let plan = Plan::from_segments(self.segs.clone());
        match check_plan_with(self.problem, self.sim, &plan, &self.stop, &mut |_| {}) {
            Ok(chk)
                if chk.touching_samples == 0
                    && chk.outside_samples == 0
                    && chk.limit_samples == 0
                    && chk.certificate.certified() =>
            {
                Err(Exit::at(LocalStatus::Converged, cur.min_clearance))
            }
            _ if self.samples < MAX_SAMPLES => {
                self.samples *= 2;
                self.qp.forget_clarabel();
                self.evals = self
                    .evaluate(&self.segs)
                    .ok_or_else(Exit::simulation_failed)?;
                Ok(Verdict::Refined)
            }
            _ => Ok(Verdict::NotYet),
        }
    }

    /// One SQP iteration from the iterate with gaps `c` and merit `cur`:
    /// the limits, the sensitivities, the QP and its step, the line search
    /// and the trust region, the splitting rule.
    fn step(&mut self, c: &[[f64; 12]], cur: &Merit) -> Result<(), Exit> {
        let at = |status| Exit::at(status, cur.min_clearance);
        if let Some(why) = self.stop.stop() {
            return Err(at(stopped_status(why)));
        }
        if self.iterations >= self.s.max_iterations {
            return Err(at(LocalStatus::IterationLimit));
        }
        let w = self.weight(cur.theta);
        self.iterations += 1;

        // Sensitivities: of each segment's end, and of active samples.
        let t0 = Instant::now();
        let sens = all_sensitivities(self.sim, &self.problem.quadrotor, &self.segs, &self.evals);
        self.sensitivity_secs += t0.elapsed().as_secs_f64();
        let sens = sens.ok_or_else(|| at(LocalStatus::SimulationFailed))?;
        if let Some(why) = self.stop.stop() {
            // The sensitivities took the rest of the time.
            return Err(at(stopped_status(why)));
        }
        let jacobians = end_jacobians(&sens);
        if let Some(last) = self.last_step.take()
            && self.s.quasi_newton
        {
            self.hessian.update(
                &last.steps,
                &last.jacobians,
                &jacobians,
                &last.gap_multipliers,
                w,
            );
        }

        let t1 = Instant::now();
        let solved = self.solve_qp(c, &sens, &jacobians, w);
        self.qp_secs += t1.elapsed().as_secs_f64();
        let Some(step) = solved.map_err(|_| at(LocalStatus::Stalled))? else {
            return self.shrink_trust(cur);
        };
        match self.line_search(&step.delta, w, cur.value) {
            Some((alpha, trial, evals)) => self.accept(alpha, trial, evals, &sens, step, jacobians),
            None => self.shrink_trust(cur),
        }
    }

    /// The QP at the current iterate (sensitivities `sens`, their end
    /// Jacobians `jacobians`), solved.
    fn solve_qp(
        &mut self,
        c: &[[f64; 12]],
        sens: &[SegmentSensitivities],
        jacobians: &[SegmentJacobian],
        w: f64,
    ) -> Result<Option<QpStep>, super::qp::SetupFailed> {
        let timed = !self.problem.scene.moving().is_empty();
        let layout = QpLayout {
            segments: self.segs.len(),
            samples: self.evals[0].samples.len(),
            witnesses: if timed { 0 } else { WITNESSES },
            limits: self.rule.limits.count(),
            timed,
        };
        let limits = StepLimits {
            trust: self.trust,
            hover: self.hover,
            max_actuator: self.max_actuator,
            tilt: self.tilt_limit,
            duration: (self.s.min_duration, self.s.max_duration),
        };
        if layout.witnesses > 0 {
            add_witnesses(self.problem, &self.segs, &mut self.evals, self.cap);
        }
        let qp = build_qp(
            self.problem,
            &self.rule,
            &self.segs,
            &self.evals,
            sens,
            jacobians,
            c,
            &self.hessian,
            layout,
            w,
            RHO,
            self.cap,
            &limits,
        );
        self.qp.solve(&qp)
    }

    /// The segments after a step `alpha·delta`, actuators and durations
    /// clamped to their ranges.
    fn trial(&self, delta: &[f64], alpha: f64) -> Vec<Segment> {
        let s = self.s;
        self.segs
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let dz = &delta[NV * i..NV * (i + 1)];
                let x = g.start.to_array();
                Segment {
                    start: State::from_array(std::array::from_fn(|v| x[v] + alpha * dz[v])),
                    actuators: Actuators(std::array::from_fn(|j| {
                        (g.actuators.0[j] + alpha * dz[12 + j]).clamp(0.0, self.max_actuator)
                    })),
                    duration: (g.duration + alpha * dz[16]).clamp(s.min_duration, s.max_duration),
                }
            })
            .collect()
    }

    /// Backtracking on the merit from `merit_now`: the first of
    /// [`LINE_SEARCH_TRIALS`] halving steps that lowers it, with its
    /// evaluations; `None` when none does or the stop fires.
    ///
    /// During the time iterations of a search from an exact plan, a step
    /// is also taken when it shortens the flight and keeps every gap
    /// within `polish_below`, clear of obstacles and within the limits (a
    /// funnel): from an exact plan the exact penalty's kink rejects every
    /// step that shortens the flight but opens the gaps to second order
    /// (the Maratos effect), and the Gauss–Newton steps that follow close
    /// gaps of that size quadratically.
    fn line_search(
        &self,
        delta: &[f64],
        w: f64,
        merit_now: f64,
    ) -> Option<(f64, Vec<Segment>, Vec<Eval>)> {
        let funnel = (self.iterations <= self.time_iterations).then_some(self.s.polish_below);
        let flight = Plan::duration_of(&self.segs);
        let mut alpha = 1.0;
        for _ in 0..LINE_SEARCH_TRIALS {
            if self.stop.should_stop() {
                return None;
            }
            let trial = self.trial(delta, alpha);
            if let Some(te) = self.evaluate(&trial) {
                let tc = gaps(self.problem, &trial, &te);
                let tm = merit(&trial, &tc, &te, &self.rule, w, RHO);
                let in_funnel = funnel.is_some_and(|f| {
                    tm.theta <= f
                        && is_clear(tm.min_clearance)
                        && !tm.beyond_limit
                        && Plan::duration_of(&trial) < flight
                });
                if tm.value < merit_now || in_funnel {
                    return Some((alpha, trial, te));
                }
            }
            alpha *= 0.5;
        }
        None
    }

    /// Takes the step found at `alpha`: the trust region grows after a full
    /// step and shrinks after a short one; the step is kept for the
    /// Hessian's update; then the splitting rule, with the old
    /// sensitivities as its indicator (a split starts the Hessian afresh).
    fn accept(
        &mut self,
        alpha: f64,
        trial: Vec<Segment>,
        evals: Vec<Eval>,
        sens: &[SegmentSensitivities],
        step: QpStep,
        jacobians: Vec<SegmentJacobian>,
    ) -> Result<(), Exit> {
        if alpha == 1.0 {
            self.trust = (self.trust * 2.0).min(4.0);
        } else if alpha < 0.25 {
            self.trust *= 0.5;
        }
        let steps = self
            .segs
            .iter()
            .zip(&trial)
            .map(|(a, b)| {
                let (za, zb) = (variables(a), variables(b));
                std::array::from_fn(|v| zb[v] - za[v])
            })
            .collect();
        self.last_step = Some(LastStep {
            steps,
            jacobians,
            gap_multipliers: step.gap_multipliers,
        });
        self.segs = trial;
        self.evals = evals;
        if self.segs.len() == sens.len()
            && split_long(self.problem, self.sim, &mut self.segs, Some(sens), self.s)
        {
            self.qp.forget_clarabel();
            self.last_step = None;
            self.hessian = Hessian::initial(
                self.segs.len(),
                &initial_diagonal(self.s.time_weight(self.problem), self.hover),
            );
            self.evals = self
                .evaluate(&self.segs)
                .ok_or_else(Exit::simulation_failed)?;
        }
        Ok(())
    }

    /// No step: the trust region shrinks, and the search stalls once it has
    /// collapsed.
    fn shrink_trust(&mut self, cur: &Merit) -> Result<(), Exit> {
        self.trust *= 0.25;
        if self.trust < 1e-8 {
            return Err(Exit::at(LocalStatus::Stalled, cur.min_clearance));
        }
        Ok(())
    }
}
