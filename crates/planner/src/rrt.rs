//! Kinodynamic RRT (registry name `rrt`) in the style of OMPL's
//! `control::RRT`, and the tree machinery it shares with [`sst`](crate::sst)
//! and [`rrt+sqp`](crate::rrt_sqp).
//!
//! Each iteration samples a state in the state space (positions uniform in
//! the workspace bounds, attitude, velocity and body rate uniform within
//! [`SamplingSettings::sample_tilt`], [`SamplingSettings::sample_speed`],
//! [`SamplingSettings::sample_rate`]; the goal itself with probability
//! [`SamplingSettings::goal_bias`]), finds the nearest tree node by a
//! weighted state distance (position 1 per m, attitude and velocity 1,
//! body rate 0.3 by default; see [`SamplingSettings::attitude_weight`] for
//! why not the weights of [`global`](crate::global)'s metric), and
//! propagates it with a random actuator vector around hover (collective,
//! roll, pitch and yaw changes, see [`SamplingSettings::actuator_variation`])
//! held for a random duration; towards the goal, the best of
//! [`SamplingSettings::goal_controls`] random controls. The new segment is
//! kept when every sample along it, sampled exactly as
//! [`check_plan`](quadplan_core::check::check_plan) samples it, keeps the
//! body clear of obstacles (by [`SamplingSettings::clearance_margin`]),
//! inside the bounds and below [`SamplingSettings::max_tilt`]. The run stops
//! when a sample along a new segment lies in the goal region (the segment is
//! cut there).
//!
//! **Nearest nodes.** A k-d tree over the scaled states, rebuilt as the
//! tree grows (module `nn`), searched with at most
//! [`SamplingSettings::nearest_checks`] distance evaluations. Measured on
//! `clear.toml` (10 s runs, test profile): a linear scan took 84% of the run
//! at 40 000 nodes; an exact k-d tree search, which in 12 dimensions and for
//! a random target far from every node visits most of them, still 78%; the
//! bounded search 15%, with 2.5 × the iterations.
//!
//! **Measured** (release, one thread, 5 seeds, 10 s limit, default
//! parameters): the goal region of `wall.toml` reached on 3 seeds (0.47,
//! 1.1, 2.8 s), of `clear.toml` (which climbs 2 m) on 1 (4.1 s).
//!
//! **Exact joins.** A node's state is the last sample of its segment's
//! simulation from its parent's state, the very state `check_plan`
//! computes, so a plan's joint gaps are exactly 0 and its start gap is 0.
//! Its goal error is whatever the goal region allows; the plan's metrics
//! carry it (`goal_gap`, max norm over the 12 variables).
//!
//! **Determinism.** The run is single-threaded and every random number comes
//! from one stream seeded by `seed`: the same seed gives the same tree and
//! plan, unless the time limit cuts the run short.

use crate::nn::NearIndex;
use crate::outcome::{already_at_goal, finished_plan, metrics_violations};
use crate::rng::Rng;
use quadplan_core::check::sample_plan;
use quadplan_core::math::Vec3;
use quadplan_core::{
    Actuators, CancelToken, Capabilities, ClearanceRule, EventSink, ParamDescriptor, ParamValues,
    Plan, PlanOutcome, PlanStatus, Planner, PlannerError, Problem, Segment, Simulator, State,
    StepEvent, StepKind, Termination,
};
use quadplan_core::{Exploration, ExplorationLayer};
use std::time::{Duration, Instant};

quadplan_core::settings_table! {
    /// The goal region: a ball of positions, a ball of body velocities and a
    /// box of attitudes around the goal state. In [`SamplingSettings`] its
    /// parameters are named `goal_` and the field's name.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct GoalRegion {
        pub radius: f64 {
            default: 0.5, range: [1e-6, 100.0], unit: "m",
            about: "Goal region: largest distance of the position from the goal's.",
        },
        pub velocity_tolerance: f64 {
            default: 1.0, range: [1e-6, 100.0], unit: "m/s",
            about: "Goal region: largest difference of the body velocity from the goal's (Euclidean).",
        },
        pub attitude_tolerance: f64 {
            default: 0.5, range: [1e-6, 10.0], unit: "rad",
            about: "Goal region: largest difference of roll, pitch and yaw each from the goal's.",
        },
    }
}

impl GoalRegion {
    /// Whether `s` lies in the region around `goal`.
    pub fn contains(&self, goal: &State, s: &State) -> bool {
        (s.pos_in_world - goal.pos_in_world).norm() <= self.radius
            && (s.vel_in_body - goal.vel_in_body).norm() <= self.velocity_tolerance
            && (s.rotation - goal.rotation).amax() <= self.attitude_tolerance
    }
}

quadplan_core::settings_table! {
    /// Settings shared by the sampling planners: the run, the goal region, the
    /// state sampler and the propagation. One field per parameter, same name.
    #[derive(Clone, Debug, PartialEq)]
    pub struct SamplingSettings {
        pub seed: u64 {
            default: 0, range: [0, u64::from(u32::MAX)],
            about: "Seed of the random stream; the same seed gives the same tree and plan.",
        },
        pub time_limit: f64 {
            default: 10.0, range: [0.001, 1e6], unit: "s",
            about: "Wall-clock limit of the run.",
        },
        /// The goal region (parameters `goal_radius`, `goal_velocity_tolerance`,
        /// `goal_attitude_tolerance`).
        pub goal: GoalRegion { nested, prefix: "goal_" },
        pub goal_bias: f64 {
            default: 0.05, range: [0.0, 1.0],
            about: "Probability of sampling the goal state instead of a random state.",
        },
        pub min_duration: f64 {
            default: 0.1, range: [0.001, 10.0], unit: "s",
            about: "Shortest random propagation.",
        },
        pub max_duration: f64 {
            default: 0.5, range: [0.001, 10.0], unit: "s",
            about: "Longest random propagation.",
        },
        /// Collective, roll, pitch and yaw changes are mixed as
        /// `d = hover × (1 + c + (−p + y, −r − y, p + y, r − y))`.
        pub actuator_variation: f64 {
            default: 0.05, range: [0.0, 1.0],
            about: "Collective variation: all rotors get hover × (1 + c), c uniform in ± this.",
        },
        pub tilt_variation: f64 {
            default: 0.02, range: [0.0, 1.0],
            about: "Roll and pitch variation: opposite rotors of each axis differ by 2 × hover × r, r uniform in ± this.",
        },
        /// With the default model the yaw torque coefficient `k2` is about
        /// 7 × the roll lever `l·k1`, and larger values spin the tree's states
        /// in yaw.
        pub yaw_variation: f64 {
            default: 0.0005, range: [0.0, 1.0],
            about: "Yaw variation: rotors 1 and 3 get + hover × y, 2 and 4 get − hover × y, y uniform in ± this.",
        },
        /// As OMPL's `SimpleDirectedControlSampler` does.
        pub controls_per_extension: usize {
            default: 1, range: [1, 100],
            about: "Random controls tried per extension; the one ending nearest the sampled state is kept.",
        },
        pub goal_controls: usize {
            default: 10, range: [1, 1000],
            about: "Random controls tried when the sampled state is the goal; the one ending nearest the goal is kept.",
        },
        pub clearance_margin: f64 {
            default: 0.05, range: [0.0, 1.0], unit: "m",
            about: "Clearance kept from obstacles at every sample along a segment.",
        },
        pub max_tilt: f64 {
            default: 0.8, range: [0.01, 1.5], unit: "rad",
            about: "States with |roll| or |pitch| above this are invalid.",
        },
        pub sample_tilt: f64 {
            default: 0.3, range: [0.0, 1.5], unit: "rad",
            about: "Sampled roll and pitch are uniform in ± this; yaw in the start's and goal's range widened by it.",
        },
        pub sample_speed: f64 {
            default: 1.5, range: [0.0, 100.0], unit: "m/s",
            about: "Sampled body velocity components are uniform in ± this.",
        },
        pub sample_rate: f64 {
            default: 1.0, range: [0.0, 100.0], unit: "rad/s",
            about: "Sampled body rate components are uniform in ± this.",
        },
        /// The metric of [`global`](crate::global)
        /// ([`METRIC_WEIGHTS`](crate::global::METRIC_WEIGHTS): 0.3, 0.3, 0.1)
        /// suits a local search that closes velocity and attitude gaps itself;
        /// a tree must reach the goal region in every variable. With those
        /// weights the node of `rrt` nearest the goal of `clear.toml` after
        /// 10 s was 1.2–3.5 off in the weighted distance on the seeds tried,
        /// with these 0.4–0.9.
        pub attitude_weight: f64 {
            default: 1.0, range: [0.0, 100.0], unit: "1/rad",
            about: "Weight of attitude in the state distance (position: 1 per m).",
        },
        pub velocity_weight: f64 {
            default: 1.0, range: [0.0, 100.0], unit: "s/m",
            about: "Weight of body velocity in the state distance (position: 1 per m).",
        },
        pub rate_weight: f64 {
            default: 0.3, range: [0.0, 100.0], unit: "s/rad",
            about: "Weight of body rate in the state distance (position: 1 per m).",
        },
        /// See module `nn`.
        pub nearest_checks: usize {
            default: 256, range: [0, 100_000_000],
            about: "Distance evaluations of one nearest-node search at most (approximate beyond); 0 for an exact search.",
        },
        pub max_nodes: usize {
            default: 1_000_000, range: [2, 100_000_000],
            about: "Most tree nodes; the run ends at this size.",
        },
        pub progress_every: usize {
            default: 2000, range: [1, 100_000_000],
            about: "A progress event every this many iterations.",
        },
    }
}

impl SamplingSettings {
    /// The budget of a nearest-node search (`usize::MAX`: exact).
    pub fn nearest_budget(&self) -> usize {
        if self.nearest_checks == 0 {
            usize::MAX
        } else {
            self.nearest_checks
        }
    }

    /// Checks that go beyond each parameter's range (e.g. `min_duration ≤
    /// max_duration`), every error at once.
    pub fn cross_check(&self) -> Vec<quadplan_core::ParamError> {
        let mut errors = Vec::new();
        if self.min_duration > self.max_duration {
            errors.push(quadplan_core::ParamError {
                name: "min_duration".into(),
                message: format!(
                    "min_duration = {} is above max_duration = {}",
                    self.min_duration, self.max_duration
                ),
            });
        }
        errors
    }
}

/// Validates `params` against `descriptors` and the cross-checks of the
/// sampling settings, returning every error at once.
pub(crate) fn validate_params(
    params: &ParamValues,
    descriptors: &[ParamDescriptor],
) -> Result<(), PlannerError> {
    let mut errors = params.validate(descriptors).err().unwrap_or_default();
    let cross = SamplingSettings::from_params(params).cross_check();
    // A cross-check on a value that is already wrong would repeat it.
    let wrong = ["min_duration", "max_duration"];
    if !errors.iter().any(|e| wrong.contains(&e.name.as_str())) {
        errors.extend(cross);
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(PlannerError::Params(errors))
    }
}

/// A node of a tree: its state and the segment that reached it from its
/// parent.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Node {
    pub state: State,
    pub parent: Option<usize>,
    /// The segment from the parent's state to `state` (unused at the root).
    pub segment: Segment,
    /// Time from the root, s.
    pub cost: f64,
}

/// What the sampling planners need of a problem, computed once.
pub(crate) struct Space<'a> {
    pub problem: &'a Problem,
    pub sim: &'a dyn Simulator,
    pub s: &'a SamplingSettings,
    pub hover: f64,
    yaw_range: (f64, f64),
    weights: [f64; 12],
    rule: ClearanceRule,
    /// Largest |roll| and |pitch|.
    tilt_limit: [f64; 2],
}

/// A propagation that stayed valid.
pub(crate) struct Extension {
    pub segment: Segment,
    pub end: State,
    /// Whether `end` lies in the goal region (the segment was cut at the
    /// first sample that does).
    pub reaches_goal: bool,
}

impl<'a> Space<'a> {
    pub fn new(
        problem: &'a Problem,
        sim: &'a dyn Simulator,
        s: &'a SamplingSettings,
        hover: f64,
    ) -> Self {
        let (ys, yg) = (problem.start.rotation.z, problem.goal.rotation.z);
        Self {
            rule: ClearanceRule::new(problem, s.clearance_margin),
            tilt_limit: crate::local::tilt_limits(problem, s.max_tilt),
            problem,
            sim,
            s,
            hover,
            yaw_range: (ys.min(yg) - s.sample_tilt, ys.max(yg) + s.sample_tilt),
            weights: std::array::from_fn(|i| match i {
                0..3 => 1.0,
                3..6 => s.attitude_weight,
                6..9 => s.velocity_weight,
                _ => s.rate_weight,
            }),
        }
    }

    /// A state scaled by the weights of the state distance.
    pub fn scaled(&self, x: &State) -> [f64; 12] {
        let a = x.to_array();
        std::array::from_fn(|i| a[i] * self.weights[i])
    }

    /// The weighted distance from `x` to the goal.
    pub fn goal_distance(&self, x: &State) -> f64 {
        squared_distance(&self.scaled(x), &self.scaled(&self.problem.goal)).sqrt()
    }

    /// A random state of the state space, or the goal with the goal bias;
    /// with the number of controls to try towards it.
    pub fn sample_state(&self, rng: &mut Rng) -> (State, usize) {
        if rng.unit() < self.s.goal_bias {
            return (self.problem.goal, self.s.goal_controls);
        }
        let b = self.problem.bounds;
        let (t, v, w) = (self.s.sample_tilt, self.s.sample_speed, self.s.sample_rate);
        let mut sym = |r: f64| rng.range(-r, r);
        let rotation = Vec3::new(sym(t), sym(t), 0.0);
        let vel_in_body = Vec3::new(sym(v), sym(v), sym(v));
        let ang_vel_in_body = Vec3::new(sym(w), sym(w), sym(w));
        let pos_in_world = Vec3::new(
            rng.range(b.min[0], b.max[0]),
            rng.range(b.min[1], b.max[1]),
            rng.range(b.min[2], b.max[2]),
        );
        let yaw = rng.range(self.yaw_range.0, self.yaw_range.1);
        let x = State {
            pos_in_world,
            rotation: Vec3::new(rotation.x, rotation.y, yaw),
            vel_in_body,
            ang_vel_in_body,
        };
        (x, self.s.controls_per_extension)
    }

    /// A random actuator vector around hover and a random duration: a
    /// collective change `c`, roll `r`, pitch `p` and yaw `y` changes, each
    /// uniform within its variation, mixed as
    /// `d = hover × (1 + c + (−p + y, −r − y, p + y, r − y))`
    /// (rotors front, right, back, left), clamped to `[0, max_actuator]`. Independent rotor
    /// changes would make yaw torques dominate (`k2 ≫ l·k1`).
    pub fn sample_control(&self, rng: &mut Rng) -> (Actuators, f64) {
        let mut sym = |r: f64| if r > 0.0 { rng.range(-r, r) } else { 0.0 };
        let c = sym(self.s.actuator_variation);
        let r = sym(self.s.tilt_variation);
        let p = sym(self.s.tilt_variation);
        let y = sym(self.s.yaw_variation);
        let h = self.hover;
        let limit = self.problem.quadrotor.actuator_limit();
        let d = Actuators(
            [-p + y, -r - y, p + y, r - y].map(|m| (h * (1.0 + c + m)).clamp(0.0, limit)),
        );
        (d, rng.range(self.s.min_duration, self.s.max_duration))
    }

    /// Whether a sampled state is valid: clear by the clearance rule (the
    /// margin, ramped near the start and goal), inside the bounds, not
    /// tilted beyond the limit (or beyond the start's or goal's own tilt).
    pub fn is_valid(&self, x: &State) -> bool {
        x.rotation.x.abs() <= self.tilt_limit[0]
            && x.rotation.y.abs() <= self.tilt_limit[1]
            && self.rule.is_valid(self.problem, x)
    }

    /// Samples `segment` exactly as `check_plan` does; its samples and end
    /// state, or `None` when the simulation fails.
    fn samples(&self, segment: &Segment) -> Option<(Vec<quadplan_core::PlanSample>, State)> {
        let plan = Plan::from_segments(vec![*segment]);
        let (samples, ends) = sample_plan(self.problem, self.sim, &plan).ok()?;
        Some((samples, *ends.first()?))
    }

    /// Propagates `from` with `control` and validates the segment; cuts it at
    /// the first sample in the goal region.
    pub fn propagate(&self, from: &State, d: Actuators, duration: f64) -> Option<Extension> {
        let segment = Segment {
            start: *from,
            actuators: d,
            duration,
        };
        let (samples, end) = self.samples(&segment)?;
        let goal = &self.problem.goal;
        let mut cut = None;
        for s in samples.iter().skip(1) {
            if !self.is_valid(&s.state) {
                return None;
            }
            if cut.is_none() && self.s.goal.contains(goal, &s.state) {
                cut = Some(s.time_secs);
            }
        }
        if let Some(t) = cut.filter(|&t| t < duration) {
            let short = Segment {
                duration: t,
                ..segment
            };
            if let Some((_, e)) = self.samples(&short)
                && self.s.goal.contains(goal, &e)
            {
                return Some(Extension {
                    segment: short,
                    end: e,
                    reaches_goal: true,
                });
            }
        }
        let reaches_goal = self.s.goal.contains(goal, &end);
        Some(Extension {
            segment,
            end,
            reaches_goal,
        })
    }

    /// Extends `from` towards `target`: the best of
    /// `controls` random controls by the end state's distance to `target`,
    /// then validated.
    pub fn extend(
        &self,
        from: &State,
        target: &[f64; 12],
        controls: usize,
        rng: &mut Rng,
    ) -> Option<Extension> {
        let k = controls.max(1);
        if k == 1 {
            let (d, t) = self.sample_control(rng);
            return self.propagate(from, d, t);
        }
        let quad = &self.problem.quadrotor;
        let mut best: Option<(f64, Actuators, f64)> = None;
        for _ in 0..k {
            let (d, t) = self.sample_control(rng);
            let Ok(end) = self.sim.end_state(
                quad,
                &Segment {
                    start: *from,
                    actuators: d,
                    duration: t,
                },
            ) else {
                continue;
            };
            let dist = squared_distance(&self.scaled(&end), target);
            if best.is_none_or(|b| dist < b.0) {
                best = Some((dist, d, t));
            }
        }
        let (_, d, t) = best?;
        self.propagate(from, d, t)
    }
}

/// Squared distance between two scaled states.
#[inline]
pub(crate) fn squared_distance(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    let mut d = 0.0;
    for i in 0..12 {
        let e = a[i] - b[i];
        d += e * e;
    }
    d
}

/// The segments from the root to `node`.
pub(crate) fn path_to(nodes: &[Node], mut node: usize) -> Vec<Segment> {
    let mut out = Vec::new();
    while let Some(p) = nodes[node].parent {
        out.push(nodes[node].segment);
        node = p;
    }
    out.reverse();
    out
}

/// Common start of the sampling planners: the problem is valid and the
/// hover actuator is found (by bisection with the simulator, as
/// `global-local` does).
pub(crate) fn hover(problem: &Problem, sim: &dyn Simulator) -> Result<f64, String> {
    quadplan_core::hover_actuator_by_bisection(sim, &problem.quadrotor).map_err(|e| e.to_string())
}

/// What a finished tree search hands back.
pub(crate) struct TreeResult {
    /// How it ended.
    pub status: PlanStatus,
    /// The segments of the plan: into the goal region when `reached`, else to
    /// the node nearest the goal (empty when the tree is only the root).
    pub segments: Vec<Segment>,
    /// Whether the plan ends in the goal region.
    pub reached: bool,
    /// Tree size at the end.
    pub nodes: usize,
    /// Iterations done.
    pub iterations: usize,
    /// Time in nearest-neighbour scans, s.
    pub nearest_secs: f64,
    /// The tree edges not yet sent in a progress event.
    pub tail: Exploration,
}

/// The RRT loop; `deadline` bounds it (the caller's time limit, or a share
/// of it).
/// `round` picks the random stream (0 for `rrt`; `rrt+sqp` grows a fresh
/// tree each round).
pub(crate) fn grow_rrt(
    space: &Space<'_>,
    round: u64,
    stop: &Termination,
    t_start: Instant,
    events: &mut dyn EventSink,
) -> TreeResult {
    let s = space.s;
    let problem = space.problem;
    let mut rng = Rng::for_item(s.seed, 3, round);
    let root = Node {
        state: problem.start,
        parent: None,
        segment: Segment {
            start: problem.start,
            actuators: Actuators::uniform(space.hover),
            duration: 0.0,
        },
        cost: 0.0,
    };
    let mut nodes = vec![root];
    let mut points = NearIndex::new();
    points.push(space.scaled(&problem.start));
    let mut closest = (space.goal_distance(&problem.start), 0usize);
    let mut nearest_secs = 0.0;
    let mut iterations = 0usize;
    // Nodes before this one were sent as exploration lines.
    let mut sent = 1usize;
    let status = loop {
        if let Some(why) = stop.stop() {
            break why.status();
        }
        if nodes.len() >= s.max_nodes {
            break PlanStatus::IterationLimit;
        }
        iterations += 1;
        let (sampled, controls) = space.sample_state(&mut rng);
        let target = space.scaled(&sampled);
        let t = Instant::now();
        let near = points
            .nearest_within_budget(&target, |_| true, s.nearest_budget())
            .map_or(0, |b| b.0);
        nearest_secs += t.elapsed().as_secs_f64();
        if let Some(ext) = space.extend(&nodes[near].state, &target, controls, &mut rng) {
            let cost = nodes[near].cost + ext.segment.duration;
            nodes.push(Node {
                state: ext.end,
                parent: Some(near),
                segment: ext.segment,
                cost,
            });
            points.push(space.scaled(&ext.end));
            let i = nodes.len() - 1;
            let dist = space.goal_distance(&ext.end);
            if dist < closest.0 {
                closest = (dist, i);
            }
            if ext.reaches_goal {
                return TreeResult {
                    status: PlanStatus::GoalRegion,
                    segments: path_to(&nodes, i),
                    reached: true,
                    nodes: nodes.len(),
                    iterations,
                    nearest_secs,
                    tail: tree_lines(&nodes, sent),
                };
            }
        }
        if iterations.is_multiple_of(s.progress_every) {
            let mut e = StepEvent::note(
                StepKind::Progress,
                t_start.elapsed().as_secs_f64(),
                format!(
                    "{iterations} iterations, tree of {} nodes; nearest to the goal at weighted distance {:.3}",
                    nodes.len(),
                    closest.0
                ),
            );
            e.iterations = Some(iterations);
            e.exploration = Some(tree_lines(&nodes, sent));
            sent = nodes.len();
            events.event(e);
        }
    };
    TreeResult {
        status,
        segments: path_to(&nodes, closest.1),
        reached: false,
        nodes: nodes.len(),
        iterations,
        nearest_secs,
        tail: tree_lines(&nodes, sent),
    }
}

/// The tree edges of `nodes[from..]` as exploration lines (each from its
/// segment's start to the node's state); a new tree when `from` is 1 (the
/// root has no edge).
pub(crate) fn tree_lines(nodes: &[Node], from: usize) -> Exploration {
    Exploration::from_pairs(
        ExplorationLayer::Tree,
        from <= 1,
        nodes
            .iter()
            .skip(from.max(1))
            .map(|n| (n.segment.start.pos_in_world, n.state.pos_in_world)),
    )
}

/// `events`, with `exploration` attached to the first event that has none
/// (the last lines of a tree ride on the event that follows it).
pub(crate) fn attaching(
    events: &mut dyn EventSink,
    exploration: Exploration,
) -> impl FnMut(StepEvent) + '_ {
    let mut pending = Some(exploration);
    move |mut e: StepEvent| {
        if e.exploration.is_none() {
            e.exploration = pending.take();
        }
        events.event(e);
    }
}

/// Emits the `Finished` event for `plan` and returns the outcome, its
/// status by [`PlanOutcome::normalised`]'s rule (the event says both when
/// they differ: "finished: Approximate (TimeLimit) ...").
pub(crate) fn finish(
    events: &mut dyn EventSink,
    t_start: Instant,
    status: PlanStatus,
    plan: Option<Plan>,
    description: String,
    timings: &[(&str, f64)],
) -> PlanOutcome {
    // Unsolved: the description says why (limit, tree size, how far the
    // nearest node is from the goal).
    let reason =
        (!status.is_solved()).then(|| description.trim_start_matches("finished: ").to_string());
    let outcome = PlanOutcome {
        status,
        plan,
        reason,
    }
    .normalised();
    let description = if outcome.status == status {
        description
    } else {
        description.replacen(
            &format!("finished: {status:?}"),
            &format!("finished: {:?} ({status:?})", outcome.status),
            1,
        )
    };
    let mut e = StepEvent::note(
        StepKind::Finished,
        t_start.elapsed().as_secs_f64(),
        description,
    );
    e.violations = outcome.plan.as_ref().and_then(metrics_violations);
    e.plan_duration_secs = outcome.plan.as_ref().map(Plan::duration_secs);
    e.within_tolerance = outcome.status.is_solved();
    e.plan = outcome.plan.clone();
    e.timings = timings.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    events.event(e);
    outcome
}

/// Largest gap between start and goal at which a start in the goal region
/// counts as the exact goal state (the default tolerance of the exact-goal
/// planners).
const START_AT_GOAL_TOLERANCE: f64 = 1e-6;

/// [`already_at_goal`] for the sampling planners: the start lies in the
/// goal region.
pub(crate) fn start_in_goal_region(
    problem: &Problem,
    sim: &dyn Simulator,
    planner: &str,
    s: &SamplingSettings,
    events: &mut dyn EventSink,
) -> Option<PlanOutcome> {
    let inside = s.goal.contains(&problem.goal, &problem.start);
    already_at_goal(
        problem,
        sim,
        planner,
        s.seed,
        inside,
        "in the goal region",
        // Exact only when the start is the goal state itself.
        if problem.start.max_abs_diff(&problem.goal) <= START_AT_GOAL_TOLERANCE {
            PlanStatus::Solved
        } else {
            PlanStatus::GoalRegion
        },
        events,
    )
}

/// Checks the problem and finds hover; the error ends the run early.
pub(crate) fn prepare(
    problem: &Problem,
    sim: &dyn Simulator,
) -> Result<Result<f64, String>, PlannerError> {
    let errors = problem.validate();
    if !errors.is_empty() {
        return Err(PlannerError::Problem(errors));
    }
    Ok(hover(problem, sim))
}

/// The deadline `secs` from `t_start`.
pub(crate) fn deadline_after(t_start: Instant, secs: f64) -> Instant {
    t_start + Duration::from_secs_f64(secs)
}

/// How far a plan's end is from the goal, by the goal region's measures.
pub(crate) fn miss(problem: &Problem, plan: &Plan) -> String {
    let Some(end) = plan.samples.last().map(|s| s.state) else {
        return "not simulated".into();
    };
    let g = &problem.goal;
    format!(
        "position {:.3} m, velocity {:.3} m/s, attitude {:.3} rad away (roll {:.3}, pitch {:.3}, yaw {:.3}; rate {:.3} rad/s)",
        (end.pos_in_world - g.pos_in_world).norm(),
        (end.vel_in_body - g.vel_in_body).norm(),
        (end.rotation - g.rotation).amax(),
        end.rotation.x - g.rotation.x,
        end.rotation.y - g.rotation.y,
        end.rotation.z - g.rotation.z,
        (end.ang_vel_in_body - g.ang_vel_in_body).norm(),
    )
}

/// Kinodynamic RRT (registry name `rrt`); see the [module docs](self).
#[derive(Clone, Copy, Debug, Default)]
pub struct Rrt;

impl Rrt {
    /// Runs with settings.
    pub fn solve_with(
        &self,
        problem: &Problem,
        sim: &dyn Simulator,
        s: &SamplingSettings,
        cancel: &CancelToken,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError> {
        let t_start = Instant::now();
        let hover = match prepare(problem, sim)? {
            Ok(h) => h,
            Err(e) => {
                let d = format!("finished: NotFound; no hover actuator value: {e}");
                return Ok(finish(events, t_start, PlanStatus::NotFound, None, d, &[]));
            }
        };
        if let Some(done) = start_in_goal_region(problem, sim, self.name(), s, events) {
            return Ok(done);
        }
        let space = Space::new(problem, sim, s, hover);
        let stop = Termination::with_time_limit(cancel.clone(), s.time_limit);
        let r = grow_rrt(&space, 0, &stop, t_start, events);
        let total = t_start.elapsed().as_secs_f64();
        let plan = (!r.segments.is_empty())
            // A region plan is not within tolerance of the goal state.
            .then(|| finished_plan(problem, sim, r.segments, self.name(), s.seed, false, &stop));
        let description = format!(
            "finished: {:?} in {total:.3} s after {} iterations, tree of {} nodes{}",
            r.status,
            r.iterations,
            r.nodes,
            plan.as_ref().map_or(String::new(), |p| format!(
                "; plan of {} segments, {:.3} s, goal error {:.3e}{}",
                p.segments.len(),
                p.duration_secs(),
                p.metrics.goal_gap.unwrap_or(f64::NAN),
                if r.reached {
                    String::new()
                } else {
                    format!(
                        " (nearest node to the goal, outside the goal region: {})",
                        miss(problem, p)
                    )
                }
            )),
        );
        Ok(finish(
            &mut attaching(events, r.tail),
            t_start,
            r.status,
            plan,
            description,
            &[("nearest", r.nearest_secs), ("total", total)],
        ))
    }
}

impl Planner for Rrt {
    fn name(&self) -> &str {
        "rrt"
    }

    fn description(&self) -> &str {
        "Kinodynamic RRT in the style of OMPL's control::RRT: sample a state (with a goal bias), take the nearest tree node by the weighted state distance, propagate a random actuator vector around hover for a random duration, keep it when the body stays clear and in bounds; stop when a node reaches the goal region (position radius, velocity and attitude tolerances). Plans join exactly; their goal error is what the region allows."
    }

    fn parameters(&self) -> Vec<ParamDescriptor> {
        SamplingSettings::parameters()
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            exact_goal: false,
            approximate_solutions: true,
            optimizing: false,
            multithreaded: false,
        }
    }

    fn solve(
        &self,
        problem: &Problem,
        simulator: &dyn Simulator,
        params: &ParamValues,
        cancel: &CancelToken,
        events: &mut dyn EventSink,
    ) -> Result<PlanOutcome, PlannerError> {
        validate_params(params, &self.parameters())?;
        let s = SamplingSettings::from_params(params);
        self.solve_with(problem, simulator, &s, cancel, events)
    }
}

/// Tests of the pieces; the planner is tested end to end in
/// `tests/sampling.rs`.
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goal_region_checks_position_velocity_and_attitude() {
        let region = GoalRegion {
            radius: 0.3,
            velocity_tolerance: 0.5,
            attitude_tolerance: 0.3,
        };
        let goal = State::at_rest(Vec3::new(1.0, 1.0, 1.0));
        let mut x = State::at_rest(Vec3::new(1.2, 1.0, 1.1));
        assert!(region.contains(&goal, &x));
        x.vel_in_body = Vec3::new(0.4, 0.35, 0.0);
        assert!(!region.contains(&goal, &x));
        x.vel_in_body = Vec3::zeros();
        x.rotation.z = 0.35;
        assert!(!region.contains(&goal, &x));
    }
}
