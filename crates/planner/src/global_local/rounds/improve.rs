//! Anytime improvement (`improve = true`): after the first exact plan the
//! run keeps shortening the flight until its time limit, the
//! `cost_threshold` or Stop.
//!
//! Two moves, alternated: **refinement** runs the local search again from
//! the best plan with the quasi-Newton Hessian (which learns the dynamics'
//! curvature and so moves the durations much farther per iteration than
//! the first plan's search, see [`crate::local`]) for as long as each
//! search ends shorter; **diversification** runs a new global round (the
//! earlier candidates' gaps penalised, the pool grown) and refines its
//! plan in turn, so a shorter route through other pool segments can win.
//! Every plan kept is exact and certified (a local search converges only
//! when the certified check passes) and strictly shorter than the one
//! before; each is an `improved` step.

use super::Run;
use crate::local::{LocalResult, LocalSettings, LocalStatus, SearchFrom};
use quadplan_core::{Plan, Segment, StepEvent, StepKind};

/// A refinement counts as shorter only by more than this fraction of the
/// flight (smaller gains end the refinement: they are the search's
/// rounding, not a new plan).
const MIN_GAIN: f64 = 1e-4;

impl Run<'_> {
    /// Whether the run improves and has an exact plan to improve on.
    pub(super) fn improving(&self) -> bool {
        self.s.improve && self.best.as_ref().is_some_and(|(score, _)| *score < 0.0)
    }

    /// The best plan's flight, s (infinite without one).
    pub(super) fn best_flight(&self) -> f64 {
        self.best
            .as_ref()
            .map_or(f64::INFINITY, |(_, b)| Plan::duration_of(b))
    }

    /// Whether a run without a time limit has improved for nothing: its
    /// last `max_rounds` rounds in a row found no shorter plan (with a time
    /// limit, the limit ends the improvement).
    pub(super) fn improvement_stale(&self) -> bool {
        self.stop.remaining_secs().is_none() && self.stale_rounds >= self.s.max_rounds
    }

    /// Whether improving is over: the cost threshold is reached (the time
    /// limit and Stop end the rounds themselves).
    pub(super) fn improvement_done(&self) -> bool {
        let threshold = self.s.cost_threshold;
        threshold > 0.0 && self.improving() && self.best_flight() <= threshold
    }

    /// A converged plan `segs` from a round: the best when it is the first
    /// or shorter than the best (an `improved` step unless it is the first),
    /// then refined.
    pub(super) fn offer_and_refine(&mut self, segs: Vec<Segment>) {
        let first = !self.improving();
        self.offer(segs.clone(), first);
        self.refine(segs);
    }

    /// Keeps `segs` as the best when shorter than the best (or `first`);
    /// an `improved` step for each that is not the first.
    fn offer(&mut self, segs: Vec<Segment>, first: bool) {
        let (d, before) = (Plan::duration_of(&segs), self.best_flight());
        if !(first || d < before * (1.0 - MIN_GAIN)) {
            return;
        }
        if !first {
            let plan = Plan::from_segments(segs.clone());
            let mut e = StepEvent::note(
                StepKind::Improved,
                self.elapsed(),
                format!("improved: flight {d:.4} s (was {before:.4} s)"),
            );
            e.plan_duration_secs = Some(d);
            e.within_tolerance = true;
            e.plan = Some(plan);
            self.events.event(e);
        }
        self.best = Some((-1.0, segs));
    }

    /// Local searches from `segs` with the quasi-Newton Hessian, each from
    /// the last one's plan, while each converges shorter; each shorter
    /// plan is offered.
    fn refine(&mut self, mut segs: Vec<Segment>) {
        let ls = LocalSettings {
            quasi_newton: true,
            ..self.s.local.clone()
        };
        loop {
            if self.stop.should_stop() || self.improvement_done() {
                return;
            }
            let r: LocalResult = self.local_search(segs.clone(), &ls, SearchFrom::ExactPlan);
            let shorter =
                Plan::duration_of(&r.segments) < Plan::duration_of(&segs) * (1.0 - MIN_GAIN);
            if r.status != LocalStatus::Converged || !shorter {
                return;
            }
            segs = r.segments;
            self.offer(segs.clone(), false);
        }
    }
}
