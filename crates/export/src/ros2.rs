//! `export ros2`: the flight as a rosbag2 file in MCAP that `ros2 bag info`
//! and `ros2 bag play` take, for PX4 (through the uXRCE-DDS agent) and
//! RViz.
//!
//! The file is what rosbag2's MCAP storage writes: header profile `ros2`,
//! one schema per type with encoding `ros2msg` (the `.msg` text with every
//! dependency's appended, [`definitions::full_text`]), channels with
//! message encoding `cdr` and the metadata `offered_qos_profiles` (rosbag2's
//! YAML, integer policies as Humble writes and Jazzy reads), messages in
//! CDR little-endian after the 4-byte encapsulation header
//! ([`messages::cdr`], the `cdr` crate), in uncompressed chunks with
//! message and chunk indexes (rosbag2 reads in time order through them),
//! statistics and CRCs (the `mcap` crate's writer). Definitions: ROS 2
//! [`definitions::ROS_DISTRO`], px4_msgs [`definitions::PX4_MSGS_RELEASE`].
//!
//! Time: the bag starts at `start` ([`crate::Options::start_time_secs`]):
//! [`LEAD_IN_SECS`] of PX4 heartbeat and setpoints holding the start pose,
//! then the plan, whose time 0 is `start + LEAD_IN_SECS`. Log and publish
//! times are the stamps. Topics (frame `map` is our world, ENU as REP 103;
//! `base_link` our body, FLU):
//!
//! * `/fmu/in/trajectory_setpoint` (`px4_msgs/msg/TrajectorySetpoint`) and
//!   `/fmu/in/offboard_control_mode` (`px4_msgs/msg/OffboardControlMode`,
//!   position, velocity and acceleration on), both every 20 ms from
//!   `start`, the heartbeat first at each time: during the lead-in the
//!   start's position and yaw with zero velocity, acceleration and yaw
//!   rate; then [`crate::px4::setpoint`] of the flight's 50 Hz grid (local
//!   NED), jerk NaN. Their `timestamp` is 0, which PX4's uXRCE-DDS client
//!   replaces with its time on arrival (a stamp of the bag's clock would
//!   be read as the agent's). The topic names follow px4_msgs' rule for
//!   message versions ([`definitions::px4_topic`]): both are version 0, so
//!   unsuffixed.
//! * `/tf` (`tf2_msgs/msg/TFMessage`, `map` → `base_link`) every 10 ms from
//!   `start`: the start pose during the lead-in, then the flight's 100 Hz
//!   grid up to its first point at or after the end.
//! * `/quadplan/path` (`nav_msgs/msg/Path`) and `/quadplan/trajectory`
//!   (`trajectory_msgs/msg/MultiDOFJointTrajectory`, joint `base_link`,
//!   stamped at the plan's start, `time_from_start` from it), once at
//!   `start`, from the flight every 10 ms and at its end: poses; world
//!   velocity and angular velocity; the model's world acceleration and
//!   angular acceleration.
//! * `/quadplan/obstacles` ([`markers`]), once at `start`.
//! * `/quadplan/moving_obstacles` (`visualization_msgs/msg/MarkerArray`,
//!   only for a scene with `[[scene.moving]]`), at every `/tf` time: each
//!   moving obstacle where it is then ([`markers::moving`]; during the
//!   lead-in where it is at the plan's time 0).
//!
//! The path, the trajectory and the obstacles are latched: their QoS is
//! transient-local with depth 1, so `ros2 bag play` offers them so and a
//! late RViz display that asks for transient-local gets them.

pub mod definitions;
pub mod markers;
pub mod messages;

use super::flight::{self, FlightSample, Tail};
use super::px4;
use crate::error::{ExportError, Result};
use messages::*;
use nalgebra::{Rotation3, UnitQuaternion};
use quadplan_core::math::{Vec3, world_from_body};
use quadplan_core::{Plan, Problem, Simulator};
use std::collections::BTreeMap;

/// Setpoints and heartbeats per second.
pub const SETPOINT_RATE_HZ: f64 = px4::RATE_HZ;

/// Transforms per second.
pub const TF_RATE_HZ: f64 = 100.0;

/// The heartbeat and setpoints at the start pose before the flight, s.
pub const LEAD_IN_SECS: f64 = 1.0;

/// The world frame.
pub const FRAME: &str = "map";

/// The body frame.
pub const BODY_FRAME: &str = "base_link";

/// The Header record's library.
const LIBRARY: &str = "quadplan export ros2";

/// A topic: name, type and whether it is latched.
struct Topic {
    name: String,
    ty: &'static str,
    latched: bool,
    depth: u32,
}

/// The channels in their order (a message's `channel` indexes it); the
/// moving obstacles' last, only `with_moving`.
fn topics(with_moving: bool) -> Vec<Topic> {
    let px4 = |base: &str, ty: &'static str| Topic {
        name: definitions::px4_topic(base, ty),
        ty,
        latched: false,
        depth: 10,
    };
    let ros = |name: &str, ty: &'static str, latched: bool, depth: u32| Topic {
        name: name.into(),
        ty,
        latched,
        depth,
    };
    let mut topics = vec![
        px4(
            "/fmu/in/offboard_control_mode",
            "px4_msgs/msg/OffboardControlMode",
        ),
        px4(
            "/fmu/in/trajectory_setpoint",
            "px4_msgs/msg/TrajectorySetpoint",
        ),
        ros("/tf", "tf2_msgs/msg/TFMessage", false, 100),
        ros("/quadplan/path", "nav_msgs/msg/Path", true, 1),
        ros(
            "/quadplan/trajectory",
            "trajectory_msgs/msg/MultiDOFJointTrajectory",
            true,
            1,
        ),
        ros(
            "/quadplan/obstacles",
            "visualization_msgs/msg/MarkerArray",
            true,
            1,
        ),
    ];
    if with_moving {
        topics.push(ros(
            MOVING_TOPIC,
            "visualization_msgs/msg/MarkerArray",
            false,
            100,
        ));
    }
    topics
}

/// The moving obstacles' topic.
pub const MOVING_TOPIC: &str = "/quadplan/moving_obstacles";

/// Channel indexes, as [`topics`] orders them.
mod channel {
    pub const HEARTBEAT: usize = 0;
    pub const SETPOINT: usize = 1;
    pub const TF: usize = 2;
    pub const PATH: usize = 3;
    pub const TRAJECTORY: usize = 4;
    pub const OBSTACLES: usize = 5;
    pub const MOVING: usize = 6;
}

/// `offered_qos_profiles` as rosbag2 writes it (one offer): reliable,
/// keep-last `depth`, volatile or transient-local, automatic liveliness,
/// every duration infinite. Integer policies (rmw's enums) as metadata
/// version 8 and Humble write them; Jazzy reads both forms.
pub fn qos_yaml(latched: bool, depth: u32) -> String {
    const INFINITE: &str = "\n    sec: 9223372036\n    nsec: 854775807";
    format!(
        "- history: 1\n  depth: {depth}\n  reliability: 1\n  durability: {}\n  deadline:{INFINITE}\n  lifespan:{INFINITE}\n  liveliness: 1\n  liveliness_lease_duration:{INFINITE}\n  avoid_ros_namespace_conventions: false",
        if latched { 1 } else { 2 }
    )
}

/// A message to write: nanoseconds, channel index, CDR bytes.
struct Out {
    ns: u64,
    channel: usize,
    data: Vec<u8>,
}

/// `t` seconds in nanoseconds.
fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

fn stamp(ns: u64) -> Time {
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

fn header(ns: u64) -> Header {
    Header {
        stamp: stamp(ns),
        frame_id: FRAME.into(),
    }
}

/// The body's orientation in `map` (`world_from_body` as a quaternion).
pub fn quaternion(rotation: &Vec3) -> Quaternion {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        world_from_body(rotation),
    ));
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

fn pose(s: &FlightSample) -> Pose {
    let p = s.state.pos_in_world;
    Pose {
        position: vector([p.x, p.y, p.z]),
        orientation: quaternion(&s.state.rotation),
    }
}

fn f32s(v: [f64; 3]) -> [f32; 3] {
    v.map(|x| x as f32)
}

/// The heartbeat and the setpoint at `at`, heartbeat first.
fn px4_pair(out: &mut Vec<Out>, at: u64, sp: &px4::Setpoint) -> Result<()> {
    let mode = OffboardControlMode {
        timestamp: 0,
        position: true,
        velocity: true,
        acceleration: true,
        ..Default::default()
    };
    out.push(Out {
        ns: at,
        channel: channel::HEARTBEAT,
        data: cdr(&mode)?,
    });
    let msg = TrajectorySetpoint {
        timestamp: 0,
        position: f32s(sp.position),
        velocity: f32s(sp.velocity),
        acceleration: f32s(sp.acceleration),
        jerk: [f32::NAN; 3],
        yaw: sp.yaw as f32,
        yawspeed: sp.yawspeed as f32,
    };
    out.push(Out {
        ns: at,
        channel: channel::SETPOINT,
        data: cdr(&msg)?,
    });
    Ok(())
}

/// The PX4 topics: the lead-in at the start pose, then the 50 Hz grid.
fn px4_messages(
    problem: &Problem,
    grid: &[FlightSample],
    start: u64,
    out: &mut Vec<Out>,
) -> Result<usize> {
    let step = ns(1.0 / SETPOINT_RATE_HZ);
    let lead = (LEAD_IN_SECS * SETPOINT_RATE_HZ).round() as u64;
    let first = px4::setpoint(problem, &grid[0]);
    let hold = px4::Setpoint {
        velocity: [0.0; 3],
        acceleration: [0.0; 3],
        yawspeed: 0.0,
        ..first
    };
    for k in 0..lead {
        px4_pair(out, start + k * step, &hold)?;
    }
    let flight_start = start + ns(LEAD_IN_SECS);
    for s in grid {
        px4_pair(
            out,
            flight_start + ns(s.time_secs),
            &px4::setpoint(problem, s),
        )?;
    }
    Ok(lead as usize + grid.len())
}

fn transform(at: u64, pose: &Pose) -> Result<Vec<u8>> {
    cdr(&TfMessage {
        transforms: vec![TransformStamped {
            header: header(at),
            child_frame_id: BODY_FRAME.into(),
            transform: Transform {
                translation: pose.position,
                rotation: pose.orientation,
            },
        }],
    })
}

/// `/tf`: the start pose during the lead-in, then the 100 Hz grid.
fn tf_messages(grid: &[FlightSample], start: u64, out: &mut Vec<Out>) -> Result<usize> {
    let step = ns(1.0 / TF_RATE_HZ);
    let lead = (LEAD_IN_SECS * TF_RATE_HZ).round() as u64;
    let first = pose(&grid[0]);
    for k in 0..lead {
        let at = start + k * step;
        out.push(Out {
            ns: at,
            channel: channel::TF,
            data: transform(at, &first)?,
        });
    }
    let flight_start = start + ns(LEAD_IN_SECS);
    for s in grid {
        let at = flight_start + ns(s.time_secs);
        out.push(Out {
            ns: at,
            channel: channel::TF,
            data: transform(at, &pose(s))?,
        });
    }
    Ok(lead as usize + grid.len())
}

/// `/quadplan/moving_obstacles` at `/tf`'s times: during the lead-in
/// where the obstacles are at plan time 0, then at each time of the grid.
fn moving_messages(
    problem: &Problem,
    grid: &[FlightSample],
    start: u64,
    out: &mut Vec<Out>,
) -> Result<usize> {
    let moving = problem.scene.moving();
    if moving.is_empty() {
        return Ok(0);
    }
    let step = ns(1.0 / TF_RATE_HZ);
    let lead = (LEAD_IN_SECS * TF_RATE_HZ).round() as u64;
    let flight_start = start + ns(LEAD_IN_SECS);
    let times = (0..lead).map(|k| (start + k * step, 0.0)).chain(
        grid.iter()
            .map(|s| (flight_start + ns(s.time_secs), s.time_secs)),
    );
    let mut n = 0;
    for (at, t) in times {
        out.push(Out {
            ns: at,
            channel: channel::MOVING,
            data: cdr(&markers::moving(moving, t, &header(at)))?,
        });
        n += 1;
    }
    Ok(n)
}

/// The world-frame twist and acceleration of `s`: linear, then angular.
fn motion(problem: &Problem, s: &FlightSample) -> (Twist, Twist) {
    let r = world_from_body(&s.state.rotation);
    let w = r * s.state.ang_vel_in_body;
    let dw = r * Vec3::from(flight::body_angular_acceleration(
        problem,
        &s.state,
        &s.actuators,
    ));
    (
        Twist {
            linear: vector(flight::world_velocity(&s.state)),
            angular: vector([w.x, w.y, w.z]),
        },
        Twist {
            linear: vector(flight::world_acceleration(problem, &s.state, &s.actuators)),
            angular: vector([dw.x, dw.y, dw.z]),
        },
    )
}

/// `/quadplan/path` and `/quadplan/trajectory`, both at `start`.
fn plan_messages(
    problem: &Problem,
    samples: &[FlightSample],
    start: u64,
    out: &mut Vec<Out>,
) -> Result<()> {
    let flight_start = start + ns(LEAD_IN_SECS);
    let path = Path {
        header: header(start),
        poses: samples
            .iter()
            .map(|s| PoseStamped {
                header: header(flight_start + ns(s.time_secs)),
                pose: pose(s),
            })
            .collect(),
    };
    let points = samples
        .iter()
        .map(|s| {
            let p = pose(s);
            let (velocity, acceleration) = motion(problem, s);
            MultiDofJointTrajectoryPoint {
                transforms: vec![Transform {
                    translation: p.position,
                    rotation: p.orientation,
                }],
                velocities: vec![velocity],
                accelerations: vec![acceleration],
                time_from_start: stamp(ns(s.time_secs)),
            }
        })
        .collect();
    let trajectory = MultiDofJointTrajectory {
        header: header(flight_start),
        joint_names: vec![BODY_FRAME.into()],
        points,
    };
    out.push(Out {
        ns: start,
        channel: channel::PATH,
        data: cdr(&path)?,
    });
    out.push(Out {
        ns: start,
        channel: channel::TRAJECTORY,
        data: cdr(&trajectory)?,
    });
    Ok(())
}

fn mcap_error(e: mcap::McapError) -> ExportError {
    ExportError::Unsupported(format!("writing the MCAP file: {e}"))
}

/// The MCAP bytes of `messages` (sorted by time) on `topics`.
fn write(topics: &[Topic], messages: &[Out]) -> Result<Vec<u8>> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .library(LIBRARY)
        .compression(None)
        .create(std::io::Cursor::new(Vec::new()))
        .map_err(mcap_error)?;
    let mut ids = Vec::new();
    for t in topics {
        let text = definitions::full_text(t.ty).ok_or_else(|| {
            ExportError::Unsupported(format!("no embedded definition of {}", t.ty))
        })?;
        let schema = w
            .add_schema(t.ty, "ros2msg", text.as_bytes())
            .map_err(mcap_error)?;
        let metadata = BTreeMap::from([(
            "offered_qos_profiles".to_string(),
            qos_yaml(t.latched, t.depth),
        )]);
        ids.push(
            w.add_channel(schema, &t.name, "cdr", &metadata)
                .map_err(mcap_error)?,
        );
    }
    let mut sequence = vec![0u32; topics.len()];
    for m in messages {
        let header = mcap::records::MessageHeader {
            channel_id: ids[m.channel],
            sequence: sequence[m.channel],
            log_time: m.ns,
            publish_time: m.ns,
        };
        sequence[m.channel] += 1;
        w.write_to_known_channel(&header, &m.data)
            .map_err(mcap_error)?;
    }
    w.finish().map_err(mcap_error)?;
    Ok(w.into_inner().into_inner())
}

/// The latest start time whose stamps `builtin_interfaces/Time` (int32
/// seconds) still holds after a flight of `duration` s.
fn latest_start(duration: f64) -> f64 {
    f64::from(i32::MAX) - LEAD_IN_SECS - duration - 1.0
}

/// The bag's bytes and the report's lines. `start_time_secs`: the bag's
/// first stamp (ROS time, s).
pub fn export(
    problem: &Problem,
    sim: &dyn Simulator,
    plan: &Plan,
    start_time_secs: f64,
) -> Result<(Vec<u8>, Vec<String>)> {
    let latest = latest_start(plan.duration_secs());
    if !(0.0..=latest).contains(&start_time_secs) {
        return Err(ExportError::Unsupported(format!(
            "the start time {start_time_secs} s is outside [0, {latest}] s (builtin_interfaces/Time holds int32 seconds)"
        )));
    }
    let start = ns(start_time_secs);
    let setpoints = px4::samples(problem, sim, plan)?;
    let tf_grid = flight::sample(problem, sim, plan, 1.0 / TF_RATE_HZ, Tail::Hover)?;
    let samples = flight::sample(problem, sim, plan, 1.0 / TF_RATE_HZ, Tail::End)?;
    if setpoints.is_empty() || samples.is_empty() {
        return Err(ExportError::NothingToFly(
            "the flight has no samples".into(),
        ));
    }
    let mut out = Vec::new();
    let obstacles = markers::obstacles(problem, &header(start));
    out.push(Out {
        ns: start,
        channel: channel::OBSTACLES,
        data: cdr(&obstacles.array)?,
    });
    plan_messages(problem, &samples, start, &mut out)?;
    let n_setpoints = px4_messages(problem, &setpoints, start, &mut out)?;
    let n_tf = tf_messages(&tf_grid, start, &mut out)?;
    let n_moving = moving_messages(problem, &tf_grid, start, &mut out)?;
    // Stable: at one time the order above (the heartbeat before its setpoint).
    out.sort_by_key(|m| m.ns);
    let topics = topics(n_moving > 0);
    let bytes = write(&topics, &out)?;
    let mut report = vec![
        format!(
            "ros2: rosbag2 (MCAP, CDR) of {} messages on {} topics from {start_time_secs} s (ROS 2 {} and px4_msgs {} definitions)",
            out.len(),
            topics.len(),
            definitions::ROS_DISTRO,
            definitions::PX4_MSGS_RELEASE
        ),
        format!(
            "{} and {}: {n_setpoints} each at {SETPOINT_RATE_HZ} Hz, the first {LEAD_IN_SECS} s at the start pose; the plan starts at {} s",
            topics[channel::SETPOINT].name,
            topics[channel::HEARTBEAT].name,
            start_time_secs + LEAD_IN_SECS
        ),
        format!(
            "/tf {FRAME} -> {BODY_FRAME}: {n_tf} at {TF_RATE_HZ} Hz; /quadplan/path and /quadplan/trajectory: {} poses",
            samples.len()
        ),
        format!(
            "/quadplan/obstacles (transient local): {}",
            if obstacles.report.is_empty() {
                "no obstacles".to_string()
            } else {
                obstacles.report.join(", ")
            }
        ),
    ];
    if n_moving > 0 {
        report.push(format!(
            "{MOVING_TOPIC}: {n_moving} MarkerArrays at {TF_RATE_HZ} Hz, a CUBE or SPHERE for each of the {} moving obstacle(s)",
            problem.scene.moving().len()
        ));
    }
    Ok((bytes, report))
}
