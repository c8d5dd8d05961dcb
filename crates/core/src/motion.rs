//! The motion validator: whether the body stays clear and in bounds along a
//! segment, between its samples as well as at them (OMPL's
//! `MotionValidator`, beside the state validity rule of [`validity`](crate::validity)).
//!
//! # The continuous-time certificate
//!
//! Samples alone prove nothing about the time between them: a body spinning
//! at 100 rad/s sweeps an arm through a thin pole between two 5 ms samples.
//! [`MotionValidator::certify`] proves every interval `[t_a, t_b]` between
//! consecutive samples clear:
//!
//! * **A speed bound.** Over the interval no point of the body moves faster
//!   than `S = V + W·ρ`, with `ρ` the body's radius about its centre, `W` a
//!   bound on the angular rate and `V` one on the centre's speed. Both follow
//!   from the model (SPEC) with the segment's constant actuators: the
//!   angular acceleration is `α + gyro(ω)` with `|gyro(ω)| ≤ K·|ω|²`, so `W`
//!   holds over `h = t_b − t_a` when `|ω_a| + (|α| + K·W²)·h ≤ W`; the
//!   centre's acceleration `a = R·(0, 0, T) − g·ẑ` turns at most as fast as
//!   the body, so `|a(t)| ≤ |a_a| + W·T·t` and
//!   `V = |v_a| + |a_a|·h + W·T·h²/2`.
//! * **Clearance at both ends.** With `c_a`, `c_b` the body's clearance at
//!   the two samples (signed distance to the nearest obstacle or bounds face,
//!   less the required clearance of the [rule](ValidityRule), plus
//!   [`CONTACT_TOLERANCE`]), the body at any time `t` in between is at least
//!   `max(c_a − S·(t − t_a), c_b − S·(t_b − t))` clear, which is positive
//!   everywhere when `c_a + c_b > S·h`. Where the rule's margin is positive,
//!   the required clearance itself changes by at most
//!   [`ENDPOINT_RAMP_SLOPE`]`·V` per second, added to `S`.
//! * **Moving obstacles.** The clearance at a time is taken with the
//!   [moving obstacles](crate::scene::moving) where they are then; over the
//!   interval the distance to one can close at most as fast as the body's
//!   speed plus the obstacle's, whose velocity is piecewise constant and
//!   known exactly, so the largest obstacle speed over the interval
//!   ([`Scene::moving_speed_over`](crate::Scene::moving_speed_over)) is
//!   added to `S`.
//! * **Bisection.** An interval that fails is split at its midpoint (the
//!   state there re-simulated from `t_a`), down to [`MIN_INTERVAL_SECS`];
//!   what is still unproved there is reported with its times. A sample that
//!   penetrates is reported as such.
//!
//! * **Limits.** Each limited quantity `f` of the problem's
//!   [`limits`](crate::limits) with limit `L` changes at most as fast as a
//!   bound `D` over the interval: a world velocity component or the speed
//!   as fast as the centre's acceleration (`|a_a| + W·T·h`), a body rate as
//!   the angular acceleration (`|α| + K·W²`), the tilt as the angular rate
//!   (`W`). With `m = L − f` the margins at the two ends, `f` stays at or
//!   below `L` in between when `m_a + m_b ≥ D·h` (a function of slope at
//!   most `D` peaks at `(f_a + f_b + D·h)/2`). The same bisection applies;
//!   an interval still unproved at [`MIN_INTERVAL_SECS`] is reported with
//!   the quantity, and a sample beyond a limit with its value.
//!
//! The certificate is about the simulated trajectory: it is exact up to the
//! simulator's own tolerance (1e-9 relative by default), far below
//! [`CONTACT_TOLERANCE`].

use crate::limits::{LIMIT_TOLERANCE, Limited, Limits, RateKind};
use crate::plan::{PlanSample, Segment};
use crate::problem::Problem;
use crate::quadrotor::Quadrotor;
use crate::simulator::{SimError, Simulator};
use crate::state::State;
use crate::termination::{Stop, Termination};
use crate::validity::{CONTACT_TOLERANCE, ENDPOINT_RAMP_SLOPE, ValidityRule, clearance_at};

/// Time between the samples of [`check_plan`](crate::check::check_plan)
/// (and the longest between those of
/// [`sample_plan`](crate::check::sample_plan)), s. Between them the
/// certificate of this module proves the body clear.
pub const CHECK_STEP_SECS: f64 = 0.005;

/// Shortest interval bisection makes, s; an interval this short that is
/// still unproved is reported.
pub const MIN_INTERVAL_SECS: f64 = 1e-6;

/// Most intervals one segment's certificate examines (bisections included)
/// before it reports the rest unproved.
pub const MAX_INTERVALS_PER_SEGMENT: usize = 4_000_000;

/// Clearance beyond this is not computed (it reads as this), m.
const CLEARANCE_CAP: f64 = 1.0;

/// Most unproved intervals a [`Certificate`] lists (all are counted).
pub const MAX_LISTED: usize = 16;

/// Why an interval could not be proved clear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Unproved {
    /// Inside the interval or at its end the body comes closer than the
    /// rule allows to an obstacle (penetrates it, at margin 0) or its centre
    /// to a bounds face (leaves the bounds), by `depth`.
    Penetrates {
        /// How far beyond the allowed contact, m.
        depth: f64,
    },
    /// Down to [`MIN_INTERVAL_SECS`] the clearance at the ends did not
    /// exceed what the body's speed can close in between.
    TooClose,
    /// The angular rate could not be bounded over the interval (it may grow
    /// without bound, e.g. a divergent spin).
    Unbounded,
    /// [`MAX_INTERVALS_PER_SEGMENT`] was reached in this segment.
    TooManyIntervals,
    /// Hovering at the goal after the plan's end (the interval starts at
    /// the arrival), the body is hit by moving obstacle `obstacle`
    /// (`scene.moving[obstacle]`) at the interval's end (see
    /// [`moving`](crate::scene::moving)).
    GoalHit {
        /// Index in [`Scene::moving`](crate::Scene::moving).
        obstacle: usize,
    },
    /// At a sample in the interval or at its end, `quantity` is beyond its
    /// limit.
    BeyondLimit {
        /// The quantity.
        quantity: Limited,
        /// Its value there.
        value: f64,
        /// Its limit.
        limit: f64,
    },
    /// Down to [`MIN_INTERVAL_SECS`] the margin of `quantity` below its
    /// limit at the ends did not exceed what it can gain in between.
    LimitNotProved {
        /// The quantity.
        quantity: Limited,
    },
}

/// An interval the certificate could not prove clear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnprovedInterval {
    /// Segment index.
    pub segment: usize,
    /// Start, s from the plan's start.
    pub from_secs: f64,
    /// End, s from the plan's start.
    pub to_secs: f64,
    /// Why.
    pub why: Unproved,
}

impl std::fmt::Display for UnprovedInterval {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "segment {} from t = {:.6} s to {:.6} s: ",
            self.segment, self.from_secs, self.to_secs
        )?;
        match self.why {
            Unproved::Penetrates { depth } => write!(
                f,
                "the body comes {depth:.3e} m closer than allowed to an obstacle or a bounds face"
            ),
            Unproved::GoalHit { obstacle } => write!(
                f,
                "hovering at the goal after arriving, the body is hit by the moving obstacle scene.moving[{obstacle}]"
            ),
            Unproved::TooClose => write!(
                f,
                "clearance not proved: the body moves too fast for its distance from an obstacle"
            ),
            Unproved::Unbounded => write!(f, "the angular rate cannot be bounded"),
            Unproved::TooManyIntervals => write!(
                f,
                "more than {MAX_INTERVALS_PER_SEGMENT} intervals in one segment"
            ),
            Unproved::BeyondLimit {
                quantity,
                value,
                limit,
            } => write!(
                f,
                "{} is {value:.6} {}, beyond its limit {limit} ({})",
                quantity.name(),
                quantity.unit(),
                quantity.key()
            ),
            Unproved::LimitNotProved { quantity } => write!(
                f,
                "{} not proved within its limit ({}): too close to it for how fast it can change",
                quantity.name(),
                quantity.key()
            ),
        }
    }
}

/// The verdict of [`MotionValidator::certify`] over one or more segments.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Certificate {
    /// Intervals proved clear (after bisection).
    pub proved: usize,
    /// Intervals not proved, all counted.
    pub unproved: usize,
    /// The first [`MAX_LISTED`] of them.
    pub listed: Vec<UnprovedInterval>,
    /// Set when a [`Termination`] cut the work short (what was not reached
    /// is not proved).
    pub stopped: Option<Stop>,
}

impl Certificate {
    /// Whether every interval was proved clear and none was left out.
    pub fn certified(&self) -> bool {
        self.unproved == 0 && self.stopped.is_none()
    }

    fn unproved(&mut self, interval: UnprovedInterval) {
        self.unproved += 1;
        if self.listed.len() < MAX_LISTED {
            self.listed.push(interval);
        }
    }

    /// Records an interval that is not proved (see [`Unproved`]).
    pub fn add_unproved(&mut self, interval: UnprovedInterval) {
        self.unproved(interval);
    }

    /// Adds another segment's verdict.
    pub fn absorb(&mut self, other: Certificate) {
        self.proved += other.proved;
        for i in other.listed {
            if self.listed.len() < MAX_LISTED {
                self.listed.push(i);
            }
        }
        self.unproved += other.unproved;
        self.stopped = self.stopped.or(other.stopped);
    }
}

/// The constants of the speed bound for one quadrotor and one segment's
/// actuators.
#[derive(Clone, Copy, Debug)]
struct SpeedBound {
    /// |α|: angular acceleration from the rotors, rad/s².
    alpha: f64,
    /// K with |gyro(ω)| ≤ K·|ω|².
    gyro: f64,
    /// T: thrust acceleration, m/s².
    thrust: f64,
    /// g.
    gravity: f64,
    /// ρ: the body's radius about its centre, m (0 for a collision sphere,
    /// which turning leaves in place).
    radius: f64,
}

impl SpeedBound {
    fn new(quad: &Quadrotor, actuators: &[f64; 4]) -> Self {
        let m = quad.total_mass();
        let [jx, jy, jz] = quad.inertia();
        let l = quad.arm_length;
        let d = actuators;
        let alpha = [
            l * quad.k1 * (d[3] - d[1]) / jx,
            l * quad.k1 * (d[2] - d[0]) / jy,
            quad.k2 * (d[0] - d[1] + d[2] - d[3]) / jz,
        ];
        // gyro = ((jy−jz)/jx·q·r, (jz−jx)/jy·r·p, (jx−jy)/jz·p·q), and
        // q²r² + r²p² + p²q² ≤ |ω|⁴/3.
        let g = [(jy - jz) / jx, (jz - jx) / jy, (jx - jy) / jz];
        let gmax = g.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        Self {
            alpha: norm3(&alpha),
            gyro: gmax / 3f64.sqrt(),
            thrust: (quad.k1 * d.iter().sum::<f64>() / m).abs(),
            gravity: quad.gravity.abs(),
            // A ball turns into itself: only its centre's motion counts.
            radius: match quad.collision_shape() {
                crate::quadrotor::CollisionShape::Sphere(_) => 0.0,
                crate::quadrotor::CollisionShape::Box(_) => {
                    crate::scene::body_shape(quad, &State::default(), 0.0)
                        .0
                        .radius()
                }
            },
        }
    }

    /// Bounds over `h` seconds from `x`: on the centre's speed, on every
    /// body point's speed, on the angular rate `W` and on the centre's
    /// acceleration; `None` where the angular rate cannot be bounded.
    fn over(&self, x: &State, h: f64) -> Option<Over> {
        let w0 = x.ang_vel_in_body.norm();
        let w = w0 + 2.0 * (self.alpha + self.gyro * w0 * w0) * h + 1e-12;
        if w0 + (self.alpha + self.gyro * w * w) * h > w || !w.is_finite() {
            return None;
        }
        let r = crate::math::world_from_body(&x.rotation);
        let mut a = r.column(2) * self.thrust;
        a.z -= self.gravity;
        let accel = a.norm() + w * self.thrust * h;
        let v = x.vel_in_body.norm() + a.norm() * h + w * self.thrust * h * h / 2.0;
        Some(Over {
            centre: v,
            body: v + w * self.radius,
            rate: w,
            accel,
        })
    }

    /// How fast a quantity of kind `kind` can change over the interval
    /// `over` bounds.
    fn change_rate(&self, kind: RateKind, over: &Over) -> f64 {
        match kind {
            RateKind::Acceleration => over.accel,
            RateKind::AngularAcceleration => self.alpha + self.gyro * over.rate * over.rate,
            RateKind::AngularRate => over.rate,
        }
    }
}

/// What [`SpeedBound::over`] bounds over one interval.
#[derive(Clone, Copy, Debug)]
struct Over {
    /// The centre's speed, m/s.
    centre: f64,
    /// Any body point's speed, m/s.
    body: f64,
    /// The angular rate `W`, rad/s.
    rate: f64,
    /// The centre's acceleration, m/s².
    accel: f64,
}

/// Whether `a ≥ b`; false when either is NaN.
fn at_least(a: f64, b: f64) -> bool {
    a >= b
}

fn norm3(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// A sample along a segment with its clearance less the required clearance.
#[derive(Clone, Copy, Debug)]
struct Point {
    /// Time from the segment's start, s.
    t: f64,
    state: State,
    /// Signed clearance less the required one, plus the contact tolerance.
    slack: f64,
    /// Per [`Limited`] (by its index in [`Limited::ALL`]): its limit (with
    /// [`LIMIT_TOLERANCE`]) less its value; infinite where not limited.
    limit_slack: [f64; Limited::ALL.len()],
}

impl Point {
    /// The first limited quantity beyond its limit here, with its value
    /// and limit.
    fn beyond_limit(&self, limits: &Limits) -> Option<Unproved> {
        limits.active().find_map(|(q, limit)| {
            (!at_least(self.limit_slack[q as usize], 0.0)).then(|| Unproved::BeyondLimit {
                quantity: q,
                value: q.value(&self.state),
                limit,
            })
        })
    }
}

/// Checks motions against one problem at one clearance margin; shared by
/// every planner, `check` and the app.
#[derive(Clone, Copy)]
pub struct MotionValidator<'a> {
    problem: &'a Problem,
    simulator: &'a dyn Simulator,
    rule: ValidityRule<'a>,
}

impl<'a> MotionValidator<'a> {
    /// A validator of `problem`'s motions at clearance `margin` (0: what
    /// `check` demands, no penetration).
    pub fn new(problem: &'a Problem, simulator: &'a dyn Simulator, margin: f64) -> Self {
        Self {
            problem,
            simulator,
            rule: ValidityRule::new(problem, margin),
        }
    }

    /// The state validity rule it applies.
    pub fn rule(&self) -> &ValidityRule<'a> {
        &self.rule
    }

    /// The problem.
    pub fn problem(&self) -> &'a Problem {
        self.problem
    }

    /// The simulator.
    pub fn simulator(&self) -> &'a dyn Simulator {
        self.simulator
    }

    /// Whether `state` is valid (in bounds and clear by the rule).
    pub fn is_valid(&self, state: &State) -> bool {
        self.rule.is_valid(self.problem, state)
    }

    /// [`Self::is_valid`] at plan time `t`: the moving obstacles where
    /// they are then, too.
    pub fn is_valid_at(&self, state: &State, t: f64) -> bool {
        self.rule.is_valid_at(self.problem, state, t)
    }

    /// The clearance slack of `state` at plan time `t`: signed clearance
    /// from obstacles (the moving ones where they are at `t`) and bounds,
    /// less the required clearance, plus the contact tolerance.
    fn slack(&self, state: &State, t: f64) -> f64 {
        let n = clearance_at(self.problem, state, t, CLEARANCE_CAP);
        n.distance - self.rule.required(&state.pos_in_world) + CONTACT_TOLERANCE
    }

    /// The point at time `t` of the segment that starts at plan time `t0`.
    fn point(&self, t0: f64, t: f64, state: State) -> Point {
        let mut limit_slack = [f64::INFINITY; Limited::ALL.len()];
        for (q, limit) in self.problem.limits.active() {
            limit_slack[q as usize] = limit * (1.0 + LIMIT_TOLERANCE) - q.value(&state);
        }
        Point {
            t,
            state,
            slack: self.slack(&state, t0 + t),
            limit_slack,
        }
    }

    /// Proves `segment` clear between every two consecutive states of
    /// `samples` (times relative to the segment's start, in order, the
    /// first at 0), bisecting where needed; `index` and `t0` (the segment's
    /// start in plan time) label what it reports.
    pub fn certify_samples(
        &self,
        segment: &Segment,
        index: usize,
        t0: f64,
        samples: impl IntoIterator<Item = (f64, State)>,
        termination: &Termination,
    ) -> Result<Certificate, SimError> {
        let mut run = SegmentRun::new(self, segment, index, t0);
        for (t, state) in samples {
            if let Some(stop) = termination.stop() {
                run.cert.stopped = Some(stop);
                break;
            }
            run.push(self.point(t0, t, state), termination)?;
        }
        Ok(run.cert)
    }

    /// Samples `segment` every [`CHECK_STEP_SECS`] and certifies it (see
    /// the module docs), in memory that does not grow with its duration.
    pub fn certify(
        &self,
        segment: &Segment,
        index: usize,
        t0: f64,
        termination: &Termination,
    ) -> Result<Certificate, SimError> {
        self.certify_with(segment, index, t0, termination, &mut |_| {})
    }

    /// [`Self::certify`], handing each sample (times relative to the
    /// segment's start) to `on_sample` too, so one pass over the samples
    /// serves both.
    pub fn certify_with(
        &self,
        segment: &Segment,
        index: usize,
        t0: f64,
        termination: &Termination,
        on_sample: &mut dyn FnMut(&PlanSample),
    ) -> Result<Certificate, SimError> {
        let mut run = SegmentRun::new(self, segment, index, t0);
        let mut failure = None;
        self.simulator.sample_each(
            &self.problem.quadrotor,
            segment,
            CHECK_STEP_SECS,
            &mut |s| {
                if failure.is_some() || run.cert.stopped.is_some() {
                    return;
                }
                if let Some(stop) = termination.stop() {
                    run.cert.stopped = Some(stop);
                    return;
                }
                on_sample(s);
                if let Err(e) = run.push(self.point(t0, s.time_secs, s.state), termination) {
                    failure = Some(e);
                }
            },
        )?;
        match failure {
            Some(e) => Err(e),
            None => Ok(run.cert),
        }
    }
}

/// The certificate of one segment under construction.
struct SegmentRun<'v, 'a> {
    validator: &'v MotionValidator<'a>,
    segment: Segment,
    bound: SpeedBound,
    ramp: f64,
    index: usize,
    t0: f64,
    last: Option<Point>,
    intervals: usize,
    cert: Certificate,
}

impl<'v, 'a> SegmentRun<'v, 'a> {
    fn new(validator: &'v MotionValidator<'a>, segment: &Segment, index: usize, t0: f64) -> Self {
        Self {
            validator,
            segment: *segment,
            bound: SpeedBound::new(&validator.problem.quadrotor, &segment.actuators.0),
            ramp: if validator.rule.margin > 0.0 {
                ENDPOINT_RAMP_SLOPE
            } else {
                0.0
            },
            index,
            t0,
            last: None,
            intervals: 0,
            cert: Certificate::default(),
        }
    }

    fn report(&mut self, a: f64, b: f64, why: Unproved) {
        self.cert.unproved(UnprovedInterval {
            segment: self.index,
            from_secs: self.t0 + a,
            to_secs: self.t0 + b,
            why,
        });
    }

    /// The largest speed of a moving obstacle over `[a, b]` (segment
    /// time): what it adds to the rate at which the clearance can close.
    fn moving_speed(&self, a: f64, b: f64) -> f64 {
        let scene = &self.validator.problem.scene;
        if scene.moving().is_empty() {
            0.0
        } else {
            scene.moving_speed_over(self.t0 + a, self.t0 + b)
        }
    }

    /// Why the sample `p` itself fails (penetration first, then a limit).
    fn sample_fails(&self, p: &Point) -> Option<Unproved> {
        if p.slack < 0.0 {
            return Some(Unproved::Penetrates { depth: -p.slack });
        }
        p.beyond_limit(&self.validator.problem.limits)
    }

    fn push(&mut self, p: Point, termination: &Termination) -> Result<(), SimError> {
        let Some(a) = self.last.replace(p) else {
            if let Some(why) = self.sample_fails(&p) {
                self.report(p.t, p.t, why);
            }
            return Ok(());
        };
        if let Some(why) = self.sample_fails(&p) {
            self.report(a.t, p.t, why);
            return Ok(());
        }
        self.interval(a, p, termination)
    }

    /// The first limited quantity not proved over `[a, b]` by the bounds
    /// `over` (see the module docs), if any.
    fn unproved_limit(&self, a: &Point, b: &Point, over: &Over) -> Option<Limited> {
        let h = b.t - a.t;
        self.validator.problem.limits.active().find_map(|(q, _)| {
            let i = q as usize;
            let gain = self.bound.change_rate(q.rate_kind(), over) * h;
            (!at_least(a.limit_slack[i] + b.limit_slack[i], gain)).then_some(q)
        })
    }

    /// Proves `[a, b]` clear, bisecting (an explicit stack, no recursion).
    fn interval(&mut self, a: Point, b: Point, termination: &Termination) -> Result<(), SimError> {
        let mut stack = vec![(a, b)];
        while let Some((a, b)) = stack.pop() {
            self.intervals += 1;
            if self.intervals > MAX_INTERVALS_PER_SEGMENT {
                self.report(a.t, b.t, Unproved::TooManyIntervals);
                continue;
            }
            let h = b.t - a.t;
            let bound = self.bound.over(&a.state, h);
            let obstacles = self.moving_speed(a.t, b.t);
            let clear = bound.is_some_and(|o| {
                a.slack + b.slack > (o.body + obstacles + self.ramp * o.centre) * h
            });
            let limit = bound.and_then(|o| self.unproved_limit(&a, &b, &o));
            if clear && limit.is_none() {
                self.cert.proved += 1;
                continue;
            }
            if h < 2.0 * MIN_INTERVAL_SECS {
                let why = match (bound, limit) {
                    (None, _) => Unproved::Unbounded,
                    (Some(_), Some(quantity)) if clear => Unproved::LimitNotProved { quantity },
                    _ => Unproved::TooClose,
                };
                self.report(a.t, b.t, why);
                continue;
            }
            if self.intervals.is_multiple_of(64)
                && let Some(stop) = termination.stop()
            {
                self.cert.stopped = Some(stop);
                return Ok(());
            }
            let half = Segment {
                start: a.state,
                actuators: self.segment.actuators,
                duration: h / 2.0,
            };
            let quad = &self.validator.problem.quadrotor;
            let mid_state = self.validator.simulator.end_state(quad, &half)?;
            let mid = self.validator.point(self.t0, a.t + h / 2.0, mid_state);
            if let Some(why) = self.sample_fails(&mid) {
                self.report(a.t, b.t, why);
                continue;
            }
            // Earlier half on top, so intervals are reported in time order.
            stack.push((mid, b));
            stack.push((a, mid));
        }
        Ok(())
    }
}
