//! Plans the earlier tool's wall task (start and goal on either side of a
//! wall) with `global-local`, prints each step as it happens, and checks
//! the plan by re-simulating it.
//!
//! ```sh
//! cargo run --release -p quadplan-planner --example plan_wall
//! ```

use quadplan_core::check::check_plan;
use quadplan_core::{
    CancelToken, DEFAULT_TIME_LIMIT_SECS, ParamValues, Planner, StepEvent, Termination,
    load_problem,
};
use quadplan_planner::GlobalLocal;
use quadplan_sim::Rk45Simulator;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args_os().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems/wall.toml"),
        PathBuf::from,
    );
    let problem = load_problem(&path)?;
    let planner = GlobalLocal;
    let simulator = Rk45Simulator::default();
    let mut params = ParamValues::default();
    params.set("seed", 1.0);

    let mut print = |e: StepEvent| {
        let gap = e
            .violations
            .as_ref()
            .map_or(String::new(), |v| format!(", largest gap {:.1e}", v.max()));
        println!(
            "{:7.3} s  {:?}: {}{gap}",
            e.elapsed_secs, e.kind, e.description
        );
    };
    let outcome = planner.solve(
        &problem,
        &simulator,
        &params,
        &Termination::with_time_limit(CancelToken::new(), DEFAULT_TIME_LIMIT_SECS),
        &mut print,
    )?;
    let plan = outcome.plan.ok_or("no plan")?;
    let check = check_plan(&problem, &simulator, &plan)?;
    println!(
        "{:?}: {} segments, {:.3} s of flight; re-simulated: start gap {:.1e}, largest joint gap {:.1e}, goal gap {:.1e}, {} of {} samples touching",
        outcome.status,
        plan.segments.len(),
        plan.duration_secs(),
        check.violations.start,
        check.violations.max_joint(),
        check.violations.goal,
        check.touching_samples,
        check.samples_checked
    );
    if check.passes(1e-6) {
        Ok(())
    } else {
        Err("the plan does not pass the check at 1e-6".into())
    }
}
