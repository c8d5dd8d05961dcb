//! Bench rows as OMPL benchmark logs ([`crate::ompl_log`]): one log per
//! problem, one planner entry per planner and simulator, one run line per
//! row, with the run properties [`RUN_PROPERTIES`].

use crate::ompl_log::{
    Log, PlannerData, Progress, STATUS_ABORT, STATUS_APPROXIMATE, STATUS_CRASH, STATUS_EXACT,
    STATUS_TIMEOUT, STATUS_VALUES,
};
use crate::results::RunResult;
use std::collections::BTreeMap;

/// What a bench knows beyond its rows, for its logs.
pub struct BenchInfo {
    /// quadplan's version.
    pub version: String,
    /// Host name.
    pub host: String,
    /// When the bench started, ISO 8601.
    pub date: String,
    /// The CPU block.
    pub cpuinfo: String,
    /// Seconds per run.
    pub time_limit: f64,
    /// Gap tolerance of success.
    pub tolerance: f64,
    /// Setup block per problem.
    pub setup: BTreeMap<String, String>,
    /// Common properties per (planner, simulator): parameter values and the
    /// simulator, sorted by name.
    pub common: BTreeMap<(String, String), Vec<(String, String)>>,
}

/// The OMPL status of a bench row: 6 (exact solution) for a plan the
/// planner reported solved whose re-simulated end is within `tolerance` of
/// the goal state; 5 (approximate) for any other plan (a goal region
/// reached, or the closest candidate); without a plan 7 (crash) for a
/// panicked or hung run, 8 (abort) for a cancelled run or one the planner
/// refused, else 4 (timeout).
pub fn status_of(r: &RunResult, tolerance: f64) -> usize {
    if r.plan_duration_secs.is_some() {
        if r.status == "Solved" && r.goal_error.is_some_and(|g| g <= tolerance) {
            STATUS_EXACT
        } else {
            STATUS_APPROXIMATE
        }
    } else if r.status == "panicked" || r.status == "hung" {
        STATUS_CRASH
    } else if r.status == "Cancelled" || r.status.starts_with("error") {
        STATUS_ABORT
    } else {
        STATUS_TIMEOUT
    }
}

/// The run properties quadplan writes, sorted as OMPL sorts them.
pub const RUN_PROPERTIES: [&str; 13] = [
    "approximate solution BOOLEAN",
    "correct solution BOOLEAN",
    "goal error REAL",
    "graph states INTEGER",
    "largest gap REAL",
    "memory REAL",
    "seed INTEGER",
    "solution length REAL",
    "solved BOOLEAN",
    "status ENUM",
    "time REAL",
    "touching samples INTEGER",
    "time to first plan REAL",
];

fn real(x: Option<f64>) -> Option<String> {
    x.filter(|v| v.is_finite()).map(|v| v.to_string())
}

fn boolean(b: bool) -> Option<String> {
    Some(if b { "1" } else { "0" }.to_string())
}

fn run_row(r: &RunResult, tolerance: f64) -> Vec<Option<String>> {
    let status = status_of(r, tolerance);
    let has_plan = r.plan_duration_secs.is_some();
    let mut props: Vec<&str> = RUN_PROPERTIES.to_vec();
    props.sort_unstable();
    props
        .iter()
        .map(|p| match *p {
            "approximate solution BOOLEAN" => has_plan
                .then(|| boolean(status == STATUS_APPROXIMATE))
                .flatten(),
            "correct solution BOOLEAN" => match (r.touching_samples, r.max_gap) {
                (Some(t), Some(g)) => boolean(t == 0 && g <= tolerance),
                _ => None,
            },
            "goal error REAL" => real(r.goal_error),
            "graph states INTEGER" => Some(r.simulations.to_string()),
            "largest gap REAL" => real(r.max_gap),
            "memory REAL" => real(r.peak_memory_mib),
            "seed INTEGER" => Some(r.seed.to_string()),
            "solution length REAL" => real(r.plan_duration_secs),
            "solved BOOLEAN" => boolean(r.success),
            "status ENUM" => Some(status.to_string()),
            "time REAL" => real(Some(r.wall_secs)),
            "time to first plan REAL" => real(r.first_plan_secs),
            "touching samples INTEGER" => r.touching_samples.map(|t| t.to_string()),
            other => unreachable!("property {other} has no value rule"),
        })
        .collect()
}

/// The best cost over time of planners that improve their plans (OMPL's
/// progress properties, which Planner Arena draws as the cost-over-time
/// curve): per run, a `best cost`, `time` sample at its first exact plan
/// and at each improvement; `None` when no run improved.
fn best_cost_progress(runs: &[&&RunResult]) -> Option<Progress> {
    if runs.iter().all(|r| r.best_cost.len() < 2) {
        return None;
    }
    Some(Progress {
        properties: vec!["best cost REAL".into(), "time REAL".into()],
        runs: runs
            .iter()
            .map(|r| {
                r.best_cost
                    .iter()
                    .map(|(t, c)| vec![Some(c.to_string()), Some(t.to_string())])
                    .collect()
            })
            .collect(),
    })
}

/// The experiment name of a problem: OMPL's script keeps only the last
/// word of the line, so whitespace becomes `_`.
pub fn experiment_name(problem: &str) -> String {
    problem
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect()
}

/// One log per problem, in the order problems first appear in `results`.
pub fn logs_from_results(results: &[RunResult], info: &BenchInfo) -> Vec<(String, Log)> {
    let mut problems: Vec<&str> = Vec::new();
    for r in results {
        if !problems.contains(&r.problem.as_str()) {
            problems.push(&r.problem);
        }
    }
    let mut props: Vec<String> = RUN_PROPERTIES.iter().map(|s| s.to_string()).collect();
    props.sort_unstable();
    problems
        .into_iter()
        .map(|problem| {
            let rows: Vec<&RunResult> = results.iter().filter(|r| r.problem == problem).collect();
            let mut planners: Vec<PlannerData> = Vec::new();
            let mut keys: Vec<(String, String)> = Vec::new();
            for r in &rows {
                let key = (r.planner.clone(), r.simulator.clone());
                if !keys.contains(&key) {
                    keys.push(key);
                }
            }
            for (planner, simulator) in &keys {
                let mine: Vec<&&RunResult> = rows
                    .iter()
                    .filter(|r| &r.planner == planner && &r.simulator == simulator)
                    .collect();
                let runs = mine.iter().map(|r| run_row(r, info.tolerance)).collect();
                planners.push(PlannerData {
                    name: crate::plot::with_simulator(planner, simulator),
                    common: info
                        .common
                        .get(&(planner.clone(), simulator.clone()))
                        .cloned()
                        .unwrap_or_default(),
                    properties: props.clone(),
                    runs,
                    progress: best_cost_progress(&mine),
                });
            }
            let log = Log {
                version: Some(("quadplan".into(), info.version.clone())),
                experiment: experiment_name(problem),
                experiment_properties: vec![("tolerance REAL".into(), info.tolerance.to_string())],
                host: info.host.clone(),
                date: info.date.clone(),
                setup: info.setup.get(problem).cloned().unwrap_or_default(),
                cpuinfo: Some(info.cpuinfo.clone()),
                seed: 0,
                time_limit: info.time_limit,
                memory_limit: 0.0,
                runs_per_planner: planners.iter().map(|p| p.runs.len() as u64).max(),
                total_time: rows.iter().map(|r| r.wall_secs).sum(),
                enums: vec![(
                    "status".into(),
                    STATUS_VALUES.iter().map(|s| s.to_string()).collect(),
                )],
                planners,
            };
            (problem.to_string(), log)
        })
        .collect()
}

/// This machine's host name, without whitespace; `UNKNOWN` as OMPL writes
/// when there is none.
pub fn host_name() -> String {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "UNKNOWN".into());
    experiment_name(&name)
}

/// The CPU block: model name and logical processors, from `/proc/cpuinfo`.
pub fn cpu_info() -> String {
    let text = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = text
        .lines()
        .find_map(|l| l.strip_prefix("model name").and_then(|r| r.split_once(':')))
        .map_or("unknown", |(_, m)| m.trim())
        .to_string();
    let count = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("model name: {model}\nlogical processors: {count}\n")
}

/// `t` (seconds since 1970, UTC) as ISO 8601 extended with microseconds,
/// the form OMPL writes (`2024-05-01T12:30:00.250000`).
pub fn iso_date(t: std::time::SystemTime) -> String {
    let d = t.duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs() as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{:06}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60,
        d.subsec_micros()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, UNIX_EPOCH};

    #[test]
    fn iso_dates_match_known_instants() {
        assert_eq!(iso_date(UNIX_EPOCH), "1970-01-01T00:00:00.000000");
        let t = UNIX_EPOCH + Duration::from_micros(1_709_210_096_250_000);
        assert_eq!(iso_date(t), "2024-02-29T12:34:56.250000");
        let t = UNIX_EPOCH + Duration::from_secs(4_102_444_799);
        assert_eq!(iso_date(t), "2099-12-31T23:59:59.000000");
    }

    fn row(planner: &str, seed: u64, status: &str, plan: bool, goal: f64) -> RunResult {
        RunResult {
            planner: planner.into(),
            simulator: "rk45".into(),
            problem: "wall".into(),
            seed,
            status: status.into(),
            success: plan && status == "Solved",
            wall_secs: 0.5,
            first_plan_secs: plan.then_some(0.2),
            solved_secs: plan.then_some(0.4),
            plan_duration_secs: plan.then_some(3.5),
            goal_error: plan.then_some(goal),
            max_gap: plan.then_some(1e-9),
            touching_samples: plan.then_some(0),
            simulations: 1234,
            peak_memory_mib: Some(50.0),
            timings: String::new(),
            sqp_iterations: Vec::new(),
            best_cost: Vec::new(),
            counts: String::new(),
            waiting_secs: None,
        }
    }

    #[test]
    fn statuses_follow_ompl_planner_status() {
        let tol = 1e-6;
        assert_eq!(
            status_of(&row("a", 0, "Solved", true, 1e-9), tol),
            STATUS_EXACT
        );
        // A goal region reached: solved, but not at the goal state.
        assert_eq!(
            status_of(&row("a", 0, "Solved", true, 0.2), tol),
            STATUS_APPROXIMATE
        );
        assert_eq!(
            status_of(&row("a", 0, "TimeLimit", true, 1e-9), tol),
            STATUS_APPROXIMATE
        );
        assert_eq!(
            status_of(&row("a", 0, "TimeLimit", false, 0.0), tol),
            STATUS_TIMEOUT
        );
        assert_eq!(
            status_of(&row("a", 0, "NotFound", false, 0.0), tol),
            STATUS_TIMEOUT
        );
        assert_eq!(
            status_of(&row("a", 0, "panicked", false, 0.0), tol),
            STATUS_CRASH
        );
        assert_eq!(
            status_of(&row("a", 0, "hung", false, 0.0), tol),
            STATUS_CRASH
        );
        assert_eq!(
            status_of(&row("a", 0, "Cancelled", false, 0.0), tol),
            STATUS_ABORT
        );
        assert_eq!(
            status_of(&row("a", 0, "error: invalid problem: x", false, 0.0), tol),
            STATUS_ABORT
        );
    }

    fn info() -> BenchInfo {
        BenchInfo {
            version: "0.1.0".into(),
            host: "h".into(),
            date: "2026-01-01T00:00:00.000000".into(),
            cpuinfo: "model name: x\n".into(),
            time_limit: 5.0,
            tolerance: 1e-6,
            setup: BTreeMap::from([("wall".into(), "problem: wall\n".into())]),
            common: BTreeMap::from([(
                ("a".into(), "rk45".into()),
                vec![("simulator".into(), "rk45".into())],
            )]),
        }
    }

    #[test]
    fn bench_rows_become_a_log_that_parses_back() {
        let rows = [
            row("a", 0, "Solved", true, 1e-9),
            row("a", 1, "TimeLimit", false, 0.0),
        ];
        let logs = logs_from_results(&rows, &info());
        assert_eq!(logs.len(), 1);
        let (problem, log) = &logs[0];
        assert_eq!(problem, "wall");
        let text = log.to_text();
        let back = Log::parse(&text, "wall.log").unwrap();
        assert_eq!(&back, log);
        let p = &back.planners[0];
        assert_eq!(p.name, "a");
        assert_eq!(p.value(0, "status ENUM"), Some("6"));
        assert_eq!(p.value(0, "solved BOOLEAN"), Some("1"));
        assert_eq!(p.value(0, "solution length REAL"), Some("3.5"));
        assert_eq!(p.value(0, "graph states INTEGER"), Some("1234"));
        assert_eq!(p.value(1, "status ENUM"), Some("4"));
        assert_eq!(p.value(1, "solved BOOLEAN"), Some("0"));
        assert_eq!(p.value(1, "solution length REAL"), None);
        assert_eq!(p.value(1, "goal error REAL"), None);
        // OMPL sorts the properties; the script relies on nothing else.
        let mut sorted = p.properties.clone();
        sorted.sort();
        assert_eq!(p.properties, sorted);
    }

    #[test]
    fn shard_logs_merge_into_one_with_runs_by_seed() {
        let a = logs_from_results(&[row("a", 1, "Solved", true, 1e-9)], &info());
        let b = logs_from_results(
            &[
                row("a", 0, "Solved", true, 1e-9),
                row("a", 2, "Solved", true, 1e-9),
            ],
            &info(),
        );
        let merged =
            Log::merge(&[("A".into(), a[0].1.clone()), ("B".into(), b[0].1.clone())]).unwrap();
        assert_eq!(merged.planners.len(), 1);
        let p = &merged.planners[0];
        let seeds: Vec<_> = (0..3).map(|i| p.value(i, "seed INTEGER")).collect();
        assert_eq!(seeds, [Some("0"), Some("1"), Some("2")]);
        assert_eq!(merged.total_time, 1.5);
        assert_eq!(merged.runs_per_planner, Some(3));
        assert_eq!(merged.host, "h");

        let mut other = info();
        other.time_limit = 9.0;
        let c = logs_from_results(&[row("a", 3, "Solved", true, 1e-9)], &other);
        let err =
            Log::merge(&[("A".into(), a[0].1.clone()), ("C".into(), c[0].1.clone())]).unwrap_err();
        assert!(
            err.contains("C: time limit 9.0 differs from 5.0 in A"),
            "{err}"
        );
    }
}
