//! Golden plans: every planner on every demo problem
//! (`assets/problems/*.toml`) for two seeds, each run cut by a node,
//! iteration or round budget (never by the clock, so the plan is the same
//! on any machine), and the hash of each plan's JSON compared with the
//! committed `tests/golden/plan-hashes.txt`.
//!
//! ARCHITECTURE.md's invariant: a refactor keeps plans bit for bit. A
//! change that alters plans on purpose regenerates the file in the same
//! commit and says why in its message:
//!
//! ```sh
//! scripts/plan-hashes.sh --update
//! ```
//!
//! (that is `QUADPLAN_UPDATE_PLAN_HASHES=1 cargo test --locked -p
//! quadplan-tests --test golden_plans`).

use quadplan_core::{CancelToken, ParamValues, PlanOutcome, Termination, load_problem};
use quadplan_tests::demo_problems;
use std::path::PathBuf;

/// Seeds of every run.
const SEEDS: [u64; 2] = [0, 1];

/// Guards a run that would hang on a slow machine; every run ends on its
/// budget long before (a run its clock cuts fails the test: its plan is
/// not reproducible).
const TIME_LIMIT_SECS: f64 = 60.0;

/// The planners and the budgets that end their runs: global-local by
/// solving (or its rounds), `rrt` and `sst` by nodes and iterations,
/// `rrt+sqp` by its rounds, each round's tree by its nodes (not
/// `rrt_time_limit`).
const RUNS: [(&str, &[(&str, f64)]); 4] = [
    ("global-local", &[("threads", 1.0)]),
    ("rrt", &[("max_nodes", 300.0)]),
    ("sst", &[("max_iterations", 1500.0)]),
    (
        "rrt+sqp",
        &[
            ("max_nodes", 300.0),
            ("rrt_time_limit", TIME_LIMIT_SECS),
            ("max_rounds", 2.0),
        ],
    ),
];

/// What a run's line says in place of its hash when the clock cut it (its
/// plan is not reproducible): give it a smaller budget.
const CUT: &str = "CUT-BY-THE-CLOCK";

/// Environment variable under which the test writes the file instead of
/// comparing.
const UPDATE: &str = "QUADPLAN_UPDATE_PLAN_HASHES";

fn golden_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("golden/plan-hashes.txt")
}

/// FNV-1a, 64 bits: enough to tell two plans apart, no dependency.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// One run's line: `problem planner seed hash status`.
fn run(problem: &str, planner: &str, seed: u64, budget: &[(&str, f64)]) -> String {
    let registry = quadplan_builtin::builtin_registry();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/problems")
        .join(format!("{problem}.toml"));
    let p = load_problem(&path).unwrap_or_else(|e| panic!("{e}"));
    let sim = registry
        .simulator("rk45", &ParamValues::default())
        .expect("rk45");
    let mut params = ParamValues::default();
    params.set("seed", seed as f64);
    for (k, v) in budget {
        params.set(k, *v);
    }
    let outcome: PlanOutcome = registry
        .planner(planner)
        .expect("a built-in planner")
        .solve(
            &p,
            sim.as_ref(),
            &params,
            &Termination::with_time_limit(CancelToken::new(), TIME_LIMIT_SECS),
            &mut Vec::new(),
        )
        .unwrap_or_else(|e| panic!("{problem} {planner} {seed}: {e}"));
    let reason = outcome.reason.clone().unwrap_or_default();
    if reason.contains("time limit") {
        return format!("{problem} {planner} {seed} {CUT} ({reason})");
    }
    let hash = outcome.plan.as_ref().map_or("noplan".to_string(), |plan| {
        format!("{:016x}", fnv1a(plan.to_json().as_bytes()))
    });
    format!("{problem} {planner} {seed} {hash} {:?}", outcome.status)
}

/// Every run's line, in order: problems sorted, then planners, then seeds.
/// The runs share the machine's cores (each planner on one thread).
fn all_runs() -> Vec<String> {
    let mut jobs = Vec::new();
    for f in demo_problems() {
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        for (planner, budget) in RUNS {
            for seed in SEEDS {
                jobs.push((name.clone(), planner, seed, budget));
            }
        }
    }
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut lines = vec![String::new(); jobs.len()];
    let results = std::sync::Mutex::new(&mut lines);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((problem, planner, seed, budget)) = jobs.get(i) else {
                        break;
                    };
                    let t = std::time::Instant::now();
                    let line = run(problem, planner, *seed, budget);
                    eprintln!("{line} ({:.1} s)", t.elapsed().as_secs_f64());
                    results.lock().unwrap()[i] = line;
                }
            });
        }
    });
    lines
}

const HEADER: &str = "\
# Golden plans: problem, planner, seed, FNV-1a 64 of the plan's JSON, status.
# Written by `scripts/plan-hashes.sh --update` (tests/golden_plans.rs has the
# runs and their budgets); a commit that changes a line says why.
";

#[test]
fn every_planner_plans_the_demo_problems_as_the_committed_hashes_say() {
    let lines = all_runs();
    let text = format!("{HEADER}{}\n", lines.join("\n"));
    if std::env::var(UPDATE).as_deref() == Ok("1") {
        let cut: Vec<&String> = lines.iter().filter(|l| l.contains(CUT)).collect();
        assert!(
            cut.is_empty(),
            "runs cut by the clock, not written: {cut:?}"
        );
        std::fs::write(golden_file(), &text).expect("writable tests/golden");
        eprintln!("wrote {} runs to {}", lines.len(), golden_file().display());
        return;
    }
    let committed = std::fs::read_to_string(golden_file()).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; write it with scripts/plan-hashes.sh --update",
            golden_file().display()
        )
    });
    let committed: Vec<&str> = committed
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .collect();
    let differ: Vec<String> = lines
        .iter()
        .zip(
            committed
                .iter()
                .map(|s| s.to_string())
                .chain(std::iter::repeat(String::new())),
        )
        .filter(|(now, then)| now != &then)
        .map(|(now, then)| format!("now  {now}\nwas  {then}"))
        .collect();
    assert!(
        differ.is_empty() && committed.len() == lines.len(),
        "plans differ from tests/golden/plan-hashes.txt ({} runs now, {} committed); if on purpose, run scripts/plan-hashes.sh --update and say why in the commit:\n{}",
        lines.len(),
        committed.len(),
        differ.join("\n")
    );
}

#[test]
fn the_hash_tells_plans_apart() {
    assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    assert_ne!(fnv1a(b"{\"t\":1.0}"), fnv1a(b"{\"t\":1.1}"));
}
