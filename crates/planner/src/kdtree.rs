//! A static k-d tree for k-nearest-neighbour queries in a scaled state space.

/// A k-d tree over points of dimension `D`, built once.
pub struct KdTree<const D: usize> {
    points: Vec<[f64; D]>,
    /// Point indices arranged as an implicit balanced tree.
    order: Vec<usize>,
}

impl<const D: usize> KdTree<D> {
    /// Builds the tree (O(n log² n)).
    pub fn new(points: Vec<[f64; D]>) -> Self {
        let mut order: Vec<usize> = (0..points.len()).collect();
        build(&points, &mut order, 0);
        Self { points, order }
    }

    /// The `k` nearest points to `query` (squared Euclidean), nearest first,
    /// as `(index, squared distance)`.
    pub fn nearest(&self, query: &[f64; D], k: usize) -> Vec<(usize, f64)> {
        let mut best: Vec<(usize, f64)> = Vec::with_capacity(k + 1);
        if k > 0 {
            self.search(query, k, &self.order, 0, &mut best);
        }
        best
    }

    fn search(
        &self,
        q: &[f64; D],
        k: usize,
        slice: &[usize],
        depth: usize,
        best: &mut Vec<(usize, f64)>,
    ) {
        if slice.is_empty() {
            return;
        }
        let mid = slice.len() / 2;
        let idx = slice[mid];
        let p = &self.points[idx];
        let d2: f64 = (0..D).map(|i| (p[i] - q[i]).powi(2)).sum();
        if best.len() < k || d2 < best[best.len() - 1].1 {
            let pos = best.partition_point(|b| b.1 <= d2);
            best.insert(pos, (idx, d2));
            best.truncate(k);
        }
        let axis = depth % D;
        let diff = q[axis] - p[axis];
        let (near, far) = if diff < 0.0 {
            (&slice[..mid], &slice[mid + 1..])
        } else {
            (&slice[mid + 1..], &slice[..mid])
        };
        self.search(q, k, near, depth + 1, best);
        if best.len() < k || diff * diff < best[best.len() - 1].1 {
            self.search(q, k, far, depth + 1, best);
        }
    }
}

fn build<const D: usize>(points: &[[f64; D]], order: &mut [usize], depth: usize) {
    if order.len() <= 1 {
        return;
    }
    let axis = depth % D;
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| points[a][axis].total_cmp(&points[b][axis]));
    let (left, right) = order.split_at_mut(mid);
    build(points, left, depth + 1);
    build(points, &mut right[1..], depth + 1);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn matches_brute_force() {
        let mut r = Rng::new(11);
        let pts: Vec<[f64; 4]> = (0..500)
            .map(|_| std::array::from_fn(|_| r.unit()))
            .collect();
        let tree = KdTree::new(pts.clone());
        for _ in 0..50 {
            let q: [f64; 4] = std::array::from_fn(|_| r.unit());
            let got: Vec<usize> = tree.nearest(&q, 7).into_iter().map(|(i, _)| i).collect();
            let mut brute: Vec<(usize, f64)> = pts
                .iter()
                .enumerate()
                .map(|(i, p)| (i, (0..4).map(|j| (p[j] - q[j]).powi(2)).sum()))
                .collect();
            brute.sort_by(|a, b| a.1.total_cmp(&b.1));
            let want: Vec<usize> = brute[..7].iter().map(|b| b.0).collect();
            assert_eq!(got, want);
        }
    }
}
