//! Evaluating an iterate: simulate each segment with its clearance
//! samples, the gaps between the segments, the merit, and the
//! sensitivities the QP is linearised with.

use quadplan_core::event::Violations;
use quadplan_core::math::Vec3;
use quadplan_core::validity::{Nearest, clearance_at};
use quadplan_core::{
    Limits, Problem, Quadrotor, Segment, Sensitivities, Simulator, State, ValidityRule,
};
use rayon::prelude::*;

/// A segment's sensitivities: of its end state, and of each sample that
/// needs a clearance row (`None` for the others).
pub(super) type SegmentSensitivities = (Sensitivities, Vec<Option<Sensitivities>>);

/// How an iterate's segments are sampled for clearance.
#[derive(Clone, Copy, Debug)]
pub(super) struct Sampling {
    /// Samples per segment at least.
    pub(super) per_segment: usize,
    /// Samples per segment at most.
    pub(super) most: usize,
    /// Farthest the body's centre may move between two samples of a
    /// segment (and from the last to its end) before every segment gets
    /// twice the samples, m.
    pub(super) spacing: f64,
    /// Clearance is capped at (and gets rows below) this, m.
    pub(super) cap: f64,
}

/// [`evaluate`] for every segment, in parallel; `None` when any fails.
/// Every segment gets the same number of samples: `per_segment`, doubled
/// (up to `most`) while some segment's centre moves farther than
/// `spacing` between two of its samples. With `spacing` at most the
/// inscribed radius plus the margin, a centre between two clear samples
/// stays at least half that from every obstacle, so a fast segment cannot
/// fly through a wall that no sample sees (and leave the search in a
/// minimum of the penalty on the wall's wrong side).
pub(super) fn evaluate_all(
    problem: &Problem,
    rule: &ValidityRule,
    sim: &dyn Simulator,
    segs: &[Segment],
    sampling: Sampling,
) -> Option<Vec<Eval>> {
    let starts = start_times(segs);
    let at = |m: usize| -> Option<Vec<Eval>> {
        segs.par_iter()
            .zip(starts.par_iter())
            .map(|(g, &t0)| evaluate(problem, rule, sim, g, t0, m, sampling.cap))
            .collect()
    };
    let m = sampling.per_segment;
    let evals = at(m)?;
    let widest = evals.iter().map(Eval::widest_step).fold(0.0f64, f64::max);
    let mut n = m;
    while n < sampling.most && widest * m as f64 > sampling.spacing * n as f64 {
        n *= 2;
    }
    let n = n.min(sampling.most);
    if n == m { Some(evals) } else { at(n) }
}

/// Each segment's start in plan time: the durations before it summed.
pub(super) fn start_times(segs: &[Segment]) -> Vec<f64> {
    let mut t = 0.0;
    segs.iter()
        .map(|g| {
            let t0 = t;
            t += g.duration;
            t0
        })
        .collect()
}

/// Half the interval over which the clearance's rate of change with plan
/// time is differenced (the obstacles' motion is piecewise linear), s.
const TIME_STEP: f64 = 1e-4;

/// How fast the clearance of the body at `x` changes with plan time at
/// `t` while the body stays where it is: what the moving obstacles do to
/// it (0 without them), by a central difference over the obstacles'
/// piecewise linear motion.
fn clearance_time_rate(problem: &Problem, x: &State, t: f64, cap: f64) -> f64 {
    if problem.scene.moving().is_empty() {
        return 0.0;
    }
    let before = clearance_at(problem, x, (t - TIME_STEP).max(0.0), cap).distance;
    let after = clearance_at(problem, x, t + TIME_STEP, cap).distance;
    (after - before) / (t + TIME_STEP - (t - TIME_STEP).max(0.0))
}

/// [`segment_sensitivities`] for every segment, in parallel; `None` when
/// any simulation fails.
pub(super) fn all_sensitivities(
    sim: &dyn Simulator,
    quad: &Quadrotor,
    segs: &[Segment],
    evals: &[Eval],
) -> Option<Vec<SegmentSensitivities>> {
    segs.par_iter()
        .zip(evals.par_iter())
        .map(|(g, e)| segment_sensitivities(sim, quad, g, e))
        .collect()
}

/// One segment evaluated: end state and clearance samples.
pub(super) struct Eval {
    /// The simulated end state.
    pub(super) end: State,
    /// `(fraction of duration, state, clearance, its gradient with respect
    /// to position and attitude)` for j = 0..M.
    pub(super) samples: Vec<(f64, State, f64, [f64; 6])>,
    /// Per sample: whether it gets rows with sensitivities (its clearance
    /// below the cap, or a limited quantity within
    /// [`LIMIT_ACTIVATION`] of its limit).
    pub(super) needs_rows: Vec<bool>,
    /// Per sample: how fast its clearance changes with plan time where
    /// the body is (the moving obstacles' doing; 0 without them), m/s.
    pub(super) time_rates: Vec<f64>,
    /// Per sample: [`WITNESSES`] more obstacles near it, beside the
    /// nearest, each as the linear model of its clearance at the sample
    /// (value, gradient in position and attitude); `(cap, 0)` where none.
    /// Empty until [`add_witnesses`]: only the iterates a QP is built at
    /// need them, not the line search's trials.
    pub(super) witnesses: Vec<[Witness; WITNESSES]>,
}

/// Gives every sample of `evals` (of `segs`, clearance capped at `cap`)
/// its witnesses, where it has none yet: those nearer an obstacle than
/// [`WITNESS_BELOW`]. The search asks for them only in a scene without
/// moving obstacles.
pub(super) fn add_witnesses(problem: &Problem, segs: &[Segment], evals: &mut [Eval], cap: f64) {
    let inscribed = problem.quadrotor.collision_shape().inscribed_radius();
    let starts = start_times(segs);
    evals
        .par_iter_mut()
        .zip(segs.par_iter().zip(starts.par_iter()))
        .filter(|(e, _)| e.witnesses.is_empty())
        .for_each(|(e, (g, &t0))| {
            e.witnesses = e
                .samples
                .iter()
                .map(|&(frac, x, d, grad)| {
                    if d < WITNESS_BELOW.min(cap) {
                        let near = Nearest {
                            distance: d,
                            normal: Vec3::new(grad[0], grad[1], grad[2]),
                            lever: Vec3::zeros(),
                        };
                        witnesses(problem, &x, t0 + frac * g.duration, cap, &near, inscribed)
                    } else {
                        [(cap, [0.0; 6]); WITNESSES]
                    }
                })
                .collect();
        });
}

/// Obstacles besides the nearest that each sample's rows keep it from
/// (a window's other sides: the nearest obstacle's row alone lets a step
/// carry a sample in a window into the frame it does not see).
pub(super) const WITNESSES: usize = 3;

/// Samples nearer an obstacle than this look for witnesses, m (each look
/// is six more clearance queries: 0.5 m slowed the demo problems more, and
/// the windows families are solved at 0.3 m as well).
const WITNESS_BELOW: f64 = 0.3;

/// A witness: the linear model of one obstacle's clearance at a sample,
/// its value there and its gradient in position and attitude.
pub(super) type Witness = (f64, [f64; 6]);

/// Witnesses whose normal is within this cosine of one already taken are
/// the same face and are dropped.
const SAME_FACE: f64 = 0.7;

/// The other obstacles near the body at `x` (plan time `t`), whose
/// nearest is `near`: the clearance probed from six points around the
/// centre, one along each axis each way, at nine tenths of the free ball's
/// radius (the clearance plus the inscribed radius `inscribed`, so each
/// probe lies in free space), linearised back to `x`; those facing
/// another way than `near` and each other, least first, at most
/// [`WITNESSES`]. Distance to a convex obstacle is convex, so the model is
/// a lower bound of that obstacle's clearance: a row on it is
/// conservative.
fn witnesses(
    problem: &Problem,
    x: &State,
    t: f64,
    cap: f64,
    near: &Nearest,
    inscribed: f64,
) -> [Witness; WITNESSES] {
    let mut out = [(cap, [0.0; 6]); WITNESSES];
    let reach = 0.9 * (near.distance.max(0.0) + inscribed);
    let mut found: Vec<(f64, Vec3, [f64; 6])> = Vec::with_capacity(6);
    for k in 0..6 {
        let mut probe = *x;
        probe.pos_in_world[k / 2] += if k % 2 == 0 { reach } else { -reach };
        let c = clearance_at(problem, &probe, t, cap);
        if c.normal == Vec3::zeros() {
            continue;
        }
        let value = c.distance + c.normal.dot(&(x.pos_in_world - probe.pos_in_world));
        if value >= cap {
            continue;
        }
        let r = c.rotation_gradient(&probe.rotation);
        found.push((
            value,
            c.normal,
            [c.normal.x, c.normal.y, c.normal.z, r[0], r[1], r[2]],
        ));
    }
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut taken = vec![near.normal];
    let mut n = 0;
    for (value, normal, grad) in found {
        if n == WITNESSES {
            break;
        }
        if taken.iter().all(|t| t.dot(&normal) < SAME_FACE) {
            taken.push(normal);
            out[n] = (value, grad);
            n += 1;
        }
    }
    out
}

impl Eval {
    /// The farthest the centre moves between two samples, or from the last
    /// to the end, m.
    fn widest_step(&self) -> f64 {
        let p = |x: &State| x.pos_in_world;
        let points: Vec<_> = self
            .samples
            .iter()
            .map(|(_, x, ..)| p(x))
            .chain(std::iter::once(p(&self.end)))
            .collect();
        points
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .fold(0.0f64, f64::max)
    }
}

/// The local search keeps each limited quantity this fraction below its
/// limit at its samples, so that the quantity's peaks between samples stay
/// within the limit itself (which `check` certifies); the problem's start
/// (its first sample) is held to the limit itself.
pub(super) const LIMIT_MARGIN: f64 = 0.02;

/// A sample whose limited quantity's margin is below this fraction of its
/// limit gets a linearised row; farther ones a constant row.
pub(super) const LIMIT_ACTIVATION: f64 = 0.5;

/// The limit the local search holds a quantity with limit `limit` to at a
/// sample (`at_start`: the problem's start, held to the limit itself).
pub(super) fn row_limit(limit: f64, at_start: bool) -> f64 {
    if at_start {
        limit
    } else {
        limit * (1.0 - LIMIT_MARGIN)
    }
}

/// Whether any limited quantity of `x` is within [`LIMIT_ACTIVATION`] of
/// its limit.
fn near_a_limit(limits: &Limits, x: &State) -> bool {
    limits
        .active()
        .any(|(q, l)| q.row(x, row_limit(l, false)).0 < LIMIT_ACTIVATION * l)
}

/// Simulates `seg` (starting at plan time `t0`) and takes `m` clearance
/// samples along it (from its start, evenly in time), each with the
/// clearance capped at `cap` (the moving obstacles where they are at the
/// sample's time) and its gradient in position and attitude; `None` when
/// the simulation fails.
pub(super) fn evaluate(
    problem: &Problem,
    rule: &ValidityRule,
    sim: &dyn Simulator,
    seg: &Segment,
    t0: f64,
    m: usize,
    cap: f64,
) -> Option<Eval> {
    let step = (seg.duration / m as f64).max(1e-9);
    let samples = sim.sample(&problem.quadrotor, seg, step).ok()?;
    let end = samples.last()?.state;
    let mut out = Vec::with_capacity(m);
    let mut needs_rows = Vec::with_capacity(m);
    let mut time_rates = Vec::with_capacity(m);
    for (j, s) in samples.iter().take(m).enumerate() {
        let t = t0 + seg.duration * j as f64 / m as f64;
        let c = clearance_at(problem, &s.state, t, cap);
        time_rates.push(if c.distance < cap {
            clearance_time_rate(problem, &s.state, t, cap)
        } else {
            0.0
        });
        let r = c.rotation_gradient(&s.state.rotation);
        let grad = [c.normal.x, c.normal.y, c.normal.z, r[0], r[1], r[2]];
        out.push((j as f64 / m as f64, s.state, c.distance, grad));
        needs_rows.push(c.distance < cap || near_a_limit(rule.limits, &s.state));
    }
    Some(Eval {
        end,
        samples: out,
        needs_rows,
        time_rates,
        witnesses: Vec::new(),
    })
}

/// The gaps of the chain: the first start less the problem's start, each
/// end less the next start, the last end less the goal (12 numbers each).
pub(super) fn gaps(problem: &Problem, segs: &[Segment], evals: &[Eval]) -> Vec<[f64; 12]> {
    let k = segs.len();
    let mut c = Vec::with_capacity(k + 1);
    let diff = |a: &State, b: &State| -> [f64; 12] {
        let (a, b) = (a.to_array(), b.to_array());
        std::array::from_fn(|i| a[i] - b[i])
    };
    c.push(diff(&segs[0].start, &problem.start));
    for i in 0..k - 1 {
        c.push(diff(&evals[i].end, &segs[i + 1].start));
    }
    c.push(diff(&evals[k - 1].end, &problem.goal));
    c
}

/// The gaps' max norms, as a step event reports them.
pub(super) fn violations_of(c: &[[f64; 12]]) -> Violations {
    let norm = |r: &[f64; 12]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Violations {
        start: norm(&c[0]),
        joints: c[1..c.len() - 1].iter().map(norm).collect(),
        goal: norm(&c[c.len() - 1]),
    }
}

/// The exact-penalty merit of an iterate and what the search reads off it.
pub(super) struct Merit {
    /// `w·½Σt² + ρ(‖c‖₁ + Σ max(0, required − clearance))`.
    pub(super) value: f64,
    /// The largest gap (max norm over all of them).
    pub(super) theta: f64,
    /// The smallest clearance at the sample points, m.
    pub(super) min_clearance: f64,
    /// Whether a sample is beyond a limit itself (not only its margin).
    pub(super) beyond_limit: bool,
}

/// The merit of `segs` with gaps `c` and samples `evals`, with time weight
/// `w` and penalty `rho`.
pub(super) fn merit(
    segs: &[Segment],
    c: &[[f64; 12]],
    evals: &[Eval],
    rule: &ValidityRule,
    w: f64,
    rho: f64,
) -> Merit {
    let l1: f64 = c.iter().flatten().map(|v| v.abs()).sum();
    let mut pen = 0.0;
    let mut min_clearance = f64::INFINITY;
    let mut beyond_limit = false;
    for (i, e) in evals.iter().enumerate() {
        for (j, (_, x, d, _)) in e.samples.iter().enumerate() {
            pen += (rule.required(&x.pos_in_world) - d).max(0.0);
            min_clearance = min_clearance.min(*d);
            for (q, l) in rule.limits.active() {
                pen += (-q.row(x, row_limit(l, i == 0 && j == 0)).0).max(0.0);
            }
            beyond_limit |= !rule.limits.holds(x);
        }
    }
    let time: f64 = segs.iter().map(|g| 0.5 * g.duration * g.duration).sum();
    Merit {
        value: w * time + rho * (l1 + pen),
        theta: c.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())),
        min_clearance,
        beyond_limit,
    }
}

/// Sensitivities of a segment's end and of its samples that need rows
/// ([`Eval::needs_rows`]; the others and the one at the start are `None`). Where a
/// sample needs them, the segment is integrated piece by piece from each
/// sample's state to the next (and the last to the end) and the pieces'
/// sensitivities are chained, `∂x_{j+1} = A_j ∂x_j` and
/// `∂x_{j+1}/∂d = A_j ∂x_j/∂d + B_j`, so the whole segment is integrated
/// once rather than once per sample; `∂/∂t` of the sample at fraction `τ`
/// is `τ·f` there.
pub(super) fn segment_sensitivities(
    sim: &dyn Simulator,
    quad: &Quadrotor,
    g: &Segment,
    e: &Eval,
) -> Option<SegmentSensitivities> {
    let needed = |j: usize| e.samples[j].0 > 0.0 && e.needs_rows[j];
    let n = e.samples.len();
    if !(0..n).any(needed) || e.samples[0].0 != 0.0 {
        let (_, end) = sim.end_state_with_sensitivities(quad, g).ok()?;
        return Some((end, vec![None; n]));
    }
    let mut sx: [[f64; 12]; 12] =
        std::array::from_fn(|r| std::array::from_fn(|c| f64::from(r == c)));
    let mut sd = [[0.0; 4]; 12];
    let mut inner = vec![None; n];
    for j in 0..n {
        let (from, state, ..) = e.samples[j];
        let to = if j + 1 < n { e.samples[j + 1].0 } else { 1.0 };
        let piece = Segment {
            start: state,
            actuators: g.actuators,
            duration: g.duration * (to - from),
        };
        let (_, ps) = sim.end_state_with_sensitivities(quad, &piece).ok()?;
        let a = &ps.wrt_start;
        sx = std::array::from_fn(|r| {
            std::array::from_fn(|c| (0..12).map(|q| a[r][q] * sx[q][c]).sum())
        });
        sd = std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                ps.wrt_actuators[r][c] + (0..12).map(|q| a[r][q] * sd[q][c]).sum::<f64>()
            })
        });
        let at = |frac: f64| Sensitivities {
            wrt_start: sx,
            wrt_actuators: sd,
            wrt_duration: ps.wrt_duration.map(|f| f * frac),
        };
        if j + 1 < n {
            if needed(j + 1) {
                inner[j + 1] = Some(at(to));
            }
        } else {
            return Some((at(1.0), inner));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::Actuators;
    use quadplan_sim::Rk45Simulator;
    use std::path::Path;

    fn problem(toml: &str) -> Problem {
        Problem::from_toml_str(toml, Path::new("eval.toml")).expect("a valid problem")
    }

    /// A wall at x = 2.4..2.6 with a square window y = 1.7..2.3,
    /// z = 0.7..1.3, and a collision sphere of 0.2 m.
    const WINDOW: &str = "[quadrotor]\ncollision = { sphere = 0.2 }\n\
        [start]\nposition = [1.0, 2.0, 1.0]\n[goal]\nposition = [4.0, 2.0, 1.0]\n\
        [scene]\nboxes = [\n\
          { min = [2.4, 0.0, 0.0], max = [2.6, 1.7, 3.0] },\n\
          { min = [2.4, 2.3, 0.0], max = [2.6, 4.0, 3.0] },\n\
          { min = [2.4, 1.7, 0.0], max = [2.6, 2.3, 0.7] },\n\
          { min = [2.4, 1.7, 1.3], max = [2.6, 2.3, 3.0] },\n]\n\
        bounds = { min = [0.0, 0.0, 0.0], max = [5.0, 4.0, 3.0] }\n";

    #[test]
    fn a_sample_in_a_window_is_kept_from_every_side_of_its_frame() {
        // 5 cm from the window's side at y = 1.7 (its nearest), 10 cm from
        // the top and the bottom, 15 cm from the other side.
        let problem = problem(WINDOW);
        let x = State::at_rest(Vec3::new(2.5, 1.95, 1.0));
        let near = clearance_at(&problem, &x, 0.0, 1.0);
        assert!((near.distance - 0.05).abs() < 1e-9, "{near:?}");
        assert!((near.normal - Vec3::y()).norm() < 1e-9);
        let mut found: Vec<(f64, [f64; 3])> = witnesses(&problem, &x, 0.0, 1.0, &near, 0.2)
            .iter()
            .map(|(v, g)| (*v, [g[0], g[1], g[2]]))
            .collect();
        found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1[2].total_cmp(&b.1[2])));
        let expected = [
            (0.1, [0.0, 0.0, -1.0]),
            (0.1, [0.0, 0.0, 1.0]),
            (0.15, [0.0, -1.0, 0.0]),
        ];
        for ((v, n), (ev, en)) in found.iter().zip(expected) {
            assert!((v - ev).abs() < 1e-9, "{found:?}");
            assert!(
                n.iter().zip(en).all(|(a, b)| (a - b).abs() < 1e-9),
                "{found:?}"
            );
        }
    }

    #[test]
    fn a_sample_far_from_everything_but_one_face_has_no_witness() {
        // Only the floor (the bounds' bottom face) is near: every probe
        // finds it again.
        let problem = problem(WINDOW);
        let x = State::at_rest(Vec3::new(1.0, 2.0, 0.3));
        let near = clearance_at(&problem, &x, 0.0, 1.0);
        assert!((near.normal - Vec3::z()).norm() < 1e-9, "{near:?}");
        let found = witnesses(&problem, &x, 0.0, 1.0, &near, 0.2);
        assert!(
            found.iter().all(|(v, g)| *v == 1.0 && *g == [0.0; 6]),
            "{found:?}"
        );
    }

    #[test]
    fn a_fast_segment_is_sampled_densely_enough_to_see_a_thin_wall() {
        // 20 m/s through a 2 cm wall at x = 0.8: six samples (every 0.33
        // m) straddle it; with the spacing at the 0.1 m sphere's radius
        // plus the 5 cm margin the samples are doubled until one sees it.
        let problem = problem(
            "[quadrotor]\ncollision = { sphere = 0.1 }\n\
             [start]\nposition = [0.0, 1.0, 1.0]\n[goal]\nposition = [3.0, 1.0, 1.0]\n\
             [scene]\nboxes = [ { min = [0.8, 0.0, 0.0], max = [0.82, 2.0, 2.0] } ]\n\
             bounds = { min = [-1.0, 0.0, 0.0], max = [3.0, 2.0, 2.0] }\n",
        );
        let rule = ValidityRule::new(&problem, 0.05);
        let sim = Rk45Simulator::default();
        let mut start = State::at_rest(Vec3::new(0.0, 1.0, 1.0));
        start.vel_in_body = Vec3::new(20.0, 0.0, 0.0);
        let seg = Segment {
            start,
            actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
            duration: 0.1,
        };
        let sampled = |spacing: f64| {
            let sampling = Sampling {
                per_segment: 6,
                most: 48,
                spacing,
                cap: 1.0,
            };
            let e = evaluate_all(&problem, &rule, &sim, &[seg], sampling).expect("simulates");
            let deepest = e[0]
                .samples
                .iter()
                .map(|s| s.2)
                .fold(f64::INFINITY, f64::min);
            (e[0].samples.len(), deepest)
        };
        let (n, deepest) = sampled(f64::INFINITY);
        assert_eq!(n, 6);
        assert!(deepest > 0.0, "a sample of six sees the wall: {deepest}");
        let (n, deepest) = sampled(0.15);
        assert_eq!(n, 24, "2 m in 24 samples is 8 cm between two");
        assert!(deepest < 0.0, "no sample in the wall: {deepest}");
    }
}
