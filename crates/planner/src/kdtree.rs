//! The k-d tree of this crate: points of dimension `D` (scaled states),
//! nearest by squared Euclidean distance. One structure serves the global
//! search's graph (built once, `k` nearest) and the sampling planners' trees
//! (growing, nearest with a filter and a budget, all within a radius).
//!
//! The points added before the last rebuild are arranged as an implicit
//! balanced tree (`order`, with each node's split axis in `axes`); those
//! added since form a tail that every query scans. The tree is rebuilt when
//! the tail exceeds `4·√n + 64` points.
//!
//! Measured on `clear.toml` (test profile): with a linear scan over every
//! node, nearest-neighbour queries took 84% of a 10 s RRT run at 40 000
//! nodes; the growing tree brings them to a few per cent.
//!
//! **Layout and determinism.** The [`Layout`] fixes how the tree splits
//! (axis and leaf size), hence the order in which a query visits points and
//! so which of equally near points a query returns: a query's answer is a
//! function of the layout and the points in the order they were added.

/// How a [`KdTree`] splits its points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Layout {
    /// Each level splits on the next axis in turn (`depth mod D`), down to
    /// single points: for a tree built once over states of similar spread
    /// in each axis (the global search's graph).
    Cycling,
    /// Each node splits on the axis of the widest spread of its points, and
    /// slices of at most 8 points are scanned, not split: for the sampling
    /// planners' growing trees, whose scaled states spread far more in
    /// position than in rate (cycling through the axes would prune poorly).
    #[default]
    Widest,
}

impl Layout {
    /// Slices of at most this many points are scanned, not split.
    fn leaf(self) -> usize {
        match self {
            Layout::Cycling => 1,
            Layout::Widest => 8,
        }
    }
}

/// Points of dimension `D`, nearest by squared Euclidean distance; see the
/// [module docs](self).
#[derive(Clone, Debug)]
pub struct KdTree<const D: usize> {
    points: Vec<[f64; D]>,
    /// Indices `0..built` arranged as an implicit balanced k-d tree.
    order: Vec<usize>,
    /// Split axis of the node at each position of `order`.
    axes: Vec<u8>,
    built: usize,
    layout: Layout,
}

impl<const D: usize> Default for KdTree<D> {
    fn default() -> Self {
        Self::new(Layout::default())
    }
}

/// Squared Euclidean distance.
#[inline]
fn d2<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut d = 0.0;
    for i in 0..D {
        let e = a[i] - b[i];
        d += e * e;
    }
    d
}

/// The best points found so far, nearest first, at most `k`: a point
/// enters when fewer than `k` are held or it is strictly nearer than the
/// farthest held (among equally near points, the one visited first ranks
/// first).
struct Best<'f, F> {
    k: usize,
    keep: &'f F,
    found: Vec<(usize, f64)>,
    /// Distance evaluations left in the tree (the tail is always scanned).
    budget: usize,
}

impl<F: Fn(usize) -> bool> Best<'_, F> {
    /// Whether a point at squared distance `d` would enter.
    fn admits(&self, d: f64) -> bool {
        self.found.len() < self.k || d < self.found[self.found.len() - 1].1
    }

    fn offer(&mut self, idx: usize, d: f64) {
        if self.admits(d) && (self.keep)(idx) {
            let pos = self.found.partition_point(|b| b.1 <= d);
            self.found.insert(pos, (idx, d));
            self.found.truncate(self.k);
        }
    }
}

impl<const D: usize> KdTree<D> {
    /// An empty tree.
    pub fn new(layout: Layout) -> Self {
        Self {
            points: Vec::new(),
            order: Vec::new(),
            axes: Vec::new(),
            built: 0,
            layout,
        }
    }

    /// A tree over `points`, built at once (O(n log² n)); point `i` has
    /// index `i`.
    pub fn from_points(points: Vec<[f64; D]>, layout: Layout) -> Self {
        let mut tree = Self::new(layout);
        tree.points = points;
        tree.rebuild();
        tree
    }

    /// Adds a point; its index is the number of points before it.
    pub fn push(&mut self, p: [f64; D]) -> usize {
        self.points.push(p);
        if self.points.len() - self.built > tail_limit(self.built) {
            self.rebuild();
        }
        self.points.len() - 1
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the tree has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    fn rebuild(&mut self) {
        self.order = (0..self.points.len()).collect();
        self.axes = vec![0; self.points.len()];
        build(
            &self.points,
            &mut self.order,
            &mut self.axes,
            self.layout,
            0,
        );
        self.built = self.points.len();
    }

    /// The `k` nearest points to `query`, nearest first, as `(index,
    /// squared distance)` (exact).
    pub fn k_nearest(&self, query: &[f64; D], k: usize) -> Vec<(usize, f64)> {
        if k == 0 {
            return Vec::new();
        }
        self.search_best(query, k, &|_| true, usize::MAX)
    }

    /// The nearest point that `keep` accepts, with its squared distance
    /// (exact).
    pub fn nearest(&self, q: &[f64; D], keep: impl Fn(usize) -> bool) -> Option<(usize, f64)> {
        self.nearest_within_budget(q, keep, usize::MAX)
    }

    /// Like [`Self::nearest`], but the tree is searched for at most about
    /// `checks` distance evaluations: the descent to the query's leaf, then
    /// backtracking while the budget lasts (approximate for a query far
    /// from the points, where an exact search in 12 dimensions visits
    /// nearly every point). The unindexed tail is always scanned.
    pub fn nearest_within_budget(
        &self,
        q: &[f64; D],
        keep: impl Fn(usize) -> bool,
        checks: usize,
    ) -> Option<(usize, f64)> {
        self.search_best(q, 1, &keep, checks).first().copied()
    }

    /// The `k` nearest points that `keep` accepts: the tail scanned, then
    /// the tree within `checks` distance evaluations.
    fn search_best<F: Fn(usize) -> bool>(
        &self,
        q: &[f64; D],
        k: usize,
        keep: &F,
        checks: usize,
    ) -> Vec<(usize, f64)> {
        let mut best = Best {
            k,
            keep,
            found: Vec::with_capacity(k + 1),
            budget: checks,
        };
        for i in self.built..self.points.len() {
            best.offer(i, d2(&self.points[i], q));
        }
        self.search(q, &self.order, &self.axes, &mut best);
        best.found
    }

    fn search<F: Fn(usize) -> bool>(
        &self,
        q: &[f64; D],
        slice: &[usize],
        axes: &[u8],
        best: &mut Best<'_, F>,
    ) {
        let leaf = self.layout.leaf();
        best.budget = best.budget.saturating_sub(slice.len().min(leaf + 1));
        if slice.len() <= leaf {
            for &idx in slice {
                best.offer(idx, d2(&self.points[idx], q));
            }
            return;
        }
        let mid = slice.len() / 2;
        let idx = slice[mid];
        let p = &self.points[idx];
        best.offer(idx, d2(p, q));
        let axis = usize::from(axes[mid]);
        let diff = q[axis] - p[axis];
        let ((near, near_axes), (far, far_axes)) = halves(slice, axes, mid, diff < 0.0);
        self.search(q, near, near_axes, best);
        if best.budget > 0 && best.admits(diff * diff) {
            self.search(q, far, far_axes, best);
        }
    }

    /// Calls `found(index, squared distance)` for every point within
    /// squared distance `r2` of `q` (in no particular order).
    pub fn within(&self, q: &[f64; D], r2: f64, mut found: impl FnMut(usize, f64)) {
        for i in self.built..self.points.len() {
            let d = d2(&self.points[i], q);
            if d <= r2 {
                found(i, d);
            }
        }
        self.search_within(q, r2, &self.order, &self.axes, &mut found);
    }

    fn search_within(
        &self,
        q: &[f64; D],
        r2: f64,
        slice: &[usize],
        axes: &[u8],
        found: &mut impl FnMut(usize, f64),
    ) {
        if slice.len() <= self.layout.leaf() {
            for &idx in slice {
                let d = d2(&self.points[idx], q);
                if d <= r2 {
                    found(idx, d);
                }
            }
            return;
        }
        let mid = slice.len() / 2;
        let idx = slice[mid];
        let p = &self.points[idx];
        let d = d2(p, q);
        if d <= r2 {
            found(idx, d);
        }
        let axis = usize::from(axes[mid]);
        let diff = q[axis] - p[axis];
        let ((near, near_axes), (far, far_axes)) = halves(slice, axes, mid, diff < 0.0);
        self.search_within(q, r2, near, near_axes, found);
        if diff * diff <= r2 {
            self.search_within(q, r2, far, far_axes, found);
        }
    }
}

/// Points added since the last rebuild before the next: `4·√built`, at
/// least 64 (a rebuild costs `O(n log n)`, a scan of the tail `O(tail)` per
/// query).
fn tail_limit(built: usize) -> usize {
    (4.0 * (built as f64).sqrt()) as usize + 64
}

type Half<'a> = (&'a [usize], &'a [u8]);

/// The two halves around `mid` (near first: the lower one when `lower`).
fn halves<'a>(slice: &'a [usize], axes: &'a [u8], mid: usize, lower: bool) -> (Half<'a>, Half<'a>) {
    let lo = (&slice[..mid], &axes[..mid]);
    let hi = (&slice[mid + 1..], &axes[mid + 1..]);
    if lower { (lo, hi) } else { (hi, lo) }
}

/// The split axis of a node at `depth` over the points `order`.
fn split_axis<const D: usize>(
    points: &[[f64; D]],
    order: &[usize],
    layout: Layout,
    depth: usize,
) -> usize {
    match layout {
        Layout::Cycling => depth % D,
        Layout::Widest => {
            let mut lo = [f64::INFINITY; D];
            let mut hi = [f64::NEG_INFINITY; D];
            for &i in order {
                for k in 0..D {
                    lo[k] = lo[k].min(points[i][k]);
                    hi[k] = hi[k].max(points[i][k]);
                }
            }
            (0..D)
                .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
                .unwrap_or(0)
        }
    }
}

/// Arranges `order` as a balanced k-d tree by `layout`, the median of each
/// slice on its split axis at the slice's middle.
fn build<const D: usize>(
    points: &[[f64; D]],
    order: &mut [usize],
    axes: &mut [u8],
    layout: Layout,
    depth: usize,
) {
    if order.len() <= layout.leaf() {
        return;
    }
    let axis = split_axis(points, order, layout, depth);
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| points[a][axis].total_cmp(&points[b][axis]));
    axes[mid] = u8::try_from(axis).expect("a k-d tree has at most 256 dimensions");
    let (left, right) = order.split_at_mut(mid);
    let (left_axes, right_axes) = axes.split_at_mut(mid);
    build(points, left, left_axes, layout, depth + 1);
    build(
        points,
        &mut right[1..],
        &mut right_axes[1..],
        layout,
        depth + 1,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn k_nearest_matches_brute_force() {
        let mut r = Rng::new(11);
        let pts: Vec<[f64; 4]> = (0..500)
            .map(|_| std::array::from_fn(|_| r.unit()))
            .collect();
        for layout in [Layout::Cycling, Layout::Widest] {
            let tree = KdTree::from_points(pts.clone(), layout);
            for _ in 0..50 {
                let q: [f64; 4] = std::array::from_fn(|_| r.unit());
                let got: Vec<usize> = tree.k_nearest(&q, 7).into_iter().map(|(i, _)| i).collect();
                let mut brute: Vec<(usize, f64)> = pts
                    .iter()
                    .enumerate()
                    .map(|(i, p)| (i, d2(p, &q)))
                    .collect();
                brute.sort_by(|a, b| a.1.total_cmp(&b.1));
                let want: Vec<usize> = brute[..7].iter().map(|b| b.0).collect();
                assert_eq!(got, want, "{layout:?}");
            }
            assert!(tree.k_nearest(&[0.0; 4], 0).is_empty());
        }
    }

    #[test]
    fn equally_near_points_rank_in_visiting_order() {
        // Four copies of one point and one farther: the copies are all
        // nearest, the k = 2 nearest are two of them, and asking again gives
        // the same two in the same order.
        let pts = vec![[1.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]];
        let tree = KdTree::from_points(pts, Layout::Cycling);
        let got = tree.k_nearest(&[0.0, 0.0], 2);
        assert_eq!(got.len(), 2);
        assert!(got.iter().all(|&(i, d)| i != 0 && d == 0.0));
        assert_ne!(got[0].0, got[1].0);
        assert_eq!(tree.k_nearest(&[0.0, 0.0], 2), got);
        assert_eq!(tree.k_nearest(&[0.0, 0.0], 5)[4].0, 0);
    }

    #[test]
    fn nearest_and_within_match_brute_force_while_growing() {
        let mut r = Rng::new(17);
        let mut index = KdTree::<12>::default();
        let mut pts = Vec::new();
        for n in 0..2000 {
            let p: [f64; 12] = std::array::from_fn(|_| r.unit());
            assert_eq!(index.push(p), n);
            pts.push(p);
            if n.is_multiple_of(97) {
                let q: [f64; 12] = std::array::from_fn(|_| r.unit());
                let keep = |i: usize| !i.is_multiple_of(3);
                let got = index.nearest(&q, keep).map(|b| b.0);
                let want = (0..pts.len())
                    .filter(|&i| keep(i))
                    .min_by(|&a, &b| d2(&pts[a], &q).total_cmp(&d2(&pts[b], &q)));
                assert_eq!(got, want, "n = {n}");
                let mut inside = Vec::new();
                index.within(&q, 0.5, |i, _| inside.push(i));
                inside.sort_unstable();
                let brute: Vec<usize> =
                    (0..pts.len()).filter(|&i| d2(&pts[i], &q) <= 0.5).collect();
                assert_eq!(inside, brute, "n = {n}");
            }
        }
        assert_eq!(index.len(), 2000);
        assert!(!index.is_empty());
        assert_eq!(index.nearest(&[0.0; 12], |_| false), None);
    }
}
