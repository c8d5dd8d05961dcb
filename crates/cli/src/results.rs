//! `results.csv`, the bench's table of runs: one [`RunResult`] per
//! (planner, simulator, problem, seed), written by `bench` and read back by
//! `bench merge`. The bench, its plots and its OMPL logs all read this
//! table; it imports none of them.

use crate::bad_input::bad;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// One row of `results.csv`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunResult {
    pub planner: String,
    pub simulator: String,
    pub problem: String,
    pub seed: u64,
    /// The planner's status, or `panicked` / `hung` / `error: ...`.
    pub status: String,
    /// The planner reached its goal (the exact goal state, or its goal region),
    /// and the certified check found no collision and joints within tolerance.
    pub success: bool,
    pub wall_secs: f64,
    /// Time to the first plan the planner returned (not a raw candidate), s.
    pub first_plan_secs: Option<f64>,
    /// Time to the first plan within tolerance, s.
    pub solved_secs: Option<f64>,
    pub plan_duration_secs: Option<f64>,
    /// Max-norm distance of the plan's end from the goal state.
    pub goal_error: Option<f64>,
    /// Largest gap at the start and the joints.
    pub max_gap: Option<f64>,
    /// Sampled states touching an obstacle or outside the bounds.
    pub touching_samples: Option<usize>,
    /// Simulator calls (segments simulated, with or without sensitivities).
    pub simulations: u64,
    /// Peak resident memory of the bench process after the run, MiB.
    pub peak_memory_mib: Option<f64>,
    /// Where the time went, as `name=secs;...` where the planner reports it.
    pub timings: String,
    /// SQP iterations of each local search of the run, in order.
    pub sqp_iterations: Vec<usize>,
    /// The best exact plan's flight over the run: `(elapsed s, flight s)`
    /// at the first exact plan and at each `improved` step.
    pub best_cost: Vec<(f64, f64)>,
    /// What the planner counted, as `name=n;...` where it reports it
    /// (global-local and rrt+sqp: QPs by solver, `qp_active_set`,
    /// `qp_elastic`, `qp_interior`, `qp_clarabel`).
    pub counts: String,
    /// The plan's waiting time: how long, before its arrival at the end, the
    /// centre moves slower than [`WAITING_SPEED`] (the sample intervals of
    /// `check_plan` at both of whose ends it does), s; `None` without a
    /// plan, and in files from before this column.
    pub waiting_secs: Option<f64>,
}

/// Below this speed, m/s, the centre counts as waiting.
pub const WAITING_SPEED: f64 = 0.05;

/// Writes `DIR/results.csv`, one row per run.
pub fn write_results(dir: &Path, results: &[RunResult]) -> Result<()> {
    let path = dir.join("results.csv");
    let mut csv = String::from(
        "planner,simulator,problem,seed,status,success,wall_secs,first_plan_secs,solved_secs,plan_duration_secs,goal_error,max_gap,touching_samples,simulations,peak_memory_mib,timings,sqp_iterations,best_cost,counts,waiting_secs\n",
    );
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for r in results {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.planner,
            r.simulator,
            r.problem,
            r.seed,
            r.status.replace(',', ";"),
            r.success,
            r.wall_secs,
            opt(r.first_plan_secs),
            opt(r.solved_secs),
            opt(r.plan_duration_secs),
            opt(r.goal_error),
            opt(r.max_gap),
            r.touching_samples.map_or(String::new(), |x| x.to_string()),
            r.simulations,
            opt(r.peak_memory_mib),
            r.timings,
            r.sqp_iterations
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(";"),
            r.best_cost
                .iter()
                .map(|(t, c)| format!("{t}:{c}"))
                .collect::<Vec<_>>()
                .join(";"),
            r.counts,
            opt(r.waiting_secs)
        );
    }
    std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))
}

/// Reads a `results.csv` written by [`write_results`] (or by a bench from
/// before the `sqp_iterations`, `best_cost`, `counts` and `waiting_secs`
/// columns, which read as none).
pub fn read_results(path: &Path) -> Result<Vec<RunResult>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad(format!("{}: cannot read: {e}", path.display())))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let err = || {
            bad(format!(
                "{}:{}: malformed results row",
                path.display(),
                i + 1
            ))
        };
        if !(16..=20).contains(&f.len()) {
            return Err(err());
        }
        let of = |s: &str| {
            if s.is_empty() {
                Ok(None)
            } else {
                s.parse::<f64>().map(Some)
            }
        };
        out.push(RunResult {
            planner: f[0].into(),
            simulator: f[1].into(),
            problem: f[2].into(),
            seed: f[3].parse().map_err(|_| err())?,
            status: f[4].into(),
            success: f[5].parse().map_err(|_| err())?,
            wall_secs: f[6].parse().map_err(|_| err())?,
            first_plan_secs: of(f[7]).map_err(|_| err())?,
            solved_secs: of(f[8]).map_err(|_| err())?,
            plan_duration_secs: of(f[9]).map_err(|_| err())?,
            goal_error: of(f[10]).map_err(|_| err())?,
            max_gap: of(f[11]).map_err(|_| err())?,
            touching_samples: if f[12].is_empty() {
                None
            } else {
                Some(f[12].parse().map_err(|_| err())?)
            },
            simulations: f[13].parse().map_err(|_| err())?,
            peak_memory_mib: of(f[14]).map_err(|_| err())?,
            timings: f[15].into(),
            sqp_iterations: match f.get(16) {
                None | Some(&"") => Vec::new(),
                Some(list) => list
                    .split(';')
                    .map(|n| n.parse().map_err(|_| err()))
                    .collect::<Result<_>>()?,
            },
            best_cost: match f.get(17) {
                None | Some(&"") => Vec::new(),
                Some(list) => list
                    .split(';')
                    .map(|pair| {
                        let (t, c) = pair.split_once(':').ok_or_else(err)?;
                        Ok((t.parse().map_err(|_| err())?, c.parse().map_err(|_| err())?))
                    })
                    .collect::<Result<_>>()?,
            },
            counts: f.get(18).map_or_else(String::new, |s| s.to_string()),
            waiting_secs: match f.get(19) {
                None => None,
                Some(s) => of(s).map_err(|_| err())?,
            },
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(waiting: Option<f64>) -> RunResult {
        RunResult {
            planner: "rrt".into(),
            simulator: "rk45".into(),
            problem: "door-0".into(),
            seed: 3,
            status: "GoalRegion".into(),
            success: true,
            wall_secs: 1.5,
            first_plan_secs: Some(1.25),
            solved_secs: Some(1.25),
            plan_duration_secs: Some(6.5),
            goal_error: Some(0.5),
            max_gap: Some(0.0),
            touching_samples: Some(0),
            simulations: 99,
            peak_memory_mib: None,
            timings: "total=1.5".into(),
            sqp_iterations: Vec::new(),
            best_cost: Vec::new(),
            counts: String::new(),
            waiting_secs: waiting,
        }
    }

    #[test]
    fn the_waiting_column_reads_back_and_is_absent_from_older_files() {
        let dir = std::env::temp_dir().join(format!("quadplan-results-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rows = vec![row(Some(2.25)), row(None)];
        write_results(&dir, &rows).unwrap();
        let path = dir.join("results.csv");
        assert_eq!(read_results(&path).unwrap(), rows);
        // A file from before the column: its rows end at `counts`.
        let text = std::fs::read_to_string(&path).unwrap();
        let old: String = text
            .lines()
            .map(|l| format!("{}\n", &l[..l.rfind(',').unwrap()]))
            .collect();
        std::fs::write(&path, old).unwrap();
        let read = read_results(&path).unwrap();
        assert_eq!(read[0].waiting_secs, None);
        assert_eq!(read[0].counts, "");
        assert_eq!(read[0].first_plan_secs, Some(1.25));
        // A malformed figure is bad input, not a panic.
        std::fs::write(&path, text.replace("2.25", "soon")).unwrap();
        assert!(read_results(&path).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
