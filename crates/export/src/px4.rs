//! `export px4`: PX4 offboard `TrajectorySetpoint` rows at 50 Hz in PX4's
//! local NED frame, from the re-simulated flight.
//!
//! Our world frame is ENU (x east, y north, z up; REP 103) and our body
//! frame is x forward, y left, z up; PX4's are NED and FRD. So
//! `x_ned = y`, `y_ned = x`, `z_ned = −z` (velocity and acceleration alike),
//! `yaw_ned = π/2 − ψ` wrapped to (−π, π], `yawspeed = −ψ̇`. The
//! acceleration is the model's world acceleration `R·(0, 0, F/mt) − g`.
//! After the plan's end the rows hold the end state as hover keeps it
//! (the grid's last point is the first at or after the end).

use super::flight::{self, FlightSample, Tail};
use crate::error::Result;
use quadplan_core::{Plan, Problem, Simulator};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::fmt::Write as _;

/// Rows per second.
pub const RATE_HZ: f64 = 50.0;

/// The CSV header.
pub const HEADER: &str = "timestamp_us,x,y,z,vx,vy,vz,ax,ay,az,yaw,yawspeed";

/// An ENU vector in NED.
pub fn ned(v: [f64; 3]) -> [f64; 3] {
    [v[1], v[0], -v[2]]
}

/// An ENU yaw (from east, counter-clockwise) as NED yaw (from north,
/// clockwise), in (−π, π].
pub fn ned_yaw(yaw: f64) -> f64 {
    let mut y = (FRAC_PI_2 - yaw).rem_euclid(TAU);
    if y > PI {
        y -= TAU;
    }
    y
}

/// One setpoint in local NED: what a CSV row and a `TrajectorySetpoint`
/// carry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setpoint {
    /// Position, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Acceleration (the model's), m/s².
    pub acceleration: [f64; 3],
    /// Yaw, rad, in (−π, π].
    pub yaw: f64,
    /// Yaw rate about NED z, rad/s.
    pub yawspeed: f64,
}

/// The setpoint of `s`.
pub fn setpoint(problem: &Problem, s: &FlightSample) -> Setpoint {
    Setpoint {
        position: ned([
            s.state.pos_in_world.x,
            s.state.pos_in_world.y,
            s.state.pos_in_world.z,
        ]),
        velocity: ned(flight::world_velocity(&s.state)),
        acceleration: ned(flight::world_acceleration(problem, &s.state, &s.actuators)),
        yaw: ned_yaw(s.state.rotation.z),
        yawspeed: -flight::yaw_rate(&s.state),
    }
}

/// One CSV row of `s`.
fn row(problem: &Problem, s: &FlightSample) -> String {
    let sp = setpoint(problem, s);
    let mut line = format!("{}", (s.time_secs * 1e6).round() as u64);
    for x in sp
        .position
        .iter()
        .chain(&sp.velocity)
        .chain(&sp.acceleration)
    {
        let _ = write!(line, ",{x:?}");
    }
    let _ = write!(line, ",{:?},{:?}", sp.yaw, sp.yawspeed);
    line
}

/// The 50 Hz grid of the flight: the points before the end, then the first
/// at or after it (hovering from the end state after the end).
pub fn samples(problem: &Problem, sim: &dyn Simulator, plan: &Plan) -> Result<Vec<FlightSample>> {
    flight::sample(problem, sim, plan, 1.0 / RATE_HZ, Tail::Hover)
}

/// The CSV text and its row count.
pub fn export(problem: &Problem, sim: &dyn Simulator, plan: &Plan) -> Result<(String, usize)> {
    let samples = samples(problem, sim, plan)?;
    let mut out = String::from(HEADER);
    out.push('\n');
    for s in &samples {
        out.push_str(&row(problem, s));
        out.push('\n');
    }
    Ok((out, samples.len()))
}
