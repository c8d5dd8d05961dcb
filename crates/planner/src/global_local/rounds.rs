//! One run of `global-local` as its parts: the pool's generation, the
//! graph and its cheapest clear path, the rounds of local search, and the
//! end that checks the best candidate.

use super::{GlobalLocalSettings, MAX_GROWTH_POOL, MAX_POOL_SEGMENTS, TimeBreakdown};
use crate::global::{Graph, PathStep, PoolSegment, clear_segment, generate, righting, with_waits};
use crate::local::{
    LocalResult, LocalSettings, LocalStatus, SearchFrom, SqpIterate, local_search_observed,
    sqp_iteration_event,
};
use crate::passage::{Need, Passage, PassageLimits, analyse};
use quadplan_core::check::{sample_plan, violations};
use quadplan_core::math::Vec3;
use quadplan_core::outcome::{Ending, Started, finished_plan};
use quadplan_core::validity::ValidityRule;
use quadplan_core::{
    Actuators, EventSink, Plan, PlanStatus, Problem, Segment, Simulator, State, StepEvent,
    StepKind, Termination,
};
use quadplan_core::{Exploration, ExplorationLayer};
use std::time::Instant;

mod improve;

/// How a round ends.
enum Round {
    /// Go on with the next round; the run's status is this if none follows.
    Next(PlanStatus),
    /// The run ends with this status.
    End(PlanStatus),
}

/// A run of `planner` (SPEC's algorithm) that [`start`](quadplan_core::outcome::start)
/// let go on (the problem is valid, hover found, the start not at the
/// goal): the rounds of [`Run`], until solved, out of rounds or `stop`
/// fires.
pub(super) fn run(
    planner: &str,
    problem: &Problem,
    sim: &dyn Simulator,
    s: &GlobalLocalSettings,
    started: Started,
    stop: &Termination,
    events: &mut dyn EventSink,
    threads: &rayon::ThreadPool,
) -> Ending {
    Run {
        planner,
        problem,
        sim,
        s,
        events,
        threads,
        t_start: started.t_start,
        stop: stop.clone(),
        hover: started.hover,
        times: TimeBreakdown::default(),
        rule: ValidityRule::new(problem, s.clearance_margin),
        pool: Vec::new(),
        generated: 0,
        penalties: Vec::new(),
        best: None,
        round: 0,
        capped: false,
        stale_rounds: 0,
        first_move: 0,
        corridor: Vec::new(),
        infeasible: None,
        analysed: false,
    }
    .plan()
}

/// A running `global-local`: the pool, the candidates' penalties, the best
/// candidate so far and where the time went.
struct Run<'a> {
    planner: &'a str,
    problem: &'a Problem,
    sim: &'a dyn Simulator,
    s: &'a GlobalLocalSettings,
    events: &'a mut dyn EventSink,
    threads: &'a rayon::ThreadPool,
    /// The run's start, for the events' elapsed time.
    t_start: Instant,
    /// The caller's time limit and cancellation.
    stop: Termination,
    /// The hover actuator value, found by bisection with the simulator.
    hover: f64,
    times: TimeBreakdown,
    rule: ValidityRule<'a>,
    /// The clear pool segments.
    pool: Vec<PoolSegment>,
    /// Pool segments generated so far (clear or not): the next one's index.
    generated: usize,
    /// The gaps of earlier candidates, penalised in every later graph.
    penalties: Vec<(usize, usize)>,
    /// The best candidate (score, segments): `-1` for a converged one, else
    /// its largest gap (infinite when it touches an obstacle).
    best: Option<(f64, Vec<Segment>)>,
    /// Rounds of local search done.
    round: usize,
    /// The pool reached [`MAX_POOL_SEGMENTS`] without a clear path.
    capped: bool,
    /// Rounds in a row, while improving, that found nothing shorter.
    stale_rounds: usize,
    /// Segments of the righting move at the pool's front (0: none).
    first_move: usize,
    /// Pool indices of the passage corridor's segments, in order.
    corridor: Vec<usize>,
    /// The passage analysis's proof that no path exists, in words.
    infeasible: Option<String>,
    /// Whether the passage analysis has run.
    analysed: bool,
}

/// Duration of a corridor segment (hovering at a corridor point), s.
const CORRIDOR_SEGMENT: f64 = 0.1;

impl Run<'_> {
    /// Seconds since the run started.
    fn elapsed(&self) -> f64 {
        self.t_start.elapsed().as_secs_f64()
    }

    /// The run: the first pool, the rounds, the end (`Solved` whatever
    /// ended an improving run: its best is exact).
    fn plan(mut self) -> Ending {
        self.first_generation();
        let status = self.rounds();
        let status = if self.improving() {
            PlanStatus::Solved
        } else {
            status
        };
        self.finish(status)
    }

    /// Pool segments `first..first + count`; item `i` depends only on the
    /// seed and `i`, so growing the pool in rounds gives the same pool.
    fn generate(&self, first: usize, count: usize) -> Vec<PoolSegment> {
        let (s, problem, sim, rule, stop) =
            (self.s, self.problem, self.sim, &self.rule, &self.stop);
        let hover = self.hover;
        self.threads.install(|| {
            generate(
                problem,
                sim,
                hover,
                s.actuator_variation,
                s.segment_duration,
                rule,
                s.seed,
                first,
                count,
                stop,
            )
        })
    }

    /// The passage analysis ([`crate::passage`]), the first time a round
    /// finds no clear path (an easy problem never pays for it): a proof
    /// that no path exists ends the run `Infeasible`; a corridor's hover
    /// segments join the pool (and every later graph, chained in order),
    /// and the next round builds its graph with them; neither: `None`, the
    /// round grows the pool as it would have. Its event in every case.
    fn passage(&mut self) -> Option<Round> {
        self.analysed = true;
        let t = Instant::now();
        let need = Need::of(self.problem, self.s.clearance_margin);
        // Bounded by its cells, not by a clock of its own, so that its
        // answer (and the plan) does not depend on the machine's speed.
        let (problem, stop) = (self.problem, &self.stop);
        let verdict = self
            .threads
            .install(|| analyse(problem, need, &PassageLimits::default(), stop));
        let (text, lines) = match verdict {
            Passage::Infeasible(proof) => {
                let why = proof.message();
                self.infeasible = Some(why.clone());
                let lines = proof.blocking.iter().map(|b| {
                    let c = |k: usize| 0.5 * (b.min[k] + b.max[k]);
                    (
                        Vec3::new(b.min[0], c(1), c(2)),
                        Vec3::new(b.max[0], c(1), c(2)),
                    )
                });
                (
                    why,
                    Exploration::from_pairs(ExplorationLayer::Path, true, lines),
                )
            }
            Passage::Corridor(points) => {
                let along = self.corridor_segments(&points);
                self.corridor = (self.pool.len()..self.pool.len() + along.len()).collect();
                self.pool.extend(along);
                (
                    format!(
                        "passage: a corridor of {} points from the start to the goal for the grown body; {} hover segments along it join the pool",
                        points.len(),
                        self.corridor.len()
                    ),
                    Exploration::from_pairs(
                        ExplorationLayer::Path,
                        true,
                        points.windows(2).map(|w| (w[0], w[1])),
                    ),
                )
            }
            Passage::Unknown { cells, finest } => (
                format!(
                    "passage: neither a proof nor a corridor within {cells} cells (finest {finest:.4} m); the random pool grows"
                ),
                Exploration::from_pairs(ExplorationLayer::Path, true, std::iter::empty()),
            ),
        };
        self.times.passage += t.elapsed().as_secs_f64();
        let mut e = StepEvent::note(StepKind::Passage, self.elapsed(), text);
        e.exploration = Some(lines);
        self.events.event(e);
        if self.infeasible.is_some() {
            Some(Round::End(PlanStatus::Infeasible))
        } else if self.corridor.is_empty() {
            None
        } else {
            Some(Round::Next(PlanStatus::NotFound))
        }
    }

    /// Hover segments at the corridor's inner points (at rest, the start's
    /// yaw), those that are clear, in order.
    fn corridor_segments(&self, points: &[Vec3]) -> Vec<PoolSegment> {
        // A corridor holds the start and the goal at least.
        let inner = &points[1..points.len() - 1];
        inner
            .iter()
            .filter_map(|p| {
                let mut start = State::at_rest(*p);
                start.rotation.z = self.problem.start.rotation.z;
                let segment = Segment {
                    start,
                    actuators: Actuators::uniform(self.hover),
                    duration: CORRIDOR_SEGMENT,
                };
                clear_segment(self.problem, self.sim, &self.rule, segment)
            })
            .collect()
    }

    /// The first pool: `segments_per_cubic_metre` of the bounds' volume,
    /// at most [`MAX_POOL_SEGMENTS`], after the righting move.
    fn first_generation(&mut self) {
        let s = self.s;
        let t = Instant::now();
        let wanted = (s.segments_per_cubic_metre * self.problem.bounds.volume()).ceil();
        let count = if wanted.is_finite() {
            (wanted as usize).min(MAX_POOL_SEGMENTS)
        } else {
            MAX_POOL_SEGMENTS
        };
        self.pool = righting(
            self.problem,
            self.sim,
            self.hover,
            s.local.max_segment_duration,
            &self.rule,
        );
        let first_move = self.pool.len();
        self.first_move = first_move;
        self.pool.extend(self.generate(0, count));
        self.generated = count;
        self.times.generation += t.elapsed().as_secs_f64();
        let mut e = StepEvent::note(
            StepKind::Generation,
            self.elapsed(),
            format!(
                "hover at {:.6}; generated {count} segments of {} s, {} stayed clear{}",
                self.hover,
                s.segment_duration,
                self.pool.len() - first_move,
                if first_move > 0 {
                    format!("; a righting move of {first_move} segments from the start")
                } else {
                    String::new()
                }
            ),
        );
        e.exploration = Some(pool_lines(&self.pool, true));
        self.events.event(e);
    }

    /// Rounds of local search until one converges (when improving: until
    /// the cost threshold) or a limit ends the run; rounds that find no
    /// clear path only grow the pool and do not count (a narrow passage,
    /// such as a window, may need many more segments than the first
    /// generation), nor do an improving run's rounds after its first plan.
    fn rounds(&mut self) -> PlanStatus {
        let mut status = PlanStatus::IterationLimit;
        while self.round < self.s.max_rounds || (self.improving() && !self.improvement_stale()) {
            if let Some(why) = self.stop.stop() {
                return why.status();
            }
            let best_before = self.improving().then(|| self.best_flight());
            match self.round() {
                Round::Next(next) => status = next,
                Round::End(end) => return end,
            }
            if let Some(before) = best_before {
                self.stale_rounds = if self.best_flight() < before {
                    0
                } else {
                    self.stale_rounds + 1
                };
            }
        }
        status
    }

    /// One round: the graph and its cheapest clear path (or a bigger pool
    /// when there is none), the candidate along it, the local search from
    /// it; a candidate that does not converge has its gaps penalised and
    /// the pool grows.
    fn round(&mut self) -> Round {
        let t = Instant::now();
        let (problem, pool, stop) = (self.problem, &self.pool, &self.stop);
        let neighbours = self.s.neighbours;
        let mut graph = self
            .threads
            .install(|| Graph::new(problem, pool, neighbours, stop));
        for &(a, b) in &self.penalties {
            graph.penalise(a, b, 3.0);
        }
        self.join_corridor(&mut graph);
        if self.first_move > 0 {
            graph.begin_with_segment(0);
        }
        let (path, removed) = self.clear_path(&mut graph);
        self.times.graph += t.elapsed().as_secs_f64();
        if let Some(why) = self.stop.stop() {
            return Round::End(why.status());
        }
        let Some((path, cost)) = path else {
            if self.s.passage_analysis
                && !self.analysed
                && let Some(round) = self.passage()
            {
                return round;
            }
            return self.grow_without_path(&graph);
        };
        let guess = candidate(self.problem, &graph, &self.pool, &path, self.hover, self.s);
        let (guess, waited) = with_waits(
            self.problem,
            guess,
            self.hover,
            self.s.clearance_margin,
            self.s.local.max_segment_duration,
        );
        self.candidate_event(&graph, (&path, cost, removed), &guess, waited);
        let s = self.s;
        let r = self.local_search(guess, &s.local, SearchFrom::Candidate);
        let ok = r.status == LocalStatus::Converged;
        let score = if quadplan_core::validity::is_clear(r.min_clearance) {
            r.violations.max()
        } else {
            f64::INFINITY
        };
        if ok && s.improve {
            self.offer_and_refine(r.segments);
            if self.improvement_done() {
                return Round::End(PlanStatus::Solved);
            }
        } else if ok {
            self.best = Some((-1.0, r.segments));
            return Round::End(PlanStatus::Solved);
        } else if self.best.as_ref().is_none_or(|(b, _)| score < *b) {
            self.best = Some((score, r.segments));
        }
        match r.status {
            LocalStatus::Cancelled => return Round::End(PlanStatus::Cancelled),
            // The run's time, not only this search's, is up.
            LocalStatus::TimeLimit if self.stop.should_stop() => {
                let why = self
                    .stop
                    .stop()
                    .map_or(PlanStatus::TimeLimit, |w| w.status());
                return Round::End(why);
            }
            _ => {}
        }
        self.penalise_and_grow(&path);
        self.round += 1;
        Round::Next(PlanStatus::IterationLimit)
    }

    /// Joins the corridor's segments in order in `graph`, from the start
    /// (or the righting move's end) to the goal.
    fn join_corridor(&self, graph: &mut Graph) {
        if self.corridor.is_empty() {
            return;
        }
        let first = if self.first_move > 0 {
            3 + 2 * (self.first_move - 1)
        } else {
            0
        };
        let mut from = first;
        for &j in &self.corridor {
            graph.join(from, 2 + 2 * j);
            from = 3 + 2 * j;
        }
        graph.join(from, 1);
    }

    /// The graph's cheapest path whose gaps are straight and clear, edges
    /// checked lazily: a gap through an obstacle is removed and the search
    /// repeated. Also says how many gaps were removed.
    fn clear_path(&self, graph: &mut Graph) -> (Option<(Vec<PathStep>, f64)>, usize) {
        let mut removed = 0;
        loop {
            if self.stop.should_stop() {
                return (None, removed);
            }
            let Some((path, cost)) = graph.shortest_path() else {
                return (None, removed);
            };
            let mut clear = true;
            for step in &path {
                if let PathStep::Gap(a, b) = *step {
                    let (pa, pb) = (graph.node(a).pos_in_world, graph.node(b).pos_in_world);
                    if !self.rule.straight_is_valid(self.problem, &pa, &pb, 0.05) {
                        graph.penalise(a, b, f64::INFINITY);
                        removed += 1;
                        clear = false;
                    }
                }
            }
            if clear {
                return (Some((path, cost)), removed);
            }
        }
    }

    /// No clear path: grow the pool by a quarter of what was generated (up
    /// to [`MAX_GROWTH_POOL`] segments; beyond, by `added_segments`), or
    /// end the run `NotFound` at the cap.
    fn grow_without_path(&mut self, graph: &Graph) -> Round {
        if self.generated >= MAX_POOL_SEGMENTS {
            self.capped = true;
            return Round::End(PlanStatus::NotFound);
        }
        let (s, generated) = (self.s, self.generated);
        let t = Instant::now();
        let more = if generated < MAX_GROWTH_POOL {
            (generated / 4).max(s.added_segments).max(1)
        } else {
            s.added_segments.max(1)
        }
        .min(MAX_POOL_SEGMENTS - generated);
        let added = self.generate(generated, more);
        let mut e = StepEvent::note(
            StepKind::ShortestPath,
            self.elapsed(),
            format!(
                "no clear path from start to goal through {} nodes; adding segments",
                graph.node_count()
            ),
        );
        e.exploration = Some(pool_lines(&added, false));
        self.events.event(e);
        self.pool.extend(added);
        self.generated += more;
        self.times.generation += t.elapsed().as_secs_f64();
        Round::Next(PlanStatus::NotFound)
    }

    /// The `shortest_path` event of a round's candidate, with its gaps.
    fn candidate_event(
        &mut self,
        graph: &Graph,
        (path, cost, removed): (&[PathStep], f64, usize),
        guess: &[Segment],
        waited: f64,
    ) {
        let waits = if waited > 0.0 {
            format!(", waiting {waited:.2} s for moving obstacles")
        } else {
            String::new()
        };
        let guess_plan = Plan::from_segments(guess.to_vec());
        let guess_viol = sample_plan(self.problem, self.sim, &guess_plan)
            .map(|(_, ends)| violations(self.problem, &guess_plan, &ends))
            .ok();
        let e = StepEvent {
            kind: StepKind::ShortestPath,
            elapsed_secs: self.elapsed(),
            description: format!(
                "round {}: graph of {} nodes, {} edges; cheapest clear path costs {cost:.3} with {} pool segments ({removed} edges through obstacles dropped); candidate of {} segments{waits}",
                self.round + 1,
                graph.node_count(),
                graph.edge_count(),
                path.iter()
                    .filter(|p| matches!(p, PathStep::Segment(_)))
                    .count(),
                guess.len()
            ),
            iterations: None,
            within_tolerance: guess_viol
                .as_ref()
                .is_some_and(|v| v.max() <= self.s.local.tolerance),
            violations: guess_viol,
            plan_duration_secs: Some(guess_plan.duration_secs()),
            plan: Some(guess_plan),
            min_clearance_m: None,
            trust_radius: None,
            exploration: Some(path_lines(graph, &self.pool, path)),
            timings: Default::default(),
            counts: Default::default(),
        };
        self.events.event(e);
    }

    /// The local search with settings `ls` from `guess` (a candidate or an
    /// exact plan to shorten), its iterations streamed as events, within
    /// `local_time_limit` and the run's time; then its `local_search` event.
    fn local_search(
        &mut self,
        guess: Vec<Segment>,
        ls: &LocalSettings,
        from: SearchFrom,
    ) -> LocalResult {
        let s = self.s;
        let stop = self.stop.within(s.local_time_limit);
        let (t_start, round, tolerance) = (self.t_start, self.round + 1, ls.tolerance);
        let r = observed_local_search(
            self.problem,
            self.sim,
            guess,
            ls,
            s.clearance_margin,
            &stop,
            from,
            self.threads,
            self.events,
            move |it| sqp_iteration_event(it, t_start.elapsed().as_secs_f64(), round, tolerance),
        );
        self.times.sensitivities += r.sensitivity_secs;
        self.times.qp += r.qp_secs;
        self.times.qp_solves += r.qp_solves;
        let e = r.event(self.elapsed(), self.round + 1);
        self.events.event(e);
        r
    }

    /// SPEC step 5: penalise this candidate's gaps, add segments.
    fn penalise_and_grow(&mut self, path: &[PathStep]) {
        self.penalties.extend(path.iter().filter_map(|p| match *p {
            PathStep::Gap(a, b) => Some((a, b)),
            PathStep::Segment(_) => None,
        }));
        let s = self.s;
        let t = Instant::now();
        let before = self.pool.len();
        let more = s.added_segments.min(MAX_POOL_SEGMENTS - self.generated);
        let added = self.generate(self.generated, more);
        self.pool.extend(added);
        self.generated += more;
        self.times.generation += t.elapsed().as_secs_f64();
        let mut e = StepEvent::note(
            StepKind::AddSegments,
            self.elapsed(),
            format!(
                "added {} segments ({} clear); pool now {}",
                s.added_segments,
                self.pool.len() - before,
                self.pool.len()
            ),
        );
        e.exploration = Some(pool_lines(&self.pool[before..], false));
        self.events.event(e);
    }

    /// The run's status and why it found no plan, where that needs saying:
    /// the pool's cap, or no candidate at all before the time limit (then
    /// `NotFound`, not `TimeLimit`).
    fn ending(&self, status: PlanStatus) -> (PlanStatus, Option<String>) {
        if self.improving() {
            // Solved: whatever ended the improvement, the best is exact.
            (status, None)
        } else if let Some(why) = &self.infeasible {
            (status, Some(why.clone()))
        } else if self.capped {
            let why = format!(
                "no clear path from start to goal: the pool reached its cap of {MAX_POOL_SEGMENTS} segments ({} clear)",
                self.pool.len()
            );
            (status, Some(why))
        } else if self.best.is_none() && status == PlanStatus::TimeLimit {
            let why = format!(
                "no clear path from start to goal after growing the pool to {} segments ({} clear) before the time limit ({:.3} s)",
                self.generated,
                self.pool.len(),
                self.elapsed()
            );
            (PlanStatus::NotFound, Some(why))
        } else {
            (status, None)
        }
    }

    /// The end: the best candidate checked as the plan, with where the
    /// time went (the shared [`finish`](quadplan_core::outcome::finish)
    /// then applies the statuses' rule: a candidate stopped by a limit is
    /// approximate, the limit in its reason).
    fn finish(mut self, status: PlanStatus) -> Ending {
        self.times.total = self.elapsed();
        let (status, reason) = self.ending(status);
        let plan = self.best.take().map(|(_, segs)| {
            finished_plan(
                self.problem,
                self.sim,
                segs,
                self.planner,
                self.s.seed,
                status.is_solved(),
                &self.stop,
            )
        });
        let times = self.times;
        let summary = format!(
            "{} in {:.3} s (passage {:.3} s, generation {:.3} s, graph {:.3} s, sensitivities {:.3} s, QP {:.3} s: {} by the active set, {} of them elastic, {} by the interior point, {} on Clarabel)",
            reason.as_ref().map_or(String::new(), |r| format!(": {r},")),
            times.total,
            times.passage,
            times.generation,
            times.graph,
            times.sensitivities,
            times.qp,
            times.qp_solves.structured,
            times.qp_solves.elastic,
            times.qp_solves.interior,
            times.qp_solves.clarabel,
        );
        Ending {
            status,
            plan,
            reason,
            summary,
            timings: vec![
                ("passage", times.passage),
                ("generation", times.generation),
                ("graph", times.graph),
                ("sensitivities", times.sensitivities),
                ("qp", times.qp),
                ("total", times.total),
            ],
            counts: times.qp_solves.counts(),
            exploration: None,
        }
    }
}

/// Roll or pitch a first guess turns at, rad/s: sizes the connectors
/// between states of different tilt (a recovery from upside down needs
/// seconds, not the fraction its short distance suggests).
const NOMINAL_TILT_RATE: f64 = 1.0;

/// Straight connecting segments from `a` to `b`: start states interpolated,
/// actuators at hover; as long as the distance at `nominal_speed` or the
/// roll and pitch change at [`NOMINAL_TILT_RATE`] needs, at least 0.2 s.
fn connector(a: &State, b: &State, hover: f64, s: &GlobalLocalSettings) -> Vec<Segment> {
    let dist = (b.pos_in_world - a.pos_in_world).norm();
    if dist < 1e-9 && a.max_abs_diff(b) < 1e-9 {
        return Vec::new();
    }
    let tilt = (b.rotation.x - a.rotation.x)
        .abs()
        .max((b.rotation.y - a.rotation.y).abs());
    let total = (dist / s.nominal_speed)
        .max(tilt / NOMINAL_TILT_RATE)
        .max(0.2);
    let n = (total / s.local.max_segment_duration).ceil().max(1.0) as usize;
    let (xa, xb) = (a.to_array(), b.to_array());
    (0..n)
        .map(|k| {
            let f = k as f64 / n as f64;
            Segment {
                start: State::from_array(std::array::from_fn(|i| xa[i] + f * (xb[i] - xa[i]))),
                actuators: Actuators::uniform(hover),
                duration: total / n as f64,
            }
        })
        .collect()
}

/// The candidate of a path as a chain of segments for the local search.
fn candidate(
    problem: &Problem,
    graph: &Graph,
    pool: &[PoolSegment],
    path: &[PathStep],
    hover: f64,
    s: &GlobalLocalSettings,
) -> Vec<Segment> {
    let mut out = Vec::new();
    for step in path {
        match *step {
            PathStep::Segment(j) => out.push(pool[j].segment),
            PathStep::Gap(a, b) => out.extend(connector(graph.node(a), graph.node(b), hover, s)),
        }
    }
    if out.is_empty() {
        out = connector(&problem.start, &problem.goal, hover, s);
    }
    out
}

/// The pool segments as exploration lines, start to end position each.
fn pool_lines(pool: &[PoolSegment], reset: bool) -> Exploration {
    Exploration::from_pairs(
        ExplorationLayer::Pool,
        reset,
        pool.iter()
            .map(|p| (p.segment.start.pos_in_world, p.end.pos_in_world)),
    )
}

/// The graph's chosen path as exploration lines: its pool segments and
/// the gaps between them.
fn path_lines(graph: &Graph, pool: &[PoolSegment], path: &[PathStep]) -> Exploration {
    Exploration::from_pairs(
        ExplorationLayer::Path,
        true,
        path.iter().map(|step| match *step {
            PathStep::Segment(j) => (pool[j].segment.start.pos_in_world, pool[j].end.pos_in_world),
            PathStep::Gap(a, b) => (graph.node(a).pos_in_world, graph.node(b).pos_in_world),
        }),
    )
}

/// Runs the local search on `threads` and streams one event per SQP
/// iteration (made by `event`) to `events` while it runs: the search runs
/// on a scoped thread inside the pool and hands its events over a channel
/// to this thread, which owns the sink.
fn observed_local_search(
    problem: &Problem,
    sim: &dyn Simulator,
    guess: Vec<Segment>,
    ls: &LocalSettings,
    clearance_margin: f64,
    stop: &Termination,
    from: SearchFrom,
    threads: &rayon::ThreadPool,
    events: &mut dyn EventSink,
    event: impl Fn(&SqpIterate<'_>) -> StepEvent + Send,
) -> LocalResult {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        let search = scope.spawn(move || {
            threads.install(move || {
                let observe = &mut |it: &SqpIterate<'_>| {
                    // The receiver lives until the search ends.
                    let _ = tx.send(event(it));
                };
                local_search_observed(
                    problem,
                    sim,
                    guess,
                    ls,
                    clearance_margin,
                    stop,
                    from,
                    observe,
                )
            })
        });
        for e in rx {
            events.event(e);
        }
        search
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}
