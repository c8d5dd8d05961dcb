//! The message definitions the bag embeds, and the `ros2msg` text of a
//! schema: the type's `.msg` text with every dependency's appended, the way
//! rosbag2 writes it (`LocalMessageDefinitionSource::get_full_text` in
//! rosbag2_cpp; its docs/message_definition_encoding.md).
//!
//! The `.msg` files under `crates/export/src/ros2/interfaces/` hold each
//! type's constants and fields as published, without the comments (which
//! the encoding lets a writer leave out): ROS 2 Jazzy's `common_interfaces`
//! 5.3.5 (std, geometry, nav, trajectory, sensor and visualization
//! messages), `rcl_interfaces`' builtin_interfaces 2.0.2 and `geometry2`'s
//! tf2_msgs 0.36.4, whose wire layout Humble's shares; and px4_msgs
//! [`PX4_MSGS_RELEASE`].

use std::collections::BTreeSet;

/// The px4_msgs release whose `TrajectorySetpoint` and
/// `OffboardControlMode` the bag embeds. The texts are the same on
/// release/1.16 (v1.16.0 to v1.16.2) and release/1.18; v1.15's lack only
/// the `MESSAGE_VERSION` constant (same wire layout).
pub const PX4_MSGS_RELEASE: &str = "v1.17.0";

/// The ROS 2 distribution whose definitions the bag embeds.
pub const ROS_DISTRO: &str = "jazzy";

/// `(package, type, the text of interfaces/package/msg/type.msg)`.
macro_rules! msg {
    ($package:literal, $ty:literal) => {
        (
            $package,
            $ty,
            include_str!(concat!("interfaces/", $package, "/msg/", $ty, ".msg")),
        )
    };
}

/// Every embedded type: package, name and `.msg` text.
const INTERFACES: &[(&str, &str, &str)] = &[
    msg!("px4_msgs", "TrajectorySetpoint"),
    msg!("px4_msgs", "OffboardControlMode"),
    msg!("builtin_interfaces", "Time"),
    msg!("builtin_interfaces", "Duration"),
    msg!("std_msgs", "Header"),
    msg!("std_msgs", "ColorRGBA"),
    msg!("geometry_msgs", "Point"),
    msg!("geometry_msgs", "Vector3"),
    msg!("geometry_msgs", "Quaternion"),
    msg!("geometry_msgs", "Pose"),
    msg!("geometry_msgs", "PoseStamped"),
    msg!("geometry_msgs", "Transform"),
    msg!("geometry_msgs", "TransformStamped"),
    msg!("geometry_msgs", "Twist"),
    msg!("nav_msgs", "Path"),
    msg!("trajectory_msgs", "MultiDOFJointTrajectory"),
    msg!("trajectory_msgs", "MultiDOFJointTrajectoryPoint"),
    msg!("tf2_msgs", "TFMessage"),
    msg!("sensor_msgs", "CompressedImage"),
    msg!("visualization_msgs", "UVCoordinate"),
    msg!("visualization_msgs", "MeshFile"),
    msg!("visualization_msgs", "MarkerArray"),
    msg!("visualization_msgs", "Marker"),
];

/// rosbag2's primitive field types (not dependencies).
const PRIMITIVES: [&str; 14] = [
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string",
];

/// The 80 `=` of the delimiter line.
const DELIMITER: &str =
    "================================================================================";

/// `pkg/Type` or `pkg/msg/Type` as (package, type).
fn split(name: &str) -> Option<(&str, &str)> {
    let mut parts = name.split('/');
    match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some(p), Some(t), None, None) => Some((p, t)),
        (Some(p), Some("msg"), Some(t), None) => Some((p, t)),
        _ => None,
    }
}

/// The `.msg` text of a type (`pkg/Type` or `pkg/msg/Type`), if embedded.
pub fn msg_text(name: &str) -> Option<&'static str> {
    let (package, ty) = split(name)?;
    INTERFACES
        .iter()
        .find(|(p, t, _)| *p == package && *t == ty)
        .map(|(_, _, text)| *text)
}

/// The field types a `.msg` text names, as rosbag2 finds them: the first
/// word of each line (`[A-Za-z0-9_/]+`, an array suffix allowed, then
/// white space), primitives left out, a type without a package taken as
/// `package`'s; in byte order, as its `std::set` iterates.
fn dependencies(text: &str, package: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let line = line.trim_start();
        let end = line
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '/'))
            .unwrap_or(line.len());
        let (ty, rest) = line.split_at(end);
        let rest = match rest.strip_prefix('[') {
            Some(r) => match r.find(']') {
                Some(close) => &r[close + 1..],
                None => continue,
            },
            None => rest,
        };
        if ty.is_empty() || !rest.starts_with(char::is_whitespace) || PRIMITIVES.contains(&ty) {
            continue;
        }
        out.insert(if ty.contains('/') {
            ty.to_string()
        } else {
            format!("{package}/{ty}")
        });
    }
    out
}

/// The `ros2msg` schema text of `root` (`pkg/msg/Type`): its `.msg` text,
/// then depth-first each dependency not yet written, after a blank line,
/// the 80 `=` and `MSG: pkg/Type` (the name as the field wrote it). `None`
/// if a type on the way is not embedded.
pub fn full_text(root: &str) -> Option<String> {
    fn append(name: &str, seen: &mut BTreeSet<String>, out: &mut String) -> Option<()> {
        let text = msg_text(name)?;
        out.push_str(text);
        let (package, _) = split(name)?;
        for dep in dependencies(text, package) {
            if seen.insert(dep.clone()) {
                out.push('\n');
                out.push_str(DELIMITER);
                out.push_str("\nMSG: ");
                out.push_str(&dep);
                out.push('\n');
                append(&dep, seen, out)?;
            }
        }
        Some(())
    }
    let mut out = String::new();
    append(root, &mut BTreeSet::new(), &mut out)?;
    Some(out)
}

/// The `MESSAGE_VERSION` constant of a px4_msgs type (0 where it has none).
pub fn message_version(name: &str) -> u32 {
    msg_text(name)
        .into_iter()
        .flat_map(str::lines)
        .find_map(|l| {
            let rest = l.trim().strip_prefix("uint32 MESSAGE_VERSION")?;
            rest.trim().strip_prefix('=')?.trim().parse().ok()
        })
        .unwrap_or(0)
}

/// The ROS 2 topic of a PX4 topic by px4_msgs' rule for message versions
/// (PX4 v1.16 on): `TOPIC_vN` for a message whose `MESSAGE_VERSION` N is
/// above 0, the name as it is for version 0 or none.
pub fn px4_topic(base: &str, message: &str) -> String {
    match message_version(message) {
        0 => base.to_string(),
        n => format!("{base}_v{n}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schema_appends_each_dependency_once_depth_first_in_name_order() {
        let text = full_text("visualization_msgs/msg/MarkerArray").unwrap();
        let headers: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        // Marker's fields in byte order, each followed by its own new ones.
        assert_eq!(
            headers,
            [
                "visualization_msgs/Marker",
                "builtin_interfaces/Duration",
                "geometry_msgs/Point",
                "geometry_msgs/Pose",
                "geometry_msgs/Quaternion",
                "geometry_msgs/Vector3",
                "sensor_msgs/CompressedImage",
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "std_msgs/ColorRGBA",
                "visualization_msgs/MeshFile",
                "visualization_msgs/UVCoordinate",
            ]
        );
        assert!(text.starts_with("Marker[] markers\n\n=====") && text.ends_with("float32 v\n"));
        assert_eq!(
            text.matches(&format!("\n\n{DELIMITER}\nMSG: ")).count(),
            headers.len()
        );
    }

    #[test]
    fn every_embedded_type_resolves_and_px4_topics_keep_their_names_at_version_0() {
        for (p, t, _) in INTERFACES {
            assert!(full_text(&format!("{p}/msg/{t}")).is_some(), "{p}/{t}");
        }
        assert_eq!(message_version("px4_msgs/msg/TrajectorySetpoint"), 0);
        assert_eq!(
            px4_topic(
                "/fmu/in/trajectory_setpoint",
                "px4_msgs/msg/TrajectorySetpoint"
            ),
            "/fmu/in/trajectory_setpoint"
        );
        assert_eq!(full_text("px4_msgs/msg/Nothing"), None);
    }
}
