//! `quadplan-cli` on real drones in real places: dynobench problems
//! imported, a physical quadrotor's limits checked, degenerate problems
//! answered with an exit code and a reason.

use std::path::PathBuf;
use std::process::{Command, Output};

fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadplan-cli"))
        .args(args)
        .output()
        .expect("runs")
}

fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadplan-real-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const DYNOBENCH: [&str; 6] = [
    "empty_0_easy",
    "empty_1_easy",
    "quad_one_obs",
    "recovery",
    "recovery_with_obs",
    "window",
];

#[test]
fn the_dynobench_assets_are_what_the_importer_writes_from_their_sources() {
    let dir = assets().join("dynobench");
    for name in DYNOBENCH {
        let source = dir.join("source").join(format!("{name}.yaml"));
        let out = tmp(&format!("{name}.toml"));
        let o = cli(&[
            "import",
            "dynobench",
            source.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let fresh = std::fs::read_to_string(&out).unwrap();
        let committed = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
        assert_eq!(
            fresh, committed,
            "{name}: re-run the import (see assets/problems/dynobench/README.md)"
        );
    }
}

#[test]
fn import_refuses_what_it_cannot_represent_with_exit_2() {
    let bad = tmp("car.yaml");
    std::fs::write(
        &bad,
        "environment:\n  min: [0, 0, 0]\n  max: [1, 1, 1]\n  obstacles:\n    - type: cylinder\n      center: [0.5, 0.5, 0.5]\nrobots:\n  - type: car1_v0\n    start: [0, 0, 0]\n    goal: [1, 1, 0]\n",
    )
    .unwrap();
    let o = cli(&["import", "dynobench", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("car.yaml: environment.obstacles[0]: type `cylinder` cannot be represented"),
        "{e}"
    );
    assert!(
        e.contains("car.yaml: robots[0].type: `car1_v0` is not a quadrotor"),
        "{e}"
    );
    assert!(
        e.contains("robots[0].start: expected 13 numbers, found 3"),
        "{e}"
    );
    let o = cli(&["import", "dynobench", "/nonexistent/x.yaml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/x.yaml: cannot read"));
}

#[test]
fn check_reports_actuators_beyond_the_quadrotors_limit() {
    // One hover segment of the default quadrotor (hover 2.20725) against a
    // problem whose rotors top out at 2.5: 2.6 is outside, 2.4 inside.
    let problem = tmp("limited.toml");
    std::fs::write(
        &problem,
        "[quadrotor]\nmax_actuator = 2.5\n[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [0.0, 0.0, 1.0]\n",
    )
    .unwrap();
    for (d, ok) in [(2.4, true), (2.6, false)] {
        let plan = tmp(&format!("limited-{d}.json"));
        std::fs::write(
            &plan,
            format!(
                r#"{{"segments": [{{"start": [0,0,1,0,0,0,0,0,0,0,0,0], "actuators": [{d},{d},{d},{d}], "duration": 0.0}}]}}"#
            ),
        )
        .unwrap();
        let o = cli(&["check", plan.to_str().unwrap(), problem.to_str().unwrap()]);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert_eq!(o.status.success(), ok, "{d}: {out}");
        let outside = if ok {
            "actuators outside  0 of 1"
        } else {
            "actuators outside  1 of 1"
        };
        assert!(out.contains(outside), "{d}: {out}");
    }
}

#[test]
fn plan_answers_start_equal_to_goal_with_exit_0_and_an_enclosed_goal_with_exit_1_and_a_proof() {
    let same = tmp("same.toml");
    std::fs::write(
        &same,
        "[start]\nposition = [1.0, 1.0, 1.0]\n[goal]\nposition = [1.0, 1.0, 1.0]\n",
    )
    .unwrap();
    let out = tmp("same.json");
    let o = cli(&[
        "plan",
        same.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = cli(&["check", out.to_str().unwrap(), same.to_str().unwrap()]);
    assert!(o.status.success());

    // The goal inside a closed box of six walls.
    let sealed = tmp("sealed.toml");
    std::fs::write(
        &sealed,
        "[start]\nposition = [0.5, 0.5, 1.0]\n[goal]\nposition = [3.0, 3.0, 1.5]\n[scene]\nboxes = [\n  { min = [2.3, 2.3, 0.8], max = [2.4, 3.7, 2.2] },\n  { min = [3.6, 2.3, 0.8], max = [3.7, 3.7, 2.2] },\n  { min = [2.3, 2.3, 0.8], max = [3.7, 2.4, 2.2] },\n  { min = [2.3, 3.6, 0.8], max = [3.7, 3.7, 2.2] },\n  { min = [2.3, 2.3, 0.8], max = [3.7, 3.7, 0.9] },\n  { min = [2.3, 2.3, 2.1], max = [3.7, 3.7, 2.2] },\n]\nbounds = { min = [0.0, 0.0, 0.0], max = [5.0, 5.0, 3.0] }\n",
    )
    .unwrap();
    let o = cli(&[
        "plan",
        sealed.to_str().unwrap(),
        "--quiet",
        "--time-limit",
        "0.5",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    // The passage analysis proves it at once: no longer "not found".
    assert!(
        e.contains(
            "Infeasible: no plan: no path for the grown body: it needs 0.100 m of clearance"
        ) && e.contains("every way from the start to the goal passes a place with at most 0.095 m"),
        "{e}"
    );
}
