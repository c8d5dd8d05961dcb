//! `quadplan-cli bench overshoot`: how late planner runs return after their
//! time limit (the [`Termination`] promise).
//!
//! Every planner × problem × limit × seed runs once, one at a time; the
//! lateness of a run is its wall time less its limit (0 when it returned
//! earlier, solved). The table gives, per planner and limit, the runs that
//! used their whole limit and the 50th, 90th and 99th percentiles and the
//! largest lateness among them.

use crate::bad_input::bad;
use anyhow::{Context, Result};
use quadplan_core::{
    CancelToken, ParamValues, Planner, Problem, Registry, Simulator, Termination, load_problem,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// What `bench overshoot` was asked.
pub struct OvershootOptions {
    /// Problem files.
    pub problems: Vec<PathBuf>,
    /// Planners (empty: every built-in).
    pub planners: Vec<String>,
    /// Time limits, s.
    pub limits: Vec<f64>,
    /// Seeds 0..N.
    pub seeds: u64,
    /// Threads per run, for planners that have the parameter.
    pub threads: u64,
    /// Lateness allowed, s (the verdict's threshold for the 99th percentile).
    pub allowed: f64,
    /// Write the table (Markdown) here too.
    pub out: Option<PathBuf>,
}

/// The `q`-quantile of sorted `v` (nearest rank).
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// Runs the bench; exit 0 when every planner's 99th percentile lateness is
/// within `allowed`, 1 otherwise.
pub fn run(registry: &Registry, o: &OvershootOptions) -> Result<ExitCode> {
    let (problems, planners) = validate(registry, o)?;
    let sim = registry
        .simulator("rk45", &ParamValues::default())
        .map_err(|_| bad("the rk45 simulator is missing"))?;
    let mut table = String::from(
        "| planner | limit (s) | runs | used the whole limit | p50 late (ms) | p90 late (ms) | p99 late (ms) | max late (ms) | latest run |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut all_ok = true;
    for name in &planners {
        let planner = registry.planner(name).expect("checked above");
        for &limit in &o.limits {
            let Lateness { late, runs, worst } =
                lateness(planner.as_ref(), sim.as_ref(), &problems, limit, o)?;
            let ms = |q: f64| quantile(&late, q) * 1e3;
            let p99 = quantile(&late, 0.99);
            if !late.is_empty() && p99 > o.allowed {
                all_ok = false;
            }
            writeln!(
                table,
                "| {name} | {limit} | {runs} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {} |",
                late.len(),
                ms(0.5),
                ms(0.9),
                ms(0.99),
                late.last().map_or(f64::NAN, |v| v * 1e3),
                worst.1
            )
            .expect("writing to a String");
            eprintln!(
                "{name} limit {limit} s: {} of {runs} runs used it, p99 late {:.1} ms",
                late.len(),
                ms(0.99)
            );
        }
    }
    print!("{table}");
    if let Some(path) = &o.out {
        std::fs::write(path, &table).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(if all_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The problems (named by file stem) and the planners to run.
type Inputs = (Vec<(String, Problem)>, Vec<String>);

/// The [`Inputs`] (every registered planner when none is named), after
/// checking the options: every error at once.
fn validate(registry: &Registry, o: &OvershootOptions) -> Result<Inputs> {
    let mut errors = Vec::new();
    let mut problems: Vec<(String, Problem)> = Vec::new();
    for path in &o.problems {
        match load_problem(path) {
            Ok(p) => problems.push((stem(path), p)),
            Err(e) => errors.push(e.to_string()),
        }
    }
    let planners: Vec<String> = if o.planners.is_empty() {
        registry
            .planners()
            .iter()
            .map(|p| p.name().to_string())
            .collect()
    } else {
        o.planners.clone()
    };
    for name in &planners {
        if registry.planner(name).is_none() {
            errors.push(format!("--planners: unknown planner {name:?}"));
        }
    }
    if o.limits.is_empty() || o.limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        errors.push(format!(
            "--limits {:?}: give positive numbers of seconds",
            o.limits
        ));
    }
    if problems.is_empty() && errors.is_empty() {
        errors.push("bench overshoot: give at least one problem file".into());
    }
    if !errors.is_empty() {
        return Err(bad(errors.join("\n")));
    }
    Ok((problems, planners))
}

/// How late one planner ran at one time limit over every problem and seed.
struct Lateness {
    /// Seconds past the limit of each run that used the whole limit (or
    /// ended unsolved), sorted.
    late: Vec<f64>,
    /// Runs in all.
    runs: usize,
    /// The latest of them and which run it was.
    worst: (f64, String),
}

/// Runs `planner` with `limit` on every problem and seed.
fn lateness(
    planner: &dyn Planner,
    sim: &dyn Simulator,
    problems: &[(String, Problem)],
    limit: f64,
    o: &OvershootOptions,
) -> Result<Lateness> {
    let name = planner.name();
    let has = |n: &str| planner.parameters().iter().any(|d| d.name == n);
    let mut late = Vec::new();
    let mut runs = 0;
    let mut worst = (0.0, String::new());
    for (problem_name, problem) in problems {
        for seed in 0..o.seeds {
            let mut values = ParamValues::default();
            if has("seed") {
                values.set("seed", seed as f64);
            }
            if has("threads") {
                values.set("threads", o.threads as f64);
            }
            let t = Instant::now();
            let stop = Termination::with_time_limit(CancelToken::new(), limit);
            let outcome = planner.solve(problem, sim, &values, &stop, &mut |_| {});
            let wall = t.elapsed().as_secs_f64();
            runs += 1;
            match outcome {
                Ok(out) if !out.status.is_solved() || wall >= limit => {
                    let l = (wall - limit).max(0.0);
                    if l >= worst.0 {
                        worst = (l, format!("{problem_name} seed {seed}"));
                    }
                    late.push(l);
                }
                Ok(_) => {}
                Err(e) => {
                    return Err(bad(format!("{name} on {problem_name}: {e}")));
                }
            }
        }
    }
    late.sort_by(f64::total_cmp);
    Ok(Lateness { late, runs, worst })
}

fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn quantiles_take_the_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.5), 50.0);
        assert_eq!(quantile(&v, 0.99), 99.0);
        assert_eq!(quantile(&v, 1.0), 100.0);
        assert_eq!(quantile(&[3.0], 0.99), 3.0);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
