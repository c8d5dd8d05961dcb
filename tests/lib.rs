//! Workspace-level tests of quadplan (the tests are in `suite.rs`), and the
//! README's library example, compiled and run as a doc test.
#![doc = include_str!("../README.md")]

use std::path::PathBuf;

pub mod fuzz;

/// The demo problems in `assets/problems/`, by file stem, sorted.
pub fn demo_problems() -> Vec<PathBuf> {
    problems_in("../assets/problems")
}

/// The dynobench quadrotor problems in `assets/problems/dynobench/`, sorted.
pub fn dynobench_problems() -> Vec<PathBuf> {
    problems_in("../assets/problems/dynobench")
}

fn problems_in(relative: &str) -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}
