//! The graph over the pool's ends and its cheapest path from the start to
//! the goal.

use super::PoolSegment;
use crate::kdtree::{KdTree, Layout};
use crate::metric::Metric;
use quadplan_core::{Problem, State, Termination};
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The graph of SPEC step 3: nodes are the start (0), the goal (1) and each
/// pool segment's start (`2 + 2j`) and end (`3 + 2j`); a segment is a
/// directed edge of weight 0; other edges join each node to its `k` nearest
/// neighbours (both ways), weighted by [`Metric::GLOBAL`].
pub struct Graph {
    nodes: Vec<State>,
    /// Adjacency: `(to, weight, is_segment)`.
    adj: Vec<Vec<(usize, f64, bool)>>,
}

/// A step of a path through the graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathStep {
    /// Follow pool segment `j`.
    Segment(usize),
    /// Jump (a gap for the local search to close) from node `a` to node `b`.
    Gap(usize, usize),
}

impl Graph {
    /// Builds the graph. Once `stop` fires, the remaining nodes get no
    /// neighbour edges (the caller then stops).
    pub fn new(problem: &Problem, pool: &[PoolSegment], k: usize, stop: &Termination) -> Self {
        let mut nodes = vec![problem.start, problem.goal];
        for p in pool {
            nodes.push(p.segment.start);
            nodes.push(p.end);
        }
        let tree = KdTree::from_points(
            nodes.iter().map(|n| Metric::GLOBAL.scaled(n)).collect(),
            Layout::Cycling,
        );
        let neighbours: Vec<Vec<(usize, f64)>> = nodes
            .par_iter()
            .map(|s| {
                if stop.should_stop() {
                    Vec::new()
                } else {
                    tree.k_nearest(&Metric::GLOBAL.scaled(s), k + 1)
                }
            })
            .collect();
        let mut adj = vec![Vec::new(); nodes.len()];
        for (a, list) in neighbours.iter().enumerate() {
            for &(b, d2) in list {
                if a != b {
                    adj[a].push((b, d2.sqrt(), false));
                    adj[b].push((a, d2.sqrt(), false));
                }
            }
        }
        for j in 0..pool.len() {
            adj[2 + 2 * j].push((3 + 2 * j, 0.0, true));
        }
        for list in &mut adj {
            list.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
            list.dedup_by_key(|x| (x.0, x.2));
        }
        Self { nodes, adj }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.adj.iter().map(Vec::len).sum()
    }

    /// The state of node `i`.
    pub fn node(&self, i: usize) -> &State {
        &self.nodes[i]
    }

    /// Multiplies the weight of the gap edge `a`–`b` (both ways) by `factor`
    /// (`f64::INFINITY` removes it).
    pub fn penalise(&mut self, a: usize, b: usize, factor: f64) {
        for (x, y) in [(a, b), (b, a)] {
            for e in self.adj[x].iter_mut().filter(|e| e.0 == y && !e.2) {
                e.1 *= factor;
            }
        }
    }

    /// Adds a gap edge between nodes `a` and `b` (both ways), weighted by
    /// their [`Metric::GLOBAL`] distance: the passage corridor's chain, joined whether or
    /// not the nodes are each other's nearest neighbours.
    pub fn join(&mut self, a: usize, b: usize) {
        let w = Metric::GLOBAL.distance(&self.nodes[a], &self.nodes[b]);
        for (x, y) in [(a, b), (b, a)] {
            if !self.adj[x].iter().any(|e| e.0 == y && !e.2) {
                self.adj[x].push((y, w, false));
            }
        }
    }

    /// Makes every path begin with pool segment `j` (which starts at the
    /// start state: a righting move): the start's only edge leads to the
    /// segment's start, whose only edge is the segment.
    pub fn begin_with_segment(&mut self, j: usize) {
        let to = 2 + 2 * j;
        self.adj[0] = vec![(to, 0.0, false)];
        self.adj[to].retain(|e| e.2);
        for (a, list) in self.adj.iter_mut().enumerate().skip(1) {
            if a != to {
                list.retain(|e| e.0 != 0 && e.0 != to);
            }
        }
    }

    /// Dijkstra's cheapest path from the start to the goal.
    pub fn shortest_path(&self) -> Option<(Vec<PathStep>, f64)> {
        let n = self.nodes.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut prev: Vec<Option<(usize, bool)>> = vec![None; n];
        let mut heap = BinaryHeap::new();
        dist[0] = 0.0;
        heap.push(Reverse((OrdF64(0.0), 0usize)));
        while let Some(Reverse((OrdF64(d), u))) = heap.pop() {
            if u == 1 {
                break;
            }
            if d > dist[u] {
                continue;
            }
            for &(v, w, seg) in &self.adj[u] {
                let nd = d + w;
                if nd < dist[v] {
                    dist[v] = nd;
                    prev[v] = Some((u, seg));
                    heap.push(Reverse((OrdF64(nd), v)));
                }
            }
        }
        if !dist[1].is_finite() {
            return None;
        }
        let mut steps = Vec::new();
        let mut v = 1;
        while let Some((u, seg)) = prev[v] {
            steps.push(if seg {
                PathStep::Segment((u - 2) / 2)
            } else {
                PathStep::Gap(u, v)
            });
            v = u;
        }
        steps.reverse();
        Some((steps, dist[1]))
    }
}

/// An `f64` ordered by `total_cmp`, for heaps.
#[derive(Clone, Copy, PartialEq)]
pub(crate) struct OrdF64(pub(crate) f64);
impl Eq for OrdF64 {}
impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrdF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}
