//! The variational equations of the quadrotor model on their structure:
//! only the entries of `S = [∂x/∂x0 | ∂x/∂d]` that can be nonzero are
//! integrated, 114 of its 192.
//!
//! The actuators enter the model only through four generalised inputs,
//! `v = M·d`: the vertical acceleration `k1/mt · Σd` and the three angular
//! accelerations `l k1/Jx (d4 − d2)`, `l k1/Jy (d3 − d1)`, `k2/Jz (d1 − d2 +
//! d3 − d4)`. Each drives one row (w, p, q, r) with coefficient 1, so the
//! sensitivities to `v` are integrated and `∂x/∂d = ∂x/∂v · M` at the end
//! (exactly the same linear equations, regrouped). What the right-hand
//! side depends on then fixes which entries of `S` ever leave zero (or
//! their start value):
//!
//! * Position appears nowhere on the right-hand side, so `∂x/∂(x0, y0, z0)`
//!   stays `[I; 0]`.
//! * Yaw appears only in the position rates, through `R`:
//!   `∂(ẋ, ẏ)/∂ψ = (−ẏ, ẋ)`. So `∂x/∂ψ0` is `(−(y − y0), x − x0, 0)` in
//!   position, 1 in yaw and 0 elsewhere, in closed form (the Runge–Kutta
//!   step of that column computes exactly this increment).
//! * The body rates depend only on the rates and the torques, so their rows
//!   are nonzero only in the columns of `p0, q0, r0` and the three torques (6).
//! * The attitude depends on roll, pitch and the rates, so its rows are
//!   nonzero only in those and the columns of `φ0, θ0` (8).
//! * Position and velocity rows can be nonzero in all 12 remaining columns
//!   (the thrust reaches only these).
//!
//! Ordering the 12 columns as `u0, v0, w0, thrust, φ0, θ0, p0, q0, r0,
//! τx, τy, τz` makes each row's pattern a suffix of even length: rows store
//! 12, 8 or 6 entries. The products `A·S` then skip every structural zero,
//! of `A` (53 of 144 entries are nonzero) and of `S`. The sensitivities are
//! those of the dense variational equations (to rounding: the same
//! products, summed over fewer zeros), in the same steps.

use crate::model::{ActuatorVec, QuadrotorModel, STATE_DIM, SensMatrix, StateVec};
use crate::model::{Attitude, Dynamics};
use crate::ode::OdeSystem;
use quadplan_core::Sensitivities;

/// Length of the packed augmented state: the 12 states, then the 114
/// entries of `S` row by row.
pub const PACKED_DIM: usize = STATE_DIM + 3 * 12 + 3 * ATT_WIDTH + 3 * 12 + 3 * RATE_WIDTH;

/// Entries stored per attitude row.
const ATT_WIDTH: usize = 8;
/// Entries stored per body-rate row.
const RATE_WIDTH: usize = 6;

/// Packed column of each start-state variable that is integrated (`None`:
/// position and yaw, in closed form), in SPEC state order.
const START_COLUMN: [Option<usize>; STATE_DIM] = [
    None,
    None,
    None,
    Some(4),
    Some(5),
    None,
    Some(0),
    Some(1),
    Some(2),
    Some(6),
    Some(7),
    Some(8),
];
/// Packed column of each generalised input (thrust, roll, pitch, yaw), in
/// the order of [`QuadrotorModel::actuator_rows`], whose rows they drive.
const INPUT_COLUMN: [usize; 4] = [3, 9, 10, 11];

/// First packed column stored in each state row (12 minus its width).
const ROW_START: [usize; STATE_DIM] = [
    0,
    0,
    0,
    12 - ATT_WIDTH,
    12 - ATT_WIDTH,
    12 - ATT_WIDTH,
    0,
    0,
    0,
    12 - RATE_WIDTH,
    12 - RATE_WIDTH,
    12 - RATE_WIDTH,
];

/// Offset of each state row's entries in the packed vector.
const ROW_OFFSET: [usize; STATE_DIM] = {
    let mut off = [0; STATE_DIM];
    let mut at = STATE_DIM;
    let mut i = 0;
    while i < STATE_DIM {
        off[i] = at;
        at += 12 - ROW_START[i];
        i += 1;
    }
    off
};

/// `S` in its packed rows.
/// (Nothing depends on the position rows, so they are not read.)
struct Rows<'a> {
    att: [&'a [f64; ATT_WIDTH]; 3],
    vel: [&'a [f64; 12]; 3],
    rate: [&'a [f64; RATE_WIDTH]; 3],
}

/// `N` rows of width `W` from `y[at..]`.
#[inline(always)]
fn block<const W: usize, const N: usize>(y: &[f64; PACKED_DIM], at: usize) -> &[[f64; W]; N] {
    y[at..at + W * N]
        .as_chunks::<W>()
        .0
        .try_into()
        .expect("the packed layout is fixed")
}

/// The state and the rows of a packed vector.
#[inline(always)]
fn rows(y: &[f64; PACKED_DIM]) -> (&StateVec, Rows<'_>) {
    let x = y.first_chunk::<STATE_DIM>().expect("PACKED_DIM > 12");
    let att = block::<ATT_WIDTH, 3>(y, ROW_OFFSET[3]);
    let vel = block::<12, 3>(y, ROW_OFFSET[6]);
    let rate = block::<RATE_WIDTH, 3>(y, ROW_OFFSET[9]);
    (
        x,
        Rows {
            att: [&att[0], &att[1], &att[2]],
            vel: [&vel[0], &vel[1], &vel[2]],
            rate: [&rate[0], &rate[1], &rate[2]],
        },
    )
}

/// `out[W − K..] += c · row`: a term of row `i` of `A·S` from a row `k`
/// whose pattern is a suffix of row `i`'s.
#[inline(always)]
fn add<const W: usize, const K: usize>(out: &mut [f64; W], c: f64, row: &[f64; K]) {
    for (o, s) in out[W - K..].iter_mut().zip(row) {
        *o += c * s;
    }
}

/// The state with its packed variational equations:
/// `x' = f(x, d)`, `S' = A(x, d)·S + [0 | B]` on the entries of `S` that
/// can be nonzero.
#[derive(Clone, Copy, Debug)]
pub struct PackedVariationalSystem<'a> {
    /// The model.
    pub model: &'a QuadrotorModel,
    /// The constant actuators.
    pub actuators: ActuatorVec,
}

impl OdeSystem<PACKED_DIM> for PackedVariationalSystem<'_> {
    #[inline]
    fn eval(&self, y: &[f64; PACKED_DIM], dy: &mut [f64; PACKED_DIM]) {
        let m = self.model;
        let (x, s) = rows(y);
        let att = Attitude::new(x);
        let f = m.rhs_with(x, &self.actuators, &att);
        let pd = m.partials(x, &att, [f[0], f[1], f[2]]);
        let [u, v, w, p, q, r] = [x[6], x[7], x[8], x[9], x[10], x[11]];
        let [s_roll, s_pitch, s_yaw] = s.att;
        let [s_u, s_v, s_w] = s.vel;
        let [s_p, s_q, s_r] = s.rate;

        let mut pos = [[0.0; 12]; 3];
        for (o, (&[da, db, dc], &[ra, rb, rc])) in
            pos.iter_mut().zip(pd.pos_att.iter().zip(&pd.pos_vel))
        {
            add(o, da, s_roll);
            add(o, db, s_pitch);
            add(o, dc, s_yaw);
            add(o, ra, s_u);
            add(o, rb, s_v);
            add(o, rc, s_w);
        }
        let mut att_rows = [[0.0; ATT_WIDTH]; 3];
        add(&mut att_rows[0], pd.roll_att[0], s_roll);
        add(&mut att_rows[0], pd.roll_att[1], s_pitch);
        add(&mut att_rows[0], 1.0, s_p);
        add(&mut att_rows[0], pd.roll_rate[0], s_q);
        add(&mut att_rows[0], pd.roll_rate[1], s_r);
        add(&mut att_rows[1], pd.pitch_roll, s_roll);
        add(&mut att_rows[1], pd.pitch_rate[0], s_q);
        add(&mut att_rows[1], pd.pitch_rate[1], s_r);
        add(&mut att_rows[2], pd.yaw_att[0], s_roll);
        add(&mut att_rows[2], pd.yaw_att[1], s_pitch);
        add(&mut att_rows[2], pd.yaw_rate[0], s_q);
        add(&mut att_rows[2], pd.yaw_rate[1], s_r);
        let mut vel = [[0.0; 12]; 3];
        // u' = r v − q w + g sθ
        add(&mut vel[0], pd.du_dtheta, s_pitch);
        add(&mut vel[0], r, s_v);
        add(&mut vel[0], -q, s_w);
        add(&mut vel[0], -w, s_q);
        add(&mut vel[0], v, s_r);
        // v' = p w − r u − g cθ sφ
        add(&mut vel[1], pd.dv_datt[0], s_roll);
        add(&mut vel[1], pd.dv_datt[1], s_pitch);
        add(&mut vel[1], -r, s_u);
        add(&mut vel[1], p, s_w);
        add(&mut vel[1], w, s_p);
        add(&mut vel[1], -u, s_r);
        // w' = q u − p v − g cθ cφ + F/mt
        add(&mut vel[2], pd.dw_datt[0], s_roll);
        add(&mut vel[2], pd.dw_datt[1], s_pitch);
        add(&mut vel[2], q, s_u);
        add(&mut vel[2], -p, s_v);
        add(&mut vel[2], -v, s_p);
        add(&mut vel[2], u, s_q);
        let mut rate = [[0.0; RATE_WIDTH]; 3];
        add(&mut rate[0], pd.rate_rate[0][0], s_q);
        add(&mut rate[0], pd.rate_rate[0][1], s_r);
        add(&mut rate[1], pd.rate_rate[1][0], s_p);
        add(&mut rate[1], pd.rate_rate[1][1], s_r);
        add(&mut rate[2], pd.rate_rate[2][0], s_p);
        add(&mut rate[2], pd.rate_rate[2][1], s_q);
        // ∂f/∂v: 1 in rows w, p, q, r, in the inputs' columns.
        vel[2][INPUT_COLUMN[0] - ROW_START[8]] += 1.0;
        for (k, row) in rate.iter_mut().enumerate() {
            row[INPUT_COLUMN[k + 1] - ROW_START[9 + k]] += 1.0;
        }
        dy[..STATE_DIM].copy_from_slice(&f);
        dy[ROW_OFFSET[0]..ROW_OFFSET[3]].copy_from_slice(pos.as_flattened());
        dy[ROW_OFFSET[3]..ROW_OFFSET[6]].copy_from_slice(att_rows.as_flattened());
        dy[ROW_OFFSET[6]..ROW_OFFSET[9]].copy_from_slice(vel.as_flattened());
        dy[ROW_OFFSET[9]..].copy_from_slice(rate.as_flattened());
    }

    fn is_admissible(&self, y: &[f64; PACKED_DIM]) -> bool {
        let x: &StateVec = y.first_chunk().expect("PACKED_DIM > 12");
        self.model.is_admissible(x) && y[STATE_DIM..].iter().all(|v| v.is_finite())
    }
}

/// `[x0, I | 0]` packed: the start of [`PackedVariationalSystem`].
pub fn packed_start(x0: &StateVec) -> [f64; PACKED_DIM] {
    let mut y = [0.0; PACKED_DIM];
    y[..STATE_DIM].copy_from_slice(x0);
    for (i, col) in START_COLUMN.iter().enumerate() {
        if let Some(col) = col {
            y[ROW_OFFSET[i] + col - ROW_START[i]] = 1.0;
        }
    }
    y
}

/// The integrated columns of a packed vector as the dense 12 × 16
/// `[∂x/∂x0 | ∂x/∂d]` (the closed-form columns zero), for `model`.
fn dense_columns(model: &QuadrotorModel, y: &[f64; PACKED_DIM]) -> SensMatrix {
    let entry = |i: usize, col: usize| {
        if col < ROW_START[i] {
            0.0
        } else {
            y[ROW_OFFSET[i] + col - ROW_START[i]]
        }
    };
    let mixing = model.actuator_rows().map(|(_, m)| m);
    std::array::from_fn(|i| {
        std::array::from_fn(|j| match j {
            0..STATE_DIM => START_COLUMN[j].map_or(0.0, |col| entry(i, col)),
            _ => (0..4)
                .map(|k| entry(i, INPUT_COLUMN[k]) * mixing[k][j - STATE_DIM])
                .sum(),
        })
    })
}

/// The end state and `∂x/∂x0`, `∂x/∂d` of a packed vector that started at
/// `x0` under `model`, with the closed-form columns filled in.
/// `wrt_duration` is `dx`, the right-hand side at the end.
pub fn unpack(
    model: &QuadrotorModel,
    y: &[f64; PACKED_DIM],
    x0: &StateVec,
    dx: &StateVec,
) -> (StateVec, Sensitivities) {
    let x: StateVec = *y.first_chunk().expect("PACKED_DIM > 12");
    let s = dense_columns(model, y);
    let mut wrt_start: [[f64; STATE_DIM]; STATE_DIM] =
        std::array::from_fn(|i| *s[i].first_chunk().expect("16 columns"));
    let wrt_actuators = std::array::from_fn(|i| *s[i].last_chunk().expect("16 columns"));
    for (i, row) in wrt_start.iter_mut().enumerate().take(3) {
        row[i] = 1.0;
    }
    wrt_start[0][5] = -(x[1] - x0[1]);
    wrt_start[1][5] = x[0] - x0[0];
    wrt_start[5][5] = 1.0;
    (
        x,
        Sensitivities {
            wrt_start,
            wrt_actuators,
            wrt_duration: *dx,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SENS_COLS;
    use crate::ode::{self, VariationalSystem};
    use crate::rk45;
    use quadplan_core::Quadrotor;

    fn model() -> QuadrotorModel {
        QuadrotorModel::new(&Quadrotor {
            arm_length: 0.2,
            center_mass: 0.7,
            k2: 0.6,
            ..Quadrotor::default()
        })
    }

    /// The packed right-hand side equals the dense one on every entry of
    /// `S` (a random packed `S`, mapped to dense), and the dense one keeps
    /// the structural zeros zero.
    #[test]
    fn packed_rhs_equals_dense_variational_rhs() {
        let m = model();
        let x = [
            0.3, -1.2, 2.0, 0.31, -0.42, 1.7, 0.8, -0.5, 0.35, 0.9, -0.6, 1.3,
        ];
        let d = [2.1, 2.4, 2.0, 2.6];
        let mut packed = [0.0; PACKED_DIM];
        packed[..STATE_DIM].copy_from_slice(&x);
        for (k, v) in packed[STATE_DIM..].iter_mut().enumerate() {
            *v = ((k as f64) * 0.37).sin();
        }
        let dense = dense_columns(&m, &packed);
        let mut ds = [[0.0; SENS_COLS]; STATE_DIM];
        let f = m.variational_rhs(&x, &d, &dense, &mut ds);
        let sys = PackedVariationalSystem {
            model: &m,
            actuators: d,
        };
        let mut dy = [0.0; PACKED_DIM];
        sys.eval(&packed, &mut dy);
        assert_eq!(dy[..STATE_DIM], f);
        let got = dense_columns(&m, &dy);
        for i in 0..STATE_DIM {
            for j in 0..SENS_COLS {
                let want = ds[i][j];
                assert!(
                    (got[i][j] - want).abs() < 1e-12,
                    "[{i}][{j}]: packed {}, dense {want}",
                    got[i][j]
                );
            }
        }
        // The closed-form columns: from the identity in position and yaw,
        // the dense derivative of the start columns is (−ẏ, ẋ) in the yaw
        // column's position rows and zero elsewhere.
        let mut start = [[0.0; SENS_COLS]; STATE_DIM];
        for i in [0, 1, 2, 5] {
            start[i][i] = 1.0;
        }
        m.variational_rhs(&x, &d, &start, &mut ds);
        for (i, row) in ds.iter().enumerate() {
            for (j, &v) in row[..STATE_DIM].iter().enumerate() {
                let want = match (i, j) {
                    (0, 5) => -f[1],
                    (1, 5) => f[0],
                    _ => 0.0,
                };
                assert!((v - want).abs() < 1e-12, "[{i}][{j}]: {v}, want {want}");
            }
        }
    }

    /// Integrated in the same steps, the packed system gives the dense
    /// system's end state bit for bit and its sensitivities to rounding.
    #[test]
    fn packed_integration_equals_dense_integration() {
        let m = model();
        let x0 = [
            1.0, 2.0, 0.5, 0.2, -0.3, 2.5, 0.6, -0.4, 0.3, 0.7, -0.9, 1.1,
        ];
        let d = [2.5, 2.2, 2.6, 2.4];
        let control = rk45::test_control(1e-9, STATE_DIM);
        let dense = rk45::integrate(
            &VariationalSystem {
                dynamics: &m,
                actuators: d,
            },
            &ode::augmented_start(&x0),
            1.3,
            &control,
            |_| {},
        )
        .unwrap();
        let packed = rk45::integrate(
            &PackedVariationalSystem {
                model: &m,
                actuators: d,
            },
            &packed_start(&x0),
            1.3,
            &control,
            |_| {},
        )
        .unwrap();
        let (xd, sd) = ode::split_augmented(&dense.y);
        let dx: StateVec = *packed.dy.first_chunk().unwrap();
        let (xp, sens) = unpack(&m, &packed.y, &x0, &dx);
        assert_eq!(xd, xp);
        assert_eq!(dense.stats, packed.stats);
        for i in 0..STATE_DIM {
            for j in 0..SENS_COLS {
                let got = if j < STATE_DIM {
                    sens.wrt_start[i][j]
                } else {
                    sens.wrt_actuators[i][j - STATE_DIM]
                };
                assert!(
                    (got - sd[i][j]).abs() < 1e-12 * sd[i][j].abs().max(1.0),
                    "[{i}][{j}]: packed {got}, dense {}",
                    sd[i][j]
                );
            }
        }
    }
}
