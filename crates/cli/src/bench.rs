//! `quadplan-cli bench`: planners × simulators × problems × seeds, every plan
//! checked the way `check` does, into `results.csv`, `summary.md`, plots
//! and OMPL benchmark logs (`ompl/PROBLEM.log`, see [`crate::bench_ompl`]).

use crate::bad_input::bad;
use crate::results::{RunResult, WAITING_SPEED, read_results, write_results};
use crate::{bench_ompl, ompl_log, plot};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use quadplan_core::check::{check_plan, sample_plan};
use quadplan_core::plan::PlanSample;
use quadplan_core::simulator::Sensitivities;
use quadplan_core::{
    CancelToken, ParamValues, Plan, PlanOutcome, PlanStatus, Planner, PlannerError, Problem,
    Quadrotor, Registry, Segment, SimError, Simulator, State, StepEvent, StepKind, Termination,
    load_problem,
};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant, SystemTime};

/// Options of `bench`.
pub struct BenchOptions {
    pub problems: Vec<PathBuf>,
    pub planners: Vec<String>,
    pub simulators: Vec<String>,
    pub seeds: u64,
    pub time_limit: f64,
    pub tolerance: f64,
    pub threads: u64,
    pub out: PathBuf,
    pub shard: Option<(usize, usize)>,
    pub params: Vec<String>,
    pub quiet: bool,
}

/// Counts calls to the simulator it wraps.
struct Counting {
    inner: Box<dyn Simulator>,
    calls: Arc<AtomicU64>,
}

impl Simulator for Counting {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn end_state(&self, quad: &Quadrotor, segment: &Segment) -> Result<State, SimError> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.inner.end_state(quad, segment)
    }
    fn sample(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
        step_secs: f64,
    ) -> Result<Vec<PlanSample>, SimError> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.inner.sample(quad, segment, step_secs)
    }
    fn end_state_with_sensitivities(
        &self,
        quad: &Quadrotor,
        segment: &Segment,
    ) -> Result<(State, Sensitivities), SimError> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.inner.end_state_with_sensitivities(quad, segment)
    }
}

fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

struct Job {
    planner: String,
    simulator: String,
    problem_index: usize,
    seed: u64,
}

/// `bench`: validates every input first (all errors at once), runs the
/// jobs one after the other, then writes the table, the summary, the plots
/// and the OMPL logs.
pub fn run(registry: &Registry, o: &BenchOptions) -> Result<ExitCode> {
    let started = SystemTime::now();
    let (problems, setup) = validate(registry, o)?;
    std::fs::create_dir_all(&o.out).with_context(|| format!("creating {}", o.out.display()))?;
    let jobs = jobs(o, problems.len());
    let bar = progress_bar(o, jobs.len());
    let check_sim: Arc<dyn Simulator> = Arc::from(
        registry
            .simulator("rk45", &ParamValues::default())
            .map_err(|_| bad("the rk45 simulator is missing"))?,
    );
    let problems: Vec<(String, Arc<Problem>)> = problems
        .into_iter()
        .map(|(n, p)| (n, Arc::new(p)))
        .collect();
    let mut results = Vec::new();
    let mut iterates = Vec::new();
    for job in &jobs {
        let (pname, problem) = &problems[job.problem_index];
        bar.set_message(format!("{} on {pname}, seed {}", job.planner, job.seed));
        let (r, its) = run_one(registry, o, job, pname, problem.clone(), check_sim.clone());
        results.push(r);
        iterates.push(its);
        bar.inc(1);
    }
    bar.finish_and_clear();
    write_results(&o.out, &results)?;
    write_reports(&o.out, &results, o.tolerance)?;
    let info = bench_ompl::BenchInfo {
        version: env!("CARGO_PKG_VERSION").to_string(),
        host: bench_ompl::host_name(),
        date: bench_ompl::iso_date(started),
        cpuinfo: bench_ompl::cpu_info(),
        time_limit: o.time_limit,
        tolerance: o.tolerance,
        setup,
        common: common_properties(registry, o),
    };
    write_ompl_logs(&o.out, &bench_ompl::logs_from_results(&results, &info))?;
    crate::convergence::write_convergence_plots(&o.out, &results, &iterates)?;
    if !o.quiet {
        eprintln!(
            "{}",
            std::fs::read_to_string(o.out.join("summary.md")).unwrap_or_default()
        );
        eprintln!("wrote {}", o.out.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The problems (named by file stem) and their OMPL setup blocks, after
/// checking the problems, planners, simulators and time limit, and each
/// planner's parameter values as its runs will have them (the `--param`s,
/// seed, tolerance and threads, checked by the planner as `plan` checks
/// them): every error at once, before any run.
type Problems = (Vec<(String, Problem)>, BTreeMap<String, String>);

/// Loads the problems and checks every option; see [`Problems`].
fn validate(registry: &Registry, o: &BenchOptions) -> Result<Problems> {
    let mut errors = Vec::new();
    let mut problems: Vec<(String, Problem)> = Vec::new();
    let mut setup = BTreeMap::new();
    for path in &o.problems {
        match load_problem(path) {
            Ok(p) => {
                let name = path.file_stem().map_or_else(
                    || path.display().to_string(),
                    |s| s.to_string_lossy().into_owned(),
                );
                setup.insert(name.clone(), setup_text(o, path, &p));
                problems.push((name, p));
            }
            Err(e) => errors.push(e.to_string()),
        }
    }
    for name in &o.planners {
        match registry.planner(name) {
            None => errors.push(format!("--planners: unknown planner {name:?}")),
            Some(p) => {
                let list = match crate::plan::parse_params(&o.params, p.as_ref()) {
                    Err(list) => list,
                    // The last seed: the largest value a run sets.
                    Ok(_) => {
                        let values = planner_values(p.as_ref(), o, o.seeds.saturating_sub(1));
                        crate::plan::param_errors(p.as_ref(), &values)
                    }
                };
                errors.extend(list.into_iter().map(|e| format!("{name}: {e}")));
            }
        }
    }
    for name in &o.simulators {
        if registry.simulator_info(name).is_none() {
            errors.push(format!("--simulators: unknown simulator {name:?}"));
        }
    }
    errors.extend(crate::plan::time_limit_error(o.time_limit));
    if !errors.is_empty() {
        return Err(bad(errors.join("\n")));
    }
    Ok((problems, setup))
}

/// Every (planner, simulator, problem, seed), in that nesting order, or
/// this shard's share of them (every `n`-th from the `k`-th).
fn jobs(o: &BenchOptions, problem_count: usize) -> Vec<Job> {
    let mut jobs = Vec::new();
    for planner in &o.planners {
        for simulator in &o.simulators {
            for problem_index in 0..problem_count {
                for seed in 0..o.seeds {
                    jobs.push(Job {
                        planner: planner.clone(),
                        simulator: simulator.clone(),
                        problem_index,
                        seed,
                    });
                }
            }
        }
    }
    match o.shard {
        Some((k, n)) => jobs
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % n == k - 1)
            .map(|(_, j)| j)
            .collect(),
        None => jobs,
    }
}

/// The progress bar on stderr (hidden with `--quiet`).
fn progress_bar(o: &BenchOptions, len: usize) -> ProgressBar {
    let bar = if o.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} [{elapsed_precise}<{eta_precise}] {msg}",
        )
        .expect("valid template"),
    );
    bar
}

/// The parameter values of a run: `--param`s (parsed; an unparsable one
/// is left out, and [`validate`] refused it before any run), then the
/// seed, tolerance and threads for a planner that has them. The time limit
/// is not a parameter: each run's [`Termination`] holds it.
fn planner_values(planner: &dyn Planner, o: &BenchOptions, seed: u64) -> ParamValues {
    let mut values = crate::plan::parse_params(&o.params, planner).unwrap_or_default();
    let descriptors = planner.parameters();
    let has = |n: &str| descriptors.iter().any(|d| d.name == n);
    for (k, v) in [
        ("seed", seed as f64),
        ("tolerance", o.tolerance),
        ("threads", o.threads as f64),
    ] {
        if has(k) {
            values.set(k, v);
        }
    }
    values
}

/// The OMPL setup block of a problem: what was run on it.
fn setup_text(o: &BenchOptions, path: &Path, problem: &Problem) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "quadplan-cli bench");
    let _ = writeln!(t, "problem: {} ({})", problem.name, path.display());
    let _ = writeln!(t, "planners: {}", o.planners.join(", "));
    let _ = writeln!(t, "simulators: {}", o.simulators.join(", "));
    let _ = writeln!(t, "seeds: 0..{}", o.seeds);
    let _ = writeln!(t, "time limit: {} s", o.time_limit);
    let _ = writeln!(t, "tolerance: {:e}", o.tolerance);
    let _ = writeln!(t, "threads per run: {}", o.threads);
    for p in &o.params {
        let _ = writeln!(t, "param: {p}");
    }
    t
}

/// OMPL's common properties of each (planner, simulator): every parameter
/// value but the seed (a run property), and the simulator; sorted by name.
fn common_properties(
    registry: &Registry,
    o: &BenchOptions,
) -> BTreeMap<(String, String), Vec<(String, String)>> {
    let mut out = BTreeMap::new();
    for name in &o.planners {
        let Some(planner) = registry.planner(name) else {
            continue;
        };
        let descriptors = planner.parameters();
        let values = planner_values(planner.as_ref(), o, 0);
        for simulator in &o.simulators {
            let mut common: Vec<(String, String)> = descriptors
                .iter()
                .filter(|d| d.name != "seed")
                .map(|d| {
                    (
                        d.name.clone(),
                        values.get(&descriptors, &d.name).to_string(),
                    )
                })
                .collect();
            common.push(("simulator".into(), simulator.clone()));
            common.sort();
            out.insert((name.clone(), simulator.clone()), common);
        }
    }
    out
}

/// Writes `DIR/ompl/PROBLEM.log` for each log.
fn write_ompl_logs(dir: &Path, logs: &[(String, ompl_log::Log)]) -> Result<()> {
    let ompl = dir.join("ompl");
    std::fs::create_dir_all(&ompl).with_context(|| format!("creating {}", ompl.display()))?;
    for (problem, log) in logs {
        let path = ompl.join(format!("{problem}.log"));
        std::fs::write(&path, log.to_text())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn run_one(
    registry: &Registry,
    o: &BenchOptions,
    job: &Job,
    pname: &str,
    problem: Arc<Problem>,
    check_sim: Arc<dyn Simulator>,
) -> (RunResult, Vec<crate::convergence::Iterate>) {
    let planner = registry.planner(&job.planner).expect("validated");
    let calls = Arc::new(AtomicU64::new(0));
    let sim = Counting {
        inner: registry
            .simulator(&job.simulator, &ParamValues::default())
            .expect("validated"),
        calls: calls.clone(),
    };
    let values = planner_values(planner.as_ref(), o, job.seed);
    let mut row = RunResult {
        planner: job.planner.clone(),
        simulator: job.simulator.clone(),
        problem: pname.to_string(),
        seed: job.seed,
        status: String::new(),
        success: false,
        wall_secs: 0.0,
        first_plan_secs: None,
        solved_secs: None,
        plan_duration_secs: None,
        goal_error: None,
        max_gap: None,
        touching_samples: None,
        simulations: 0,
        peak_memory_mib: None,
        timings: String::new(),
        sqp_iterations: Vec::new(),
        best_cost: Vec::new(),
        counts: String::new(),
        waiting_secs: None,
    };
    let started = Instant::now();
    let received = solve_in_thread(job, planner, problem.clone(), sim, values, o.time_limit);
    row.wall_secs = started.elapsed().as_secs_f64();
    row.simulations = calls.load(Ordering::Relaxed);
    row.peak_memory_mib = peak_memory_mib();
    let (outcome, events) = match received {
        Err(_) => {
            row.status = "hung".into();
            return (row, Vec::new());
        }
        Ok(Err(_)) => {
            row.status = "panicked".into();
            return (row, Vec::new());
        }
        Ok(Ok((Err(e), _))) => {
            row.status = format!("error: {e}");
            return (row, Vec::new());
        }
        Ok(Ok((Ok(out), events))) => (out, events),
    };
    row.status = format!("{:?}", outcome.status);
    fill_events(&mut row, &events);
    if let Some(plan) = &outcome.plan {
        fill_check(
            &mut row,
            &problem,
            check_sim.as_ref(),
            plan,
            outcome.status,
            o.tolerance,
        );
    }
    (row, crate::convergence::iterates(&events))
}

/// What a planner's thread sends back: its outcome and events, or the
/// panic that ended it.
type Solved = std::thread::Result<(Result<PlanOutcome, PlannerError>, Vec<StepEvent>)>;

/// Runs the planner on its own thread (a panic is caught, not spread),
/// handed the time limit and a cancel token as its [`Termination`]: waits
/// 1.5 × the time limit + 5 s, then cancels and waits 5 s more before
/// calling it hung (the `Err`).
fn solve_in_thread(
    job: &Job,
    planner: Arc<dyn Planner>,
    problem: Arc<Problem>,
    sim: Counting,
    values: ParamValues,
    time_limit: f64,
) -> Result<Solved, RecvTimeoutError> {
    let cancel = CancelToken::new();
    let (tx, rx) = std::sync::mpsc::channel();
    {
        let cancel = cancel.clone();
        std::thread::Builder::new()
            .name(format!("bench-{}", job.planner))
            .spawn(move || {
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    let mut events: Vec<StepEvent> = Vec::new();
                    let stop = Termination::with_time_limit(cancel, time_limit);
                    let out = planner.solve(&problem, &sim, &values, &stop, &mut events);
                    (out, events)
                }));
                let _ = tx.send(result);
            })
            .expect("spawn a bench thread");
    }
    let grace = Duration::from_secs_f64(time_limit * 1.5 + 5.0);
    rx.recv_timeout(grace).or_else(|_| {
        cancel.cancel();
        rx.recv_timeout(Duration::from_secs(5))
    })
}

/// The times to the first plan and to the first plan within tolerance,
/// and the last reported breakdown of where the time went.
fn fill_events(row: &mut RunResult, events: &[StepEvent]) {
    // SQP iterates are steps inside a local search, not plans it returned.
    let is_iterate = |e: &StepEvent| e.kind == StepKind::SqpIteration;
    row.first_plan_secs = events
        .iter()
        .find(|e| e.plan.is_some() && e.kind != StepKind::ShortestPath && !is_iterate(e))
        .map(|e| e.elapsed_secs);
    row.solved_secs = events
        .iter()
        .find(|e| e.within_tolerance && !is_iterate(e))
        .map(|e| e.elapsed_secs);
    row.sqp_iterations = events
        .iter()
        .filter(|e| e.kind == StepKind::LocalSearch)
        .filter_map(|e| e.iterations)
        .collect();
    row.best_cost = quadplan_core::event::best_exact_flight(events);
    if let Some(last) = events.iter().rev().find(|e| !e.counts.is_empty()) {
        row.counts = last
            .counts
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(";");
    }
    if let Some(last) = events.iter().rev().find(|e| !e.timings.is_empty()) {
        row.timings = last
            .timings
            .iter()
            .map(|(k, v)| format!("{k}={v:.4}"))
            .collect::<Vec<_>>()
            .join(";");
    }
}

fn fill_check(
    row: &mut RunResult,
    problem: &Problem,
    sim: &dyn Simulator,
    plan: &Plan,
    status: PlanStatus,
    tolerance: f64,
) {
    row.plan_duration_secs = Some(plan.duration_secs());
    row.waiting_secs = sample_plan(problem, sim, plan)
        .ok()
        .map(|(samples, _)| waiting_secs(&samples));
    if let Ok(c) = check_plan(problem, sim, plan) {
        let v = &c.violations;
        row.goal_error = Some(v.goal);
        row.max_gap = Some(v.start.max(v.max_joint()));
        let touching = c.touching_samples + c.outside_samples;
        row.touching_samples = Some(touching);
        // Success: the planner's own goal reached (the exact goal state, or
        // for rrt and sst their goal region), the plan certified collision
        // free, joined, within the actuator limits and within every limit
        // of the problem's `[limits]`.
        row.success = (status.is_solved() || status == PlanStatus::GoalRegion)
            && touching == 0
            && c.actuator_violations == 0
            && c.limit_samples == 0
            && c.certificate.certified()
            && v.start.max(v.max_joint()) <= tolerance;
        // A goal-region planner's plan is never within the exact goal's
        // tolerance: its time to a solution is its time to this plan, the
        // first that reached its region.
        if row.success && status == PlanStatus::GoalRegion && row.solved_secs.is_none() {
            row.solved_secs = row.first_plan_secs;
        }
    }
}

/// How long the centre moves slower than [`WAITING_SPEED`] along a plan's
/// samples (in time order): the intervals at both of whose ends it does, s.
/// A plan ends at its arrival, so this is the waiting before it (a hover
/// at the start before moving off counts; the hover at the goal does not).
fn waiting_secs(samples: &[PlanSample]) -> f64 {
    let slow = |s: &PlanSample| s.state.vel_in_body.norm() < WAITING_SPEED;
    samples
        .windows(2)
        .filter(|w| slow(&w[0]) && slow(&w[1]))
        .map(|w| (w[1].time_secs - w[0].time_secs).max(0.0))
        .sum()
}

/// `bench merge DIR... --out DIR`.
///
/// Refuses a run (planner, simulator, problem, seed) found in two
/// directories (a shard given twice), and joins the shards' OMPL logs
/// problem by problem ([`ompl_log::Log::merge`]).
pub fn merge(dirs: &[PathBuf], out: &Path, tolerance: f64) -> Result<ExitCode> {
    let mut all = Vec::new();
    let mut seen: BTreeMap<(String, String, String, u64), &Path> = BTreeMap::new();
    for d in dirs {
        let rows = read_results(&d.join("results.csv"))?;
        for r in &rows {
            let key = (
                r.planner.clone(),
                r.simulator.clone(),
                r.problem.clone(),
                r.seed,
            );
            if let Some(first) = seen.insert(key, d) {
                return Err(bad(format!(
                    "{} and {} both hold the run of {} ({}) on {} with seed {}: give each shard once",
                    first.display(),
                    d.display(),
                    r.planner,
                    r.simulator,
                    r.problem,
                    r.seed
                )));
            }
        }
        all.extend(rows);
    }
    let logs = merge_ompl_logs(dirs)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_results(out, &all)?;
    write_reports(out, &all, tolerance)?;
    if !logs.is_empty() {
        write_ompl_logs(out, &logs)?;
    }
    println!(
        "{}",
        std::fs::read_to_string(out.join("summary.md")).unwrap_or_default()
    );
    Ok(ExitCode::SUCCESS)
}

/// The OMPL logs of `dirs`, joined per problem (file name). Every
/// directory must have its `ompl/`, or none.
fn merge_ompl_logs(dirs: &[PathBuf]) -> Result<Vec<(String, ompl_log::Log)>> {
    let (with, without): (Vec<&PathBuf>, Vec<&PathBuf>) =
        dirs.iter().partition(|d| d.join("ompl").is_dir());
    if with.is_empty() {
        return Ok(Vec::new());
    }
    if let Some(d) = without.first() {
        return Err(bad(format!(
            "{}: no ompl/ directory, while {} has one: every directory must come from a bench that writes OMPL logs",
            d.display(),
            with[0].display()
        )));
    }
    let mut by_problem: Vec<(String, Vec<(String, ompl_log::Log)>)> = Vec::new();
    for d in dirs {
        let dir = d.join("ompl");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map_err(|e| bad(format!("{}: cannot read: {e}", dir.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "log"))
            .collect();
        files.sort();
        for path in files {
            let origin = path.display().to_string();
            let text = std::fs::read_to_string(&path)
                .map_err(|e| bad(format!("{origin}: cannot read: {e}")))?;
            let log = ompl_log::Log::parse(&text, &origin).map_err(bad)?;
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            match by_problem.iter_mut().find(|(n, _)| *n == name) {
                Some((_, logs)) => logs.push((origin, log)),
                None => by_problem.push((name, vec![(origin, log)])),
            }
        }
    }
    by_problem
        .into_iter()
        .map(|(name, logs)| Ok((name, ompl_log::Log::merge(&logs).map_err(bad)?)))
        .collect()
}

fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64))
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// (planner, simulator, problem).
pub type GroupKey = (String, String, String);

/// Groups by (planner, simulator, problem), in first-seen order.
pub fn groups(results: &[RunResult]) -> Vec<(GroupKey, Vec<&RunResult>)> {
    let mut order: Vec<GroupKey> = Vec::new();
    let mut map: BTreeMap<GroupKey, Vec<&RunResult>> = BTreeMap::new();
    for r in results {
        let key = (r.planner.clone(), r.simulator.clone(), r.problem.clone());
        if !map.contains_key(&key) {
            order.push(key.clone());
        }
        map.entry(key).or_default().push(r);
    }
    order
        .into_iter()
        .map(|k| {
            let v = map.remove(&k).unwrap_or_default();
            (k, v)
        })
        .collect()
}

/// The QPs of `rows` by solver, summed over the runs (active set / interior
/// point / Clarabel), or – where no run counted them.
fn qp_solvers(rows: &[&RunResult]) -> String {
    let mut sums = [0u64; 3];
    let mut any = false;
    for r in rows {
        for kv in r.counts.split(';') {
            let Some((k, v)) = kv.split_once('=') else {
                continue;
            };
            let at = match k {
                "qp_active_set" => 0,
                "qp_interior" => 1,
                "qp_clarabel" => 2,
                _ => continue,
            };
            if let Ok(n) = v.parse::<u64>() {
                sums[at] += n;
                any = true;
            }
        }
    }
    if any {
        format!("{} / {} / {}", sums[0], sums[1], sums[2])
    } else {
        "–".into()
    }
}

fn write_reports(dir: &Path, results: &[RunResult], tolerance: f64) -> Result<()> {
    let fmt = |v: Option<f64>, unit: &str| v.map_or("–".to_string(), |x| format!("{x:.3}{unit}"));
    let fmt_e = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.1e}"));
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| planner | simulator | problem | runs | success | median time | p90 time | worst time | median plan duration | median goal error | median largest gap | median simulations | median SQP iterations per local search | QPs by solver: active set / interior point / Clarabel |"
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for ((planner, simulator, problem), rows) in groups(results) {
        let ok: Vec<&&RunResult> = rows.iter().filter(|r| r.success).collect();
        let times = sorted(ok.iter().filter_map(|r| r.solved_secs).collect());
        let durations = sorted(ok.iter().filter_map(|r| r.plan_duration_secs).collect());
        let goals = sorted(rows.iter().filter_map(|r| r.goal_error).collect());
        let gaps = sorted(rows.iter().filter_map(|r| r.max_gap).collect());
        let sims = sorted(rows.iter().map(|r| r.simulations as f64).collect());
        let iterations = sorted(
            rows.iter()
                .flat_map(|r| r.sqp_iterations.iter().map(|&n| n as f64))
                .collect(),
        );
        let _ = writeln!(
            md,
            "| {planner} | {simulator} | {problem} | {} | {:.0}% | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            rows.len(),
            100.0 * ok.len() as f64 / rows.len() as f64,
            fmt(quantile(&times, 0.5), " s"),
            fmt(quantile(&times, 0.9), " s"),
            fmt(times.last().copied(), " s"),
            fmt(quantile(&durations, 0.5), " s"),
            fmt_e(quantile(&goals, 0.5)),
            fmt_e(quantile(&gaps, 0.5)),
            quantile(&sims, 0.5).map_or("–".into(), |x| format!("{x:.0}")),
            quantile(&iterations, 0.5).map_or("–".into(), |x| format!("{x:.0}")),
            qp_solvers(&rows),
        );
    }
    let _ = writeln!(
        md,
        "\nSuccess: the planner reported its goal reached (planners with an exact goal: every gap, the goal's included, within {tolerance:e}; planners with a goal region: the region reached, and the goal error column says how close), and re-simulation of every segment with the adaptive rk45 simulator found the start and every joint within {tolerance:e} and no sample touching an obstacle, leaving the bounds or beyond a limit of the problem's `[limits]`, the continuous-time certificate proving the same between the samples. Times are to the first such plan, over successful runs; the goal error and largest gap are max norms over the 12 state variables; the SQP iterations are over every local search of every run (planners without one: –); the QPs are every SQP iteration's, summed over the runs, by the solver that solved them (the structured active set, the structured interior point where that does not settle, Clarabel where both fail)."
    );
    // Where the time goes, for planners that report it.
    let mut breakdown: BTreeMap<String, BTreeMap<String, Vec<f64>>> = BTreeMap::new();
    for r in results.iter().filter(|r| !r.timings.is_empty()) {
        for kv in r.timings.split(';') {
            if let Some((k, v)) = kv.split_once('=')
                && let Ok(x) = v.parse::<f64>()
            {
                breakdown
                    .entry(r.planner.clone())
                    .or_default()
                    .entry(k.to_string())
                    .or_default()
                    .push(x);
            }
        }
    }
    if !breakdown.is_empty() {
        let _ = writeln!(md, "\nWhere the time goes (median over runs, s):\n");
        for (planner, parts) in breakdown {
            let cells: Vec<String> = parts
                .into_iter()
                .map(|(k, v)| format!("{k} {:.4}", quantile(&sorted(v), 0.5).unwrap_or(0.0)))
                .collect();
            let _ = writeln!(md, "- {planner}: {}", cells.join(", "));
        }
    }
    let path = dir.join("summary.md");
    std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;
    plot::write_plots(dir, results)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::math::Vec3;

    /// Samples every 0.1 s with these speeds along x, m/s.
    fn samples(speeds: &[f64]) -> Vec<PlanSample> {
        speeds
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let mut state = State::at_rest(Vec3::zeros());
                state.vel_in_body = Vec3::new(v, 0.0, 0.0);
                PlanSample {
                    time_secs: i as f64 * 0.1,
                    segment: 0,
                    state,
                    actuators: quadplan_core::Actuators::uniform(1.0),
                }
            })
            .collect()
    }

    #[test]
    fn waiting_is_the_time_between_samples_both_slower_than_the_threshold() {
        assert_eq!(waiting_secs(&[]), 0.0);
        assert_eq!(waiting_secs(&samples(&[0.0])), 0.0);
        // Slow from 0 to 0.2 s, moving, slow again from 0.4 to 0.6 s.
        let w = waiting_secs(&samples(&[0.0, 0.01, 0.04, 1.0, 0.02, 0.0, 0.0, 0.5]));
        assert!((w - 0.4).abs() < 1e-12, "{w}");
        assert_eq!(waiting_secs(&samples(&[0.3; 6])), 0.0);
        let w = waiting_secs(&samples(&[WAITING_SPEED; 3]));
        assert_eq!(w, 0.0, "at the threshold it moves");
    }
}
