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
//! * **Moving obstacles.** As in [`rrt`](crate::rrt): samples checked at
//!   their plan time, the goal only where its hover stays clear, waits as
//!   random controls; the points of the selection and of the witnesses
//!   carry the plan time (weight `time_weight`), so a node reached later at
//!   the same state, which a closing door may need, has a witness of its
//!   own instead of being dominated by the earlier one (cost is time).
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

use crate::kdtree::{KdTree, Layout};
use crate::rng::Rng;
use crate::tree::SamplingSettings;
use crate::tree::{Node, Point, Space, path_to, start_in_goal_region, tree_lines};
use quadplan_core::outcome::{Ending, Started, finished_plan};
use quadplan_core::{
    Capabilities, EventSink, Plan, PlanStatus, PlannerError, Problem, Segment, Simulator,
    StepEvent, StepKind, Termination,
};
use quadplan_core::{CrossCheck, TablePlanner};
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
            about: "Iterations at most; 0 for no limit (the caller's time limit ends the run).",
        },
    }
}

/// Stable Sparse RRT (registry name `sst`); see the [module docs](self).
#[derive(Clone, Copy, Debug, Default)]
pub struct Sst;

/// The tree, its active set and the witnesses.
struct Forest {
    nodes: Vec<Node>,
    points: KdTree<13>,
    /// Active: may be selected for extension.
    active: Vec<bool>,
    /// Still in the tree (inactive leaves are removed).
    alive: Vec<bool>,
    children: Vec<u32>,
    witnesses: KdTree<13>,
    representative: Vec<Option<usize>>,
}

impl Forest {
    /// The root alone, at the start (scaled: `root_point`), its own
    /// witness's representative.
    fn new(root: Node, root_point: Point) -> Self {
        let mut f = Forest {
            nodes: vec![root],
            points: KdTree::new(Layout::Widest),
            active: vec![true],
            alive: vec![true],
            children: vec![0],
            witnesses: KdTree::new(Layout::Widest),
            representative: vec![Some(0)],
        };
        f.points.push(root_point);
        f.witnesses.push(root_point);
        f
    }

    /// Best-first selection (Algorithm 3 of the paper).
    fn select(&self, target: &Point, radius2: f64, budget: usize) -> usize {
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

    /// The witness of `point`: the nearest one when it lies within squared
    /// distance `witness2`, else a new witness at `point` (with no
    /// representative yet).
    fn witness_of(&mut self, point: Point, witness2: f64) -> usize {
        match self.witnesses.nearest(&point, |_| true) {
            Some((w, d)) if d <= witness2 => w,
            _ => {
                self.representative.push(None);
                self.witnesses.push(point)
            }
        }
    }

    /// Adds `node` (scaled: `point`) as a child of its parent, active, and
    /// returns its index.
    fn add(&mut self, node: Node, point: Point) -> usize {
        let parent = node.parent.unwrap_or(0);
        self.nodes.push(node);
        self.points.push(point);
        self.active.push(true);
        self.alive.push(true);
        self.children.push(0);
        self.children[parent] += 1;
        self.nodes.len() - 1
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

    /// Nodes still in the tree.
    fn in_tree(&self) -> usize {
        self.alive.iter().filter(|a| **a).count()
    }
}

/// One run of SST: the forest and what the run has found so far.
struct SstRun<'a> {
    space: Space<'a>,
    s: &'a SstSettings,
    t_start: Instant,
    f: Forest,
    rng: Rng,
    /// Squared selection and witness radii.
    radius2: f64,
    witness2: f64,
    /// The best plan so far: its duration and segments.
    best: Option<(f64, Vec<Segment>)>,
    /// The node nearest the goal, with its weighted distance.
    closest: (f64, usize),
    /// The latest plan time of a node made.
    latest: f64,
    improvements: usize,
    iterations: usize,
    /// Nodes before this one were sent as exploration lines (pruned nodes
    /// stay drawn: the lines show what was explored).
    sent: usize,
}

impl<'a> SstRun<'a> {
    /// The setup: the forest of the root alone, the random stream of the
    /// seed.
    fn new(space: Space<'a>, s: &'a SstSettings, t_start: Instant) -> Self {
        let problem = space.problem;
        let f = Forest::new(Node::root(&space), space.point(&problem.start, 0.0));
        Self {
            closest: (space.goal_distance(&problem.start), 0),
            rng: Rng::for_item(s.sampling.seed, 4, 0),
            space,
            s,
            t_start,
            f,
            radius2: s.selection_radius.powi(2),
            witness2: s.witness_radius.powi(2),
            best: None,
            latest: 0.0,
            improvements: 0,
            iterations: 0,
            sent: 1,
        }
    }

    fn elapsed(&self) -> f64 {
        self.t_start.elapsed().as_secs_f64()
    }

    /// The extension loop, until `stop` fires or a limit is reached; the
    /// status it ends with.
    fn grow(&mut self, stop: &Termination, events: &mut dyn EventSink) -> PlanStatus {
        let ss = &self.s.sampling;
        loop {
            if let Some(why) = stop.stop() {
                break why.status();
            }
            if (self.s.max_iterations > 0 && self.iterations >= self.s.max_iterations)
                || self.f.nodes.len() >= ss.max_nodes
            {
                break PlanStatus::IterationLimit;
            }
            self.iterations += 1;
            if self.iterations.is_multiple_of(ss.progress_every) {
                let e = self.progress_event();
                events.event(e);
            }
            self.extend(events);
        }
    }

    /// A `Progress` event with the tree's lines since the last one.
    fn progress_event(&mut self) -> StepEvent {
        let active = self.f.active.iter().filter(|a| **a).count();
        let mut e = StepEvent::note(
            StepKind::Progress,
            self.elapsed(),
            format!(
                "{} iterations: {active} active nodes, {} in the tree, {} witnesses; best plan {}",
                self.iterations,
                self.f.in_tree(),
                self.f.witnesses.len(),
                self.best
                    .as_ref()
                    .map_or("none yet".to_string(), |b| format!("{:.3} s", b.0))
            ),
        );
        e.iterations = Some(self.iterations);
        e.exploration = Some(tree_lines(&self.f.nodes, self.sent));
        self.sent = self.f.nodes.len();
        e
    }

    /// One iteration: sample, select best-first, propagate; the new node is
    /// kept when it beats the best plan (branch and bound) and its
    /// witness's representative, which it then replaces.
    fn extend(&mut self, events: &mut dyn EventSink) {
        let space = &self.space;
        let (sampled, controls) = space.sample_state(&mut self.rng);
        let horizon = self.latest + space.s.max_duration;
        let goal_time = self.f.nodes[self.closest.1].cost;
        let target = space.target(&sampled, horizon, goal_time, &mut self.rng);
        let budget = space.s.nearest_budget();
        let sel = self.f.select(&target, self.radius2, budget);
        let (from, t0) = (self.f.nodes[sel].state, self.f.nodes[sel].cost);
        let Some(ext) = space.extend(&from, t0, &target, controls, &mut self.rng) else {
            return;
        };
        let cost = t0 + ext.segment.duration;
        if self.best.as_ref().is_some_and(|(c, _)| cost >= *c) {
            return;
        }
        let point = space.point(&ext.end, cost);
        let witness = self.f.witness_of(point, self.witness2);
        let peer = self.f.representative[witness];
        if peer.is_some_and(|p| self.f.nodes[p].cost <= cost) {
            return;
        }
        let node = Node {
            state: ext.end,
            parent: Some(sel),
            segment: ext.segment,
            cost,
        };
        let i = self.f.add(node, point);
        self.latest = self.latest.max(cost);
        if let Some(p) = peer {
            self.f.prune(p);
        }
        self.f.representative[witness] = Some(i);
        let dist = self.space.goal_distance(&ext.end);
        if dist < self.closest.0 {
            self.closest = (dist, i);
        }
        if ext.reaches_goal {
            self.improved(i, cost, events);
        }
    }

    /// The improvement: node `i`, in the goal region at `cost`, is the best
    /// plan so far; a `Progress` event carries it.
    fn improved(&mut self, i: usize, cost: f64, events: &mut dyn EventSink) {
        let segments = path_to(&self.f.nodes, i);
        self.improvements += 1;
        let plan = Plan::from_segments(segments.clone());
        let mut e = StepEvent::note(
            StepKind::Progress,
            self.elapsed(),
            format!(
                "better plan #{}: {cost:.3} s in {} segments (iteration {}, {} nodes)",
                self.improvements,
                segments.len(),
                self.iterations,
                self.f.nodes.len()
            ),
        );
        e.iterations = Some(self.iterations);
        e.plan_duration_secs = Some(cost);
        e.within_tolerance = true;
        e.plan = Some(plan);
        events.event(e);
        self.best = Some((cost, segments));
    }

    /// The end: the best plan (in the goal region, whatever stopped the
    /// run), else the path to the node nearest the goal.
    fn end(self, status: PlanStatus, planner: &str, stop: &Termination) -> Ending {
        let total = self.elapsed();
        let (problem, sim, seed) = (self.space.problem, self.space.sim, self.s.sampling.seed);
        let (status, segments) = match self.best {
            Some((_, segments)) => (PlanStatus::GoalRegion, segments),
            None => (status, path_to(&self.f.nodes, self.closest.1)),
        };
        // Not within tolerance of the goal state: at best in its region.
        let plan = (!segments.is_empty())
            .then(|| finished_plan(problem, sim, segments, planner, seed, false, stop));
        let summary = format!(
            " in {total:.3} s after {} iterations; {} nodes made, {} in the tree, {} witnesses; {} better plans{}",
            self.iterations,
            self.f.nodes.len(),
            self.f.in_tree(),
            self.f.witnesses.len(),
            self.improvements,
            plan.as_ref().map_or(String::new(), |p| format!(
                "; plan of {} segments, {:.3} s, goal error {:.3e}",
                p.segments.len(),
                p.duration_secs(),
                p.metrics.goal_gap.unwrap_or(f64::NAN)
            )),
        );
        Ending {
            status,
            plan,
            reason: None,
            summary,
            timings: vec![("total", total)],
            counts: Vec::new(),
            exploration: Some(tree_lines(&self.f.nodes, self.sent)),
        }
    }
}

impl TablePlanner for Sst {
    type Settings = SstSettings;

    const NAME: &'static str = "sst";

    const DESCRIPTION: &'static str = "Stable Sparse RRT (Li, Littlefield, Bekris, IJRR 2016): best-first selection of the least-cost active node within δ_BN of a sampled state, random actuator vectors around hover for random durations, and witnesses of radius δ_s that keep only the least-cost node near each and prune dominated ones. Keeps shortening the plan's duration until the time limit; reports each better plan. Plans join exactly; their goal error is what the goal region allows.";

    const CAPABILITIES: Capabilities = Capabilities {
        approximate_solutions: true,
        optimizing: true,
        ..Capabilities::NONE
    };

    fn cross_check(s: &SstSettings) -> Vec<CrossCheck> {
        s.sampling.cross_check()
    }

    fn at_goal(&self, problem: &Problem, sim: &dyn Simulator, s: &SstSettings) -> Option<Ending> {
        start_in_goal_region(problem, sim, Self::NAME, &s.sampling)
    }

    /// Runs with settings until `stop` fires or a limit is reached: the
    /// setup, the extension loop, the end.
    fn solve_with(
        &self,
        problem: &Problem,
        sim: &dyn Simulator,
        s: &SstSettings,
        started: Started,
        stop: &Termination,
        events: &mut dyn EventSink,
    ) -> Result<Ending, PlannerError> {
        let space = Space::new(problem, sim, &s.sampling, started.hover);
        let mut run = SstRun::new(space, s, started.t_start);
        let status = run.grow(stop, events);
        Ok(run.end(status, Self::NAME, stop))
    }
}
