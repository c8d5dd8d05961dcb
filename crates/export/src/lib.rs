//! quadplan-export: a plan for the tools a real drone and its users run,
//! each format written from the re-simulated flight ([`flight`]):
//! Crazyflie polynomial trajectories ([`crazyflie`]), PX4 setpoints
//! ([`px4`]), MCAP for Foxglove and Lichtblick ([`mcap`]), rosbag2 for
//! ROS 2, PX4 and RViz ([`ros2`]) and dynobench results ([`dynobench`],
//! which also reads dynobench's problems and model files). The world frame is ENU (x east, y north, z up, REP 103).
//!
//! [`export`] writes any of them and says what it did in a few lines;
//! `quadplan-cli export` and the app's "Save plan as…" both call it.
//!
//! ```no_run
//! use quadplan_export::{Format, Options, export};
//! # fn run(problem: &quadplan_core::Problem, sim: &dyn quadplan_core::Simulator, plan: &quadplan_core::Plan) -> Result<(), Box<dyn std::error::Error>> {
//! let out = export(Format::Px4, problem, sim, plan, &Options::default())?;
//! std::fs::write("flight.csv", &out.bytes)?;
//! for line in &out.report {
//!     println!("{line}");
//! }
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

pub mod crazyflie;
pub mod dynobench;
mod error;
pub mod flight;
pub mod mcap;
pub mod px4;
pub mod ros2;

pub use error::{ExportError, Result};
use quadplan_core::{Plan, Problem, Simulator};

quadplan_core::enum_with_all! {
    /// The formats a plan exports to; `ALL` in menu order (the CLI's values
    /// and the app's save filters read it).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Format {
        /// Crazyflie piecewise 7th-order polynomials (Crazyswarm CSV).
        Crazyflie,
        /// PX4 `TrajectorySetpoint` rows at 50 Hz, local NED (CSV).
        Px4,
        /// MCAP for Foxglove and Lichtblick (JSON messages).
        Mcap,
        /// rosbag2 in MCAP (CDR messages) for `ros2 bag play`: PX4 offboard
        /// setpoints and heartbeat, path, trajectory, tf and obstacle markers.
        Ros2,
        /// dynobench's result YAML, for problems imported from dynobench.
        Dynobench,
    }
}

impl Format {
    /// What a menu calls it.
    pub fn label(self) -> &'static str {
        match self {
            Format::Crazyflie => "Crazyflie trajectory (CSV)",
            Format::Px4 => "PX4 setpoints (CSV)",
            Format::Mcap => "MCAP for Foxglove",
            Format::Ros2 => "rosbag2 for ROS 2, PX4 and RViz (MCAP)",
            Format::Dynobench => "dynobench result (YAML)",
        }
    }

    /// What the format is, in a line (`quadplan-cli export --help`).
    pub fn description(self) -> &'static str {
        match self {
            Format::Crazyflie => "Crazyflie piecewise 7th-order polynomials (Crazyswarm CSV)",
            Format::Px4 => "PX4 TrajectorySetpoint rows at 50 Hz, local NED (CSV)",
            Format::Mcap => "MCAP for Foxglove and Lichtblick (JSON messages)",
            Format::Ros2 => {
                "rosbag2 (MCAP, CDR) for ros2 bag play: PX4 offboard setpoints and heartbeat at 50 Hz, path, trajectory, tf, obstacle markers"
            }
            Format::Dynobench => "dynobench's result YAML, for problems imported from dynobench",
        }
    }

    /// The file name extensions a save dialog offers, without the dot; the
    /// first is the one a file gets.
    pub fn extensions(self) -> &'static [&'static str] {
        match self {
            Format::Crazyflie | Format::Px4 => &["csv"],
            Format::Mcap | Format::Ros2 => &["mcap"],
            Format::Dynobench => &["yaml", "yml"],
        }
    }

    /// The file name extension a file gets, without the dot.
    pub fn extension(self) -> &'static str {
        self.extensions()[0]
    }

    /// The name `quadplan-cli export` takes.
    pub fn name(self) -> &'static str {
        match self {
            Format::Crazyflie => "crazyflie",
            Format::Px4 => "px4",
            Format::Mcap => "mcap",
            Format::Ros2 => "ros2",
            Format::Dynobench => "dynobench",
        }
    }
}

/// What some formats take beside the plan.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// dynobench: the quad3d model (default: `quad3d_v0.yaml` as
    /// published).
    pub model: dynobench::Model,
    /// mcap: a step log of `plan --log` as (elapsed seconds, event), for
    /// the `/steps` channel.
    pub steps: Vec<(f64, serde_json::Value)>,
    /// ros2: the bag's first stamp, ROS time in seconds (default 0); the
    /// plan starts [`ros2::LEAD_IN_SECS`] later.
    pub start_time_secs: f64,
}

/// An export: the file's bytes, and a few lines saying what was written
/// and how close it is to the flight.
#[derive(Clone, Debug)]
pub struct Exported {
    /// The file's contents.
    pub bytes: Vec<u8>,
    /// What was written (the fit's deviation, the residuals, the counts).
    pub report: Vec<String>,
}

/// Writes `plan` of `problem`, re-simulated with `sim`, in `format`. Fails
/// with the reason on a plan that has no segments, cannot be re-simulated
/// or cannot be written in the format within its limits (for example a
/// Crazyflie trajectory that needs more than 31 pieces, or a dynobench
/// result for a problem that is not one of dynobench's).
pub fn export(
    format: Format,
    problem: &Problem,
    sim: &dyn Simulator,
    plan: &Plan,
    options: &Options,
) -> Result<Exported> {
    if plan.segments.is_empty() {
        return Err(ExportError::NothingToFly("the plan has no segments".into()));
    }
    Ok(match format {
        Format::Crazyflie => {
            let fit = crazyflie::fit(problem, sim, plan)?;
            let report = vec![format!(
                "crazyflie: {} pieces; worst deviation over {} samples at {} Hz: {:.4} m in position (at {:.2} s), {:.4} rad in yaw (limits {} m, {} rad)",
                fit.pieces.len(),
                fit.samples,
                crazyflie::RATE_HZ,
                fit.position.0,
                fit.position.1,
                fit.yaw,
                crazyflie::POSITION_TOL,
                crazyflie::YAW_TOL
            )];
            Exported {
                bytes: crazyflie::csv(&fit).into_bytes(),
                report,
            }
        }
        Format::Px4 => {
            let (text, rows) = px4::export(problem, sim, plan)?;
            Exported {
                bytes: text.into_bytes(),
                report: vec![format!(
                    "px4: {rows} setpoints at {} Hz in local NED",
                    px4::RATE_HZ
                )],
            }
        }
        Format::Mcap => {
            let (bytes, n) = mcap::export(problem, sim, plan, &options.steps)?;
            Exported {
                bytes,
                report: vec![format!("mcap: {n} messages")],
            }
        }
        Format::Ros2 => {
            let (bytes, report) = ros2::export(problem, sim, plan, options.start_time_secs)?;
            Exported { bytes, report }
        }
        Format::Dynobench => {
            dynobench::check_problem(problem, &options.model, "the problem")
                .map_err(ExportError::Unsupported)?;
            let (text, r) = dynobench::export(problem, sim, plan, &options.model)?;
            Exported {
                bytes: text.into_bytes(),
                report: dynobench::report_lines(&r, &options.model),
            }
        }
    })
}
