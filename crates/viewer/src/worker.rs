//! The planner on a named worker thread, streaming its step events to the
//! UI through a channel. The UI polls [`PlannerRun::poll`] each frame and
//! never blocks on the planner.

use quadplan_core::{
    CancelToken, ParamValues, PlanOutcome, Planner, PlannerError, Problem, Simulator, StepEvent,
    Termination,
};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::thread::JoinHandle;
use std::time::Instant;

/// Name of the planner's thread (it shows in debuggers and `top -H`).
pub const PLANNER_THREAD_NAME: &str = "quadplan-planner";

/// What the worker sends.
#[derive(Debug)]
pub enum WorkerMessage {
    /// One planner step, as it happened.
    Event(Box<StepEvent>),
    /// The run ended: its outcome, or why the planner refused to run.
    Finished(Result<Box<PlanOutcome>, String>),
}

/// A planner running on its own thread.
pub struct PlannerRun {
    rx: Receiver<WorkerMessage>,
    cancel: CancelToken,
    handle: Option<JoinHandle<()>>,
    started: Instant,
    finished: bool,
}

impl PlannerRun {
    /// Starts `planner` on `problem` on a thread named
    /// [`PLANNER_THREAD_NAME`], handed `time_limit_secs` and this run's
    /// cancel token as its [`Termination`]. `wake` is called after each
    /// message (the app passes `egui::Context::request_repaint`).
    pub fn spawn(
        planner: Arc<dyn Planner>,
        simulator: Box<dyn Simulator>,
        problem: Problem,
        params: ParamValues,
        time_limit_secs: f64,
        wake: impl Fn() + Send + 'static,
    ) -> std::io::Result<Self> {
        let (tx, rx) = channel();
        let cancel = CancelToken::new();
        let token = cancel.clone();
        let handle = std::thread::Builder::new()
            .name(PLANNER_THREAD_NAME.into())
            .spawn(move || {
                let events_tx = tx.clone();
                let mut sink = |e: StepEvent| {
                    let _ = events_tx.send(WorkerMessage::Event(Box::new(e)));
                    wake();
                };
                let stop = Termination::with_time_limit(token, time_limit_secs);
                let result = planner
                    .solve(&problem, simulator.as_ref(), &params, &stop, &mut sink)
                    .map(Box::new)
                    .map_err(|e: PlannerError| e.to_string());
                let _ = tx.send(WorkerMessage::Finished(result));
                wake();
            })?;
        Ok(Self {
            rx,
            cancel,
            handle: Some(handle),
            started: Instant::now(),
            finished: false,
        })
    }

    /// Asks the planner to stop; it returns its best candidate promptly.
    pub fn cancel(&self) {
        self.cancel.cancel();
    }

    /// Whether [`Self::cancel`] was called.
    pub fn is_cancelling(&self) -> bool {
        self.cancel.is_cancelled()
    }

    /// Seconds since the run started.
    pub fn elapsed_secs(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Every message that arrived since the last call, without waiting. A
    /// planner thread that died without finishing (a panic) is reported as
    /// a `Finished` error.
    pub fn poll(&mut self) -> Vec<WorkerMessage> {
        let mut out = Vec::new();
        loop {
            match self.rx.try_recv() {
                Ok(m) => {
                    if matches!(m, WorkerMessage::Finished(_)) {
                        self.finished = true;
                    }
                    out.push(m);
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    if !self.finished {
                        self.finished = true;
                        out.push(WorkerMessage::Finished(Err(
                            "the planner stopped unexpectedly (it panicked)".into(),
                        )));
                    }
                    break;
                }
            }
        }
        if self.finished
            && let Some(h) = self.handle.take()
        {
            let _ = h.join();
        }
        out
    }
}

impl Drop for PlannerRun {
    fn drop(&mut self) {
        // Closing the app while planning: stop the planner, don't wait for it.
        self.cancel.cancel();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::{Capabilities, EventSink, ParamDescriptor, PlanStatus, StepKind};
    use std::time::Duration;

    /// A planner that reports its thread's name and waits for cancellation.
    struct Waiter;
    impl Planner for Waiter {
        fn name(&self) -> &str {
            "waiter"
        }
        fn description(&self) -> &str {
            ""
        }
        fn parameters(&self) -> Vec<ParamDescriptor> {
            Vec::new()
        }
        fn capabilities(&self) -> Capabilities {
            Capabilities::default()
        }
        fn solve(
            &self,
            _: &Problem,
            _: &dyn Simulator,
            _: &ParamValues,
            stop: &Termination,
            events: &mut dyn EventSink,
        ) -> Result<PlanOutcome, PlannerError> {
            let name = std::thread::current().name().unwrap_or("").to_string();
            events.event(StepEvent::note(StepKind::Progress, 0.0, name));
            while !stop.should_stop() {
                std::thread::sleep(Duration::from_millis(2));
            }
            Ok(PlanOutcome {
                status: stop.stop().map_or(PlanStatus::NotFound, |why| why.status()),
                plan: None,
                reason: None,
            })
        }
    }

    /// Polls `run` until it finishes (at most 10 s) and returns its result.
    fn finished(run: &mut PlannerRun) -> Result<Box<PlanOutcome>, String> {
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(10) {
            for m in run.poll() {
                if let WorkerMessage::Finished(r) = m {
                    return r;
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        panic!("not finished in 10 s");
    }

    /// The waiting planner on the demo problem with rk45, spawned with
    /// `time_limit` seconds.
    fn spawn_waiter(time_limit: f64) -> PlannerRun {
        let registry = quadplan_builtin::builtin_registry();
        let sim = registry
            .simulator("rk45", &ParamValues::default())
            .expect("rk45");
        PlannerRun::spawn(
            Arc::new(Waiter),
            sim,
            crate::demo::demo_problem(),
            ParamValues::default(),
            time_limit,
            || {},
        )
        .unwrap()
    }

    #[test]
    fn the_run_is_handed_its_time_limit() {
        let mut run = spawn_waiter(0.05);
        let outcome = finished(&mut run).unwrap();
        assert_eq!(outcome.status, PlanStatus::TimeLimit);
        assert!(!run.is_cancelling());
    }

    #[test]
    fn planner_runs_on_the_named_thread_and_stops_when_cancelled() {
        let mut run = spawn_waiter(1e6);
        let mut got = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(10);
        while got.is_empty() && Instant::now() < deadline {
            got.extend(run.poll());
            std::thread::sleep(Duration::from_millis(1));
        }
        match &got[0] {
            WorkerMessage::Event(e) => assert_eq!(e.description, PLANNER_THREAD_NAME),
            m => panic!("{m:?}"),
        }
        run.cancel();
        let t = Instant::now();
        let mut finished = None;
        while finished.is_none() && t.elapsed() < Duration::from_secs(10) {
            for m in run.poll() {
                if let WorkerMessage::Finished(r) = m {
                    finished = Some(r);
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let outcome = finished.expect("finished after cancel").unwrap();
        assert_eq!(outcome.status, PlanStatus::Cancelled);
        assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
    }
}
