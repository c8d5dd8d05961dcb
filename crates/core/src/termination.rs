//! [`Termination`]: when a long computation must stop (a cancel token and a
//! deadline), in the spirit of OMPL's `PlannerTerminationCondition`.
//!
//! Every loop that can take long (the global search's pool generation and
//! graph, each SQP iteration and its line search, the QP solver, the
//! sampling planners' trees, `check`) asks [`Termination::should_stop`]
//! often enough that a run returns within tens of milliseconds of its
//! limit. The overshoot is measured by `quadplan-cli bench overshoot`.
//!
//! The caller of [`Planner::solve`](crate::Planner::solve) builds it (the
//! CLI from `--time-limit` and Ctrl-C, the app from its time limit and
//! Stop, the bench from its time limit): a planner's time is not one of
//! its parameters.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The time limit of a run when its caller names none (`quadplan-cli
/// plan` without `--time-limit`, the app's default), s.
pub const DEFAULT_TIME_LIMIT_SECS: f64 = 10.0;

/// Why a [`Termination`] fired (its status as a run's is
/// [`Stop::status`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// [`CancelToken::cancel`] was called (the app's Stop, Ctrl-C).
    Cancelled,
    /// The deadline passed.
    TimeLimit,
}

/// Cancels a planner run from another thread. Cheap to clone.
#[derive(Clone, Debug, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A token not yet cancelled.
    pub fn new() -> Self {
        Self::default()
    }
    /// Asks the run to stop; it returns its best candidate promptly.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
    /// Whether [`Self::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// A cancel token and an optional deadline. Cheap to clone; clones share
/// the token.
#[derive(Clone, Debug, Default)]
pub struct Termination {
    cancel: CancelToken,
    deadline: Option<Instant>,
}

impl Termination {
    /// Never stops unless `cancel` is cancelled.
    pub fn new(cancel: CancelToken) -> Self {
        Self {
            cancel,
            deadline: None,
        }
    }

    /// Stops when `cancel` is cancelled or `secs` from now have passed (a
    /// limit that is not a finite number ≥ 0 counts as none).
    pub fn with_time_limit(cancel: CancelToken, secs: f64) -> Self {
        Self::new(cancel).within(secs)
    }

    /// Never stops.
    pub fn never() -> Self {
        Self::default()
    }

    /// This condition, also stopping `secs` from now if that is sooner.
    pub fn within(&self, secs: f64) -> Self {
        let deadline = if secs.is_finite() && secs >= 0.0 {
            Instant::now().checked_add(Duration::from_secs_f64(secs.min(1e9)))
        } else {
            None
        };
        self.until(deadline)
    }

    /// This condition, also stopping at `deadline` if that is sooner.
    pub fn until(&self, deadline: Option<Instant>) -> Self {
        let deadline = match (self.deadline, deadline) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        Self {
            cancel: self.cancel.clone(),
            deadline,
        }
    }

    /// Whether to stop now, and why.
    pub fn stop(&self) -> Option<Stop> {
        if self.cancel.is_cancelled() {
            Some(Stop::Cancelled)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(Stop::TimeLimit)
        } else {
            None
        }
    }

    /// Whether to stop now.
    pub fn should_stop(&self) -> bool {
        self.stop().is_some()
    }

    /// Whether the cancel token fired (not merely the deadline).
    pub fn is_cancelled(&self) -> bool {
        self.cancel.is_cancelled()
    }

    /// The deadline, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// Seconds left before the deadline (0 once passed); `None` without one.
    pub fn remaining_secs(&self) -> Option<f64> {
        self.deadline
            .map(|d| d.saturating_duration_since(Instant::now()).as_secs_f64())
    }

    /// The cancel token.
    pub fn cancel_token(&self) -> &CancelToken {
        &self.cancel
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_passed_deadline_stops_with_its_reason() {
        let t = Termination::with_time_limit(CancelToken::new(), 0.0);
        assert_eq!(t.stop(), Some(Stop::TimeLimit));
        assert_eq!(t.remaining_secs(), Some(0.0));
    }

    #[test]
    fn cancelling_stops_every_clone_and_wins_over_the_deadline() {
        let token = CancelToken::new();
        let t = Termination::with_time_limit(token.clone(), 0.0);
        let inner = t.within(100.0);
        assert_eq!(
            inner.deadline(),
            t.deadline(),
            "the sooner deadline is kept"
        );
        token.cancel();
        assert_eq!(inner.stop(), Some(Stop::Cancelled));
        assert!(t.is_cancelled());
    }

    #[test]
    fn no_limit_never_stops_and_bad_limits_mean_none() {
        assert_eq!(Termination::never().stop(), None);
        for secs in [f64::NAN, f64::INFINITY, -1.0] {
            let t = Termination::with_time_limit(CancelToken::new(), secs);
            assert_eq!(t.deadline(), None, "{secs}");
        }
        let far = Termination::never().within(1e300);
        assert!(far.deadline().is_some() && !far.should_stop());
    }
}
