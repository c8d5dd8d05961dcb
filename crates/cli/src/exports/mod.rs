//! `quadplan-cli export FORMAT PLAN.json PROBLEM.toml --out FILE`: a plan
//! for other tools, each format from the re-simulated flight
//! ([`flight`]): Crazyflie polynomial trajectories ([`crazyflie`]), PX4
//! setpoints ([`px4`]), MCAP for Foxglove ([`mcap`]) and dynobench results
//! ([`dynobench`]). The world frame is ENU (x east, y north, z up, REP 103).

pub mod crazyflie;
pub mod dynobench;
pub mod flight;
pub mod mcap;
pub mod px4;

use crate::bad_input::{bad, build_simulator};
use anyhow::{Context, Result};
use quadplan_core::{Plan, Registry, load_problem};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The formats of `export`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Crazyflie piecewise 7th-order polynomials (Crazyswarm CSV).
    Crazyflie,
    /// PX4 TrajectorySetpoint rows at 50 Hz, local NED (CSV).
    Px4,
    /// MCAP for Foxglove and Lichtblick (JSON messages).
    Mcap,
    /// dynobench's result YAML, for problems imported from dynobench.
    Dynobench,
}

/// The arguments of `export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    /// The format.
    #[arg(value_enum)]
    pub format: Format,
    /// Plan file (JSON).
    pub plan: PathBuf,
    /// Problem file (TOML).
    pub problem: PathBuf,
    /// Write the export here.
    #[arg(long)]
    pub out: PathBuf,
    /// Simulator that re-simulates the plan.
    #[arg(long, default_value = "rk45")]
    pub simulator: String,
    /// dynobench: the quad3d model file (models/quad3d_v0.yaml); default:
    /// the values published with the benchmark.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// mcap: a step log of `plan --log` to add as the /steps channel.
    #[arg(long)]
    pub log: Option<PathBuf>,
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| bad(format!("{}: cannot read: {e}", path.display())))
}

/// The lines of a step log as (elapsed seconds, event).
fn step_log(path: &Path) -> Result<Vec<(f64, serde_json::Value)>> {
    let mut steps = Vec::new();
    for (i, line) in read(path)?.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: serde_json::Value = serde_json::from_str(line).map_err(|e| {
            bad(format!(
                "{}:{}:{}: not JSON: {e}",
                path.display(),
                i + 1,
                e.column()
            ))
        })?;
        let t = v["elapsed_secs"]
            .as_f64()
            .filter(|t| t.is_finite() && *t >= 0.0);
        let Some(t) = t else {
            return Err(bad(format!(
                "{}:{}: the step has no `elapsed_secs` >= 0",
                path.display(),
                i + 1
            )));
        };
        steps.push((t, v));
    }
    Ok(steps)
}

/// Runs `export`.
pub fn run(registry: &Registry, a: &ExportArgs) -> Result<ExitCode> {
    let problem = load_problem(&a.problem).map_err(|e| bad(e.to_string()))?;
    let plan = Plan::load(&a.plan).map_err(|e| bad(e.to_string()))?;
    if plan.segments.is_empty() {
        return Err(bad(format!(
            "{}: the plan has no segments",
            a.plan.display()
        )));
    }
    let sim = build_simulator(registry, &a.simulator)?;
    let sim = sim.as_ref();
    let failed = |e: anyhow::Error| bad(format!("{}: {e:#}", a.plan.display()));
    let bytes: Vec<u8> = match a.format {
        Format::Crazyflie => {
            let fit = crazyflie::fit(&problem, sim, &plan).map_err(failed)?;
            println!(
                "crazyflie: {} pieces; worst deviation over {} samples at {} Hz: {:.4} m in position (at {:.2} s), {:.4} rad in yaw (limits {} m, {} rad)",
                fit.pieces.len(),
                fit.samples,
                crazyflie::RATE_HZ,
                fit.position.0,
                fit.position.1,
                fit.yaw,
                crazyflie::POSITION_TOL,
                crazyflie::YAW_TOL
            );
            crazyflie::csv(&fit).into_bytes()
        }
        Format::Px4 => {
            let (text, rows) = px4::export(&problem, sim, &plan).map_err(failed)?;
            println!("px4: {rows} setpoints at {} Hz in local NED", px4::RATE_HZ);
            text.into_bytes()
        }
        Format::Mcap => {
            let steps = match &a.log {
                Some(p) => step_log(p)?,
                None => Vec::new(),
            };
            let (bytes, n) = mcap::export(&problem, sim, &plan, &steps).map_err(failed)?;
            println!("mcap: {n} messages");
            bytes
        }
        Format::Dynobench => {
            let model = match &a.model {
                Some(m) => {
                    dynobench::Model::from_yaml(&read(m)?, m).map_err(|e| bad(e.join("\n")))?
                }
                None => dynobench::Model::default(),
            };
            dynobench::check_problem(&problem, &model, &a.problem.display().to_string())
                .map_err(bad)?;
            let (text, r) = dynobench::export(&problem, sim, &plan, &model).map_err(failed)?;
            print_report(&r, &model);
            text.into_bytes()
        }
    };
    std::fs::write(&a.out, bytes).with_context(|| format!("writing {}", a.out.display()))?;
    Ok(ExitCode::SUCCESS)
}

fn print_report(r: &dynobench::Report, model: &dynobench::Model) {
    println!(
        "dynobench: {} states, {} actions every {} s",
        r.states,
        r.states - 1,
        model.dt
    );
    println!(
        "largest one-step residual  {:e} (step {}; traj_tol {:e})",
        r.max_residual.0,
        r.max_residual.1,
        dynobench::TRAJ_TOL
    );
    println!(
        "goal distance              {:e} (goal_tol {:e})",
        r.goal_distance,
        dynobench::GOAL_TOL
    );
    println!("start distance             {:e}", r.start_distance);
    println!(
        "state bounds exceeded by   {:e} (max_vel {}, max_angular_vel {})",
        r.x_bound_distance, model.max_vel, model.max_angular_vel
    );
    println!(
        "action bounds exceeded by  {:e} ([0, {}])",
        r.u_bound_distance, model.quad.max_f
    );
    if r.max_residual.0 > 0.5 * dynobench::TRAJ_TOL {
        println!(
            "note: the residual is near traj_tol; a faster plan than dynobench's Euler step resolves at {} s",
            model.dt
        );
    }
    println!(
        "verdict                    {} at check_trajectory's default thresholds (collisions: see `check`)",
        if r.accepted() {
            "accepted"
        } else {
            "NOT accepted"
        }
    );
}
