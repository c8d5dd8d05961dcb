//! The tree machinery shared by the sampling planners [`rrt`](crate::rrt),
//! [`sst`](crate::sst) and [`rrt+sqp`](crate::rrt_sqp): the state space
//! ([`Space`]: distance, sampler, validated propagation), the tree's
//! [`Node`]s and the path from the root, the RRT loop ([`grow_rrt`]), and
//! what a sampling run adds to the shared beginning
//! ([`start`](quadplan_core::outcome::start)): the start already in the
//! goal region. (The tree's last lines ride on the `Ending` the planners
//! return.)
//!
//! **Invariant.** Node 0 is the root at the problem's start; every other
//! node's state is the last sample of its segment's simulation from its
//! parent's state (the state `check_plan` computes), so the segments from
//! the root to any node join exactly.

mod end;
mod settings;
mod space;

pub(crate) use end::start_in_goal_region;
pub use settings::{GoalRegion, SamplingSettings};
pub(crate) use space::{Point, Space};

use crate::kdtree::{KdTree, Layout};
use crate::rng::Rng;
use quadplan_core::{
    Actuators, EventSink, Exploration, ExplorationLayer, PlanStatus, Segment, State, StepEvent,
    StepKind, Termination,
};
use std::time::Instant;

/// A node of a tree: its state and the segment that reached it from its
/// parent.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Node {
    pub state: State,
    pub parent: Option<usize>,
    /// The segment from the parent's state to `state` (unused at the root).
    pub segment: Segment,
    /// Time from the root (the sum of the segments' durations): the plan
    /// time at which the node's state is reached, s.
    pub cost: f64,
}

impl Node {
    /// The root of a tree in `space`: the problem's start, reached by a
    /// segment of 0 s at hover.
    pub fn root(space: &Space<'_>) -> Self {
        let start = space.problem.start;
        Node {
            state: start,
            parent: None,
            segment: Segment {
                start,
                actuators: Actuators::uniform(space.hover),
                duration: 0.0,
            },
            cost: 0.0,
        }
    }
}

/// The segments from the root to `node`.
pub(crate) fn path_to(nodes: &[Node], mut node: usize) -> Vec<Segment> {
    let mut out = Vec::new();
    while let Some(p) = nodes[node].parent {
        out.push(nodes[node].segment);
        node = p;
    }
    out.reverse();
    out
}

/// What a finished tree search hands back.
pub(crate) struct TreeResult {
    /// How it ended.
    pub status: PlanStatus,
    /// The segments of the plan: into the goal region when `reached`, else to
    /// the node nearest the goal (empty when the tree is only the root).
    pub segments: Vec<Segment>,
    /// Whether the plan ends in the goal region.
    pub reached: bool,
    /// Tree size at the end.
    pub nodes: usize,
    /// Iterations done.
    pub iterations: usize,
    /// Time in nearest-neighbour scans, s.
    pub nearest_secs: f64,
    /// The tree edges not yet sent in a progress event.
    pub tail: Exploration,
}

/// The RRT loop, until a node reaches the goal region, `stop` fires (the
/// caller's time limit, or a share of it) or the tree has `max_nodes`.
/// `round` picks the random stream (0 for `rrt`; `rrt+sqp` grows a fresh
/// tree each round).
pub(crate) fn grow_rrt(
    space: &Space<'_>,
    round: u64,
    stop: &Termination,
    t_start: Instant,
    events: &mut dyn EventSink,
) -> TreeResult {
    let s = space.s;
    let problem = space.problem;
    let mut rng = Rng::for_item(s.seed, 3, round);
    let root = Node::root(space);
    let mut nodes = vec![root];
    let mut points: KdTree<13> = KdTree::new(Layout::Widest);
    points.push(space.point(&problem.start, 0.0));
    // The latest node's plan time.
    let mut latest = 0.0f64;
    let mut closest = (space.goal_distance(&problem.start), 0usize);
    let mut nearest_secs = 0.0;
    let mut iterations = 0usize;
    // Nodes before this one were sent as exploration lines.
    let mut sent = 1usize;
    let status = loop {
        if let Some(why) = stop.stop() {
            break why.status();
        }
        if nodes.len() >= s.max_nodes {
            break PlanStatus::IterationLimit;
        }
        iterations += 1;
        let (sampled, controls) = space.sample_state(&mut rng);
        let goal_time = nodes[closest.1].cost;
        let target = space.target(&sampled, latest + s.max_duration, goal_time, &mut rng);
        let t = Instant::now();
        let near = points
            .nearest_within_budget(&target, |_| true, s.nearest_budget())
            .map_or(0, |b| b.0);
        nearest_secs += t.elapsed().as_secs_f64();
        let (from, t0) = (nodes[near].state, nodes[near].cost);
        if let Some(ext) = space.extend(&from, t0, &target, controls, &mut rng) {
            let cost = t0 + ext.segment.duration;
            latest = latest.max(cost);
            nodes.push(Node {
                state: ext.end,
                parent: Some(near),
                segment: ext.segment,
                cost,
            });
            points.push(space.point(&ext.end, cost));
            let i = nodes.len() - 1;
            let dist = space.goal_distance(&ext.end);
            if dist < closest.0 {
                closest = (dist, i);
            }
            if ext.reaches_goal {
                return TreeResult {
                    status: PlanStatus::GoalRegion,
                    segments: path_to(&nodes, i),
                    reached: true,
                    nodes: nodes.len(),
                    iterations,
                    nearest_secs,
                    tail: tree_lines(&nodes, sent),
                };
            }
        }
        if iterations.is_multiple_of(s.progress_every) {
            let mut e = StepEvent::note(
                StepKind::Progress,
                t_start.elapsed().as_secs_f64(),
                format!(
                    "{iterations} iterations, tree of {} nodes; nearest to the goal at weighted distance {:.3}",
                    nodes.len(),
                    closest.0
                ),
            );
            e.iterations = Some(iterations);
            e.exploration = Some(tree_lines(&nodes, sent));
            sent = nodes.len();
            events.event(e);
        }
    };
    TreeResult {
        status,
        segments: path_to(&nodes, closest.1),
        reached: false,
        nodes: nodes.len(),
        iterations,
        nearest_secs,
        tail: tree_lines(&nodes, sent),
    }
}

/// The tree edges of `nodes[from..]` as exploration lines (each from its
/// segment's start to the node's state); a new tree when `from` is 1 (the
/// root has no edge).
pub(crate) fn tree_lines(nodes: &[Node], from: usize) -> Exploration {
    Exploration::from_pairs(
        ExplorationLayer::Tree,
        from <= 1,
        nodes
            .iter()
            .skip(from.max(1))
            .map(|n| (n.segment.start.pos_in_world, n.state.pos_in_world)),
    )
}
