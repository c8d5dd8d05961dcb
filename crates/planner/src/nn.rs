//! A growing nearest-neighbour index for the sampling planners' trees: a
//! k-d tree over the points added before its last rebuild, and a linear
//! scan over those added since. It is rebuilt when the unindexed tail
//! exceeds `4·√n + 64` points.
//!
//! Measured on `clear.toml` (test profile): with a linear scan over every
//! node, nearest-neighbour queries took 84% of a 10 s RRT run at 40 000
//! nodes; this index brings them to a few per cent.

/// Points of dimension 12 (scaled states), nearest by squared Euclidean
/// distance, with a filter on the candidates.
#[derive(Clone, Debug, Default)]
pub(crate) struct NearIndex {
    points: Vec<[f64; 12]>,
    /// Indices `0..built` arranged as an implicit balanced k-d tree.
    order: Vec<usize>,
    /// Split axis of the node at each position of `order`.
    axes: Vec<u8>,
    built: usize,
}

#[inline]
fn d2(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    let mut d = 0.0;
    for i in 0..12 {
        let e = a[i] - b[i];
        d += e * e;
    }
    d
}

impl NearIndex {
    /// An empty index.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a point; its index is the number of points before it.
    pub fn push(&mut self, p: [f64; 12]) -> usize {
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

    fn rebuild(&mut self) {
        self.order = (0..self.points.len()).collect();
        self.axes = vec![0; self.points.len()];
        build(&self.points, &mut self.order, &mut self.axes);
        self.built = self.points.len();
    }

    /// The nearest point that `keep` accepts, with its squared distance.
    pub fn nearest(&self, q: &[f64; 12], keep: impl Fn(usize) -> bool) -> Option<(usize, f64)> {
        self.nearest_within_budget(q, keep, usize::MAX)
    }

    /// Like [`Self::nearest`], but the tree is searched for at most about
    /// `checks` distance evaluations: the descent to the query's leaf, then
    /// backtracking while the budget lasts (approximate for a query far
    /// from the points, where an exact search in 12 dimensions visits
    /// nearly every point). The unindexed tail is always scanned.
    pub fn nearest_within_budget(
        &self,
        q: &[f64; 12],
        keep: impl Fn(usize) -> bool,
        checks: usize,
    ) -> Option<(usize, f64)> {
        let mut budget = checks;
        let mut best: Option<(usize, f64)> = None;
        for i in self.built..self.points.len() {
            let d = d2(&self.points[i], q);
            if best.is_none_or(|b| d < b.1) && keep(i) {
                best = Some((i, d));
            }
        }
        self.search(q, &self.order, &self.axes, &keep, &mut best, &mut budget);
        best
    }

    fn search(
        &self,
        q: &[f64; 12],
        slice: &[usize],
        axes: &[u8],
        keep: &impl Fn(usize) -> bool,
        best: &mut Option<(usize, f64)>,
        budget: &mut usize,
    ) {
        *budget = budget.saturating_sub(slice.len().min(LEAF + 1));
        if slice.len() <= LEAF {
            for &idx in slice {
                let d = d2(&self.points[idx], q);
                if best.is_none_or(|b| d < b.1) && keep(idx) {
                    *best = Some((idx, d));
                }
            }
            return;
        }
        let mid = slice.len() / 2;
        let idx = slice[mid];
        let p = &self.points[idx];
        let d = d2(p, q);
        if best.is_none_or(|b| d < b.1) && keep(idx) {
            *best = Some((idx, d));
        }
        let axis = usize::from(axes[mid]);
        let diff = q[axis] - p[axis];
        let ((near, near_axes), (far, far_axes)) = halves(slice, axes, mid, diff < 0.0);
        self.search(q, near, near_axes, keep, best, budget);
        if *budget > 0 && best.is_none_or(|b| diff * diff < b.1) {
            self.search(q, far, far_axes, keep, best, budget);
        }
    }

    /// Calls `found(index, squared distance)` for every point within
    /// squared distance `r2` of `q` (in no particular order).
    pub fn within(&self, q: &[f64; 12], r2: f64, mut found: impl FnMut(usize, f64)) {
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
        q: &[f64; 12],
        r2: f64,
        slice: &[usize],
        axes: &[u8],
        found: &mut impl FnMut(usize, f64),
    ) {
        if slice.len() <= LEAF {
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

/// Slices of at most this many points are scanned, not split.
const LEAF: usize = 8;

type Half<'a> = (&'a [usize], &'a [u8]);

/// The two halves around `mid` (near first: the lower one when `lower`).
fn halves<'a>(slice: &'a [usize], axes: &'a [u8], mid: usize, lower: bool) -> (Half<'a>, Half<'a>) {
    let lo = (&slice[..mid], &axes[..mid]);
    let hi = (&slice[mid + 1..], &axes[mid + 1..]);
    if lower { (lo, hi) } else { (hi, lo) }
}

/// Arranges `order` as a balanced k-d tree, each node split on the axis of
/// the widest spread of its points (the scaled states spread far more in
/// position than in rate, so cycling through the axes would prune poorly).
fn build(points: &[[f64; 12]], order: &mut [usize], axes: &mut [u8]) {
    if order.len() <= LEAF {
        return;
    }
    let mut lo = [f64::INFINITY; 12];
    let mut hi = [f64::NEG_INFINITY; 12];
    for &i in order.iter() {
        for k in 0..12 {
            lo[k] = lo[k].min(points[i][k]);
            hi[k] = hi[k].max(points[i][k]);
        }
    }
    let axis = (0..12)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| points[a][axis].total_cmp(&points[b][axis]));
    axes[mid] = axis as u8;
    let (left, right) = order.split_at_mut(mid);
    let (left_axes, right_axes) = axes.split_at_mut(mid);
    build(points, left, left_axes);
    build(points, &mut right[1..], &mut right_axes[1..]);
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn nearest_and_within_match_brute_force_while_growing() {
        let mut r = Rng::new(17);
        let mut index = NearIndex::new();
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
        assert_eq!(index.nearest(&[0.0; 12], |_| false), None);
    }
}
