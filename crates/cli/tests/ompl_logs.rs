//! `bench` writes `DIR/ompl/PROBLEM.log` in OMPL's benchmark log format:
//! read back by a strict parser of that format, compared value by value
//! with `results.csv`, and, where OMPL's own `ompl_benchmark_statistics.py`
//! is at hand, turned into the SQLite database Planner Arena reads.

#[allow(dead_code)]
#[path = "../src/ompl_log.rs"]
mod ompl_log;

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Names OMPL's script (`ompl_benchmark_statistics.py`, e.g. from Debian's
/// `ompl-demos`); when set, the script must run and its database must hold
/// every run. `.ci/run` sets it.
const SCRIPT_VARIABLE: &str = "QUADPLAN_OMPL_STATISTICS";

/// When `1`, a missing script fails the test instead of skipping it.
/// `.ci/run` sets it, so CI cannot pass without running OMPL's script.
const REQUIRE_VARIABLE: &str = "QUADPLAN_REQUIRE_OMPL_SCRIPT";

fn asset(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/problems")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small bench of two planners on two problems into a fresh directory.
fn bench(name: &str) -> PathBuf {
    bench_with(
        name,
        &[
            &asset("clear.toml"),
            &asset("wall.toml"),
            "--planners",
            "global-local,rrt",
            "--seeds",
            "2",
            "--time-limit",
            "0.5",
            "--threads",
            "1",
        ],
    )
}

/// `bench ARGS --quiet --out DIR` into a fresh directory `DIR` named
/// `name`, which must exit 0.
fn bench_with(name: &str, args: &[&str]) -> PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("quadplan-ompl-test-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    let o = Command::new(env!("CARGO_BIN_EXE_quadplan-cli"))
        .arg("bench")
        .args(args)
        .args(["--quiet", "--out", dir.to_str().unwrap()])
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    dir
}

/// `results.csv` as one map of column to value per row.
fn results(dir: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn none_if_empty(s: &str) -> Option<&str> {
    (!s.is_empty()).then_some(s)
}

#[test]
fn every_bench_run_is_a_run_line_of_its_problems_ompl_log() {
    let dir = bench("values");
    let rows = results(&dir);
    assert_eq!(rows.len(), 8);
    for problem in ["clear", "wall"] {
        let path = dir.join(format!("ompl/{problem}.log"));
        let text = std::fs::read_to_string(&path).unwrap();
        let log = ompl_log::Log::parse(&text, &path.display().to_string())
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(log.experiment, problem);
        assert_eq!(log.version.as_ref().map(|v| v.0.as_str()), Some("quadplan"));
        assert_eq!(log.time_limit, 0.5);
        assert_eq!(log.runs_per_planner, Some(2));
        assert_eq!(log.enums.len(), 1);
        assert_eq!(log.enums[0].0, "status");
        assert_eq!(log.enums[0].1, ompl_log::STATUS_VALUES);
        let names: Vec<&str> = log.planners.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["global-local", "rrt"]);
        for p in &log.planners {
            for property in [
                "time REAL",
                "status ENUM",
                "solved BOOLEAN",
                "solution length REAL",
                "graph states INTEGER",
                "goal error REAL",
                "largest gap REAL",
            ] {
                assert!(p.properties.iter().any(|q| q == property), "{property}");
            }
            assert!(
                p.common
                    .iter()
                    .any(|(k, v)| k == "simulator" && v == "rk45"),
                "{:?}",
                p.common
            );
            assert!(p.common.iter().all(|(k, _)| k != "seed"));
            let mine: Vec<&BTreeMap<String, String>> = rows
                .iter()
                .filter(|r| r["problem"] == problem && r["planner"] == p.name)
                .collect();
            assert_eq!(p.runs.len(), mine.len());
            for (i, r) in mine.iter().enumerate() {
                let v = |prop: &str| p.value(i, prop);
                assert_eq!(v("seed INTEGER"), Some(r["seed"].as_str()));
                assert_eq!(v("time REAL"), Some(r["wall_secs"].as_str()));
                assert_eq!(v("graph states INTEGER"), Some(r["simulations"].as_str()));
                assert_eq!(
                    v("solution length REAL"),
                    none_if_empty(&r["plan_duration_secs"])
                );
                assert_eq!(v("goal error REAL"), none_if_empty(&r["goal_error"]));
                assert_eq!(v("largest gap REAL"), none_if_empty(&r["max_gap"]));
                let success = r["success"] == "true";
                assert_eq!(v("solved BOOLEAN"), Some(if success { "1" } else { "0" }));
                let status: usize = v("status ENUM").unwrap().parse().unwrap();
                if p.name == "global-local" && success {
                    // At the goal state within 1e-6: OMPL's exact solution.
                    assert_eq!(status, ompl_log::STATUS_EXACT);
                }
                if p.name == "rrt" {
                    // A goal region at best: approximate, or timeout.
                    assert!(
                        [ompl_log::STATUS_APPROXIMATE, ompl_log::STATUS_TIMEOUT].contains(&status),
                        "{status}"
                    );
                }
                let has_plan = !r["plan_duration_secs"].is_empty();
                assert_eq!(status == ompl_log::STATUS_TIMEOUT, !has_plan);
            }
        }
    }
}

/// OMPL's script: [`SCRIPT_VARIABLE`], else `ompl_benchmark_statistics` on
/// the PATH; with python3.
fn ompl_script() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(SCRIPT_VARIABLE) {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("ompl_benchmark_statistics"))
        .find(|p| p.is_file())
}

fn python(args: &[&str]) -> Output {
    Command::new("python3")
        .args(args)
        .output()
        .expect("python3 runs")
}

#[test]
fn ompls_own_script_builds_the_planner_arena_database() {
    let Some(script) = ompl_script() else {
        assert!(
            std::env::var(REQUIRE_VARIABLE).as_deref() != Ok("1"),
            "{REQUIRE_VARIABLE}=1 but OMPL's ompl_benchmark_statistics.py was not found: set {SCRIPT_VARIABLE}=PATH"
        );
        // Straight to stderr: libtest captures only print!/eprint!.
        let _ = writeln!(
            std::io::stderr(),
            "quadplan-cli OMPL test: SKIPPING the run of OMPL's ompl_benchmark_statistics.py: not found; set {SCRIPT_VARIABLE}=PATH (Debian: the script is /usr/bin/ompl_benchmark_statistics in ompl-demos)"
        );
        return;
    };
    let dir = bench("arena");
    let db = dir.join("arena.db");
    let logs = [dir.join("ompl/clear.log"), dir.join("ompl/wall.log")];
    let o = python(&[
        script.to_str().unwrap(),
        logs[0].to_str().unwrap(),
        logs[1].to_str().unwrap(),
        "-d",
        db.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "{}: {}{}",
        script.display(),
        String::from_utf8_lossy(&o.stdout),
        stderr(&o)
    );
    let query = "import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
for t in ['experiments', 'plannerConfigs', 'runs', 'enums']:
    print(t, c.execute('SELECT COUNT(*) FROM ' + t).fetchone()[0])
print('named', c.execute(\"SELECT COUNT(*) FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id WHERE p.name IN ('global-local', 'rrt')\").fetchone()[0])
print('statuses', c.execute('SELECT COUNT(*) FROM runs WHERE status BETWEEN 4 AND 6').fetchone()[0])
print('solved', c.execute('SELECT COUNT(*) FROM runs WHERE solved IN (0, 1)').fetchone()[0])
print('exact', c.execute(\"SELECT COUNT(*) FROM enums WHERE name = 'status' AND value = 6 AND description = 'Exact solution'\").fetchone()[0])
";
    let o = python(&["-c", query, db.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    // Two problems (experiments), two planners, 2 x 2 x 2 runs, OMPL's nine
    // status values.
    for line in [
        "experiments 2",
        "plannerConfigs 2",
        "runs 8",
        "enums 9",
        "named 8",
        "statuses 8",
        "solved 8",
        "exact 1",
    ] {
        assert!(out.lines().any(|l| l == line), "{line} in\n{out}");
    }
}

/// An improving run's best flight over time is its planner's progress
/// block (`best cost REAL`, `time REAL`), the curve Planner Arena draws: a
/// sample at the first exact plan and at each improvement, the cost falling
/// and the time rising; where OMPL's script is at hand, its database holds
/// them in its progress table.
#[test]
fn an_improving_run_logs_its_best_cost_over_time_as_ompl_progress() {
    // The wall task's first plan (seed 0) is about 2.2 s long; the cost
    // threshold, not the clock, ends the run once improvement reaches 1.7 s.
    let dir = bench_with(
        "progress",
        &[
            &asset("wall.toml"),
            "--seeds",
            "1",
            "--time-limit",
            "120",
            "--param",
            "improve=true",
            "--param",
            "cost_threshold=1.7",
        ],
    );
    let rows = results(&dir);
    let pairs: Vec<(f64, f64)> = rows[0]["best_cost"]
        .split(';')
        .map(|p| {
            let (t, c) = p.split_once(':').unwrap();
            (t.parse().unwrap(), c.parse().unwrap())
        })
        .collect();
    assert!(
        pairs.len() >= 2,
        "the first plan and an improvement: {pairs:?}"
    );
    assert!(pairs.last().unwrap().1 <= 1.7, "{pairs:?}");
    let path = dir.join("ompl/wall.log");
    let text = std::fs::read_to_string(&path).unwrap();
    let log = ompl_log::Log::parse(&text, &path.display().to_string())
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    let progress = log.planners[0].progress.as_ref().expect("a progress block");
    assert_eq!(progress.properties, ["best cost REAL", "time REAL"]);
    let samples = &progress.runs[0];
    assert_eq!(samples.len(), pairs.len());
    for (w, (t, c)) in samples.windows(2).zip(pairs.iter().skip(1)) {
        let value = |s: &Vec<Option<String>>, k: usize| -> f64 {
            s[k].as_deref().unwrap().parse().unwrap()
        };
        assert!(value(&w[1], 0) < value(&w[0], 0), "cost falls: {samples:?}");
        assert!(
            value(&w[1], 1) >= value(&w[0], 1),
            "time rises: {samples:?}"
        );
        assert_eq!((value(&w[1], 1), value(&w[1], 0)), (*t, *c));
    }
    if let Some(script) = ompl_script() {
        let db = dir.join("arena.db");
        let o = python(&[
            script.to_str().unwrap(),
            path.to_str().unwrap(),
            "-d",
            db.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let query = "import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
print(c.execute('SELECT COUNT(*) FROM progress').fetchone()[0])";
        let o = python(&["-c", query, db.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        let n: usize = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
        assert_eq!(n, pairs.len());
    } else {
        assert!(
            std::env::var(REQUIRE_VARIABLE).as_deref() != Ok("1"),
            "{REQUIRE_VARIABLE}=1 but OMPL's ompl_benchmark_statistics.py was not found"
        );
    }
}
