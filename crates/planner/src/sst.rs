//! Stable Sparse RRT (registry name `sst`): Li, Littlefield and Bekris,
//! "Asymptotically optimal sampling-based kinodynamic planning", IJRR 35(5),
//! 2016, Algorithms 3–6.
//!
//! * **Best-first selection.** Sample a state (as [`rrt`](crate::rrt)
//!   does, with its goal bias); among the active nodes within
//!   [`SstSettings::selection_radius`] (`δ_BN`) of it, select the one with
//!   the least cost (time from the start); if none, the nearest active node.
//! * **Monte-Carlo propagation.** A random actuator vector around hover for
//!   a random duration, validated exactly as in `rrt`.
//! * **Witnesses.** The new node's nearest witness, or a new witness at the
//!   node when none lies within [`SstSettings::witness_radius`] (`δ_s`). The
//!   node is kept only when it is the best (least cost) node the witness
//!   has seen; the witness's previous representative becomes inactive, and
//!   inactive leaves are removed from the tree, up the chain of inactive
//!   parents that become leaves.
//! * **Branch and bound.** Once a plan is found, nodes costing at least as
//!   much as it are not added.
//!
//! The run keeps improving the plan's duration until the time limit (or
//! `max_iterations`); each better plan is reported by a `Progress` event
//! carrying it. Plans join exactly by construction, as in `rrt`.
//!
//! **Measured** (release, one thread, 5 seeds, 10 s, default parameters):
//! a plan in the goal region of `wall.toml` on 2 seeds (then 4 and 5 better
//! ones, down to 4.8 s and 5.5 s of flight), of `clear.toml` on 1: the
//! witnesses' sparsity costs the first solution more time than `rrt`
//! needs. The tree stays at about 85% of the nodes made.
//!
//! **Determinism.** Single-threaded, one random stream from `seed`: the
//! same seed gives the same plan when `max_iterations`, not the time limit,
//! ends the run.

use crate::nn::NearIndex;
use crate::outcome::finished_plan;
use crate::rng::Rng;
use crate::rrt::{
    Node, SamplingSettings, Space, attaching, finish, path_to, prepare, start_in_goal_region,
    tree_lines, validate_params,
};
use quadplan_core::{
    Actuators, CancelToken, Capabilities, EventSink, ParamDescriptor, ParamValues, Plan,
    PlanOutcome, PlanStatus, Planner, PlannerError, Problem, Segment, Simulator, StepEvent,
    StepKind, Termination,
};
use std::time::Instant;

quadplan_core::settings_table! {
    /// Settings of [`Sst`]: the sampling settings of `rrt` and SST's radii.
    #[derive(Clone, Debug, PartialEq)]
    pub struct SstSettings {
        /// Run, goal region, sampler and propagation (every parameter of `rrt`,
        /// same names and defaults).
        pub sampling: SamplingSettings { nested },
        /// `δ_BN`: radius of the best-first selection, in the weighted state
        /// distance.
        pub selection_radius: f64 {
            default: 0.5, range: [0.0, 100.0],
            about: "δ_BN: among active nodes this near the sampled state (weighted state distance), the one of least cost is extended.",
        },
        /// `δ_s`: radius of a witness's neighbourhood, in the weighted state
        /// distance.
        pub witness_radius: f64 {
            default: 0.2, range: [0.0, 100.0],
            about: "δ_s: a node is kept only when it is the least-cost node within this distance of its witness (weighted state distance).",
        },
        pub max_iterations: usize {
            default: 0, range: [0, 1_000_000_000],
            about: "Iterations at most; 0 for no limit (the time limit ends the run).",
        },
    }
}

/// Stable Sparse RRT (registry name `sst`); see the [module docs](self).
#[derive(Clone, Copy, Debug, Default)]
pub struct Sst;

/// The tree, its active set and the witnesses.
struct Forest {
    nodes: Vec<Node>,
    points: NearIndex,
    /// Active: may be selected for extension.
    active: Vec<bool>,
    /// Still in the tree (inactive leaves are removed).
    alive: Vec<bool>,
    children: Vec<u32>,
    witnesses: NearIndex,
    representative: Vec<Option<usize>>,
}

impl Forest {
    /// Best-first selection (Algorithm 3 of the paper).
    fn select(&self, target: &[f64; 12], radius2: f64, budget: usize) -> usize {
        let mut best_near: Option<(f64, usize)> = None;
        self.points.within(target, radius2, |i, _| {
            let c = self.nodes[i].cost;
            // Ties go to the lower index, so the result is independent of
            // the order the index visits points in.
            if self.active[i] && best_near.is_none_or(|(bc, bi)| c < bc || (c == bc && i < bi)) {
                best_near = Some((c, i));
            }
        });
        match best_near {
            Some((_, i)) => i,
            None => self
                .points
                .nearest_within_budget(target, |i| self.active[i], budget)
                .map_or(0, |b| b.0),
        }
    }

    /// The nearest witness and its squared distance.
    fn nearest_witness(&self, q: &[f64; 12]) -> Option<(usize, f64)> {
        self.witnesses.nearest(q, |_| true)
    }

    /// Makes `node` inactive and removes inactive leaves up the tree
    /// (Algorithm 6 of the paper).
    fn prune(&mut self, node: usize) {
        self.active[node] = false;
        let mut x = node;
        while x != 0 && self.alive[x] && !self.active[x] && self.children[x] == 0 {
            self.alive[x] = false;
            let Some(parent) = self.nodes[x].parent else {
                break;
            };
            self.children[parent] -= 1;
            x = parent;
        }
    }
}

impl Sst {
    /// Runs with settings.
    pub fn solve_with(
        &self,
        problem: &Problem,
        sim: &dyn Simulator,
        s: &SstSettings,
        cancel: &CancelToken,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError> {
        let t_start = Instant::now();
        let elapsed = || t_start.elapsed().as_secs_f64();
        let ss = &s.sampling;
        let hover = match prepare(problem, sim)? {
            Ok(h) => h,
            Err(e) => {
                let d = format!("finished: NotFound; no hover actuator value: {e}");
                return Ok(finish(events, t_start, PlanStatus::NotFound, None, d, &[]));
            }
        };
        if let Some(done) = start_in_goal_region(problem, sim, self.name(), ss, events) {
            return Ok(done);
        }
        let space = Space::new(problem, sim, ss, hover);
        let stop = Termination::with_time_limit(cancel.clone(), ss.time_limit);
        let mut rng = Rng::for_item(ss.seed, 4, 0);
        let root_point = space.scaled(&problem.start);
        let mut f = Forest {
            nodes: vec![Node {
                state: problem.start,
                parent: None,
                segment: Segment {
                    start: problem.start,
                    actuators: Actuators::uniform(hover),
                    duration: 0.0,
                },
                cost: 0.0,
            }],
            points: NearIndex::new(),
            active: vec![true],
            alive: vec![true],
            children: vec![0],
            witnesses: NearIndex::new(),
            representative: vec![Some(0)],
        };
        f.points.push(root_point);
        f.witnesses.push(root_point);
        let (radius2, witness2) = (s.selection_radius.powi(2), s.witness_radius.powi(2));
        let mut best: Option<(f64, Vec<Segment>)> = None;
        let mut closest = (space.goal_distance(&problem.start), 0usize);
        let mut improvements = 0usize;
        let mut iterations = 0usize;
        // Nodes before this one were sent as exploration lines (pruned
        // nodes stay drawn: the lines show what was explored).
        let mut sent = 1usize;
        let status = loop {
            if let Some(why) = stop.stop() {
                break why.status();
            }
            if (s.max_iterations > 0 && iterations >= s.max_iterations)
                || f.nodes.len() >= ss.max_nodes
            {
                break PlanStatus::IterationLimit;
            }
            iterations += 1;
            if iterations.is_multiple_of(ss.progress_every) {
                let active = f.active.iter().filter(|a| **a).count();
                let mut e = StepEvent::note(
                    StepKind::Progress,
                    elapsed(),
                    format!(
                        "{iterations} iterations: {active} active nodes, {} in the tree, {} witnesses; best plan {}",
                        f.alive.iter().filter(|a| **a).count(),
                        f.witnesses.len(),
                        best.as_ref()
                            .map_or("none yet".to_string(), |b| format!("{:.3} s", b.0))
                    ),
                );
                e.iterations = Some(iterations);
                e.exploration = Some(tree_lines(&f.nodes, sent));
                sent = f.nodes.len();
                events.event(e);
            }
            let (sampled, controls) = space.sample_state(&mut rng);
            let target = space.scaled(&sampled);
            let sel = f.select(&target, radius2, ss.nearest_budget());
            let Some(ext) = space.extend(&f.nodes[sel].state, &target, controls, &mut rng) else {
                continue;
            };
            let cost = f.nodes[sel].cost + ext.segment.duration;
            if best.as_ref().is_some_and(|(c, _)| cost >= *c) {
                continue;
            }
            let point = space.scaled(&ext.end);
            let witness = match f.nearest_witness(&point) {
                Some((w, d)) if d <= witness2 => w,
                _ => {
                    f.representative.push(None);
                    f.witnesses.push(point)
                }
            };
            let peer = f.representative[witness];
            if peer.is_some_and(|p| f.nodes[p].cost <= cost) {
                continue;
            }
            f.nodes.push(Node {
                state: ext.end,
                parent: Some(sel),
                segment: ext.segment,
                cost,
            });
            f.points.push(point);
            f.active.push(true);
            f.alive.push(true);
            f.children.push(0);
            f.children[sel] += 1;
            let i = f.nodes.len() - 1;
            if let Some(p) = peer {
                f.prune(p);
            }
            f.representative[witness] = Some(i);
            let dist = space.goal_distance(&ext.end);
            if dist < closest.0 {
                closest = (dist, i);
            }
            if ext.reaches_goal {
                let segments = path_to(&f.nodes, i);
                improvements += 1;
                let plan = Plan::from_segments(segments.clone());
                let mut e = StepEvent::note(
                    StepKind::Progress,
                    elapsed(),
                    format!(
                        "better plan #{improvements}: {cost:.3} s in {} segments (iteration {iterations}, {} nodes)",
                        segments.len(),
                        f.nodes.len()
                    ),
                );
                e.iterations = Some(iterations);
                e.plan_duration_secs = Some(cost);
                e.within_tolerance = true;
                e.plan = Some(plan);
                events.event(e);
                best = Some((cost, segments));
            }
        };
        let total = elapsed();
        let (status, plan) = match best {
            Some((_, segments)) => {
                // In the goal region, whatever stopped the run.
                let _ = status;
                (
                    PlanStatus::GoalRegion,
                    // Not within tolerance of the goal state: in its region.
                    Some(finished_plan(
                        problem,
                        sim,
                        segments,
                        self.name(),
                        ss.seed,
                        false,
                        &stop,
                    )),
                )
            }
            None => {
                let segments = path_to(&f.nodes, closest.1);
                (
                    status,
                    (!segments.is_empty()).then(|| {
                        finished_plan(problem, sim, segments, self.name(), ss.seed, false, &stop)
                    }),
                )
            }
        };
        let description = format!(
            "finished: {status:?} in {total:.3} s after {iterations} iterations; {} nodes made, {} in the tree, {} witnesses; {} better plans{}",
            f.nodes.len(),
            f.alive.iter().filter(|a| **a).count(),
            f.witnesses.len(),
            improvements,
            plan.as_ref().map_or(String::new(), |p| format!(
                "; plan of {} segments, {:.3} s, goal error {:.3e}",
                p.segments.len(),
                p.duration_secs(),
                p.metrics.goal_gap.unwrap_or(f64::NAN)
            )),
        );
        Ok(finish(
            &mut attaching(events, tree_lines(&f.nodes, sent)),
            t_start,
            status,
            plan,
            description,
            &[("total", total)],
        ))
    }
}

impl Planner for Sst {
    fn name(&self) -> &str {
        "sst"
    }

    fn description(&self) -> &str {
        "Stable Sparse RRT (Li, Littlefield, Bekris, IJRR 2016): best-first selection of the least-cost active node within δ_BN of a sampled state, random actuator vectors around hover for random durations, and witnesses of radius δ_s that keep only the least-cost node near each and prune dominated ones. Keeps shortening the plan's duration until the time limit; reports each better plan. Plans join exactly; their goal error is what the goal region allows."
    }

    fn parameters(&self) -> Vec<ParamDescriptor> {
        SstSettings::parameters()
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            exact_goal: false,
            approximate_solutions: true,
            optimizing: true,
            multithreaded: false,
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
        let s = SstSettings::from_params(params);
        self.solve_with(problem, simulator, &s, cancel, events)
    }
}
