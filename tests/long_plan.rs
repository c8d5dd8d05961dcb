//! `check` streams: a plan far longer than any flight checks in memory
//! that does not grow with its duration. Alone in its own test binary so
//! the process's peak memory is this test's.

use quadplan_core::check::check_plan;
use quadplan_core::math::Vec3;
use quadplan_core::{Actuators, Plan, Problem, Quadrotor, Segment, State};
use quadplan_sim::Rk45Simulator;

/// Peak resident memory of this process, MiB (Linux), if known.
fn peak_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

#[test]
fn a_4000_s_hover_checks_in_under_100_mib() {
    let start = State::at_rest(Vec3::new(0.0, 0.0, 1.0));
    let problem = Problem::new(
        "long hover",
        Quadrotor::default(),
        start,
        start,
        vec![],
        None,
    )
    .unwrap();
    let plan = Plan::from_segments(vec![Segment {
        start,
        actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
        duration: 4000.0,
    }]);
    let check = check_plan(&problem, &Rk45Simulator::default(), &plan).unwrap();
    // 800 001 samples: kept in memory they alone would take 120 MiB.
    assert_eq!(check.samples_checked, 800_001);
    assert!(check.passes(1e-6), "{check:?}");
    if let Some(peak) = peak_mib() {
        assert!(peak < 100.0, "peak memory {peak:.1} MiB");
    } else {
        println!("no /proc/self/status here: the memory bound is not measured");
    }
}
