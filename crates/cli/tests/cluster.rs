//! `bench --shard auto` under a scheduler's variables, each shard a separate
//! process as on a cluster, then `bench merge`: the merged runs are exactly
//! an unsharded bench's.

#[allow(dead_code)]
#[path = "../src/ompl_log.rs"]
mod ompl_log;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Every variable `--shard auto` reads; removed from each child first, so
/// a test run inside a real job array sees only what the test sets.
const SCHEDULER_VARIABLES: [&str; 7] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
    "QUADPLAN_SHARD_COUNT",
];

fn cli(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_quadplan-cli"));
    c.args(args);
    for v in SCHEDULER_VARIABLES {
        c.env_remove(v);
    }
    c.envs(env.iter().copied());
    c.output().expect("runs")
}

fn asset(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/problems")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadplan-cluster-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A tiny bench: one problem, two planners, two seeds, short runs.
fn bench(out: &Path, env: &[(&str, &str)], extra: &[&str]) -> Output {
    let mut args = vec![
        "bench",
        "--planners",
        "global-local,rrt",
        "--seeds",
        "2",
        "--time-limit",
        "0.5",
        "--threads",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let clear = asset("clear.toml");
    args.push(&clear);
    cli(&args, env)
}

/// (problem, planner, simulator, seed) of every row of `DIR/results.csv`.
fn runs(dir: &Path) -> Vec<(String, String, String, String)> {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (p, pl, s, seed) = (
        col("problem"),
        col("planner"),
        col("simulator"),
        col("seed"),
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[p].to_string(),
                f[pl].to_string(),
                f[s].to_string(),
                f[seed].to_string(),
            )
        })
        .collect()
}

fn ompl(dir: &Path) -> ompl_log::Log {
    let path = dir.join("ompl/clear.log");
    let text = std::fs::read_to_string(&path).unwrap();
    ompl_log::Log::parse(&text, &path.display().to_string()).unwrap()
}

/// Planner name with its seeds, in log order.
fn seeds(log: &ompl_log::Log) -> Vec<(String, Vec<String>)> {
    log.planners
        .iter()
        .map(|p| {
            let seeds = (0..p.runs.len())
                .map(|i| p.value(i, "seed INTEGER").unwrap_or("").to_string())
                .collect();
            (p.name.clone(), seeds)
        })
        .collect()
}

#[test]
fn slurm_array_shards_in_separate_processes_merge_into_the_unsharded_runs() {
    let whole = tmp("whole");
    let o = bench(&whole, &[], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // sbatch --array=0-1: what Slurm sets in each task.
    let shards = [tmp("shard-0"), tmp("shard-1")];
    for (id, dir) in ["0", "1"].iter().zip(&shards) {
        let env = [
            ("SLURM_ARRAY_TASK_ID", *id),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "1"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ];
        let o = bench(dir, &env, &["--shard", "auto"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let (a, b) = (runs(&shards[0]), runs(&shards[1]));
    assert!(!a.is_empty() && !b.is_empty(), "{a:?} {b:?}");
    let (sa, sb): (BTreeSet<_>, BTreeSet<_>) = (a.iter().collect(), b.iter().collect());
    assert!(sa.is_disjoint(&sb), "each run in one shard: {a:?} {b:?}");

    let merged = tmp("merged");
    let o = cli(
        &[
            "bench",
            "merge",
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut m = runs(&merged);
    let mut w = runs(&whole);
    assert_eq!(m.len(), 4);
    m.sort();
    w.sort();
    assert_eq!(m, w, "the merged runs are the unsharded bench's");

    // The OMPL logs join too: the same planners and seeds as unsharded,
    // every run once.
    let (ml, wl) = (ompl(&merged), ompl(&whole));
    assert_eq!(seeds(&ml), seeds(&wl));
    assert_eq!(
        seeds(&ml),
        [
            (
                "global-local".to_string(),
                vec!["0".to_string(), "1".to_string()]
            ),
            ("rrt".to_string(), vec!["0".to_string(), "1".to_string()]),
        ]
    );
    assert_eq!(ml.runs_per_planner, Some(2));
    for (p, q) in ml.planners.iter().zip(&wl.planners) {
        assert_eq!(p.common, q.common, "{}", p.name);
    }
    let total: f64 = shards.iter().map(|d| ompl(d).total_time).sum();
    assert!((ml.total_time - total).abs() < 1e-9);

    // A shard given twice is refused.
    let o = cli(
        &[
            "bench",
            "merge",
            shards[0].to_str().unwrap(),
            shards[0].to_str().unwrap(),
            "--out",
            tmp("twice").to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("give each shard once"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_kubernetes_indexed_job_shard_takes_its_count_from_the_flag_or_the_variable() {
    let by_flag = tmp("k8s-flag");
    let o = bench(
        &by_flag,
        &[("JOB_COMPLETION_INDEX", "1")],
        &["--shard", "auto", "--shard-count", "4"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Four runs over four shards: the second holds the second run.
    assert_eq!(
        runs(&by_flag),
        [(
            "clear".to_string(),
            "global-local".to_string(),
            "rk45".to_string(),
            "1".to_string()
        )]
    );
    let by_var = tmp("k8s-var");
    let o = bench(
        &by_var,
        &[("JOB_COMPLETION_INDEX", "1"), ("QUADPLAN_SHARD_COUNT", "4")],
        &["--shard", "auto"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(runs(&by_var), runs(&by_flag));
}

#[test]
fn shard_auto_without_a_scheduler_or_with_bad_values_is_bad_input() {
    let o = bench(&tmp("none"), &[], &["--shard", "auto"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no job scheduler found"),
        "{}",
        stderr(&o)
    );
    let o = bench(
        &tmp("no-count"),
        &[("JOB_COMPLETION_INDEX", "0")],
        &["--shard", "auto"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--shard-count N"), "{}", stderr(&o));
    let o = bench(
        &tmp("gaps"),
        &[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ],
        &["--shard", "auto"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("an array with gaps"), "{}", stderr(&o));
    let o = bench(
        &tmp("count-alone"),
        &[],
        &["--shard", "1/2", "--shard-count", "2"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--shard-count goes with --shard auto"),
        "{}",
        stderr(&o)
    );
}

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

#[test]
fn the_sbatch_script_runs_each_array_task_as_a_shard() {
    let out = tmp("sbatch");
    let script = repo("docs/cluster/bench.sbatch");
    for id in ["0", "1"] {
        let o = Command::new("bash")
            .arg(&script)
            .envs([
                ("SLURM_ARRAY_JOB_ID", "4242"),
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "1"),
                ("SLURM_ARRAY_TASK_STEP", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
                ("SLURM_CPUS_PER_TASK", "1"),
                ("QUADPLAN_CLI", env!("CARGO_BIN_EXE_quadplan-cli")),
                ("OUT", out.to_str().unwrap()),
                ("PROBLEMS", &asset("clear.toml")),
                ("PLANNERS", "global-local"),
                ("SEEDS", "2"),
                ("TIME_LIMIT", "1"),
            ])
            .env_remove("JOB_COMPLETION_INDEX")
            .env_remove("QUADPLAN_SHARD_COUNT")
            .output()
            .expect("bash runs");
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let shards = [out.join("shard-0"), out.join("shard-1")];
    assert_eq!(runs(&shards[0]).len(), 1);
    assert_eq!(runs(&shards[1]).len(), 1);
    let merged = out.join("merged");
    let o = cli(
        &[
            "bench",
            "merge",
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        seeds(&ompl(&merged)),
        [(
            "global-local".to_string(),
            vec!["0".to_string(), "1".to_string()]
        )]
    );
}

#[test]
fn the_job_manifest_runs_one_shard_of_its_completions() {
    let text = std::fs::read_to_string(repo("docs/cluster/bench-job.yaml")).unwrap();
    let value = |key: &str| {
        text.lines()
            .find_map(|l| l.trim().strip_prefix(key))
            .map(|v| {
                v.split('#')
                    .next()
                    .unwrap()
                    .trim()
                    .trim_matches('"')
                    .to_string()
            })
            .unwrap_or_else(|| panic!("{key} in the manifest"))
    };
    assert_eq!(value("completionMode:"), "Indexed");
    let completions = value("completions:");
    // QUADPLAN_SHARD_COUNT's value is on the line after its name.
    let count = text
        .lines()
        .skip_while(|l| !l.contains("name: QUADPLAN_SHARD_COUNT"))
        .nth(1)
        .and_then(|l| l.trim().strip_prefix("value:"))
        .map(|v| {
            v.split('#')
                .next()
                .unwrap()
                .trim()
                .trim_matches('"')
                .to_string()
        })
        .expect("QUADPLAN_SHARD_COUNT's value");
    assert_eq!(
        count, completions,
        "QUADPLAN_SHARD_COUNT = spec.completions"
    );

    // The container's arguments, as Kubernetes passes them, on a smaller
    // scale: the problems from assets/, one seed, short runs.
    let out = tmp("k8s-manifest");
    let args: Vec<String> = text
        .lines()
        .skip_while(|l| l.trim() != "args:")
        .skip(1)
        .take_while(|l| l.trim().starts_with("- "))
        .map(|l| l.trim()[2..].to_string())
        .map(|a| {
            a.replace("/problems/", &format!("{}/", asset("")))
                .replace("/results/", &format!("{}/", out.display()))
                .replace("$(JOB_COMPLETION_INDEX)", "3")
        })
        .map(|a| match a.split_once('=') {
            Some(("--seeds", _)) => "--seeds=1".to_string(),
            Some(("--time-limit", _)) => "--time-limit=0.3".to_string(),
            Some(("--threads", _)) => "--threads=1".to_string(),
            _ => a,
        })
        .collect();
    assert_eq!(args[0], "bench");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = cli(
        &args,
        &[
            ("JOB_COMPLETION_INDEX", "3"),
            ("QUADPLAN_SHARD_COUNT", &count),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    // Four planners x two problems x one seed = 8 runs over 8 shards.
    assert_eq!(runs(&out.join("shard-3")).len(), 1);
}
