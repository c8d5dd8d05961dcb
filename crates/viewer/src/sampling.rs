//! Sampling plans for display off the UI thread. Showing a plan means
//! re-simulating every segment finely ([`ShownPlan::new`]); for a long plan
//! that takes seconds, so the UI hands it to a thread named
//! [`SAMPLER_THREAD_NAME`] and shows the plan when its samples arrive on a
//! channel. While the planner streams candidates faster than they can be
//! sampled, only the newest one waiting is sampled.

use crate::playback::ShownPlan;
use quadplan_core::{Plan, Problem, Simulator};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Name of the sampling thread.
pub const SAMPLER_THREAD_NAME: &str = "quadplan-sampler";

/// What to do with the playback clock when a shown plan arrives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OnArrival {
    /// Keep the time (clamped to the new plan).
    Keep,
    /// Pause at this time (clamped).
    PauseAt(f64),
    /// Play from the start.
    PlayFromStart,
}

/// What a plan is sampled for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Purpose {
    /// The view: the plan of `step` (none: a file or the result), then the
    /// clock as `then` says. Only the newest request of this kind counts.
    Show {
        /// The step whose plan it is.
        step: Option<usize>,
        /// The clock on arrival.
        then: OnArrival,
    },
    /// A table window of its samples.
    Table,
}

/// One plan to sample.
pub struct Request {
    /// Numbered in order of submission.
    pub id: u64,
    /// Its label.
    pub label: String,
    /// The plan.
    pub plan: Plan,
    /// The problem it is sampled against.
    pub problem: Arc<Problem>,
    /// The simulator.
    pub simulator: Box<dyn Simulator>,
    /// What for.
    pub purpose: Purpose,
}

/// A sampled plan, back from the thread.
#[derive(Debug)]
pub struct Sampled {
    /// The request's id.
    pub id: u64,
    /// The plan with its samples.
    pub shown: ShownPlan,
    /// What it was for.
    pub purpose: Purpose,
}

type Wake = Arc<Mutex<Option<Box<dyn Fn() + Send>>>>;

/// The sampling thread and its channels. Dropping it closes the request
/// channel; the thread ends after the plan in hand (not waited for).
pub struct PlanSampler {
    tx: Option<Sender<Request>>,
    rx: Receiver<Sampled>,
    next_id: u64,
    wake: Wake,
}

impl PlanSampler {
    /// Starts the thread.
    pub fn new() -> std::io::Result<Self> {
        let (tx, requests) = channel::<Request>();
        let (results, rx) = channel();
        let wake: Wake = Arc::new(Mutex::new(None));
        let waker = wake.clone();
        std::thread::Builder::new()
            .name(SAMPLER_THREAD_NAME.into())
            .spawn(move || {
                while let Ok(first) = requests.recv() {
                    let mut batch = vec![first];
                    batch.extend(requests.try_iter());
                    let newest_show = batch
                        .iter()
                        .rposition(|r| matches!(r.purpose, Purpose::Show { .. }));
                    for (k, r) in batch.into_iter().enumerate() {
                        if matches!(r.purpose, Purpose::Show { .. }) && Some(k) != newest_show {
                            continue; // superseded before it was sampled
                        }
                        let shown =
                            ShownPlan::new(r.label, r.plan, &r.problem, r.simulator.as_ref());
                        let sent = results.send(Sampled {
                            id: r.id,
                            shown,
                            purpose: r.purpose,
                        });
                        if sent.is_err() {
                            return;
                        }
                        if let Some(w) = waker.lock().ok().as_deref().and_then(Option::as_ref) {
                            w();
                        }
                    }
                }
            })?;
        Ok(Self {
            tx: Some(tx),
            rx,
            next_id: 1,
            wake,
        })
    }

    /// Sets what the thread calls after each result (the app passes
    /// `egui::Context::request_repaint`).
    pub fn set_wake(&self, wake: impl Fn() + Send + 'static) {
        if let Ok(mut w) = self.wake.lock() {
            *w = Some(Box::new(wake));
        }
    }

    /// Queues a plan; returns its id.
    pub fn submit(
        &mut self,
        label: String,
        plan: Plan,
        problem: Arc<Problem>,
        simulator: Box<dyn Simulator>,
        purpose: Purpose,
    ) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        if let Some(tx) = &self.tx {
            let _ = tx.send(Request {
                id,
                label,
                plan,
                problem,
                simulator,
                purpose,
            });
        }
        id
    }

    /// Results that have arrived, without waiting.
    pub fn ready(&self) -> Vec<Sampled> {
        self.rx.try_iter().collect()
    }

    /// Waits up to `timeout` for the next result.
    pub fn wait(&self, timeout: Duration) -> Option<Sampled> {
        self.rx.recv_timeout(timeout).ok()
    }
}
