//! Plans on their way to the view or a table: [`PendingSamples`], the plans
//! handed to the sampling thread and not yet back, and how the app asks for
//! them and applies them when they arrive. Only the newest plan asked to be
//! shown is shown when it arrives; an older one is dropped as superseded.

use super::QuadplanApp;
use super::shared::ProblemDoc;
use crate::playback::ShownPlan;
use crate::sampling::{OnArrival, PlanSampler, Purpose, Sampled};
use eframe::egui;
use quadplan_core::{Plan, Problem, Simulator};
use std::sync::Arc;
use std::time::Duration;

/// The sampling thread and what is waiting on it.
pub(crate) struct PendingSamples {
    /// Samples plans for display off the UI thread (`None`: the thread
    /// could not start; plans are then sampled in place).
    sampler: Option<PlanSampler>,
    /// The newest plan asked to be shown, still being sampled.
    show: Option<u64>,
    /// Table windows whose samples are still being made.
    tables: usize,
    /// How long a frame may wait for pending samples (zero: never).
    pub wait: Duration,
    /// The problem as the sampler sees it, with the revision it was taken at.
    snapshot: Option<(u64, Arc<Problem>)>,
    woken: bool,
}

/// Where a submitted plan went.
pub(crate) enum Submitted {
    /// To the thread, with this id.
    Queued(u64),
    /// Sampled here (no thread): apply it at once.
    Here(Box<Sampled>),
}

impl PendingSamples {
    /// Starts the sampling thread (or, if it cannot start, samples in place).
    pub fn new() -> Self {
        Self {
            sampler: PlanSampler::new().ok(),
            show: None,
            tables: 0,
            wait: Duration::ZERO,
            snapshot: None,
            woken: false,
        }
    }

    /// No thread: every plan is sampled in place, as when the thread
    /// cannot start.
    #[cfg(test)]
    pub fn in_place() -> Self {
        Self {
            sampler: None,
            ..Self::new()
        }
    }

    /// Whether plans asked to be shown (or opened as tables) are still
    /// being sampled.
    pub fn is_sampling(&self) -> bool {
        self.show.is_some() || self.tables > 0
    }

    /// Hands `plan` to the thread against `doc`'s problem as it is now.
    pub fn submit(
        &mut self,
        label: String,
        plan: Plan,
        purpose: Purpose,
        doc: &ProblemDoc,
        sim: Box<dyn Simulator>,
    ) -> Submitted {
        let problem = match &self.snapshot {
            Some((rev, p)) if *rev == doc.rev => p.clone(),
            _ => {
                let p = Arc::new(doc.problem.clone());
                self.snapshot = Some((doc.rev, p.clone()));
                p
            }
        };
        if matches!(purpose, Purpose::Table) {
            self.tables += 1;
        }
        match &mut self.sampler {
            Some(sampler) => Submitted::Queued(sampler.submit(label, plan, problem, sim, purpose)),
            None => {
                let shown = ShownPlan::new(label, plan, &problem, sim.as_ref());
                self.show = None;
                Submitted::Here(Box::new(Sampled {
                    id: 0,
                    shown,
                    purpose,
                }))
            }
        }
    }

    /// The plan with this id is the one to show when it arrives.
    pub fn expect_show(&mut self, id: u64) {
        self.show = Some(id);
    }

    /// A plan asked to be shown is no longer wanted.
    pub fn forget_show(&mut self) {
        self.show = None;
    }

    /// Whether `s`, just arrived, is to be applied (false: a plan to show
    /// that a newer request superseded); it is no longer pending.
    pub fn accept(&mut self, s: &Sampled) -> bool {
        match s.purpose {
            Purpose::Show { .. } => {
                if self.sampler.is_some() && self.show != Some(s.id) {
                    return false;
                }
                self.show = None;
            }
            Purpose::Table => self.tables = self.tables.saturating_sub(1),
        }
        true
    }

    /// The samples that have arrived; the first call makes the thread
    /// repaint `ctx` after each result.
    pub fn ready(&mut self, ctx: &egui::Context) -> Vec<Sampled> {
        let Some(sampler) = &self.sampler else {
            return Vec::new();
        };
        if !self.woken {
            let ctx = ctx.clone();
            sampler.set_wake(move || ctx.request_repaint());
            self.woken = true;
        }
        sampler.ready()
    }

    /// Waits up to `timeout` for the next result (`None` without a thread).
    pub fn next(&self, timeout: Duration) -> Option<Sampled> {
        self.sampler.as_ref().and_then(|s| s.wait(timeout))
    }

    /// Whether there is a sampling thread.
    pub fn has_thread(&self) -> bool {
        self.sampler.is_some()
    }
}

impl QuadplanApp {
    /// Shows `plan` once it is sampled (off the UI thread), then sets the
    /// clock as `then` says. A newer request supersedes one not yet shown.
    pub(super) fn show_plan(
        &mut self,
        label: String,
        plan: Plan,
        step: Option<usize>,
        then: OnArrival,
    ) {
        if let Err(e) = self.request_show(label, plan, step, then) {
            self.shared
                .error(format!("cannot simulate: {}", e.join("; ")));
        }
    }

    pub(super) fn request_show(
        &mut self,
        label: String,
        plan: Plan,
        step: Option<usize>,
        then: OnArrival,
    ) -> Result<(), Vec<String>> {
        // Sampled here (no thread), the plan is already shown: nothing to
        // wait for.
        if let Some(id) = self.request_samples(label, plan, Purpose::Show { step, then })? {
            self.pending.expect_show(id);
        }
        Ok(())
    }

    /// Hands `plan` to the sampling thread and returns its id (or, without
    /// a thread, samples it here, applies it at once and returns `None`).
    pub(super) fn request_samples(
        &mut self,
        label: String,
        plan: Plan,
        purpose: Purpose,
    ) -> Result<Option<u64>, Vec<String>> {
        let sim = self.modules.simulator(&self.shared.registry)?;
        match self
            .pending
            .submit(label, plan, purpose, &self.shared.doc, sim)
        {
            Submitted::Queued(id) => Ok(Some(id)),
            Submitted::Here(s) => {
                self.apply_sampled(*s);
                Ok(None)
            }
        }
    }

    fn apply_sampled(&mut self, s: Sampled) {
        if !self.pending.accept(&s) {
            return; // superseded
        }
        match s.purpose {
            Purpose::Show { step, then } => self.shared.shown.arrive(s.shown, step, then),
            Purpose::Table => self.tables.open(s.shown.label, s.shown.samples),
        }
    }

    /// Whether plans asked to be shown (or opened as tables) are still
    /// being sampled.
    pub fn is_sampling(&self) -> bool {
        self.pending.is_sampling()
    }

    /// Lets each frame wait up to `wait` for pending samples before it
    /// draws (default zero: a frame never waits). For UI tests that step
    /// frames faster than a plan samples and expect it shown.
    pub fn with_sample_wait(mut self, wait: std::time::Duration) -> Self {
        self.pending.wait = wait;
        self
    }

    /// Blocks until every pending plan is sampled and applied, or `timeout`
    /// passes; whether nothing is pending. Never called by the UI itself.
    pub fn wait_for_samples(&mut self, timeout: std::time::Duration) -> bool {
        let deadline = std::time::Instant::now() + timeout;
        while self.is_sampling() {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                break;
            }
            match self.pending.next(left) {
                Some(s) => self.apply_sampled(s),
                None => break,
            }
        }
        !self.is_sampling()
    }

    /// Applies the samples that have arrived (waiting up to the sample wait
    /// for pending ones).
    pub(super) fn poll_sampler(&mut self, ctx: &egui::Context) {
        if !self.pending.has_thread() {
            return;
        }
        for s in self.pending.ready(ctx) {
            self.apply_sampled(s);
        }
        if self.is_sampling() && !self.pending.wait.is_zero() {
            self.wait_for_samples(self.pending.wait);
        }
        if self.is_sampling() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
    }
}
