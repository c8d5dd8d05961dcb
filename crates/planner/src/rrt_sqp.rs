//! `rrt+sqp`: a kinodynamic RRT plan handed to the local search of
//! `global-local` ([`local_search`](crate::local::local_search)) as its first candidate, every segment
//! a variable, to snap it to the exact goal state (all 12 variables within
//! `tolerance`, default 1e-6).
//!
//! The RRT runs for at most [`RrtSqpSettings::rrt_time_limit`] (and half
//! the time limit). When it reaches the goal region, its plan is the
//! candidate; when it does not, the path to its node nearest the goal is
//! (the local search closed the rest on most seeds of `clear.toml` and
//! `wall.toml` tried). When the local search fails, a new round grows a
//! fresh tree (the next random stream of the seed) and tries again, until
//! the time limit. The plan is deterministic for a seed when every RRT
//! round reaches the goal region before its time limit.
//!
//! At the time limit without a snapped plan, the run reports the best RRT
//! plan: status `GoalRegion` when it lies in the goal region (but not at
//! the exact goal), else `Approximate` (the time limit in its reason).

use crate::local::{LocalSettings, LocalStatus, local_search_observed, sqp_iteration_event};
use crate::outcome::{finished_plan, start_within_tolerance};
use crate::rrt::{
    SamplingSettings, Space, deadline_after, finish, grow_rrt, prepare, validate_params,
};
use quadplan_core::{
    CancelToken, Capabilities, EventSink, ParamDescriptor, ParamValues, Plan, PlanOutcome,
    PlanStatus, Planner, PlannerError, Problem, Simulator, StepEvent, StepKind, Termination,
};
use std::time::Instant;

quadplan_core::settings_table! {
    /// Settings of [`RrtSqp`]: the RRT's, and the local search's.
    #[derive(Clone, Debug, PartialEq)]
    pub struct RrtSqpSettings {
        /// The RRT (every parameter of `rrt`, same names and defaults).
        pub rrt: SamplingSettings { nested },
        /// Why 0.5 s: on `clear.toml` and `wall.toml`, 5 seeds each, it
        /// solved all in a median 0.96 s and 0.72 s, against 2.5 s and 2.6 s
        /// with 2 s, because the local search closes the gap from the path
        /// to the nearest node as well as from a plan in the goal region.
        pub rrt_time_limit: f64 {
            default: 0.5, range: [0.001, 1e6], unit: "s",
            about: "Longest one round's RRT may run before its plan (or the path to its node nearest the goal) goes to the local search; at most half the time left.",
        },
        pub tolerance: f64 {
            default: 1e-6, range: [1e-12, 1.0],
            about: "Largest allowed gap at start, joints and goal after the local search (max over the 12 state variables).",
        },
        pub sqp_max_iterations: usize {
            default: 60, range: [1, 10_000],
            about: "SQP iterations of the local search at most.",
        },
        pub max_segment_duration: f64 {
            default: 0.4, range: [0.01, 10.0], unit: "s",
            about: "Segments longer than this are split in the local search.",
        },
        pub local_clearance_margin: f64 {
            default: 0.05, range: [0.0, 1.0], unit: "m",
            about: "Clearance the local search keeps from obstacles and the bounds.",
        },
        pub duration_weight: f64 {
            default: 1.0, range: [0.0, 1e3],
            about: "Weight of the time objective ½Σt² in the local search.",
        },
    }
}

/// RRT, then the local search of `global-local` (registry name `rrt+sqp`);
/// see the [module docs](self).
#[derive(Clone, Copy, Debug, Default)]
pub struct RrtSqp;

impl RrtSqp {
    /// Runs with settings.
    pub fn solve_with(
        &self,
        problem: &Problem,
        sim: &dyn Simulator,
        s: &RrtSqpSettings,
        cancel: &CancelToken,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError> {
        let t_start = Instant::now();
        let elapsed = || t_start.elapsed().as_secs_f64();
        let hover = match prepare(problem, sim)? {
            Ok(h) => h,
            Err(e) => {
                let d = format!("finished: NotFound; no hover actuator value: {e}");
                return Ok(finish(events, t_start, PlanStatus::NotFound, None, d, &[]));
            }
        };
        let seed = s.rrt.seed;
        if let Some(done) =
            start_within_tolerance(problem, sim, self.name(), seed, s.tolerance, events)
        {
            return Ok(done);
        }
        let space = Space::new(problem, sim, &s.rrt, hover);
        let deadline = deadline_after(t_start, s.rrt.time_limit);
        let stop = Termination::new(cancel.clone()).until(Some(deadline));
        let (mut rrt_secs, mut local_secs) = (0.0, 0.0);
        // The fallback: the RRT plan nearest the goal so far, and whether it
        // is in the goal region.
        let mut fallback: Option<(f64, bool, Plan)> = None;
        let mut status = PlanStatus::TimeLimit;
        let mut solved: Option<Plan> = None;
        for round in 0u64.. {
            if cancel.is_cancelled() {
                status = PlanStatus::Cancelled;
                break;
            }
            let now = Instant::now();
            if now >= deadline {
                status = PlanStatus::TimeLimit;
                break;
            }
            let remaining = deadline.duration_since(now).as_secs_f64();
            let t_rrt = Instant::now();
            let rrt_stop =
                Termination::with_time_limit(cancel.clone(), s.rrt_time_limit.min(0.5 * remaining));
            let r = grow_rrt(&space, round, &rrt_stop, t_start, events);
            rrt_secs += t_rrt.elapsed().as_secs_f64();
            let rrt_plan = (!r.segments.is_empty()).then(|| {
                finished_plan(
                    problem,
                    sim,
                    r.segments.clone(),
                    self.name(),
                    seed,
                    false,
                    &stop,
                )
            });
            let mut e = StepEvent::note(
                StepKind::Progress,
                elapsed(),
                format!(
                    "round {}: rrt {}: {} iterations, tree of {} nodes, plan of {} segments{}",
                    round + 1,
                    if r.reached {
                        "reached the goal region"
                    } else {
                        "did not reach the goal region"
                    },
                    r.iterations,
                    r.nodes,
                    r.segments.len(),
                    rrt_plan.as_ref().map_or(String::new(), |p| format!(
                        ", goal error {:.3e}",
                        p.metrics.goal_gap.unwrap_or(f64::NAN)
                    )),
                ),
            );
            e.iterations = Some(r.iterations);
            e.plan_duration_secs = rrt_plan.as_ref().map(Plan::duration_secs);
            e.plan = rrt_plan.clone();
            e.exploration = Some(r.tail.clone());
            events.event(e);
            if r.status == PlanStatus::Cancelled {
                status = PlanStatus::Cancelled;
                break;
            }
            let Some(rrt_plan) = rrt_plan else { continue };
            let gap = rrt_plan.metrics.goal_gap.unwrap_or(f64::INFINITY);
            if fallback
                .as_ref()
                .is_none_or(|(g, reached, _)| (r.reached, -gap) > (*reached, -*g))
            {
                fallback = Some((gap, r.reached, rrt_plan));
            }

            let t_local = Instant::now();
            let mut ls = LocalSettings::new(deadline);
            ls.tolerance = s.tolerance;
            ls.max_iterations = s.sqp_max_iterations;
            ls.clearance_margin = s.local_clearance_margin;
            ls.duration_weight = s.duration_weight;
            ls.max_segment_duration = s.max_segment_duration;
            let tolerance = s.tolerance;
            let local = local_search_observed(problem, sim, r.segments, &ls, cancel, &mut |it| {
                events.event(sqp_iteration_event(
                    it,
                    elapsed(),
                    round as usize + 1,
                    tolerance,
                ));
            });
            local_secs += t_local.elapsed().as_secs_f64();
            let ok = local.status == LocalStatus::Converged;
            let mut e = StepEvent::note(
                StepKind::LocalSearch,
                elapsed(),
                format!(
                    "round {}: local search {:?} after {} SQP iterations; largest gap {:.3e}, {} segments, min clearance {:.3} m",
                    round + 1,
                    local.status,
                    local.iterations,
                    local.violations.max(),
                    local.segments.len(),
                    local.min_clearance
                ),
            );
            e.iterations = Some(local.iterations);
            e.violations = Some(local.violations.clone());
            e.within_tolerance = ok;
            let local_plan = Plan::from_segments(local.segments.clone());
            e.plan_duration_secs = Some(local_plan.duration_secs());
            e.plan = Some(local_plan);
            events.event(e);
            if ok {
                status = PlanStatus::Solved;
                solved = Some(finished_plan(
                    problem,
                    sim,
                    local.segments,
                    self.name(),
                    seed,
                    true,
                    &stop,
                ));
                break;
            }
            if local.status == LocalStatus::Cancelled {
                status = PlanStatus::Cancelled;
                break;
            }
        }
        let timings = [
            ("rrt", rrt_secs),
            ("local", local_secs),
            ("total", elapsed()),
        ];
        let (status, plan, what) = match (solved, fallback) {
            (Some(p), _) => (status, Some(p), "snapped to the exact goal"),
            (None, Some((_, reached, p))) => {
                let status = if reached && status == PlanStatus::TimeLimit {
                    PlanStatus::GoalRegion
                } else {
                    status
                };
                let what = if reached {
                    "the best RRT plan, in the goal region but not at the exact goal"
                } else {
                    "the RRT plan nearest the goal, outside the goal region"
                };
                (status, Some(p), what)
            }
            (None, None) => (status, None, "no plan"),
        };
        let d = format!(
            "finished: {status:?} in {:.3} s (rrt {rrt_secs:.3} s, local search {local_secs:.3} s); {what}",
            elapsed()
        );
        Ok(finish(events, t_start, status, plan, d, &timings))
    }
}

impl Planner for RrtSqp {
    fn name(&self) -> &str {
        "rrt+sqp"
    }

    fn description(&self) -> &str {
        "A kinodynamic RRT plan (as planner rrt; the path to the nearest node when the goal region is not reached in its share of the time) handed to the SQP local search of global-local as its first candidate, every segment a variable, to join all 12 state variables at the exact goal state within the tolerance while keeping clear of obstacles. Falls back to the RRT plan when the local search fails."
    }

    fn parameters(&self) -> Vec<ParamDescriptor> {
        RrtSqpSettings::parameters()
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            exact_goal: true,
            approximate_solutions: true,
            optimizing: false,
            multithreaded: true,
        }
    }

    fn solve(
        &self,
        problem: &Problem,
        simulator: &dyn Simulator,
        params: &ParamValues,
        cancel: &CancelToken,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError> {
        validate_params(params, &self.parameters())?;
        let s = RrtSqpSettings::from_params(params);
        self.solve_with(problem, simulator, &s, cancel, events)
    }
}
