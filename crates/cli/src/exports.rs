//! `quadplan-cli export FORMAT PLAN.json PROBLEM.toml --out FILE`: a plan
//! for other tools, written by the `quadplan-export` crate (Crazyflie,
//! PX4, MCAP, rosbag2, dynobench): this module reads the files and the options and
//! prints what the exporter reports.

use crate::bad_input::{bad, build_simulator};
use anyhow::{Context, Result};
use quadplan_core::{Plan, Registry, load_problem};
use quadplan_export::{Options, dynobench};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// A format of `export` as clap reads it: the names, the help lines and the
/// order are [`quadplan_export::Format`]'s, the one declaration of the
/// formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FormatArg(pub quadplan_export::Format);

/// [`quadplan_export::Format::ALL`] wrapped for clap.
static FORMATS: std::sync::LazyLock<Vec<FormatArg>> =
    std::sync::LazyLock::new(|| quadplan_export::Format::ALL.map(FormatArg).to_vec());

impl clap::ValueEnum for FormatArg {
    fn value_variants<'a>() -> &'a [Self] {
        &FORMATS
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()).help(self.0.description()))
    }
}

/// The arguments of `export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    /// The format.
    #[arg(value_enum)]
    pub format: FormatArg,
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
    /// ros2: the bag's first stamp, ROS time in seconds; the plan starts a
    /// second later, after the PX4 heartbeat's lead-in.
    #[arg(long, value_name = "SECS", default_value_t = 0.0)]
    pub start_time: f64,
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
    let mut options = Options::default();
    if let Some(m) = &a.model {
        options.model = dynobench::Model::from_yaml(&read(m)?, m).map_err(|e| bad(e.join("\n")))?;
    }
    if let Some(p) = &a.log {
        options.steps = step_log(p)?;
    }
    if !(a.start_time.is_finite() && a.start_time >= 0.0) {
        return Err(bad(format!(
            "--start-time {}: not a time of at least 0 s",
            a.start_time
        )));
    }
    options.start_time_secs = a.start_time;
    let format = a.format.0;
    if format == quadplan_export::Format::Dynobench {
        // Checked here too, to name the problem file in the message.
        dynobench::check_problem(&problem, &options.model, &a.problem.display().to_string())
            .map_err(bad)?;
    }
    let out = quadplan_export::export(format, &problem, sim.as_ref(), &plan, &options)
        .map_err(|e| bad(format!("{}: {e:#}", a.plan.display())))?;
    for line in &out.report {
        println!("{line}");
    }
    std::fs::write(&a.out, &out.bytes).with_context(|| format!("writing {}", a.out.display()))?;
    Ok(ExitCode::SUCCESS)
}
