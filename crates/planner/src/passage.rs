//! Where the grown body can go: an adaptive grid over the bounds that
//! either **proves** that no path joins the start to the goal, or finds a
//! **corridor** of cells the body fits through, for the global search to
//! put segments along.
//!
//! **The grid.** The bounds are covered by cubic root cells (16 along the
//! longest side), each the root of an octree. A cell is judged by the part
//! of it inside the bounds (a valid centre lies there; a cell wholly
//! outside is blocked) and one distance, `d`, from that part's centre to
//! the nearest obstacle (`Scene::point_distance`: 0 inside a solid).
//! Distance is 1-Lipschitz, so every point of a closed box of
//! half-diagonal `r` lies between `d − r` and `d + r` from the obstacles.
//!
//! **What the body needs.** A ball of radius `ρ` at a point is clear
//! exactly when the point's distance exceeds `ρ`. The planners keep the
//! body, grown by the required clearance of
//! `ValidityRule` (the margin, ramping
//! to 0 at the start and the goal) less
//! `CONTACT_TOLERANCE`, out
//! of every obstacle, and its centre inside the bounds. A collision sphere
//! of radius `R` is such a ball; a collision box, turned any way, contains
//! the ball of its smallest half side. So a valid centre `p` has distance
//! above `need(p) = R + required(p) − CONTACT_TOLERANCE` (`R` the sphere's
//! radius or the box's smallest half side: for a box a necessary
//! condition only).
//!
//! **The proof.** A cell is *blocked* when `d + r < need_lo`, where
//! `need_lo` is the least need over the cell (the ramp taken at the cell's
//! nearest possible distance from each endpoint): then no point of the
//! cell is a valid centre. A continuous path of the centre from the start
//! to the goal passes through a chain of cells, each consecutive two
//! touching (26-connected, closed cells), each holding a valid point of
//! the path, so none blocked; the cells cover the bounds. So when the
//! start's cell and the goal's cell are not connected through cells that
//! are not blocked, **no valid path exists**, for any dynamics and any
//! planner that keeps the rule. The grid is refined where it cannot decide
//! (cells neither blocked nor wholly clear, in the start's region), up to a
//! finest cell and a budget of evaluated cells; refining changes what can
//! be proved, never what a proof says.
//!
//! **The corridor.** A cell is *good* when its centre keeps the guide's
//! ball clear (the sphere's radius, or a box's larger horizontal half
//! side, plus the required clearance) and the body hovering there (level,
//! the start's yaw) is valid for the planner's rule. When the start's and
//! the goal's cells are joined through good cells, the chain whose
//! narrowest centre keeps the most clearance is the corridor: its straight
//! moves are checked with the planner's own rule (a move that cuts a
//! corner is bridged, or its two cells refined) and drawn tight.
//! It is only a guide: the segments placed along it are closed by the SQP
//! and certified like any other.

use crate::global::OrdF64;
use quadplan_core::math::Vec3;
use quadplan_core::validity::CONTACT_TOLERANCE;
use quadplan_core::{Bounds, CollisionShape, Problem, Termination, ValidityRule};
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

/// Depth of the finest possible cell below a root (the integer units of a
/// cell's corner are root side / 2^MAX_DEPTH).
const MAX_DEPTH: u32 = 16;

/// Root cells along the bounds' longest side.
const ROOTS_ALONG_LONGEST: f64 = 16.0;

/// Safety added to every comparison of the proof, m: far above the
/// rounding of the distance queries, far below any passage that matters.
const PROOF_EPS: f64 = 1e-6;

/// The limits of one analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassageLimits {
    /// Cells evaluated at most (each one distance query).
    pub max_cells: usize,
    /// Smallest side a cell is refined to, m.
    pub finest: f64,
}

impl Default for PassageLimits {
    fn default() -> Self {
        Self {
            max_cells: 400_000,
            finest: 0.002,
        }
    }
}

/// What the body needs of a point's distance to the obstacles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Need<'p> {
    /// Radius of the ball the body always contains: the collision sphere's
    /// radius or the collision box's smallest half side, m.
    pub proof_radius: f64,
    /// Radius of the ball the corridor keeps clear: the sphere's radius or
    /// the box's larger horizontal half side, m.
    pub guide_radius: f64,
    /// The planner's rule: its margin and the endpoints its ramp starts at.
    pub rule: ValidityRule<'p>,
}

impl<'p> Need<'p> {
    /// What `problem`'s body needs at clearance `margin` (the planner's
    /// `clearance_margin`).
    pub fn of(problem: &'p Problem, margin: f64) -> Self {
        let shape = problem.quadrotor.collision_shape();
        let proof_radius = shape.inscribed_radius();
        let guide_radius = match shape {
            CollisionShape::Sphere(r) => r,
            CollisionShape::Box(s) => 0.5 * s[0].max(s[1]),
        };
        Self {
            proof_radius,
            guide_radius,
            rule: ValidityRule::new(problem, margin),
        }
    }

    /// The need away from the start and the goal: the proof's ball grown
    /// by the margin, m.
    pub fn full(&self) -> f64 {
        self.proof_radius + self.rule.margin
    }
}

/// How a cell is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// No point of it is a valid centre.
    Blocked,
    /// Undecided at its size.
    Open,
    /// Its centre is clear for the guide's ball, and the body hovering
    /// there is valid.
    Good,
}

#[derive(Clone, Copy, Debug)]
struct Cell {
    /// Its min corner in grid units.
    lo: [u32; 3],
    /// Its depth below a root.
    depth: u8,
    kind: Kind,
    /// Index of its first of 8 children; 0 for a leaf (roots are never
    /// children).
    child: u32,
    /// Upper bound over the cell of (distance − need), m: below 0 blocked.
    slack: f64,
    /// The centre's distance less the guide's need there, m.
    clear: f64,
}

/// What an analysis found.
#[derive(Clone, Debug)]
pub enum Passage {
    /// No path exists: the proof.
    Infeasible(Proof),
    /// A corridor of points from the start's position to the goal's, each
    /// straight move between two of them valid for the planner's rule at
    /// rest and level.
    Corridor(Vec<Vec3>),
    /// Neither, within the limits.
    Unknown {
        /// Cells evaluated.
        cells: usize,
        /// Side of the finest cell, m.
        finest: f64,
    },
}

/// A proof that no path joins the start to the goal.
#[derive(Clone, Debug, PartialEq)]
pub struct Proof {
    /// Distance the centre needs from every obstacle away from the start
    /// and the goal: the body's ball plus the margin, m.
    pub needed: f64,
    /// Distance from the obstacles that no way from the start to the goal
    /// keeps everywhere, as an upper bound in the terms of `needed` (every
    /// way passes a cell where even the best point is this close), m.
    pub widest: f64,
    /// Side of the finest cell the proof used, m.
    pub finest: f64,
    /// Cells evaluated.
    pub cells: usize,
    /// The blocked cells that touch the start's region, the wall that
    /// encloses it (at most [`MAX_LISTED_CELLS`]).
    pub blocking: Vec<Bounds>,
    /// Whether the proof is about a box body's inscribed ball (necessary,
    /// not sufficient: the box itself may need more).
    pub inscribed: bool,
}

/// Most blocking cells a [`Proof`] lists.
pub const MAX_LISTED_CELLS: usize = 20_000;

impl Proof {
    /// The proof in words, for a run's reason.
    pub fn message(&self) -> String {
        format!(
            "no path for the grown body: it needs {:.3} m of clearance ({}the clearance margin; less near the start and the goal), and every way from the start to the goal passes a place with at most {:.3} m (proved on a grid refined to {:.4} m where the proof needed it, {} cells)",
            self.needed,
            if self.inscribed {
                "the collision box's inscribed ball plus "
            } else {
                "the collision sphere plus "
            },
            self.widest.max(0.0),
            self.finest,
            self.cells
        )
    }
}

/// The adaptive grid.
struct Grid<'a> {
    problem: &'a Problem,
    need: Need<'a>,
    origin: Vec3,
    /// Side of a root cell, m.
    root: f64,
    /// Roots per axis.
    n: [u32; 3],
    cells: Vec<Cell>,
    /// Deepest depth a cell may be refined to.
    max_depth: u8,
    /// Deepest depth reached.
    deepest: u8,
}

impl<'a> Grid<'a> {
    fn new(problem: &'a Problem, need: Need<'a>, limits: &PassageLimits) -> Self {
        let b = problem.bounds;
        let ext: [f64; 3] = std::array::from_fn(|k| (b.max[k] - b.min[k]).max(1e-6));
        let root = ext.iter().copied().fold(0.0, f64::max) / ROOTS_ALONG_LONGEST;
        let n = ext.map(|e| ((e / root).ceil() as u32).max(1));
        let levels = (root / limits.finest.max(1e-6)).log2().ceil().max(0.0);
        let max_depth = (levels as u32).min(MAX_DEPTH) as u8;
        let mut g = Self {
            problem,
            need,
            origin: Vec3::new(b.min[0], b.min[1], b.min[2]),
            root,
            n,
            cells: Vec::new(),
            max_depth,
            deepest: 0,
        };
        let mut roots = Vec::new();
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    roots.push(([i, j, k].map(|v| v << MAX_DEPTH), 0u8));
                }
            }
        }
        g.cells = g.evaluate(&roots);
        g
    }

    /// Side of a cell at `depth`, in grid units.
    fn units(depth: u8) -> u32 {
        1 << (MAX_DEPTH - depth as u32)
    }

    /// Side of a cell at `depth`, m.
    fn side(&self, depth: u8) -> f64 {
        self.root / f64::from(1u32 << depth)
    }

    fn centre(&self, lo: &[u32; 3], depth: u8) -> Vec3 {
        let unit = self.root / f64::from(1u32 << MAX_DEPTH);
        let half = 0.5 * f64::from(Self::units(depth));
        Vec3::new(
            self.origin.x + (f64::from(lo[0]) + half) * unit,
            self.origin.y + (f64::from(lo[1]) + half) * unit,
            self.origin.z + (f64::from(lo[2]) + half) * unit,
        )
    }

    /// The part of a cell inside the bounds (where a valid centre may
    /// be): its centre and half-diagonal, or `None` when the cell lies
    /// wholly outside.
    fn inside(&self, lo: &[u32; 3], depth: u8) -> Option<(Vec3, f64)> {
        let (c, h) = (self.centre(lo, depth), 0.5 * self.side(depth));
        let b = &self.problem.bounds;
        let lo: [f64; 3] = std::array::from_fn(|k| (c[k] - h).max(b.min[k]));
        let hi: [f64; 3] = std::array::from_fn(|k| (c[k] + h).min(b.max[k]));
        if (0..3).any(|k| lo[k] > hi[k]) {
            return None;
        }
        let mid = Vec3::from_fn(|k, _| 0.5 * (lo[k] + hi[k]));
        let half = Vec3::from_fn(|k, _| 0.5 * (hi[k] - lo[k]));
        Some((mid, half.norm()))
    }

    fn bounds_of(&self, c: &Cell) -> Bounds {
        let p = self.centre(&c.lo, c.depth);
        let h = 0.5 * self.side(c.depth);
        Bounds {
            min: [p.x - h, p.y - h, p.z - h],
            max: [p.x + h, p.y + h, p.z + h],
        }
    }

    /// The cells at these corners and depths, judged (in parallel).
    fn evaluate(&self, at: &[([u32; 3], u8)]) -> Vec<Cell> {
        let need = &self.need;
        let guide = need.guide_radius + need.rule.margin;
        at.par_iter()
            .map(|&(lo, depth)| {
                let Some((p, r)) = self.inside(&lo, depth) else {
                    return Cell {
                        lo,
                        depth,
                        kind: Kind::Blocked,
                        child: 0,
                        slack: f64::NEG_INFINITY,
                        clear: f64::NEG_INFINITY,
                    };
                };
                let cap = guide.max(need.full()) + r + 0.01;
                let d = self.problem.scene.point_distance(&p, cap);
                let need_lo =
                    need.proof_radius + need.rule.required_within(&p, r) - CONTACT_TOLERANCE;
                let slack = d + r - need_lo;
                let clear = d - need.guide_radius - need.rule.required(&p);
                let kind = if slack < -PROOF_EPS {
                    Kind::Blocked
                } else if clear >= 0.0 && self.hover_is_valid(&p) {
                    Kind::Good
                } else {
                    Kind::Open
                };
                Cell {
                    lo,
                    depth,
                    kind,
                    child: 0,
                    slack,
                    clear,
                }
            })
            .collect()
    }

    /// Whether the body hovering at `p` (level, the start's yaw) is valid
    /// for the planner's rule: a collision box is not its ball.
    fn hover_is_valid(&self, p: &Vec3) -> bool {
        let mut state = quadplan_core::State::at_rest(*p);
        state.rotation.z = self.problem.start.rotation.z;
        self.need.rule.is_valid(self.problem, &state)
    }

    /// Splits these leaves into 8 children each.
    fn refine(&mut self, leaves: &[u32]) {
        let mut at = Vec::with_capacity(8 * leaves.len());
        for &i in leaves {
            let c = self.cells[i as usize];
            let half = Self::units(c.depth + 1);
            for k in 0..8u32 {
                let off = [k & 1, (k >> 1) & 1, (k >> 2) & 1].map(|b| b * half);
                at.push((std::array::from_fn(|a| c.lo[a] + off[a]), c.depth + 1));
            }
        }
        let children = self.evaluate(&at);
        for (n, &i) in leaves.iter().enumerate() {
            self.cells[i as usize].child = (self.cells.len() + 8 * n) as u32;
        }
        self.cells.extend(children);
        for &i in leaves {
            self.deepest = self.deepest.max(self.cells[i as usize].depth + 1);
        }
    }

    /// The leaf whose closed cell holds `p` (clamped into the grid).
    fn leaf_at(&self, p: &Vec3) -> u32 {
        let unit = self.root / f64::from(1u32 << MAX_DEPTH);
        let u: [u32; 3] = std::array::from_fn(|k| {
            let top = (self.n[k] << MAX_DEPTH) - 1;
            (((p[k] - self.origin[k]) / unit).floor().max(0.0) as u64).min(u64::from(top)) as u32
        });
        let r = u.map(|v| v >> MAX_DEPTH);
        let mut i = (r[0] + self.n[0] * (r[1] + self.n[1] * r[2])) as usize;
        while self.cells[i].child != 0 {
            let c = &self.cells[i];
            let shift = MAX_DEPTH - 1 - c.depth as u32;
            let k =
                ((u[0] >> shift) & 1) | (((u[1] >> shift) & 1) << 1) | (((u[2] >> shift) & 1) << 2);
            i = c.child as usize + k as usize;
        }
        i as u32
    }

    /// The leaves whose closed cells touch leaf `i`'s (itself left out).
    fn touching(&self, i: u32, out: &mut Vec<u32>, stack: &mut Vec<u32>) {
        let c = &self.cells[i as usize];
        let s = i64::from(Self::units(c.depth));
        let qlo: [i64; 3] = c.lo.map(|v| i64::from(v) - 1);
        let qhi: [i64; 3] = c.lo.map(|v| i64::from(v) + s + 1);
        self.leaves_in(qlo, qhi, i, out, stack);
    }

    /// The leaves (but `skip`) that meet the half-open box `qlo..qhi` of
    /// grid units; `stack` is the caller's scratch space.
    fn leaves_in(
        &self,
        qlo: [i64; 3],
        qhi: [i64; 3],
        skip: u32,
        out: &mut Vec<u32>,
        stack: &mut Vec<u32>,
    ) {
        out.clear();
        let rs = 1i64 << MAX_DEPTH;
        let range = |k: usize| {
            let a = qlo[k].max(0) / rs;
            let b = ((qhi[k] - 1) / rs).min(i64::from(self.n[k]) - 1);
            a..=b
        };
        stack.clear();
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    let n = &self.n;
                    stack.push((x + i64::from(n[0]) * (y + i64::from(n[1]) * z)) as u32);
                }
            }
        }
        while let Some(j) = stack.pop() {
            let d = &self.cells[j as usize];
            let ds = i64::from(Self::units(d.depth));
            let meets = (0..3).all(|k| {
                let lo = i64::from(d.lo[k]);
                lo < qhi[k] && qlo[k] < lo + ds
            });
            if !meets {
                continue;
            }
            if d.child == 0 {
                if j != skip {
                    out.push(j);
                }
            } else {
                stack.extend(d.child..d.child + 8);
            }
        }
    }

    /// Breadth-first search from leaf `from` along the steps between
    /// touching leaves that `pass` accepts: the leaves reached, and the
    /// chain of leaves to `to` when it is reached.
    fn flood(
        &self,
        from: u32,
        to: u32,
        pass: impl Fn(u32, u32) -> bool,
    ) -> (Vec<u32>, Option<Vec<u32>>) {
        let mut parent = vec![u32::MAX; self.cells.len()];
        let mut queue = VecDeque::from([from]);
        parent[from as usize] = from;
        let mut reached = vec![from];
        let (mut out, mut stack) = (Vec::new(), Vec::new());
        while let Some(i) = queue.pop_front() {
            if i == to {
                return (reached, Some(chain_back(&parent, from, to)));
            }
            self.touching(i, &mut out, &mut stack);
            for &j in &out {
                if parent[j as usize] == u32::MAX && pass(i, j) {
                    parent[j as usize] = i;
                    reached.push(j);
                    queue.push_back(j);
                }
            }
        }
        (reached, None)
    }

    /// The widest way from leaf `from` to leaf `to` along the steps `pass`
    /// accepts: the largest, over chains of touching leaves, of the least
    /// `value` along the chain, and that chain (of the widest, one of the
    /// least summed `cost`).
    fn widest(
        &self,
        from: u32,
        to: u32,
        pass: impl Fn(u32, u32) -> bool,
        value: impl Fn(&Cell) -> f64,
        cost: impl Fn(&Cell) -> u32,
    ) -> Option<(f64, Vec<u32>)> {
        // Labels are (narrowest value, −cost): of the widest chains, the
        // one of least cost (else, the values being capped, ties in open
        // space would be broken by the cells' order and the chain wander).
        let mut best = vec![(f64::NEG_INFINITY, 0u32); self.cells.len()];
        let mut parent = vec![u32::MAX; self.cells.len()];
        let mut heap = BinaryHeap::new();
        let first = value(&self.cells[from as usize]);
        best[from as usize] = (first, 0);
        parent[from as usize] = from;
        heap.push((OrdF64(first), Reverse(0u32), from));
        let (mut out, mut stack) = (Vec::new(), Vec::new());
        while let Some((OrdF64(w), Reverse(hops), i)) = heap.pop() {
            if i == to {
                return Some((w, chain_back(&parent, from, to)));
            }
            if (w, hops) != best[i as usize] {
                continue;
            }
            self.touching(i, &mut out, &mut stack);
            for &j in &out {
                if !pass(i, j) {
                    continue;
                }
                let v = w.min(value(&self.cells[j as usize]));
                let (bv, bh) = best[j as usize];
                let h = hops.saturating_add(cost(&self.cells[j as usize]));
                if v > bv || (v == bv && h < bh) {
                    best[j as usize] = (v, h);
                    parent[j as usize] = i;
                    heap.push((OrdF64(v), Reverse(h), j));
                }
            }
        }
        None
    }

    /// The leaves that meet the box of half side `rho` around `p`.
    fn near(&self, p: &Vec3, rho: f64, out: &mut Vec<u32>) {
        let unit = self.root / f64::from(1u32 << MAX_DEPTH);
        let qlo: [i64; 3] =
            std::array::from_fn(|k| ((p[k] - rho - self.origin[k]) / unit).floor() as i64);
        let qhi: [i64; 3] =
            std::array::from_fn(|k| ((p[k] + rho - self.origin[k]) / unit).ceil() as i64 + 1);
        self.leaves_in(qlo, qhi, u32::MAX, out, &mut Vec::new());
    }

    /// The point of leaf `i` a corridor passes: the centre of its part
    /// inside the bounds.
    fn point(&self, i: u32) -> Vec3 {
        let c = &self.cells[i as usize];
        self.inside(&c.lo, c.depth)
            .map_or_else(|| self.centre(&c.lo, c.depth), |(p, _)| p)
    }

    /// Whether cell `c`'s centre lies within `r` of the start or the goal.
    fn near_endpoint(&self, c: &Cell, r: f64) -> bool {
        let p = self.centre(&c.lo, c.depth);
        self.need.rule.endpoints.iter().any(|e| (p - e).norm() <= r)
    }

    /// Whether refining `c` may decide something: it is open, or
    /// (`strict`) good but too coarse to be sure to join its good
    /// neighbours.
    fn undecided(&self, c: &Cell, strict: bool) -> bool {
        c.kind == Kind::Open
            || strict && c.kind == Kind::Good && c.clear < 0.5 * self.side(c.depth) * 3f64.sqrt()
    }

    fn evaluated(&self) -> usize {
        self.cells.len()
    }

    /// The leaves to split this round: the two cells of a `broken`
    /// corridor step (a step that crosses a wall between two coarse cells),
    /// else the undecided cells of the widest `way`; and the undecided
    /// cells of the start's `region` within `max(2·need, 8·side)` of each.
    /// Undecided: an open cell, or (`strict`) a good one too coarse to be
    /// sure to join its good neighbours (its clearance below its
    /// half-diagonal).
    fn to_refine(
        &self,
        way: &[u32],
        broken: Option<[u32; 2]>,
        region: &[u32],
        strict: bool,
        near: &mut Vec<u32>,
    ) -> Vec<u32> {
        let splits = |c: &Cell| c.depth < self.max_depth && c.child == 0;
        let can_split = |c: &Cell| self.undecided(c, strict) && splits(c);
        let targets: Vec<u32> = match broken {
            Some(cells) => cells
                .into_iter()
                .filter(|&i| {
                    let c = &self.cells[i as usize];
                    splits(c) && c.kind != Kind::Blocked
                })
                .collect(),
            None => way
                .iter()
                .copied()
                .filter(|&i| can_split(&self.cells[i as usize]))
                .collect(),
        };
        let mut refine = vec![false; self.cells.len()];
        let mut in_region = vec![false; self.cells.len()];
        for &i in region {
            in_region[i as usize] = true;
        }
        let mut chosen = Vec::new();
        for &i in &targets {
            if !refine[i as usize] {
                refine[i as usize] = true;
                chosen.push(i);
            }
        }
        let rho_of = |c: &Cell| (2.0 * self.need.full()).max(8.0 * self.side(c.depth));
        for i in targets {
            let c = self.cells[i as usize];
            self.near(&self.centre(&c.lo, c.depth), rho_of(&c), near);
            for &j in near.iter() {
                if !refine[j as usize]
                    && in_region[j as usize]
                    && can_split(&self.cells[j as usize])
                {
                    refine[j as usize] = true;
                    chosen.push(j);
                }
            }
        }
        chosen
    }
}

/// The chain of leaves from `from` to `to` that a search's `parent` links
/// (each leaf's predecessor) trace back.
fn chain_back(parent: &[u32], from: u32, to: u32) -> Vec<u32> {
    let mut chain = vec![to];
    let mut k = to;
    while k != from {
        k = parent[k as usize];
        chain.push(k);
    }
    chain.reverse();
    chain
}

/// Analyses `problem` for a body that needs `need`, within `limits`, until
/// `stop` fires: a proof that no path exists, a corridor, or neither.
pub fn analyse<'p>(
    problem: &'p Problem,
    need: Need<'p>,
    limits: &PassageLimits,
    stop: &Termination,
) -> Passage {
    let mut grid = Grid::new(problem, need, limits);
    let (start, goal) = (problem.start.pos_in_world, problem.goal.pos_in_world);
    let mut near = Vec::new();
    // Whether good cells join only where the move between them is sure to
    // be clear: from the first corridor that crossed a wall between two
    // coarse cells on (most problems never need it, and it refines more).
    let mut strict = false;
    loop {
        let mut broken = None;
        let (s, g) = (grid.leaf_at(&start), grid.leaf_at(&goal));
        let open = |_: u32, j: u32| j == g || grid.cells[j as usize].kind != Kind::Blocked;
        let (region, chain) = grid.flood(s, g, open);
        if chain.is_none() {
            return Passage::Infeasible(proof(&grid, s, g, &region));
        }
        // The corridor may leave the start and reach the goal through
        // undecided cells near them (a start resting on a floor is never in
        // a cell whose centre keeps the full need).
        let near_end = |c: &Cell| {
            c.kind != Kind::Blocked
                && grid.near_endpoint(c, 2.0 * need.guide_radius + need.rule.margin)
        };
        let good_cell = |i: u32| {
            let c = &grid.cells[i as usize];
            i == g || near_end(c) || c.kind == Kind::Good
        };
        // Strict: two good cells join when the straight move between their
        // points keeps the guide's ball clear: along it the distance falls
        // at most 1 per metre from either end, so the clearances at the
        // ends must add up to the move's length (two coarse cells on
        // either side of a thin wall do not join).
        let good = |i: u32, j: u32| {
            let (a, b) = (&grid.cells[i as usize], &grid.cells[j as usize]);
            good_cell(i)
                && good_cell(j)
                && (!strict
                    || i == g
                    || j == g
                    || near_end(a)
                    || near_end(b)
                    || a.clear + b.clear >= (grid.point(i) - grid.point(j)).norm())
        };
        let (_, reached) = grid.flood(s, g, good);
        if reached.is_some() {
            // The way through Good cells whose centres keep the most
            // clearance at its narrowest (a BFS chain hugs corners).
            let (_, chain) = grid
                .widest(
                    s,
                    g,
                    good,
                    |c| if near_end(c) { f64::INFINITY } else { c.clear },
                    |_| 0,
                )
                .expect("the flood reached the goal");
            match corridor(&grid, &chain) {
                Ok(points) => return Passage::Corridor(points),
                Err(cells) => broken = Some(cells),
            }
        }
        let unknown = || Passage::Unknown {
            cells: grid.evaluated(),
            finest: grid.side(grid.deepest),
        };
        // Refine the undecided cells of the widest way (the way through
        // the start's region whose narrowest place is widest) and those
        // around them: there refining may block the way or open the
        // corridor. All of them at once, so the grid grows geometrically
        // (one place a round took thousands of rounds, each a search over
        // the whole grid).
        // Of the widest ways, the one through the fewest undecided cells:
        // the rest of the way needs no refining.
        let Some((_, way)) = grid.widest(
            s,
            g,
            open,
            |c| c.slack,
            |c| u32::from(grid.undecided(c, strict)),
        ) else {
            return unknown();
        };
        let was_broken = broken.is_some();
        let chosen = grid.to_refine(&way, broken, &region, strict, &mut near);
        if chosen.is_empty()
            || grid.evaluated() + 8 * chosen.len() > limits.max_cells
            || stop.should_stop()
        {
            return unknown();
        }
        strict |= was_broken;
        grid.refine(&chosen);
    }
}

/// The proof of a grid whose start leaf `s` reaches `region` and not the
/// goal leaf `g`.
fn proof(grid: &Grid, s: u32, g: u32, region: &[u32]) -> Proof {
    let mut inside = vec![false; grid.cells.len()];
    for &i in region {
        inside[i as usize] = true;
    }
    let (mut out, mut stack) = (Vec::new(), Vec::new());
    let mut blocking = Vec::new();
    let mut listed = vec![false; grid.cells.len()];
    'cells: for &i in region {
        grid.touching(i, &mut out, &mut stack);
        for &j in &out {
            if !inside[j as usize] && !listed[j as usize] {
                listed[j as usize] = true;
                blocking.push(grid.bounds_of(&grid.cells[j as usize]));
                if blocking.len() >= MAX_LISTED_CELLS {
                    break 'cells;
                }
            }
        }
    }
    let need = grid.need;
    Proof {
        needed: need.full(),
        widest: need.full()
            + grid
                .widest(s, g, |_, _| true, |c| c.slack, |_| 0)
                .map_or(f64::NEG_INFINITY, |w| w.0)
                .min(0.0),
        finest: grid.side(grid.deepest),
        cells: grid.evaluated(),
        blocking,
        inscribed: matches!(
            grid.problem.quadrotor.collision_shape(),
            CollisionShape::Box(_)
        ),
    }
}

/// The corridor of a chain of leaves from the start's to the goal's: the
/// start, the leaves' centres, the goal, drawn tight where a straight move
/// between two of them is valid for the rule (at rest and level); the
/// two cells of the first step that is not (and cannot be bridged).
fn corridor(grid: &Grid, chain: &[u32]) -> Result<Vec<Vec3>, [u32; 2]> {
    let problem = grid.problem;
    let mut points = vec![problem.start.pos_in_world];
    points.extend(
        chain[1..chain.len().saturating_sub(1)]
            .iter()
            .map(|&i| grid.point(i)),
    );
    points.push(problem.goal.pos_in_world);
    let rule = &grid.need.rule;
    let step = 0.5 * grid.side(grid.deepest).min(0.05);
    let valid = |a: &Vec3, b: &Vec3| rule.straight_is_valid(problem, a, b, step);
    // A step between the centres of two touching cells may cut a corner
    // (only the centres were judged): bridge it through a point off its
    // middle that both halves accept.
    let mut bridged = vec![points[0]];
    for (k, w) in points.windows(2).enumerate() {
        if !valid(&w[0], &w[1]) {
            // Two touching coarse cells on either side of a thin wall
            // are no corridor: the caller refines them.
            bridged.push(bridge(grid, &w[0], &w[1], &valid).ok_or([chain[k], chain[k + 1]])?);
        }
        bridged.push(w[1]);
    }
    let points = bridged;
    let mut tight = vec![points[0]];
    let mut i = 0;
    while i + 1 < points.len() {
        // The farthest point reachable in a straight move, looking on
        // while moves keep being valid.
        let mut j = i + 1;
        while j + 1 < points.len() && valid(&points[i], &points[j + 1]) {
            j += 1;
        }
        tight.push(points[j]);
        i = j;
    }
    Ok(tight)
}

/// A point near the middle of `a`–`b` (off it by up to 0.2 m, across the
/// move) through which both straight moves are `valid`, the one farthest
/// from the obstacles; `None` when there is none.
fn bridge(grid: &Grid, a: &Vec3, b: &Vec3, valid: &impl Fn(&Vec3, &Vec3) -> bool) -> Option<Vec3> {
    let d = b - a;
    let mid = a + d * 0.5;
    let u = if d.x.abs() < 0.9 * d.norm() {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let e1 = d.cross(&u).normalize();
    let e2 = d.cross(&e1).normalize();
    let mut best: Option<(f64, Vec3)> = None;
    for i in -4i32..=4 {
        for j in -4i32..=4 {
            let p = mid + e1 * (0.05 * f64::from(i)) + e2 * (0.05 * f64::from(j));
            let dist = grid.problem.scene.point_distance(&p, 10.0);
            if best.is_some_and(|(bd, _)| bd >= dist) {
                continue;
            }
            if valid(a, &p) && valid(&p, b) {
                best = Some((dist, p));
            }
        }
    }
    best.map(|(_, p)| p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::{Quadrotor, State};

    /// A room 4 × 2 × 2 m split at x = 2 by a 0.1 m wall with a square
    /// window of side `side` around (2, 1, 1); a sphere body of radius 0.15.
    fn window(side: f64) -> Problem {
        let h = side / 2.0;
        let b = |min: [f64; 3], max: [f64; 3]| Bounds { min, max };
        let boxes = vec![
            b([1.95, 0.0, 0.0], [2.05, 1.0 - h, 2.0]),
            b([1.95, 1.0 + h, 0.0], [2.05, 2.0, 2.0]),
            b([1.95, 1.0 - h, 0.0], [2.05, 1.0 + h, 1.0 - h]),
            b([1.95, 1.0 - h, 1.0 + h], [2.05, 1.0 + h, 2.0]),
        ];
        let quadrotor = Quadrotor {
            collision: Some(CollisionShape::Sphere(0.15)),
            ..Quadrotor::default()
        };
        let bounds = b([0.0, 0.0, 0.0], [4.0, 2.0, 2.0]);
        Problem::new(
            "window",
            quadrotor,
            State::at_rest(Vec3::new(0.7, 1.0, 1.0)),
            State::at_rest(Vec3::new(3.3, 1.0, 1.0)),
            boxes,
            Some(bounds),
        )
        .unwrap()
    }

    fn run(p: &Problem) -> Passage {
        analyse(
            p,
            Need::of(p, 0.05),
            &PassageLimits::default(),
            &Termination::never(),
        )
    }

    #[test]
    fn a_window_two_centimetres_too_narrow_is_proved_closed() {
        // The grown sphere needs 2 × 0.2 = 0.4 m.
        let Passage::Infeasible(proof) = run(&window(0.38)) else {
            panic!("not proved")
        };
        assert!((proof.needed - 0.2).abs() < 1e-12);
        assert!(proof.widest < 0.2 && proof.widest > 0.18, "{proof:?}");
        assert!(!proof.blocking.is_empty());
        assert!(
            proof.message().contains("needs 0.200 m"),
            "{}",
            proof.message()
        );
    }

    #[test]
    fn a_window_two_centimetres_wide_enough_gets_a_corridor_through_it() {
        let p = window(0.42);
        let Passage::Corridor(points) = run(&p) else {
            panic!("no corridor")
        };
        assert_eq!(points[0], p.start.pos_in_world);
        assert_eq!(*points.last().unwrap(), p.goal.pos_in_world);
        let rule = ValidityRule::new(&p, 0.05);
        for w in points.windows(2) {
            assert!(rule.straight_is_valid(&p, &w[0], &w[1], 0.005), "{w:?}");
        }
    }
}
