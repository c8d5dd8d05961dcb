//! The QP's Hessian: a partitioned quasi-Newton model of the Lagrangian's.
//!
//! The Lagrangian of the multiple-shooting problem is a sum over the
//! segments: the objective `½w Σ t_i²` and each gap `Φ(z_i) − x0_{i+1}`
//! couple the variables of one segment only (the `x0_{i+1}` term is
//! linear), so its Hessian is block diagonal, one 17 × 17 block per
//! segment. Each block starts as the trust-region scales' diagonal plus the
//! time term (the regularised Gauss–Newton model the search used alone
//! before) and after every accepted step gets a damped BFGS update (Powell's
//! damping keeps it positive definite) from the segment's own step `s_i`
//! and the change of its Lagrangian gradient
//! `y_i = w Δt_i e_t + (J_i⁺ − J_i)ᵀ λ_{i+1}`, `J_i` the exact end-state
//! sensitivities and `λ_{i+1}` the QP's multipliers of the gap after the
//! segment. Along the directions the search moves in, the block then holds
//! the dynamics' curvature instead of the fixed scales, so the steps lengthen
//! to Newton steps and the search converges superlinearly instead of
//! shortening the flight by a fixed fraction per iteration.

use super::dense::{Block, NV, inverse, mul};
use super::kkt::SegmentJacobian;

/// Smallest `sᵀy / sᵀBs` taken undamped (Powell's constant).
const DAMPING: f64 = 0.2;

/// The block-diagonal Hessian of the QP over the segments' steps.
#[derive(Clone, Debug)]
pub(super) struct Hessian {
    blocks: Vec<Block>,
}

/// The initial block: the diagonal `diagonal`.
fn initial_block(diagonal: &[f64; NV]) -> Block {
    let mut b = [[0.0; NV]; NV];
    for (v, row) in b.iter_mut().enumerate() {
        row[v] = diagonal[v];
    }
    b
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Hessian {
    /// The initial model for `segments` segments: every block the
    /// diagonal `diagonal` (the search's: the trust-region scales and the
    /// time weight).
    pub(super) fn initial(segments: usize, diagonal: &[f64; NV]) -> Self {
        Self {
            blocks: vec![initial_block(diagonal); segments],
        }
    }

    /// The blocks, one per segment.
    pub(super) fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// The damped BFGS update of every block from the step `steps` (per
    /// segment), the Jacobians of the segments' ends before (`before`) and
    /// after it (`after`), the gap multipliers `lambda` (start, then the
    /// gap after each segment) and the time weight `w`.
    pub(super) fn update(
        &mut self,
        steps: &[[f64; NV]],
        before: &[SegmentJacobian],
        after: &[SegmentJacobian],
        lambda: &[[f64; 12]],
        w: f64,
    ) {
        let k = self.blocks.len();
        if steps.len() != k || before.len() != k || after.len() != k || lambda.len() != k + 1 {
            return;
        }
        for i in 0..k {
            let s = &steps[i];
            let l = &lambda[i + 1];
            let y: [f64; NV] = std::array::from_fn(|v| {
                let dyn_part: f64 = (0..12)
                    .map(|r| (after[i][r][v] - before[i][r][v]) * l[r])
                    .sum();
                dyn_part + if v == 16 { w * s[16] } else { 0.0 }
            });
            self.update_block(i, s, &y);
        }
    }

    /// Powell-damped BFGS update of block `i` with step `s` and gradient
    /// change `y`; says whether it was updated (not for a zero step or a
    /// non-finite change).
    fn update_block(&mut self, i: usize, s: &[f64; NV], y: &[f64; NV]) -> bool {
        let b = &mut self.blocks[i];
        let bs = mul(b, s);
        let sbs = dot(s, &bs);
        if !(sbs.is_finite() && sbs > 1e-16) || y.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let sy = dot(s, y);
        let theta = if sy >= DAMPING * sbs {
            1.0
        } else {
            (1.0 - DAMPING) * sbs / (sbs - sy)
        };
        let r: [f64; NV] = std::array::from_fn(|v| theta * y[v] + (1.0 - theta) * bs[v]);
        let sr = dot(s, &r);
        if !(sr.is_finite() && sr > 0.0) {
            return false;
        }
        for a in 0..NV {
            for c in 0..NV {
                b[a][c] += r[a] * r[c] / sr - bs[a] * bs[c] / sbs;
            }
        }
        true
    }

    /// Each block's inverse, or `None` when one is not clearly positive
    /// definite.
    pub(super) fn inverses(&self) -> Option<Vec<Block>> {
        self.blocks.iter().map(inverse).collect()
    }
}
#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    #[test]
    fn an_update_makes_the_block_map_its_step_to_its_gradient_change() {
        // The secant condition B⁺s = y holds after an undamped update, and
        // the block stays symmetric positive definite.
        let mut seed = 3;
        let mut h = Hessian::initial(1, &[1.0; NV]);
        for _ in 0..30 {
            let s: [f64; NV] = std::array::from_fn(|_| lcg(&mut seed));
            // y from a fixed positive definite matrix A: sᵀy > 0.
            let y: [f64; NV] = std::array::from_fn(|v| {
                (0..NV)
                    .map(|c| {
                        let a = if v == c {
                            3.0
                        } else {
                            0.1 * ((v * c) % 5) as f64
                        };
                        a * s[c]
                    })
                    .sum()
            });
            assert!(h.update_block(0, &s, &y));
            let bs = mul(&h.blocks()[0], &s);
            for v in 0..NV {
                assert!((bs[v] - y[v]).abs() < 1e-9 * (1.0 + y[v].abs()));
            }
            let inv = inverse(&h.blocks()[0]).expect("positive definite");
            let back = mul(&inv, &bs);
            for v in 0..NV {
                assert!((back[v] - s[v]).abs() < 1e-8 * (1.0 + s[v].abs()));
            }
        }
    }

    #[test]
    fn negative_curvature_is_damped_and_the_block_stays_positive_definite() {
        let mut h = Hessian::initial(1, &[1.0; NV]);
        let s: [f64; NV] = std::array::from_fn(|v| if v == 16 { 0.1 } else { 0.0 });
        let y: [f64; NV] = std::array::from_fn(|v| if v == 16 { -5.0 } else { 0.0 });
        assert!(h.update_block(0, &s, &y));
        assert!(h.blocks()[0][16][16] > 0.0);
        assert!(inverse(&h.blocks()[0]).is_some());
    }
}
