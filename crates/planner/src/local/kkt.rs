//! The SQP step's QP, solved on its structure.
//!
//! In the multiple-shooting formulation each segment's 17 variables
//! `z_i = (x0, d, t)` enter only two blocks of 12 gap equations: the gap
//! before the segment (through `x0`, with `±I`) and the gap after it
//! (through `A_i = ∂Φ_i/∂z_i`). A clearance row or a bound of segment `i`
//! involves `z_i` alone. With a block-diagonal Hessian `H` (one symmetric
//! 17 × 17 block per segment, [`super::hessian`]) and some of these rows
//! held as equalities `RΔ = −b` (the gaps and a working set of
//! inequalities),
//!
//! ```text
//! min ½ΔᵀHΔ + gᵀΔ   s.t.   RΔ = −b
//! ```
//!
//! has the solution `Δ = −H⁻¹(g + Rᵀλ)` with `(R H⁻¹ Rᵀ) λ = b − R H⁻¹ g`.
//! Grouping the rows of segment `i` with the gap after it, `R H⁻¹ Rᵀ` is
//! block tridiagonal: a block Cholesky factorisation solves it in time
//! linear in the number of segments. With `g = 0` and no inequality this
//! is the (weighted) minimum-norm Gauss–Newton step.
//!
//! [`solve_qp`] finds the working set by a primal–dual active-set loop and
//! returns a step only when it satisfies the whole QP's optimality
//! conditions (feasible, multipliers of the right sign and below the
//! elastic penalty), so a step it returns is the QP's solution. Its first
//! rounds change a row per segment at once; later rounds one row in all
//! (the simultaneous changes can cycle); a row whose addition makes the
//! equations dependent is taken out again and not added back (a QP that
//! then leaves it violated is refused), and a dependent warm start is
//! dropped for a cold one.

use super::dense::{Block, Mat, NV, mul};

/// Gap equations per block.
const NE: usize = 12;

/// One segment's Jacobian of its end state, 12 rows × 17 variables
/// (`x0`, `d`, `t`).
pub(super) type SegmentJacobian = [[f64; NV]; NE];

/// An inequality `aᵀz_i + b ≥ 0` of one segment's variables, with the
/// largest multiplier it may take (its elastic penalty; infinite when
/// hard).
#[derive(Clone, Copy, Debug)]
pub(super) struct Inequality {
    /// The segment.
    pub segment: usize,
    /// The row, in the segment's 17 variables.
    pub row: [f64; NV],
    /// Its value at `Δ = 0`.
    pub value: f64,
    /// Largest multiplier.
    pub max_multiplier: f64,
}

/// Sign of segment `i`'s `x0` in the gap block before it: `+I` in the
/// start gap (`x0 − start`), `−I` in a joint (`end_{i−1} − x0_i`).
fn x0_sign(i: usize) -> f64 {
    if i == 0 { 1.0 } else { -1.0 }
}

/// The equality rows, grouped in blocks: block 0 is the start gap (on
/// `x0` of segment 0); block `r ≥ 1` holds the gap after segment `r − 1`
/// (on `z_{r−1}`, and `−I` on `x0_r` unless `r` is the goal gap) followed
/// by the working rows of segment `r − 1` (on `z_{r−1}` alone).
struct Rows<'a> {
    jac: &'a [SegmentJacobian],
    /// Per segment, its working rows (indices into the inequalities).
    working: Vec<Vec<usize>>,
    ineq: &'a [Inequality],
}

impl Rows<'_> {
    fn segments(&self) -> usize {
        self.jac.len()
    }
    fn block_len(&self, r: usize) -> usize {
        if r == 0 {
            NE
        } else {
            NE + self.working[r - 1].len()
        }
    }
    /// Row `a` of block `r ≥ 1` on segment `r − 1`.
    fn p_row(&self, r: usize, a: usize) -> &[f64; NV] {
        if a < NE {
            &self.jac[r - 1][a]
        } else {
            &self.ineq[self.working[r - 1][a - NE]].row
        }
    }
    /// `R v`, one vector per block.
    fn apply(&self, v: &[f64]) -> Vec<Vec<f64>> {
        self.apply_terms(v, |t| t)
    }
    /// `|R| |v|`, one vector per block: the size of each row's terms, for
    /// the rounding error of a residual.
    fn apply_abs(&self, v: &[f64]) -> Vec<Vec<f64>> {
        self.apply_terms(v, f64::abs)
    }
    /// `R v` with each product term `x` summed as `term(x)`.
    fn apply_terms(&self, v: &[f64], term: impl Fn(f64) -> f64) -> Vec<Vec<f64>> {
        let k = self.segments();
        (0..=k)
            .map(|r| {
                let mut out = vec![0.0; self.block_len(r)];
                if r < k {
                    let s = x0_sign(r);
                    for q in 0..NE {
                        out[q] += term(s * v[NV * r + q]);
                    }
                }
                if r >= 1 {
                    let z = &v[NV * (r - 1)..NV * r];
                    for (a, o) in out.iter_mut().enumerate() {
                        *o += self
                            .p_row(r, a)
                            .iter()
                            .zip(z)
                            .map(|(x, y)| term(x * y))
                            .sum::<f64>();
                    }
                }
                out
            })
            .collect()
    }
    /// `Rᵀ λ`, 17 per segment.
    fn apply_t(&self, lambda: &[Vec<f64>]) -> Vec<f64> {
        let k = self.segments();
        let mut out = vec![0.0; NV * k];
        for (r, l) in lambda.iter().enumerate() {
            if r < k {
                let s = x0_sign(r);
                for q in 0..NE {
                    out[NV * r + q] += s * l[q];
                }
            }
            if r >= 1 {
                let z = &mut out[NV * (r - 1)..NV * r];
                for (a, la) in l.iter().enumerate() {
                    for (zc, pc) in z.iter_mut().zip(self.p_row(r, a)) {
                        *zc += pc * la;
                    }
                }
            }
        }
        out
    }
}

/// The factorised `R H⁻¹ Rᵀ`: diagonal Cholesky factors `C_r` and the
/// sub-diagonal blocks `E_r = M_{r,r−1} C_{r−1}⁻ᵀ`.
struct Factor {
    diag: Vec<Mat>,
    sub: Vec<Mat>,
}

impl Factor {
    fn new(rows: &Rows<'_>, hinv: &[Block]) -> Option<Self> {
        let k = rows.segments();
        let mut diag = Vec::with_capacity(k + 1);
        let mut sub = Vec::with_capacity(k + 1);
        sub.push(Mat::zeros(0, 0));
        for r in 0..=k {
            let n = rows.block_len(r);
            let mut d = Mat::zeros(n, n);
            if r < k {
                // Through x0_r (sign ±1, squared away): H_r⁻¹'s x0 block.
                for q in 0..NE {
                    for p in 0..=q {
                        *d.at_mut(q, p) += hinv[r][q][p];
                    }
                }
            }
            if r >= 1 {
                let hi = &hinv[r - 1];
                let prev_len = rows.block_len(r - 1);
                let mut e = Mat::zeros(n, prev_len);
                let s = x0_sign(r - 1);
                for a in 0..n {
                    let pa = rows.p_row(r, a);
                    let ar = mul(hi, pa);
                    for b in 0..=a {
                        *d.at_mut(a, b) += ar
                            .iter()
                            .zip(rows.p_row(r, b))
                            .map(|(x, y)| x * y)
                            .sum::<f64>();
                    }
                    // M_{r,r−1}: through x0_{r−1}, the first 12 rows of block r − 1.
                    for q in 0..NE {
                        *e.at_mut(a, q) = s * ar[q];
                    }
                }
                // E_r = M_{r,r−1} C_{r−1}⁻ᵀ, and the Schur complement.
                let prev: &Mat = &diag[r - 1];
                for a in 0..n {
                    prev.forward(&mut e.a[a * prev_len..(a + 1) * prev_len]);
                }
                for a in 0..n {
                    for b in 0..=a {
                        *d.at_mut(a, b) -= e
                            .row(a)
                            .iter()
                            .zip(e.row(b))
                            .map(|(x, y)| x * y)
                            .sum::<f64>();
                    }
                }
                sub.push(e);
            }
            d.cholesky()?;
            diag.push(d);
        }
        Some(Self { diag, sub })
    }

    fn solve(&self, rhs: &mut [Vec<f64>]) {
        let nb = rhs.len();
        self.diag[0].forward(&mut rhs[0]);
        for r in 1..nb {
            let e = &self.sub[r];
            let (done, rest) = rhs.split_at_mut(r);
            let prev = &done[r - 1];
            for (a, v) in rest[0].iter_mut().enumerate() {
                *v -= e.row(a).iter().zip(prev).map(|(x, y)| x * y).sum::<f64>();
            }
            self.diag[r].forward(&mut rest[0]);
        }
        self.diag[nb - 1].backward(&mut rhs[nb - 1]);
        for r in (0..nb - 1).rev() {
            let e = &self.sub[r + 1];
            let (head, tail) = rhs.split_at_mut(r + 1);
            let next = &tail[0];
            for (b, v) in head[r].iter_mut().enumerate() {
                *v -= (0..e.rows).map(|a| e.at(a, b) * next[a]).sum::<f64>();
            }
            self.diag[r].backward(&mut head[r]);
        }
    }
}

/// `H⁻¹ v` segment by segment.
fn blocks_mul(hinv: &[Block], v: &[f64]) -> Vec<f64> {
    hinv.iter()
        .zip(v.chunks(NV))
        .flat_map(|(b, z)| mul(b, z))
        .collect()
}

/// A solved equality-constrained QP.
struct Eqp {
    delta: Vec<f64>,
    /// Per block: the gap multipliers (12), then the working rows'.
    lambda: Vec<Vec<f64>>,
}

/// Solves `min ½ΔᵀHΔ + gᵀΔ s.t. RΔ = −b` for the gaps and the working
/// rows; `None` when the system is too ill-conditioned to solve to the
/// gaps' accuracy.
fn solve_eqp(rows: &Rows<'_>, hinv: &[Block], g: &[f64], c: &[[f64; NE]]) -> Option<Eqp> {
    let k = rows.segments();
    let factor = Factor::new(rows, hinv)?;
    let b: Vec<Vec<f64>> = (0..=k)
        .map(|r| {
            let mut v = c[r].to_vec();
            if r >= 1 {
                v.extend(rows.working[r - 1].iter().map(|&w| rows.ineq[w].value));
            }
            v
        })
        .collect();
    let u = blocks_mul(hinv, g);
    let mut lambda: Vec<Vec<f64>> = rows
        .apply(&u)
        .iter()
        .zip(&b)
        .map(|(ru, br)| br.iter().zip(ru).map(|(x, y)| x - y).collect())
        .collect();
    factor.solve(&mut lambda);
    let step = |lambda: &[Vec<f64>]| -> Vec<f64> {
        let rhs: Vec<f64> = rows
            .apply_t(lambda)
            .iter()
            .zip(g)
            .map(|(rl, gv)| -(gv + rl))
            .collect();
        blocks_mul(hinv, &rhs)
    };
    let mut delta = step(&lambda);
    let scale = b.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    // Iterative refinement on RΔ = −b, to 1e-6 of the largest gap (an
    // inexact Newton step with that forcing term still converges
    // superlinearly: in the polish phase the gaps fall from 1e-3 to 1e-6
    // and below) or to the rounding error of the residual itself (64 ε of
    // its terms' size).
    for _ in 0..4 {
        let floor = rows
            .apply_abs(&delta)
            .iter()
            .flatten()
            .fold(scale, |m, v| m.max(*v));
        let mut res: Vec<Vec<f64>> = rows
            .apply(&delta)
            .iter()
            .zip(&b)
            .map(|(rd, br)| rd.iter().zip(br).map(|(x, y)| x + y).collect())
            .collect();
        let worst = res.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        if !worst.is_finite() {
            return None;
        }
        if worst <= 1e-6 * scale + 64.0 * f64::EPSILON * floor {
            return Some(Eqp { delta, lambda });
        }

        factor.solve(&mut res);
        for (l, d) in lambda.iter_mut().zip(&res) {
            for (lv, dv) in l.iter_mut().zip(d) {
                *lv += dv;
            }
        }
        delta = step(&lambda);
    }
    None
}

/// Why [`solve_qp`] handed the QP back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Refused {
    /// The equations with the working rows are (nearly) dependent, or the
    /// data do not fit together.
    Singular,
    /// The working set did not settle in the rounds allowed.
    Unsettled,
    /// The QP's solution needs slack: a multiplier exceeds its penalty.
    NeedsSlack,
}

/// What [`solve_qp`] found.
#[derive(Clone, Debug)]
pub(super) struct Solution {
    /// The step.
    pub delta: Vec<f64>,
    /// Its working set (indices into the inequalities).
    pub working: Vec<usize>,
    /// The multipliers of the gap rows, start then the gap after each
    /// segment (Lagrangian `½ΔᵀHΔ + gᵀΔ + λᵀ(JΔ + c)`).
    pub gap_multipliers: Vec<[f64; NE]>,
}

/// Slack allowed on an inequality and on a multiplier's sign.
const SLACK: f64 = 1e-10;

/// Solves the QP
///
/// ```text
/// min ½ΔᵀHΔ + gᵀΔ + ρ‖e‖₁ + Σ ρ_j σ_j
/// s.t. JΔ + e = −c,  a_jᵀΔ + b_j + σ_j ≥ 0,  σ ≥ 0
/// ```
///
/// (`hinv` the inverse of `H`'s blocks, one symmetric positive definite
/// 17 × 17 block per segment; `c` the gaps, start, joints and goal, `k + 1`
/// blocks for `k` segments; `ρ_j` each inequality's `max_multiplier`) at a
/// solution without slack (`e = 0`, `σ = 0`). It starts from the working
/// set `warm` (indices into `ineq`) and returns the step with its working
/// set and the gaps' multipliers, or why it could not (its loop did not
/// settle in `max_rounds`, the equations are dependent, or the solution
/// needs slack): then the caller solves the QP in general.
pub(super) fn solve_qp(
    hinv: &[Block],
    g: &[f64],
    jac: &[SegmentJacobian],
    c: &[[f64; NE]],
    ineq: &[Inequality],
    rho: f64,
    warm: &[usize],
    max_rounds: usize,
) -> Result<Solution, Refused> {
    let k = jac.len();
    if k == 0 || hinv.len() != k || g.len() != NV * k || c.len() != k + 1 {
        return Err(Refused::Singular);
    }
    if hinv.iter().flatten().flatten().any(|v| !v.is_finite()) {
        return Err(Refused::Singular);
    }
    let mut in_set = vec![false; ineq.len()];
    let mut working = vec![Vec::new(); k];
    for &w in warm {
        if w < ineq.len() && ineq[w].segment < k && !in_set[w] {
            in_set[w] = true;
            working[ineq[w].segment].push(w);
        }
    }
    // An inequality's value at Δ, and the allowance for rounding in it.
    let value = |j: usize, delta: &[f64]| -> (f64, f64) {
        let q = &ineq[j];
        let z = &delta[NV * q.segment..NV * (q.segment + 1)];
        let (mut v, mut size) = (q.value, q.value.abs());
        for (a, b) in q.row.iter().zip(z) {
            v += a * b;
            size += (a * b).abs();
        }
        (v, SLACK + 1e-12 * size)
    };
    // Rows whose addition made the equations dependent: not added again
    // (still checked: one violated at the end refuses the QP).
    let mut blocked = vec![false; ineq.len()];
    let mut last_added: Vec<usize> = Vec::new();
    let mut cold = false;
    for round in 0..max_rounds {
        let rows = Rows {
            jac,
            working: working.clone(),
            ineq,
        };
        let Some(eqp) = solve_eqp(&rows, hinv, g, c) else {
            if last_added.is_empty() {
                // The warm start's rows are dependent: once, start cold.
                if working.iter().all(Vec::is_empty) || cold {
                    return Err(Refused::Singular);
                }
                cold = true;
                working.iter_mut().for_each(Vec::clear);
                in_set.iter_mut().for_each(|v| *v = false);
                continue;
            }
            for &j in &last_added {
                let set = &mut working[ineq[j].segment];
                set.retain(|&w| w != j);
                in_set[j] = false;
                blocked[j] = true;
            }
            last_added.clear();
            continue;
        };
        // After the first rounds, one change per round (the most wrongly
        // signed row out, else the most violated in): changing a row per
        // segment at once can cycle.
        let one = round >= SIMULTANEOUS_ROUNDS;
        let dropped = drop_wrongly_signed(&eqp, &mut working, &mut in_set, one);
        let violated;
        (last_added, violated) = if dropped && one {
            (Vec::new(), true)
        } else {
            add_most_violated(ineq, &eqp, &mut working, &mut in_set, &blocked, value, one)
        };
        if !dropped && last_added.is_empty() {
            if violated {
                return Err(Refused::Unsettled);
            }
            return without_slack(eqp, working, ineq, rho);
        }
    }
    Err(Refused::Unsettled)
}

/// Rounds of [`solve_qp`] that change a row per segment at once; later
/// rounds change one row in all.
const SIMULTANEOUS_ROUNDS: usize = 8;

/// Drops, per segment (with `one`: of all segments), the working row with
/// the most wrongly signed multiplier. With Lagrangian ½ΔᵀHΔ + gᵀΔ + λᵀ(RΔ + b), an inequality
/// aᵀΔ + b ≥ 0 held as an equality needs λ ≤ 0 (and −λ ≤ ρ_j); the sign is
/// tested to 1e-9 of the largest multiplier. Says whether any was dropped.
fn drop_wrongly_signed(
    eqp: &Eqp,
    working: &mut [Vec<usize>],
    in_set: &mut [bool],
    one: bool,
) -> bool {
    let largest = eqp
        .lambda
        .iter()
        .flatten()
        .fold(1.0f64, |m, v| m.max(v.abs()));
    let wrong = 1e-9 * largest;
    let worst: Vec<Option<(usize, f64)>> = working
        .iter()
        .enumerate()
        .map(|(i, _)| {
            eqp.lambda[i + 1][NE..]
                .iter()
                .copied()
                .enumerate()
                .filter(|(_, v)| *v > wrong)
                .max_by(|a, b| a.1.total_cmp(&b.1))
        })
        .collect();
    let chosen = only_the_largest(worst, one);
    for (i, w) in chosen.iter().enumerate().rev() {
        if let Some((a, _)) = *w {
            in_set[working[i][a]] = false;
            working[i].remove(a);
        }
    }
    chosen.iter().any(Option::is_some)
}

/// The per-segment choices, or with `one` only the one of largest value.
fn only_the_largest(
    mut per_segment: Vec<Option<(usize, f64)>>,
    one: bool,
) -> Vec<Option<(usize, f64)>> {
    if one {
        let best = per_segment
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.map(|(_, v)| (i, v)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i);
        for (i, c) in per_segment.iter_mut().enumerate() {
            if Some(i) != best {
                *c = None;
            }
        }
    }
    per_segment
}

/// Adds, per segment (with `one`: of all segments), its most violated row (by `value`: the row's value
/// at the step and its rounding allowance), unless the working set holds
/// its opposite (the other bound of the same variable: both hold only
/// where the two bounds meet, and one of them suffices) or it is
/// `blocked`. Returns the rows added and whether any row is violated.
fn add_most_violated(
    ineq: &[Inequality],
    eqp: &Eqp,
    working: &mut [Vec<usize>],
    in_set: &mut [bool],
    blocked: &[bool],
    value: impl Fn(usize, &[f64]) -> (f64, f64),
    one: bool,
) -> (Vec<usize>, bool) {
    let mut most: Vec<Option<(usize, f64)>> = vec![None; working.len()];
    let mut violated = false;
    for (j, q) in ineq.iter().enumerate() {
        if in_set[j] {
            continue;
        }
        let (v, allowance) = value(j, &eqp.delta);
        if v >= -allowance {
            continue;
        }
        violated = true;
        if blocked[j] {
            continue;
        }
        let opposite = working[q.segment]
            .iter()
            .any(|&w| ineq[w].row.iter().zip(&q.row).all(|(a, b)| *a == -*b));
        if !opposite && most[q.segment].is_none_or(|(_, w)| v < w) {
            most[q.segment] = Some((j, v));
        }
    }
    // The most violated has the most negative value.
    let most = only_the_largest(
        most.into_iter().map(|m| m.map(|(j, v)| (j, -v))).collect(),
        one,
    );
    let mut added = Vec::new();
    for (i, m) in most.iter().enumerate() {
        if let Some((j, _)) = *m {
            in_set[j] = true;
            working[i].push(j);
            added.push(j);
        }
    }
    (added, violated)
}

/// The settled step, optimal for the QP without slack; the elastic QP has
/// no slack at it when every multiplier is within its penalty.
fn without_slack(
    eqp: Eqp,
    working: Vec<Vec<usize>>,
    ineq: &[Inequality],
    rho: f64,
) -> Result<Solution, Refused> {
    let gaps_ok = eqp
        .lambda
        .iter()
        .all(|l| l[..NE].iter().all(|v| v.abs() < rho));
    let rows_ok = working.iter().enumerate().all(|(i, set)| {
        set.iter()
            .zip(&eqp.lambda[i + 1][NE..])
            .all(|(&j, l)| -l < ineq[j].max_multiplier)
    });
    if !(gaps_ok && rows_ok) {
        return Err(Refused::NeedsSlack);
    }
    let gap_multipliers = eqp
        .lambda
        .iter()
        .map(|l| std::array::from_fn(|q| l[q]))
        .collect();
    Ok(Solution {
        delta: eqp.delta,
        working: working.into_iter().flatten().collect(),
        gap_multipliers,
    })
}

#[cfg(test)]
mod tests {
    use super::super::dense::inverse;
    use super::*;

    /// Diagonal blocks with the entries `h` (17 per segment): the inverse
    /// blocks of `diag(h)`, for the structured solver's tests.
    fn diagonal_inverses(h: &[f64]) -> Vec<Block> {
        h.chunks(NV)
            .map(|c| {
                let mut b = [[0.0; NV]; NV];
                for (v, hv) in c.iter().enumerate() {
                    b[v][v] = 1.0 / hv;
                }
                b
            })
            .collect()
    }

    /// A small deterministic generator.
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    struct Qp {
        /// The Hessian's blocks (dense: a diagonal plus a rank-one term, as
        /// a BFGS update makes them) and their inverses.
        h: Vec<Block>,
        hinv: Vec<Block>,
        g: Vec<f64>,
        jac: Vec<SegmentJacobian>,
        c: Vec<[f64; NE]>,
    }

    fn problem(k: usize, seed: &mut u64) -> Qp {
        let h: Vec<Block> = (0..k)
            .map(|_| {
                let u: [f64; NV] = std::array::from_fn(|_| lcg(seed));
                let d: [f64; NV] = std::array::from_fn(|_| 0.6 + lcg(seed));
                std::array::from_fn(|a| {
                    std::array::from_fn(|b| u[a] * u[b] + if a == b { d[a] } else { 0.0 })
                })
            })
            .collect();
        Qp {
            hinv: h
                .iter()
                .map(|b| inverse(b).expect("positive definite"))
                .collect(),
            h,
            g: (0..NV * k).map(|_| lcg(seed)).collect(),
            jac: (0..k)
                .map(|_| {
                    std::array::from_fn(|r| {
                        std::array::from_fn(|v| if v == r { 1.0 } else { 0.0 } + 3.0 * lcg(seed))
                    })
                })
                .collect(),
            c: (0..=k)
                .map(|_| std::array::from_fn(|_| lcg(seed)))
                .collect(),
        }
    }

    fn gap_rows(jac: &[SegmentJacobian]) -> Rows<'_> {
        Rows {
            jac,
            working: vec![Vec::new(); jac.len()],
            ineq: &[],
        }
    }

    fn objective(qp: &Qp, d: &[f64]) -> f64 {
        let hd = blocks_mul(&qp.h, d);
        d.iter()
            .zip(&hd)
            .zip(&qp.g)
            .map(|((x, hx), gv)| 0.5 * x * hx + gv * x)
            .sum()
    }

    #[test]
    fn the_equality_step_is_feasible_and_stationary() {
        let mut seed = 7;
        // From 3 segments on there are more variables (17 k) than gap
        // equations (12 (k + 1)).
        for k in [3, 5, 30] {
            let qp = problem(k, &mut seed);
            let rows = gap_rows(&qp.jac);
            let s = solve_eqp(&rows, &qp.hinv, &qp.g, &qp.c).expect("well conditioned");
            for (jr, cr) in rows.apply(&s.delta).iter().zip(&qp.c) {
                for q in 0..NE {
                    assert!(
                        (jr[q] + cr[q]).abs() < 1e-10,
                        "k = {k}: residual {}",
                        jr[q] + cr[q]
                    );
                }
            }
            let rl = rows.apply_t(&s.lambda);
            let hd = blocks_mul(&qp.h, &s.delta);
            for v in 0..NV * k {
                let r = hd[v] + qp.g[v] + rl[v];
                assert!(r.abs() < 1e-9, "k = {k}, variable {v}: stationarity {r}");
            }
        }
    }

    #[test]
    fn the_equality_step_minimises_the_objective_among_feasible_steps() {
        // Any feasible step differs from Δ by a null-space direction n of
        // J; the objective at Δ + n is never below the one at Δ.
        let mut seed = 11;
        let k = 4;
        let qp = problem(k, &mut seed);
        let rows = gap_rows(&qp.jac);
        let s = solve_eqp(&rows, &qp.hinv, &qp.g, &qp.c).expect("well conditioned");
        let ones = vec![1.0; NV * k];
        let zeros = vec![0.0; NV * k];
        for _ in 0..20 {
            // A random direction projected on the null space of J: r less
            // the minimum-norm p with J p = J r.
            let r: Vec<f64> = (0..NV * k).map(|_| lcg(&mut seed)).collect();
            let minus_jr: Vec<[f64; NE]> = rows
                .apply(&r)
                .iter()
                .map(|b| std::array::from_fn(|q| -b[q]))
                .collect();
            let p =
                solve_eqp(&rows, &diagonal_inverses(&ones), &zeros, &minus_jr).expect("solvable");
            let n: Vec<f64> = r.iter().zip(&p.delta).map(|(a, b)| a - b).collect();
            for b in rows.apply(&n) {
                assert!(b.iter().all(|v| v.abs() < 1e-9));
            }
            let moved: Vec<f64> = s.delta.iter().zip(&n).map(|(a, b)| a + b).collect();
            assert!(objective(&qp, &moved) >= objective(&qp, &s.delta) - 1e-12);
        }
    }

    #[test]
    fn a_singular_system_is_refused_not_solved_wrongly() {
        let mut seed = 3;
        let mut qp = problem(4, &mut seed);
        // The last segment's 12 end-state rows made identical: only the
        // start of a next segment could make the goal block of J H⁻¹ Jᵀ
        // regular, and there is none, so it has rank 1.
        let row = qp.jac[3][0];
        for r in 1..NE {
            qp.jac[3][r] = row;
        }
        assert_eq!(
            solve_qp(&qp.hinv, &qp.g, &qp.jac, &qp.c, &[], 100.0, &[], 10).err(),
            Some(Refused::Singular)
        );
    }

    /// Inequalities that the equality step breaks: each segment's duration
    /// kept above its step and a row mixing its variables.
    fn binding(qp: &Qp, k: usize, seed: &mut u64) -> Vec<Inequality> {
        let free = solve_eqp(&gap_rows(&qp.jac), &qp.hinv, &qp.g, &qp.c).expect("solvable");
        let mut out = Vec::new();
        for i in 0..k {
            let mut row = [0.0; NV];
            row[16] = 1.0;
            // Δt_i ≥ free Δt_i + 0.1: broken by the free step.
            out.push(Inequality {
                segment: i,
                row,
                value: -(free.delta[NV * i + 16] + 0.1),
                max_multiplier: f64::INFINITY,
            });
            let row: [f64; NV] = std::array::from_fn(|_| lcg(seed));
            out.push(Inequality {
                segment: i,
                row,
                value: 1.0,
                max_multiplier: f64::INFINITY,
            });
        }
        out
    }

    #[test]
    fn the_active_set_step_satisfies_the_optimality_conditions() {
        let mut seed = 5;
        for k in [4, 6, 12] {
            let qp = problem(k, &mut seed);
            let ineq = binding(&qp, k, &mut seed);
            let Solution { delta, working, .. } =
                solve_qp(&qp.hinv, &qp.g, &qp.jac, &qp.c, &ineq, 1e9, &[], 50).expect("settles");
            assert!(!working.is_empty(), "k = {k}: the free step breaks a row");
            // Feasible for the gaps and every inequality.
            for (jr, cr) in gap_rows(&qp.jac).apply(&delta).iter().zip(&qp.c) {
                assert!(jr.iter().zip(cr).all(|(a, b)| (a + b).abs() < 1e-9));
            }
            for q in &ineq {
                let z = &delta[NV * q.segment..NV * (q.segment + 1)];
                let v = q.value + q.row.iter().zip(z).map(|(a, b)| a * b).sum::<f64>();
                assert!(v >= -1e-9, "k = {k}: inequality {v}");
            }
            // Optimal: the same as a general QP solver's answer.
            let reference = clarabel_reference(&qp, &ineq);
            for (v, (a, b)) in delta.iter().zip(&reference).enumerate() {
                assert!(
                    (a - b).abs() < 1e-6,
                    "k = {k}, variable {v}: {a} against {b}"
                );
            }
            // From its own working set it settles at once on the same step.
            let again = solve_qp(&qp.hinv, &qp.g, &qp.jac, &qp.c, &ineq, 1e9, &working, 1)
                .expect("settles from its own working set in one round");
            assert!(
                delta
                    .iter()
                    .zip(&again.delta)
                    .all(|(a, b)| (a - b).abs() < 1e-9)
            );
        }
    }

    #[test]
    fn a_dependent_warm_start_is_dropped_and_the_qp_still_solved() {
        // Each binding row twice, both in the warm start: holding both
        // makes the equations dependent (refused as singular before a
        // dependent warm start was dropped). The step must still be the
        // QP's solution.
        let mut seed = 11;
        for k in [4, 9] {
            let qp = problem(k, &mut seed);
            let once = binding(&qp, k, &mut seed);
            let twice: Vec<Inequality> = once.iter().flat_map(|q| [*q, *q]).collect();
            let warm: Vec<usize> = (0..twice.len()).collect();
            let sol = solve_qp(&qp.hinv, &qp.g, &qp.jac, &qp.c, &twice, 1e9, &warm, 60)
                .expect("settles from a cold start");
            let reference = clarabel_reference(&qp, &once);
            for (v, (a, b)) in sol.delta.iter().zip(&reference).enumerate() {
                assert!(
                    (a - b).abs() < 1e-6,
                    "k = {k}, variable {v}: {a} against {b}"
                );
            }
        }
    }

    /// The QP with hard inequalities, solved by Clarabel.
    fn clarabel_reference(qp: &Qp, ineq: &[Inequality]) -> Vec<f64> {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
        let k = qp.jac.len();
        let n = NV * k;
        let (mut pr, mut pc, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        for (i, b) in qp.h.iter().enumerate() {
            for c in 0..NV {
                for r in 0..=c {
                    pr.push(NV * i + r);
                    pc.push(NV * i + c);
                    pv.push(b[r][c]);
                }
            }
        }
        let p = CscMatrix::new_from_triplets(n, n, pr, pc, pv);
        let (mut ri, mut ci, mut vi, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut row = 0;
        for (r, block) in gap_rows(&qp.jac).apply(&vec![0.0; n]).iter().enumerate() {
            for q in 0..block.len() {
                if r < k {
                    ri.push(row);
                    ci.push(NV * r + q);
                    vi.push(x0_sign(r));
                }
                if r >= 1 {
                    for v in 0..NV {
                        ri.push(row);
                        ci.push(NV * (r - 1) + v);
                        vi.push(qp.jac[r - 1][q][v]);
                    }
                }
                b.push(-qp.c[r][q]);
                row += 1;
            }
        }
        for q in ineq {
            for v in 0..NV {
                ri.push(row);
                ci.push(NV * q.segment + v);
                vi.push(-q.row[v]);
            }
            b.push(q.value);
            row += 1;
        }
        let a = CscMatrix::new_from_triplets(row, n, ri, ci, vi);
        let cones = [
            SupportedConeT::ZeroConeT(NE * (k + 1)),
            SupportedConeT::NonnegativeConeT(ineq.len()),
        ];
        let settings = DefaultSettings {
            verbose: false,
            tol_gap_abs: 1e-12,
            tol_gap_rel: 1e-12,
            tol_feas: 1e-12,
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&p, &qp.g, &a, &b, &cones, settings).expect("a valid QP");
        solver.solve();
        solver.solution.x.clone()
    }

    #[test]
    fn a_multiplier_above_the_penalty_hands_the_qp_back() {
        let mut seed = 9;
        let qp = problem(4, &mut seed);
        let ineq = binding(&qp, 4, &mut seed);
        assert!(solve_qp(&qp.hinv, &qp.g, &qp.jac, &qp.c, &ineq, 1e9, &[], 50).is_ok());
        assert_eq!(
            solve_qp(&qp.hinv, &qp.g, &qp.jac, &qp.c, &ineq, 1e-6, &[], 50).err(),
            Some(Refused::NeedsSlack)
        );
    }
}
