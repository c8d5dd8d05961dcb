//! The messages the bag carries, as serde structs whose fields are the
//! `.msg` fields in order, so that the `cdr` crate writes them in ROS 2's
//! CDR layout: fixed arrays (`float32[3]`) as Rust arrays with no length,
//! sequences (`T[]`) as `Vec`s with their `uint32` count, strings with their
//! `uint32` length counting the closing NUL, each primitive aligned to its
//! size from the start of the data after the encapsulation header.

use crate::error::{ExportError, Result};
use serde::Serialize;

/// `builtin_interfaces/msg/Time` (also `Duration`'s layout).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, in [0, 1e9).
    pub nanosec: u32,
}

/// `builtin_interfaces/msg/Duration`.
pub type Duration = Time;

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Header {
    /// The stamp.
    pub stamp: Time,
    /// The frame.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Point` and `Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Point`.
pub type Point = Vector3;

/// `geometry_msgs/msg/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Pose {
    /// Position.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Clone, Debug, Serialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// `geometry_msgs/msg/Transform`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Transform {
    /// Translation.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`.
#[derive(Clone, Debug, Serialize)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// The child's pose in the parent.
    pub transform: Transform,
}

/// `geometry_msgs/msg/Twist`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Twist {
    /// Linear part.
    pub linear: Vector3,
    /// Angular part.
    pub angular: Vector3,
}

/// `nav_msgs/msg/Path`.
#[derive(Clone, Debug, Serialize)]
pub struct Path {
    /// Stamp and frame.
    pub header: Header,
    /// The poses.
    pub poses: Vec<PoseStamped>,
}

/// `trajectory_msgs/msg/MultiDOFJointTrajectoryPoint`.
#[derive(Clone, Debug, Serialize)]
pub struct MultiDofJointTrajectoryPoint {
    /// One transform per joint.
    pub transforms: Vec<Transform>,
    /// One velocity per joint.
    pub velocities: Vec<Twist>,
    /// One acceleration per joint.
    pub accelerations: Vec<Twist>,
    /// From the header's stamp.
    pub time_from_start: Duration,
}

/// `trajectory_msgs/msg/MultiDOFJointTrajectory`.
#[derive(Clone, Debug, Serialize)]
pub struct MultiDofJointTrajectory {
    /// Stamp (the trajectory's start) and frame.
    pub header: Header,
    /// The joints.
    pub joint_names: Vec<String>,
    /// The points.
    pub points: Vec<MultiDofJointTrajectoryPoint>,
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Clone, Debug, Serialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

/// `std_msgs/msg/ColorRGBA`.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct ColorRgba {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

/// `sensor_msgs/msg/CompressedImage`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CompressedImage {
    /// Stamp and frame.
    pub header: Header,
    /// The format.
    pub format: String,
    /// The image.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/UVCoordinate`.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `visualization_msgs/msg/MeshFile`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct MeshFile {
    /// The file's name.
    pub filename: String,
    /// The file.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id in the namespace.
    pub id: i32,
    /// [`marker::CUBE`] and the others.
    #[serde(rename = "type")]
    pub kind: i32,
    /// [`marker::ADD`] and the others.
    pub action: i32,
    /// Pose in the frame.
    pub pose: Pose,
    /// Size (cube, cube list), point size (points), scale (triangles).
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRgba,
    /// 0: forever.
    pub lifetime: Duration,
    /// Re-transformed every frame.
    pub frame_locked: bool,
    /// The points (lists).
    pub points: Vec<Point>,
    /// Per-point colours, or none.
    pub colors: Vec<ColorRgba>,
    /// Texture URI.
    pub texture_resource: String,
    /// Embedded texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UvCoordinate>,
    /// Text.
    pub text: String,
    /// Mesh URI.
    pub mesh_resource: String,
    /// Embedded mesh.
    pub mesh_file: MeshFile,
    /// Use the mesh's materials.
    pub mesh_use_embedded_materials: bool,
}

/// `visualization_msgs/msg/Marker`'s constants that the bag uses.
pub mod marker {
    /// One box.
    pub const CUBE: i32 = 1;
    /// One sphere (an ellipsoid of diameters `scale`).
    pub const SPHERE: i32 = 2;
    /// A polyline through `points`, `scale.x` wide.
    pub const LINE_STRIP: i32 = 4;
    /// Boxes of one size at `points`.
    pub const CUBE_LIST: i32 = 6;
    /// Points of `scale.x` by `scale.y`.
    pub const POINTS: i32 = 8;
    /// Triangles, three `points` each.
    pub const TRIANGLE_LIST: i32 = 11;
    /// Add or modify.
    pub const ADD: i32 = 0;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Clone, Debug, Serialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

/// `px4_msgs/msg/TrajectorySetpoint`: local NED.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TrajectorySetpoint {
    /// PX4's time, µs (0: PX4 stamps it on arrival).
    pub timestamp: u64,
    /// Position, m.
    pub position: [f32; 3],
    /// Velocity, m/s.
    pub velocity: [f32; 3],
    /// Acceleration, m/s².
    pub acceleration: [f32; 3],
    /// Jerk, m/s³ (NaN: not given).
    pub jerk: [f32; 3],
    /// Yaw, rad, in (−π, π].
    pub yaw: f32,
    /// Yaw rate about NED z, rad/s.
    pub yawspeed: f32,
}

/// `px4_msgs/msg/OffboardControlMode`: which setpoints PX4 follows.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct OffboardControlMode {
    /// PX4's time, µs (0: PX4 stamps it on arrival).
    pub timestamp: u64,
    /// Position.
    pub position: bool,
    /// Velocity.
    pub velocity: bool,
    /// Acceleration.
    pub acceleration: bool,
    /// Attitude.
    pub attitude: bool,
    /// Body rates.
    pub body_rate: bool,
    /// Thrust and torque.
    pub thrust_and_torque: bool,
    /// Actuators.
    pub direct_actuator: bool,
}

/// `value` in CDR, little-endian, after the 4-byte encapsulation header
/// (`00 01 00 00`: CDR_LE, no options), as rmw writes a message. (The
/// `cdr` crate fails only on a sequence of unknown length, a size limit or
/// a multi-byte `char`, none of which these structs have.)
pub fn cdr<T: Serialize>(value: &T) -> Result<Vec<u8>> {
    cdr::serialize::<_, _, cdr::CdrLe>(value, cdr::Infinite)
        .map_err(|e| ExportError::Unsupported(format!("CDR encoding: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdr_aligns_from_after_the_encapsulation_header_and_counts_the_nul() {
        let h = Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "map".into(),
        };
        let b = cdr(&PoseStamped {
            header: h,
            pose: Pose::default(),
        })
        .unwrap();
        assert_eq!(&b[..4], &[0, 1, 0, 0]);
        let d = &b[4..];
        assert_eq!(&d[..8], &[1, 0, 0, 0, 2, 0, 0, 0]);
        // "map" and its NUL: length 4.
        assert_eq!(&d[8..16], &[4, 0, 0, 0, b'm', b'a', b'p', 0]);
        // Doubles aligned to 8 from the data's start: 16 is.
        assert_eq!(d.len(), 16 + 7 * 8);
        assert_eq!(&d[16 + 6 * 8..], &1.0f64.to_le_bytes());
        let o = cdr(&OffboardControlMode {
            position: true,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(o.len(), 4 + 8 + 7);
        assert_eq!(o[12], 1);
    }
}
