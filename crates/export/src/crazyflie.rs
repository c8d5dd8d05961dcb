//! `export crazyflie`: the flight as Crazyflie's uploadable piecewise
//! polynomial trajectory, in the CSV layout the Crazyswarm tools read
//! (`uav_trajectory.py`): a header `Duration,x^0,…,x^7,y^0,…,y^7,z^0,…,
//! z^7,yaw^0,…,yaw^7`, then one row per piece, each polynomial in the
//! piece's own time from 0.
//!
//! The fit: the re-simulated flight at 100 Hz; pieces join at samples,
//! where each axis takes the flight's value, velocity and acceleration
//! (for yaw: ψ, ψ̇ and ψ̈ by central differences), so the trajectory is
//! continuous in position, velocity and acceleration. Each piece's two
//! remaining coefficients per axis are the least-squares fit of the
//! samples inside it; pieces are grown greedily, each as long as its
//! samples stay within [`POSITION_TOL`] (Euclidean) and [`YAW_TOL`]. More
//! than [`MAX_PIECES`] pieces is an error that says what it would take.
//! Yaw is ψ, the heading of the body x axis (our rotor 1), unwrapped, in
//! radians; the world frame is ENU, as Crazyflie's.

use super::flight::{self, FlightSample, Tail};
use crate::error::{ExportError, Result};
use nalgebra::{DMatrix, DVector};
use quadplan_core::{Plan, Problem, Simulator};
use std::fmt::Write as _;

/// Samples per second of the fit.
pub const RATE_HZ: f64 = 100.0;
/// Largest distance of the trajectory from a sample, m.
pub const POSITION_TOL: f64 = 0.01;
/// Largest yaw difference from a sample, rad.
pub const YAW_TOL: f64 = 0.02;
/// Pieces the Crazyflie's 4 KB trajectory memory holds (132 bytes each:
/// a duration and 4 × 8 single-precision coefficients).
pub const MAX_PIECES: usize = 31;
/// Polynomial order.
pub const ORDER: usize = 7;

/// One axis's value, first and second derivatives at a sample.
#[derive(Clone, Copy, Debug)]
struct Knot {
    value: f64,
    velocity: f64,
    acceleration: f64,
}

/// The four axes (x, y, z, yaw) of the flight at each sample.
struct Track {
    times: Vec<f64>,
    axes: [Vec<Knot>; 4],
}

fn track(problem: &Problem, samples: &[FlightSample]) -> Track {
    let times: Vec<f64> = samples.iter().map(|s| s.time_secs).collect();
    let mut axes: [Vec<Knot>; 4] = Default::default();
    for s in samples {
        let p = s.state.pos_in_world;
        let v = flight::world_velocity(&s.state);
        let a = flight::world_acceleration(problem, &s.state, &s.actuators);
        for (k, axis) in axes.iter_mut().take(3).enumerate() {
            axis.push(Knot {
                value: p[k],
                velocity: v[k],
                acceleration: a[k],
            });
        }
    }
    let rates: Vec<f64> = samples.iter().map(|s| flight::yaw_rate(&s.state)).collect();
    let n = samples.len();
    for (i, s) in samples.iter().enumerate() {
        let (lo, hi) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let span = times[hi] - times[lo];
        axes[3].push(Knot {
            value: s.state.rotation.z,
            velocity: rates[i],
            acceleration: if span > 0.0 {
                (rates[hi] - rates[lo]) / span
            } else {
                0.0
            },
        });
    }
    Track { times, axes }
}

/// The degree-7 polynomial in local time on `[t_i, t_j]` through the knots
/// at both ends (value, velocity, acceleration), fitted to the samples
/// between; coefficients of `τ^0 … τ^7`.
fn fit_axis(times: &[f64], knots: &[Knot], i: usize, j: usize) -> [f64; ORDER + 1] {
    const N: usize = ORDER + 1;
    let d = times[j] - times[i];
    // In scaled time s = τ / d on [0, 1].
    let rows = j - i + 1;
    let mut a = DMatrix::<f64>::zeros(rows, N);
    let mut y = DVector::<f64>::zeros(rows);
    for (r, k) in (i..=j).enumerate() {
        let s = (times[k] - times[i]) / d;
        let mut p = 1.0;
        for c in 0..N {
            a[(r, c)] = p;
            p *= s;
        }
        y[r] = knots[k].value;
    }
    let (k0, k1) = (knots[i], knots[j]);
    let mut e = DMatrix::<f64>::zeros(6, N);
    let mut f = DVector::<f64>::zeros(6);
    e[(0, 0)] = 1.0;
    f[0] = k0.value;
    e[(1, 1)] = 1.0;
    f[1] = k0.velocity * d;
    e[(2, 2)] = 2.0;
    f[2] = k0.acceleration * d * d;
    for c in 0..N {
        let cf = c as f64;
        e[(3, c)] = 1.0;
        e[(4, c)] = cf;
        e[(5, c)] = cf * (cf - 1.0);
    }
    f[3] = k1.value;
    f[4] = k1.velocity * d;
    f[5] = k1.acceleration * d * d;
    // KKT of min |A c − y|² + ε|c|² subject to E c = f.
    let mut kkt = DMatrix::<f64>::zeros(N + 6, N + 6);
    let ata = a.transpose() * &a;
    let eps = 1e-10 * (1.0 + ata.trace());
    for r in 0..N {
        for c in 0..N {
            kkt[(r, c)] = 2.0 * ata[(r, c)] + if r == c { 2.0 * eps } else { 0.0 };
        }
    }
    for r in 0..6 {
        for c in 0..N {
            kkt[(N + r, c)] = e[(r, c)];
            kkt[(c, N + r)] = e[(r, c)];
        }
    }
    let mut rhs = DVector::<f64>::zeros(N + 6);
    let aty = a.transpose() * &y;
    for r in 0..N {
        rhs[r] = 2.0 * aty[r];
    }
    for r in 0..6 {
        rhs[N + r] = f[r];
    }
    let sol = kkt
        .lu()
        .solve(&rhs)
        .unwrap_or_else(|| DVector::from_element(N + 6, f64::NAN));
    std::array::from_fn(|c| sol[c] / d.powi(c as i32))
}

/// Evaluates `c` (coefficients of `τ^0 …`) at `tau`.
pub fn eval(c: &[f64], tau: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, x| acc * tau + x)
}

/// One piece: its duration and the coefficients of x, y, z and yaw.
#[derive(Clone, Debug)]
pub struct Piece {
    /// Duration, s.
    pub duration: f64,
    /// Coefficients of `τ^0 … τ^7` for x, y, z, yaw.
    pub coeffs: [[f64; ORDER + 1]; 4],
}

/// The worst deviation of a piece from the samples it covers:
/// (position, m; yaw, rad; time of the worst position, s).
fn deviation(track: &Track, piece: &Piece, i: usize, j: usize) -> (f64, f64, f64) {
    let mut worst = (0.0, 0.0, track.times[i]);
    for k in i..=j {
        let tau = track.times[k] - track.times[i];
        let sq: f64 = (0..3)
            .map(|a| (eval(&piece.coeffs[a], tau) - track.axes[a][k].value).powi(2))
            .sum();
        let yaw = (eval(&piece.coeffs[3], tau) - track.axes[3][k].value).abs();
        if sq.sqrt() > worst.0 {
            worst.0 = sq.sqrt();
            worst.2 = track.times[k];
        }
        worst.1 = f64::max(worst.1, yaw);
    }
    worst
}

fn fit_piece(track: &Track, i: usize, j: usize) -> (Piece, (f64, f64, f64)) {
    let piece = Piece {
        duration: track.times[j] - track.times[i],
        coeffs: std::array::from_fn(|a| fit_axis(&track.times, &track.axes[a], i, j)),
    };
    let dev = deviation(track, &piece, i, j);
    (piece, dev)
}

fn fits(dev: (f64, f64, f64)) -> bool {
    // NaN (a failed solve) does not fit.
    dev.0 <= POSITION_TOL && dev.1 <= YAW_TOL
}

/// The fitted pieces and the worst deviation over all of them.
pub struct Fit {
    /// The pieces, in order.
    pub pieces: Vec<Piece>,
    /// Worst position deviation, m, and the time where it is, s.
    pub position: (f64, f64),
    /// Worst yaw deviation, rad.
    pub yaw: f64,
    /// Samples compared (100 Hz and the end).
    pub samples: usize,
}

/// Fits the flight; more than [`MAX_PIECES`] pieces is an error.
pub fn fit(problem: &Problem, sim: &dyn Simulator, plan: &Plan) -> Result<Fit> {
    let samples = flight::sample(problem, sim, plan, 1.0 / RATE_HZ, Tail::End)?;
    if samples.len() < 2 {
        return Err(ExportError::NothingToFly(
            "the plan has no duration to fly".into(),
        ));
    }
    let track = track(problem, &samples);
    let last = samples.len() - 1;
    let mut pieces = Vec::new();
    let (mut position, mut yaw) = ((0.0, 0.0), 0.0_f64);
    let mut i = 0;
    while i < last {
        // Grow by doubling, then bisect between the last fit and the first miss.
        let (mut good, mut step) = (i + 1, 1);
        let mut best = fit_piece(&track, i, good);
        let mut bad = None;
        while good < last {
            let j = (i + 2 * step).min(last);
            let f = fit_piece(&track, i, j);
            if fits(f.1) {
                (good, best) = (j, f);
                step *= 2;
            } else {
                bad = Some(j);
                break;
            }
        }
        if let Some(mut bad) = bad {
            while bad - good > 1 {
                let mid = (good + bad) / 2;
                let f = fit_piece(&track, i, mid);
                if fits(f.1) {
                    (good, best) = (mid, f);
                } else {
                    bad = mid;
                }
            }
        }
        let (piece, dev) = best;
        if !fits(dev) {
            return Err(ExportError::Unsupported(format!(
                "no polynomial fits the flight between two samples at {} s (deviation {} m, {} rad)",
                track.times[i], dev.0, dev.1
            )));
        }
        if dev.0 > position.0 {
            position = (dev.0, dev.2);
        }
        yaw = yaw.max(dev.1);
        pieces.push(piece);
        i = good;
    }
    let total = track.times[last];
    if pieces.len() > MAX_PIECES {
        return Err(ExportError::Unsupported(format!(
            "the flight ({total:.2} s) needs {} pieces of 7th-order polynomials to stay within {} m \
             and {} rad at {RATE_HZ} Hz; the Crazyflie's 4 KB trajectory memory holds {MAX_PIECES} \
             (132 bytes a piece). Fly it as {} shorter plans (split at the joins of its segments), \
             or plan a shorter or gentler flight",
            pieces.len(),
            POSITION_TOL,
            YAW_TOL,
            pieces.len().div_ceil(MAX_PIECES)
        )));
    }
    Ok(Fit {
        pieces,
        position,
        yaw,
        samples: samples.len(),
    })
}

/// The CSV header.
pub fn header() -> String {
    let mut h = String::from("Duration");
    for axis in ["x", "y", "z", "yaw"] {
        for k in 0..=ORDER {
            let _ = write!(h, ",{axis}^{k}");
        }
    }
    h
}

/// The CSV text of `fit`.
pub fn csv(fit: &Fit) -> String {
    let mut out = header();
    out.push('\n');
    for p in &fit.pieces {
        let _ = write!(out, "{:?}", p.duration);
        for c in p.coeffs.iter().flatten() {
            let _ = write!(out, ",{:?}", c + 0.0);
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fitted_axis_passes_through_its_knots_with_their_derivatives() {
        let times: Vec<f64> = (0..=50).map(|k| k as f64 * 0.01).collect();
        let f = |t: f64| (3.0 * t).sin();
        let knots: Vec<Knot> = times
            .iter()
            .map(|&t| Knot {
                value: f(t),
                velocity: 3.0 * (3.0 * t).cos(),
                acceleration: -9.0 * f(t),
            })
            .collect();
        let c = fit_axis(&times, &knots, 10, 50);
        let d = times[50] - times[10];
        let der: Vec<f64> = (1..8).map(|k| k as f64 * c[k]).collect();
        let der2: Vec<f64> = (1..7).map(|k| k as f64 * der[k]).collect();
        assert!((eval(&c, 0.0) - knots[10].value).abs() < 1e-12);
        assert!((eval(&c, d) - knots[50].value).abs() < 1e-10);
        assert!((eval(&der, d) - knots[50].velocity).abs() < 1e-8);
        assert!((eval(&der2, d) - knots[50].acceleration).abs() < 1e-6);
        for k in 10..=50 {
            assert!((eval(&c, times[k] - times[10]) - knots[k].value).abs() < 1e-6);
        }
    }
}
