//! Loads a problem file and prints what quadplan reads from it: the
//! quadrotor, start and goal, obstacles and bounds, and any problem with it.
//!
//! ```sh
//! cargo run -p quadplan-core --example load_problem -- assets/problems/wall.toml
//! ```

use quadplan_core::load_problem;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let path = std::env::args_os().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems/wall.toml"),
        PathBuf::from,
    );
    let problem = match load_problem(&path) {
        Ok(p) => p,
        Err(e) => {
            // Every error at once, each with its file, line and column.
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let q = &problem.quadrotor;
    println!("{}: {}", path.display(), problem.name);
    println!(
        "quadrotor: {:.3} kg in all, hover at actuator {:.5}",
        q.total_mass(),
        q.hover_actuator()
    );
    println!("start {:?}", problem.start.to_array());
    println!("goal  {:?}", problem.goal.to_array());
    println!(
        "scene: {} obstacles, {} triangles; bounds {:?} to {:?}",
        problem.scene.obstacles().len(),
        problem.scene.triangle_count(),
        problem.bounds.min,
        problem.bounds.max
    );
    for o in problem.scene.obstacles() {
        let b = o.bounds();
        println!("  {}: {:?} to {:?}", o.name, b.min, b.max);
    }
    let issues = problem.validate();
    if issues.is_empty() {
        println!("valid: start and goal clear of obstacles and inside the bounds");
        ExitCode::SUCCESS
    } else {
        for i in &issues {
            eprintln!("{}: {i}", path.display());
        }
        ExitCode::from(2)
    }
}
