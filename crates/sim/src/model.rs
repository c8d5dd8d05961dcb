//! The quadrotor model of SPEC ("The model"): its right-hand side `f(x, d)`
//! and analytic Jacobians `A = ∂f/∂x`, `B = ∂f/∂d`.
//!
//! Frames, rotor numbering and state order follow the
//! [core conventions](quadplan_core#conventions). Everything works on plain
//! fixed-size arrays so the integrator's inner loop allocates nothing.
//!
//! [`Dynamics`] is the interface an integrator needs; [`QuadrotorModel`] is
//! the one implementation, with per-quadrotor constants computed once.

use quadplan_core::Quadrotor;

/// Number of state variables (see [`quadplan_core::state::STATE_NAMES`]).
pub const STATE_DIM: usize = quadplan_core::state::STATE_DIM;
/// Number of actuators (rotor commands `d1..d4`).
pub const ACTUATOR_DIM: usize = 4;
/// Columns of the sensitivity matrix `S = [∂x/∂x0 | ∂x/∂d]`.
pub const SENS_COLS: usize = STATE_DIM + ACTUATOR_DIM;

/// A state as 12 numbers in SPEC order.
pub type StateVec = [f64; STATE_DIM];
/// Rotor commands `d1..d4` (front, right, back, left).
pub type ActuatorVec = [f64; ACTUATOR_DIM];
/// `A = ∂f/∂x`, row = component of `f`, column = state variable.
pub type StateJacobian = [[f64; STATE_DIM]; STATE_DIM];
/// `B = ∂f/∂d`, row = component of `f`, column = actuator.
pub type ActuatorJacobian = [[f64; ACTUATOR_DIM]; STATE_DIM];
/// `S = [∂x/∂x0 | ∂x/∂d]`, 12 rows × 16 columns.
pub type SensMatrix = [[f64; SENS_COLS]; STATE_DIM];

/// A right-hand side `x' = f(x, d)` with constant actuators `d`, and its
/// Jacobians. Integrators are written against this trait only.
pub trait Dynamics {
    /// `f(x, d)`.
    fn rhs(&self, x: &StateVec, d: &ActuatorVec) -> StateVec;

    /// Writes `A = ∂f/∂x (x, d)` and `B = ∂f/∂d (x, d)` (every entry).
    fn jacobians(
        &self,
        x: &StateVec,
        d: &ActuatorVec,
        a: &mut StateJacobian,
        b: &mut ActuatorJacobian,
    );

    /// The variational equations: returns `f(x, d)` and writes
    /// `ds = A·s + [0 | B]`.
    ///
    /// The default forms dense `A` and `B`; implementations override it to
    /// exploit their sparsity.
    fn variational_rhs(
        &self,
        x: &StateVec,
        d: &ActuatorVec,
        s: &SensMatrix,
        ds: &mut SensMatrix,
    ) -> StateVec {
        let mut a = [[0.0; STATE_DIM]; STATE_DIM];
        let mut b = [[0.0; ACTUATOR_DIM]; STATE_DIM];
        self.jacobians(x, d, &mut a, &mut b);
        for (i, ds_row) in ds.iter_mut().enumerate() {
            *ds_row = [0.0; SENS_COLS];
            for (k, &aik) in a[i].iter().enumerate() {
                for (out, skj) in ds_row.iter_mut().zip(&s[k]) {
                    *out += aik * skj;
                }
            }
            for (out, bij) in ds_row[STATE_DIM..].iter_mut().zip(&b[i]) {
                *out += bij;
            }
        }
        self.rhs(x, d)
    }

    /// Whether the model is defined at `x`; an integrator reaching a state
    /// where it is not reports divergence. Default: every number finite.
    fn is_admissible(&self, x: &StateVec) -> bool {
        x.iter().all(|v| v.is_finite())
    }
}

/// Largest pitch magnitude at which the Euler-angle model is still
/// considered defined, rad: `π/2 − 1e-9` (the Euler-rate matrix divides by
/// `cos θ`). The same constant as problem validation's.
pub use quadplan_core::state::MAX_ABS_PITCH;

/// The SPEC model for one quadrotor, with its constants precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadrotorModel {
    /// Gravitational acceleration `g`, m/s².
    gravity: f64,
    /// `k1 / mt`: vertical body acceleration per unit of `Σd`, m/s².
    thrust_accel: f64,
    /// `l·k1 / Jx`: roll acceleration per unit of `d4 − d2`, rad/s².
    roll_accel: f64,
    /// `l·k1 / Jy`: pitch acceleration per unit of `d3 − d1`, rad/s².
    pitch_accel: f64,
    /// `k2 / Jz`: yaw acceleration per unit of `d1 − d2 + d3 − d4`, rad/s².
    yaw_accel: f64,
    /// Gyroscopic coefficients `(Jy − Jz)/Jx`, `(Jz − Jx)/Jy`, `(Jx − Jy)/Jz`.
    gyro: [f64; 3],
}

/// Sines, cosines and derived terms of the attitude, computed once per call.
pub(crate) struct Attitude {
    sf: f64,
    cf: f64,
    st: f64,
    ct: f64,
    sp: f64,
    cp: f64,
    /// `tan θ`.
    tt: f64,
    /// `1 / cos θ`.
    sec: f64,
    /// `world_from_body`, row-major.
    r: [[f64; 3]; 3],
}

impl Attitude {
    #[inline(always)]
    pub(crate) fn new(x: &StateVec) -> Self {
        let [(sf, cf), (st, ct), (sp, cp)] = sin_cos3([x[3], x[4], x[5]]);
        let sec = 1.0 / ct;
        let r = [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ];
        Self {
            sf,
            cf,
            st,
            ct,
            sp,
            cp,
            tt: st * sec,
            sec,
            r,
        }
    }
}

/// The nonzero entries of `A = ∂f/∂x`, by block. Position (0..3) never
/// appears on the right-hand side, so its columns are zero.
pub(crate) struct Partials {
    /// `∂(pos')/∂(φ, θ, ψ)`, rows x, y, z.
    pub(crate) pos_att: [[f64; 3]; 3],
    /// `∂(pos')/∂(u, v, w)` = `world_from_body`.
    pub(crate) pos_vel: [[f64; 3]; 3],
    /// `∂φ'/∂φ`, `∂φ'/∂θ` (`∂φ'/∂p = 1`).
    pub(crate) roll_att: [f64; 2],
    /// `∂φ'/∂q`, `∂φ'/∂r`.
    pub(crate) roll_rate: [f64; 2],
    /// `∂θ'/∂φ`.
    pub(crate) pitch_roll: f64,
    /// `∂θ'/∂q`, `∂θ'/∂r`.
    pub(crate) pitch_rate: [f64; 2],
    /// `∂ψ'/∂φ`, `∂ψ'/∂θ`.
    pub(crate) yaw_att: [f64; 2],
    /// `∂ψ'/∂q`, `∂ψ'/∂r`.
    pub(crate) yaw_rate: [f64; 2],
    /// `∂u'/∂θ`; `∂v'/∂φ`, `∂v'/∂θ`; `∂w'/∂φ`, `∂w'/∂θ` (gravity terms).
    pub(crate) du_dtheta: f64,
    pub(crate) dv_datt: [f64; 2],
    pub(crate) dw_datt: [f64; 2],
    /// `∂ω'/∂ω` off-diagonal: `∂p'/∂q, ∂p'/∂r`; `∂q'/∂p, ∂q'/∂r`; `∂r'/∂p, ∂r'/∂q`.
    pub(crate) rate_rate: [[f64; 2]; 3],
}

impl QuadrotorModel {
    /// The model of `quad`. Does not validate `quad`: a non-physical
    /// quadrotor (zero mass) gives non-finite derivatives, which an
    /// integrator reports as divergence.
    pub fn new(quad: &Quadrotor) -> Self {
        let mt = quad.total_mass();
        let [jx, jy, jz] = quad.inertia();
        let l_k1 = quad.arm_length * quad.k1;
        Self {
            gravity: quad.gravity,
            thrust_accel: quad.k1 / mt,
            roll_accel: l_k1 / jx,
            pitch_accel: l_k1 / jy,
            yaw_accel: quad.k2 / jz,
            gyro: [(jy - jz) / jx, (jz - jx) / jy, (jx - jy) / jz],
        }
    }

    #[inline(always)]
    pub(crate) fn rhs_with(&self, x: &StateVec, d: &ActuatorVec, att: &Attitude) -> StateVec {
        let [u, v, w, p, q, r] = [x[6], x[7], x[8], x[9], x[10], x[11]];
        let rm = &att.r;
        let g = self.gravity;
        // e = sφ q + cφ r, o = cφ q − sφ r.
        let e = att.sf * q + att.cf * r;
        let o = att.cf * q - att.sf * r;
        [
            rm[0][0] * u + rm[0][1] * v + rm[0][2] * w,
            rm[1][0] * u + rm[1][1] * v + rm[1][2] * w,
            rm[2][0] * u + rm[2][1] * v + rm[2][2] * w,
            p + e * att.tt,
            o,
            e * att.sec,
            r * v - q * w + g * att.st,
            p * w - r * u - g * att.ct * att.sf,
            q * u - p * v - g * att.ct * att.cf + self.thrust_accel * (d[0] + d[1] + d[2] + d[3]),
            self.roll_accel * (d[3] - d[1]) + self.gyro[0] * q * r,
            self.pitch_accel * (d[2] - d[0]) + self.gyro[1] * r * p,
            self.yaw_accel * (d[0] - d[1] + d[2] - d[3]) + self.gyro[2] * p * q,
        ]
    }

    #[inline(always)]
    pub(crate) fn partials(&self, x: &StateVec, att: &Attitude, pos_rate: [f64; 3]) -> Partials {
        let [u, v, w, p, q, r] = [x[6], x[7], x[8], x[9], x[10], x[11]];
        let rm = &att.r;
        let g = self.gravity;
        let e = att.sf * q + att.cf * r;
        let o = att.cf * q - att.sf * r;
        // ∂R/∂φ = [0, R[:,2], −R[:,1]]; ∂R/∂θ·V = u·(−cψsθ, −sψsθ, −cθ) +
        // (v sφ + w cφ)·(cψcθ, sψcθ, −sθ); ∂R/∂ψ·V = (−ẏ, ẋ, 0).
        let vw = v * att.sf + w * att.cf;
        let dr0_dtheta = [-att.cp * att.st, -att.sp * att.st, -att.ct];
        let c_theta = [att.cp * att.ct, att.sp * att.ct, -att.st];
        let pos_att = std::array::from_fn(|i| {
            [
                rm[i][2] * v - rm[i][1] * w,
                u * dr0_dtheta[i] + vw * c_theta[i],
                match i {
                    0 => -pos_rate[1],
                    1 => pos_rate[0],
                    _ => 0.0,
                },
            ]
        });
        let sec2 = att.sec * att.sec;
        Partials {
            pos_att,
            pos_vel: *rm,
            roll_att: [o * att.tt, e * sec2],
            roll_rate: [att.sf * att.tt, att.cf * att.tt],
            pitch_roll: -e,
            pitch_rate: [att.cf, -att.sf],
            yaw_att: [o * att.sec, e * att.tt * att.sec],
            yaw_rate: [att.sf * att.sec, att.cf * att.sec],
            du_dtheta: g * att.ct,
            dv_datt: [-g * att.ct * att.cf, g * att.st * att.sf],
            dw_datt: [g * att.ct * att.sf, g * att.st * att.cf],
            rate_rate: [
                [self.gyro[0] * r, self.gyro[0] * q],
                [self.gyro[1] * r, self.gyro[1] * p],
                [self.gyro[2] * q, self.gyro[2] * p],
            ],
        }
    }

    /// `B = ∂f/∂d`, constant for this model: rows w, p, q, r only.
    pub(crate) fn actuator_rows(&self) -> [(usize, [f64; ACTUATOR_DIM]); 4] {
        let (t, ro, pi, ya) = (
            self.thrust_accel,
            self.roll_accel,
            self.pitch_accel,
            self.yaw_accel,
        );
        [
            (8, [t, t, t, t]),
            (9, [0.0, -ro, 0.0, ro]),
            (10, [-pi, 0.0, pi, 0.0]),
            (11, [ya, -ya, ya, -ya]),
        ]
    }
}

/// `Σ c_k · row_k` over rows of `S`.
#[inline(always)]
fn combine<const K: usize>(terms: [(f64, &[f64; SENS_COLS]); K]) -> [f64; SENS_COLS] {
    let mut out = [0.0; SENS_COLS];
    for (c, row) in terms {
        for (o, s) in out.iter_mut().zip(row) {
            *o += c * s;
        }
    }
    out
}

impl Dynamics for QuadrotorModel {
    #[inline]
    fn rhs(&self, x: &StateVec, d: &ActuatorVec) -> StateVec {
        self.rhs_with(x, d, &Attitude::new(x))
    }

    fn jacobians(
        &self,
        x: &StateVec,
        d: &ActuatorVec,
        a: &mut StateJacobian,
        b: &mut ActuatorJacobian,
    ) {
        let att = Attitude::new(x);
        let f = self.rhs_with(x, d, &att);
        let pd = self.partials(x, &att, [f[0], f[1], f[2]]);
        *a = [[0.0; STATE_DIM]; STATE_DIM];
        for (row, (att_row, vel_row)) in a.iter_mut().zip(pd.pos_att.iter().zip(&pd.pos_vel)) {
            row[3..6].copy_from_slice(att_row);
            row[6..9].copy_from_slice(vel_row);
        }
        // φ'
        a[3][3] = pd.roll_att[0];
        a[3][4] = pd.roll_att[1];
        a[3][9] = 1.0;
        a[3][10] = pd.roll_rate[0];
        a[3][11] = pd.roll_rate[1];
        // θ'
        a[4][3] = pd.pitch_roll;
        a[4][10] = pd.pitch_rate[0];
        a[4][11] = pd.pitch_rate[1];
        // ψ'
        a[5][3] = pd.yaw_att[0];
        a[5][4] = pd.yaw_att[1];
        a[5][10] = pd.yaw_rate[0];
        a[5][11] = pd.yaw_rate[1];
        // u' = r v − q w + g sθ
        let [u, v, w, p, q, r] = [x[6], x[7], x[8], x[9], x[10], x[11]];
        a[6][4] = pd.du_dtheta;
        a[6][7] = r;
        a[6][8] = -q;
        a[6][10] = -w;
        a[6][11] = v;
        // v' = p w − r u − g cθ sφ
        a[7][3] = pd.dv_datt[0];
        a[7][4] = pd.dv_datt[1];
        a[7][6] = -r;
        a[7][8] = p;
        a[7][9] = w;
        a[7][11] = -u;
        // w' = q u − p v − g cθ cφ + F/mt
        a[8][3] = pd.dw_datt[0];
        a[8][4] = pd.dw_datt[1];
        a[8][6] = q;
        a[8][7] = -p;
        a[8][9] = -v;
        a[8][10] = u;
        // ω'
        a[9][10] = pd.rate_rate[0][0];
        a[9][11] = pd.rate_rate[0][1];
        a[10][9] = pd.rate_rate[1][0];
        a[10][11] = pd.rate_rate[1][1];
        a[11][9] = pd.rate_rate[2][0];
        a[11][10] = pd.rate_rate[2][1];

        *b = [[0.0; ACTUATOR_DIM]; STATE_DIM];
        for (row, values) in self.actuator_rows() {
            b[row] = values;
        }
    }

    /// The same products as the default, with only the nonzero entries of
    /// `A` (53 of 144) and `B` (13 of 48).
    fn variational_rhs(
        &self,
        x: &StateVec,
        d: &ActuatorVec,
        s: &SensMatrix,
        ds: &mut SensMatrix,
    ) -> StateVec {
        let att = Attitude::new(x);
        let f = self.rhs_with(x, d, &att);
        let pd = self.partials(x, &att, [f[0], f[1], f[2]]);
        let [u, v, w, p, q, r] = [x[6], x[7], x[8], x[9], x[10], x[11]];
        let [s_roll, s_pitch, s_yaw] = [&s[3], &s[4], &s[5]];
        let [s_u, s_v, s_w] = [&s[6], &s[7], &s[8]];
        let [s_p, s_q, s_r] = [&s[9], &s[10], &s[11]];
        for (ds_i, (&[da, db, dc], &[ra, rb, rc])) in
            ds.iter_mut().zip(pd.pos_att.iter().zip(&pd.pos_vel))
        {
            *ds_i = combine([
                (da, s_roll),
                (db, s_pitch),
                (dc, s_yaw),
                (ra, s_u),
                (rb, s_v),
                (rc, s_w),
            ]);
        }
        ds[3] = combine([
            (pd.roll_att[0], s_roll),
            (pd.roll_att[1], s_pitch),
            (1.0, s_p),
            (pd.roll_rate[0], s_q),
            (pd.roll_rate[1], s_r),
        ]);
        ds[4] = combine([
            (pd.pitch_roll, s_roll),
            (pd.pitch_rate[0], s_q),
            (pd.pitch_rate[1], s_r),
        ]);
        ds[5] = combine([
            (pd.yaw_att[0], s_roll),
            (pd.yaw_att[1], s_pitch),
            (pd.yaw_rate[0], s_q),
            (pd.yaw_rate[1], s_r),
        ]);
        ds[6] = combine([
            (pd.du_dtheta, s_pitch),
            (r, s_v),
            (-q, s_w),
            (-w, s_q),
            (v, s_r),
        ]);
        ds[7] = combine([
            (pd.dv_datt[0], s_roll),
            (pd.dv_datt[1], s_pitch),
            (-r, s_u),
            (p, s_w),
            (w, s_p),
            (-u, s_r),
        ]);
        ds[8] = combine([
            (pd.dw_datt[0], s_roll),
            (pd.dw_datt[1], s_pitch),
            (q, s_u),
            (-p, s_v),
            (-v, s_p),
            (u, s_q),
        ]);
        ds[9] = combine([(pd.rate_rate[0][0], s_q), (pd.rate_rate[0][1], s_r)]);
        ds[10] = combine([(pd.rate_rate[1][0], s_p), (pd.rate_rate[1][1], s_r)]);
        ds[11] = combine([(pd.rate_rate[2][0], s_p), (pd.rate_rate[2][1], s_q)]);
        for (row, values) in self.actuator_rows() {
            for (o, b) in ds[row][STATE_DIM..].iter_mut().zip(values) {
                *o += b;
            }
        }
        f
    }

    /// Finite, and `|pitch| < π/2 − 1e-9` (see [`MAX_ABS_PITCH`]).
    fn is_admissible(&self, x: &StateVec) -> bool {
        x.iter().all(|v| v.is_finite()) && x[4].abs() < MAX_ABS_PITCH
    }
}

/// Arguments up to this size take [`sin_cos3`]'s own reduction; larger ones
/// (and non-finite ones) the standard library's.
const FAST_TRIG_LIMIT: f64 = 1e5;

/// `(sin x, cos x)` of three angles at once, inlined: the libm calls were
/// half the time of a state-only integration.
///
/// For `|x| ≤ 1e5` the argument is reduced by `x − n·π/2` with `π/2` in two
/// parts (Cody–Waite; the first has 33 bits, so `n·π/2_hi` is exact for
/// `|n| < 2²⁰`), which leaves an absolute error below `|n|·2e-21 + 2⁻⁵⁴`;
/// the kernels on `[−π/4, π/4]` are the minimax polynomials of Sun's fdlibm
/// (`k_sin.c`, `k_cos.c`, in musl's form), accurate to under an ulp. The
/// lanes are independent and branch-free, so they vectorise. Within an ulp
/// of the standard library's (tested); if any argument is larger or not
/// finite, all three take the standard library's.
// The constants are fdlibm's, digit for digit.
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub(crate) fn sin_cos3(x: [f64; 3]) -> [(f64, f64); 3] {
    // This comparison is false for NaN, which takes the fallback.
    if !x.iter().all(|v| v.abs() <= FAST_TRIG_LIMIT) {
        return x.map(f64::sin_cos);
    }
    use std::f64::consts::FRAC_2_PI;
    // π/2 = PIO2_HI + PIO2_LO (to about 2e-21).
    const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
    const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;
    // Adding and subtracting 1.5·2⁵² rounds to the nearest integer.
    const TO_INT: f64 = 1.5 / f64::EPSILON;
    let lanes = [x[0], x[1], x[2], 0.0];
    let mut r = [0.0; 4];
    let mut tail = [0.0; 4];
    let mut quadrant = [0; 4];
    for i in 0..4 {
        let n = (lanes[i] * FRAC_2_PI + TO_INT) - TO_INT;
        let hi = lanes[i] - n * PIO2_HI;
        let w = n * PIO2_LO;
        r[i] = hi - w;
        tail[i] = (hi - r[i]) - w;
        // |n| ≤ 1e5·2/π, exact as an integer.
        quadrant[i] = (n as i64) & 3;
    }
    let mut sin = [0.0; 4];
    let mut cos = [0.0; 4];
    for i in 0..4 {
        sin[i] = kernel_sin(r[i], tail[i]);
        cos[i] = kernel_cos(r[i], tail[i]);
    }
    std::array::from_fn(|i| match quadrant[i] {
        0 => (sin[i], cos[i]),
        1 => (cos[i], -sin[i]),
        2 => (-sin[i], -cos[i]),
        _ => (-cos[i], sin[i]),
    })
}

/// `sin(r + tail)` for `|r| ≤ π/4`, `|tail|` below an ulp of `r`.
// The constants are fdlibm's, digit for digit.
#[allow(clippy::excessive_precision)]
#[inline(always)]
fn kernel_sin(r: f64, tail: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = r * r;
    let w = z * z;
    let p = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * r;
    r - ((z * (0.5 * tail - v * p) - tail) - v * S1)
}

/// `cos(r + tail)` for `|r| ≤ π/4`, `|tail|` below an ulp of `r`.
// The constants are fdlibm's, digit for digit.
#[allow(clippy::excessive_precision)]
#[inline(always)]
fn kernel_cos(r: f64, tail: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = r * r;
    let w = z * z;
    let p = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_less = 1.0 - hz;
    one_less + (((1.0 - one_less) - hz) + (z * p - r * tail))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inlined sine and cosine against the standard library's, within
    /// 2 ulp on small, moderate and large arguments, near multiples of π/2
    /// and across the fallback limit.
    #[test]
    fn fast_sin_cos_matches_the_standard_library() {
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut args: Vec<f64> = vec![0.0, -0.0, 1e-300, -1e-20, 1.0, f64::MIN_POSITIVE];
        for k in -40..=40 {
            let base = k as f64 * std::f64::consts::FRAC_PI_2;
            args.extend([
                base,
                base + 1e-9,
                base - 1e-13,
                base.next_up(),
                base.next_down(),
            ]);
        }
        for scale in [1e-6, 0.1, 1.0, 2.0, 10.0, 1e3, 9.9e4, 1e5, 2e5, 1e9] {
            for _ in 0..20_000 {
                args.push((2.0 * next() - 1.0) * scale);
            }
        }
        // Error in ulps of the value, where the reduction's absolute error
        // |x|·1e-20 is granted on top (it matters only near zeros).
        let ulps = |got: f64, want: f64, x: f64| {
            let ulp = (want.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
            ((got - want).abs() - x.abs().min(FAST_TRIG_LIMIT) * 1e-20).max(0.0) / ulp
        };
        let worst = args
            .iter()
            .map(|&x| {
                let lanes = sin_cos3([x, 0.5 * x, -x]);
                [x, 0.5 * x, -x]
                    .iter()
                    .zip(lanes)
                    .map(|(&x, (s, c))| {
                        let (s0, c0) = x.sin_cos();
                        ulps(s, s0, x).max(ulps(c, c0, x))
                    })
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        assert!(worst <= 2.0, "worst {worst} ulp");
        let [(s, c), (s1, c1), _] = sin_cos3([f64::NAN, 0.5, f64::INFINITY]);
        assert!(s.is_nan() && c.is_nan());
        assert_eq!((s1, c1), 0.5f64.sin_cos());
        let [_, _, (s, c)] = sin_cos3([1.0, 2.0, f64::INFINITY]);
        assert!(s.is_nan() && c.is_nan());
    }

    fn model() -> QuadrotorModel {
        QuadrotorModel::new(&Quadrotor {
            arm_length: 0.2,
            center_mass: 0.7,
            k2: 0.6,
            ..Quadrotor::default()
        })
    }

    fn sample_state() -> StateVec {
        [
            0.3, -1.2, 2.0, 0.31, -0.42, 1.7, 0.8, -0.5, 0.35, 0.9, -0.6, 1.3,
        ]
    }

    /// Hover thrust `mt·g/(4k1)` cancels gravity exactly at rest.
    #[test]
    fn hover_actuators_give_zero_rhs() {
        let quad = Quadrotor::default();
        let f = QuadrotorModel::new(&quad).rhs(&[0.0; 12], &[quad.hover_actuator(); 4]);
        assert!(f.iter().all(|v| v.abs() < 1e-15), "{f:?}");
    }

    /// Guards the analytic Jacobians against the right-hand side itself.
    #[test]
    fn analytic_jacobians_match_central_differences_of_rhs() {
        let m = model();
        let x = sample_state();
        let d = [2.1, 2.4, 2.0, 2.6];
        let (mut a, mut b) = ([[0.0; 12]; 12], [[0.0; 4]; 12]);
        m.jacobians(&x, &d, &mut a, &mut b);
        let h = 1e-6;
        for j in 0..12 {
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let (fp, fm) = (m.rhs(&xp, &d), m.rhs(&xm, &d));
            for i in 0..12 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (fd - a[i][j]).abs() < 1e-7 * fd.abs().max(1.0),
                    "A[{i}][{j}] = {} vs {fd}",
                    a[i][j]
                );
            }
        }
        for j in 0..4 {
            let (mut dp, mut dm) = (d, d);
            dp[j] += h;
            dm[j] -= h;
            let (fp, fm) = (m.rhs(&x, &dp), m.rhs(&x, &dm));
            for i in 0..12 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (fd - b[i][j]).abs() < 1e-7 * fd.abs().max(1.0),
                    "B[{i}][{j}] = {} vs {fd}",
                    b[i][j]
                );
            }
        }
    }

    /// The dense default and the sparse override compute the same product.
    #[test]
    fn sparse_variational_rhs_equals_dense_default() {
        struct Dense(QuadrotorModel);
        impl Dynamics for Dense {
            fn rhs(&self, x: &StateVec, d: &ActuatorVec) -> StateVec {
                self.0.rhs(x, d)
            }
            fn jacobians(
                &self,
                x: &StateVec,
                d: &ActuatorVec,
                a: &mut StateJacobian,
                b: &mut ActuatorJacobian,
            ) {
                self.0.jacobians(x, d, a, b);
            }
        }
        let m = model();
        let x = sample_state();
        let d = [2.1, 2.4, 2.0, 2.6];
        let s: SensMatrix =
            std::array::from_fn(|i| std::array::from_fn(|j| ((i * 16 + j) as f64 * 0.37).sin()));
        let (mut ds_sparse, mut ds_dense) = ([[0.0; 16]; 12], [[0.0; 16]; 12]);
        let f1 = m.variational_rhs(&x, &d, &s, &mut ds_sparse);
        let f2 = Dense(m).variational_rhs(&x, &d, &s, &mut ds_dense);
        assert_eq!(f1, f2);
        for i in 0..12 {
            for j in 0..16 {
                assert!(
                    (ds_sparse[i][j] - ds_dense[i][j]).abs() < 1e-13,
                    "[{i}][{j}]"
                );
            }
        }
    }

    #[test]
    fn pitch_at_ninety_degrees_is_not_admissible() {
        let m = model();
        let mut x = [0.0; 12];
        assert!(m.is_admissible(&x));
        x[4] = -std::f64::consts::FRAC_PI_2;
        assert!(!m.is_admissible(&x));
        x[4] = 0.0;
        x[7] = f64::NAN;
        assert!(!m.is_admissible(&x));
    }
}
