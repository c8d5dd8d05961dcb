//! The million-point bench: the wall task (assets/problems/wall.toml) with
//! its four boxes replaced by their surfaces sampled every centimetre, as
//! a binary PCD cloud of about a million points (balls of 1 cm); loads the
//! problem, plans it with global-local, checks the plan, and prints the
//! figures. Peak memory: run it under `/usr/bin/time -v` (see
//! `scripts/bench_maps.sh` and docs/evaluation.md). With
//! `QUADPLAN_MAP_BENCH_KEEP=DIR` the cloud and its problem are written to
//! `DIR` and kept.
//!
//! ```text
//! cargo run --release -p quadplan-tests --bin quadplan-map-bench -- [SPACING_M] [SEED]
//! ```

use quadplan_core::check::check_plan;
use quadplan_core::{CancelToken, ObstacleShape, ParamValues, Termination, load_problem};
use std::io::Write;
use std::time::Instant;

/// The wall task's boxes (min, max).
const BOXES: [([f64; 3], [f64; 3]); 4] = [
    ([4.0, 0.0, 0.0], [4.1, 2.0, 2.0]),
    ([0.0, 0.0, 0.0], [6.0, 6.0, 0.1]),
    ([2.0, 4.0, 0.0], [5.1, 4.1, 2.0]),
    ([0.0, 0.0, 0.0], [0.1, 2.0, 2.0]),
];

/// Points on every face of every box, `step` apart.
fn surfaces(step: f64) -> Vec<[f32; 3]> {
    let mut out = Vec::new();
    for (min, max) in BOXES {
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let nu = ((max[u] - min[u]) / step).round().max(1.0) as usize;
            let nv = ((max[v] - min[v]) / step).round().max(1.0) as usize;
            for side in [min[axis], max[axis]] {
                for i in 0..=nu {
                    for j in 0..=nv {
                        let mut p = [0.0f32; 3];
                        p[axis] = side as f32;
                        p[u] = (min[u] + (max[u] - min[u]) * i as f64 / nu as f64) as f32;
                        p[v] = (min[v] + (max[v] - min[v]) * j as f64 / nv as f64) as f32;
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let step: f64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(0.01);
    let seed: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(0.0);
    // QUADPLAN_MAP_BENCH_KEEP=DIR writes the cloud and its problem there
    // and keeps them (scripts/bench_map_frames.sh opens them in the app).
    let keep = std::env::var_os("QUADPLAN_MAP_BENCH_KEEP").map(std::path::PathBuf::from);
    let dir = keep.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("quadplan-map-bench-{}", std::process::id()))
    });
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let points = surfaces(step);
    let pcd = dir.join("wall_surfaces.pcd");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&pcd).expect("writable"));
    write!(
        f,
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n",
        n = points.len()
    )
    .unwrap();
    for p in &points {
        for v in p {
            f.write_all(&v.to_le_bytes()).unwrap();
        }
    }
    drop(f);
    let toml = dir.join("wall_surfaces.toml");
    std::fs::write(
        &toml,
        format!(
            "# The wall task, its boxes as a cloud of their surfaces every {step} m.\n[start]\nposition = [6.0, 1.0, 1.0]\n[goal]\nposition = [1.0, 1.0, 1.0]\n[scene]\npoints = {{ file = \"wall_surfaces.pcd\", radius = {r} }}\nbounds = {{ min = [-1.0, -3.0, -0.5], max = [7.0, 7.0, 3.0] }}\n",
            r = step
        ),
    )
    .unwrap();

    let t = Instant::now();
    let problem = load_problem(&toml).unwrap_or_else(|e| panic!("{e}"));
    let load = t.elapsed().as_secs_f64();
    let n: usize = problem
        .scene
        .obstacles()
        .iter()
        .map(|o| match &o.shape {
            ObstacleShape::Balls { centres, .. } => centres.len(),
            _ => 0,
        })
        .sum();

    let registry = quadplan_builtin::builtin_registry();
    let planner = registry.planner("global-local").expect("global-local");
    let sim = registry.simulator("rk45", &ParamValues::default()).unwrap();
    let mut params = ParamValues::default();
    params.set("seed", seed);
    let t = Instant::now();
    let outcome = planner
        .solve(
            &problem,
            sim.as_ref(),
            &params,
            &Termination::with_time_limit(CancelToken::new(), 30.0),
            &mut Vec::new(),
        )
        .expect("the planner runs");
    let plan_secs = t.elapsed().as_secs_f64();
    let verdict = match &outcome.plan {
        Some(plan) => {
            let c = check_plan(&problem, sim.as_ref(), plan).expect("checkable");
            if c.passes(1e-6) {
                "passes check at 1e-6"
            } else {
                "FAILS check"
            }
        }
        None => "no plan",
    };
    println!(
        "points {n} (spacing {step} m), file {:.1} MB\nload  {load:.2} s\nplan  {plan_secs:.2} s ({:?}), {verdict}",
        std::fs::metadata(&pcd).map(|m| m.len()).unwrap_or(0) as f64 / 1e6,
        outcome.status
    );
    if keep.is_none() {
        std::fs::remove_dir_all(&dir).ok();
    }
    if !outcome.status.is_solved() || verdict != "passes check at 1e-6" {
        std::process::exit(1);
    }
}
