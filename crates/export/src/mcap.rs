//! `export mcap`: the plan as an MCAP file (mcap.dev spec, version 0) that
//! Foxglove and Lichtblick open without set-up, written here by hand:
//! uncompressed and unchunked, JSON messages with JSON Schema schemas,
//! a summary section (schemas, channels, statistics) and CRCs.
//!
//! Channels (times from the plan's start at 0):
//!
//! * `/scene` (`foxglove.SceneUpdate`, once at 0): the obstacles (cubes for
//!   boxes, triangle lists for meshes) and the planned path as a line strip;
//! * `/pose` (`foxglove.PoseInFrame`) and `/tf` (`foxglove.FrameTransform`,
//!   `world` → `body`) at 100 Hz and at the end;
//! * `/state` (`quadplan.State`): the 12 states and 4 actuators per sample,
//!   for plots;
//! * `/steps` (`quadplan.Step`, with `--log`): one message per line of a
//!   `plan --log` step log, at the step's elapsed time;
//! * `/moving` (`foxglove.SceneUpdate`, only for a scene with
//!   `[[scene.moving]]`): at every time of `/pose`, one entity per moving
//!   obstacle (its id the obstacle's name, a cube or a sphere where
//!   [`MovingObstacle::position_at`] puts it then); its path is a line
//!   strip of entity `moving_paths` in `/scene`.
//!
//! A scene without moving obstacles writes neither `/moving` nor
//! `moving_paths`.

use super::flight::{self, Tail};
use crate::error::Result;
use nalgebra::{Rotation3, UnitQuaternion};
use quadplan_core::math::world_from_body;
use quadplan_core::{MovingObstacle, MovingShape, ObstacleShape, Plan, Problem, Simulator};
use serde_json::{Value, json};

/// Samples per second of the pose, transform and state channels.
pub const RATE_HZ: f64 = 100.0;

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const STATISTICS: u8 = 0x0B;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// CRC-32 (IEEE, as zlib and the MCAP spec).
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Record bodies, little-endian as the spec says.
#[derive(Default)]
struct Body(Vec<u8>);

impl Body {
    fn u16(mut self, v: u16) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    fn u32(mut self, v: u32) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    fn u64(mut self, v: u64) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    fn str(self, s: &str) -> Self {
        self.bytes(s.as_bytes())
    }
    fn bytes(mut self, b: &[u8]) -> Self {
        self.0.extend((b.len() as u32).to_le_bytes());
        self.0.extend(b);
        self
    }
    fn raw(mut self, b: &[u8]) -> Self {
        self.0.extend(b);
        self
    }
}

fn record(out: &mut Vec<u8>, opcode: u8, body: Body) {
    out.push(opcode);
    out.extend((body.0.len() as u64).to_le_bytes());
    out.extend(body.0);
}

/// A channel: topic, schema name and its JSON Schema.
struct Channel {
    topic: &'static str,
    schema: &'static str,
    definition: Value,
}

fn vec3_schema() -> Value {
    json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}})
}

fn time_schema() -> Value {
    json!({"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

fn quat_schema() -> Value {
    json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}})
}

fn pose_schema() -> Value {
    json!({"type": "object", "properties": {"position": vec3_schema(), "orientation": quat_schema()}})
}

fn color_schema() -> Value {
    json!({"type": "object", "properties": {"r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}})
}

fn scene_update_schema() -> Value {
    let list = |items: Value| json!({"type": "array", "items": items});
    let cube = json!({"type": "object", "properties": {"pose": pose_schema(), "size": vec3_schema(), "color": color_schema()}});
    let line = json!({"type": "object", "properties": {
        "type": {"type": "integer", "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"},
        "pose": pose_schema(), "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"},
        "points": list(vec3_schema()), "color": color_schema(), "colors": list(color_schema()),
        "indices": list(json!({"type": "integer"}))}});
    let triangles = json!({"type": "object", "properties": {
        "pose": pose_schema(), "points": list(vec3_schema()), "color": color_schema(),
        "colors": list(color_schema()), "indices": list(json!({"type": "integer"}))}});
    let entity = json!({"type": "object", "properties": {
        "timestamp": time_schema(), "frame_id": {"type": "string"}, "id": {"type": "string"},
        "lifetime": time_schema(), "frame_locked": {"type": "boolean"},
        "metadata": list(json!({"type": "object", "properties": {"key": {"type": "string"}, "value": {"type": "string"}}})),
        "arrows": list(json!({})), "cubes": list(cube), "spheres": list(json!({})),
        "cylinders": list(json!({})), "lines": list(line), "triangles": list(triangles),
        "texts": list(json!({})), "models": list(json!({}))}});
    json!({"title": "foxglove.SceneUpdate", "type": "object", "properties": {
        "deletions": list(json!({})), "entities": list(entity)}})
}

/// The channels in order: `/scene`, `/pose`, `/tf`, `/state`, then
/// `/steps` with a step log and `/moving` with moving obstacles (a
/// message's `channel` indexes this list).
fn channels(with_steps: bool, with_moving: bool) -> Vec<Channel> {
    let mut c = vec![
        Channel {
            topic: "/scene",
            schema: "foxglove.SceneUpdate",
            definition: scene_update_schema(),
        },
        Channel {
            topic: "/pose",
            schema: "foxglove.PoseInFrame",
            definition: json!({"title": "foxglove.PoseInFrame", "type": "object", "properties": {
                "timestamp": time_schema(), "frame_id": {"type": "string"}, "pose": pose_schema()}}),
        },
        Channel {
            topic: "/tf",
            schema: "foxglove.FrameTransform",
            definition: json!({"title": "foxglove.FrameTransform", "type": "object", "properties": {
                "timestamp": time_schema(), "parent_frame_id": {"type": "string"},
                "child_frame_id": {"type": "string"}, "translation": vec3_schema(),
                "rotation": quat_schema()}}),
        },
        Channel {
            topic: "/state",
            schema: "quadplan.State",
            definition: state_schema(),
        },
    ];
    if with_steps {
        c.push(Channel {
            topic: "/steps",
            schema: "quadplan.Step",
            definition: json!({"title": "quadplan.Step", "type": "object",
                "description": "one planner step, as a line of `plan --log`"}),
        });
    }
    if with_moving {
        c.push(Channel {
            topic: "/moving",
            schema: "foxglove.SceneUpdate",
            definition: scene_update_schema(),
        });
    }
    c
}

/// The names of the state channel's numbers, in SPEC order.
pub const STATE_FIELDS: [&str; 16] = [
    "x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r", "d1", "d2", "d3", "d4",
];

fn state_schema() -> Value {
    let mut props = serde_json::Map::new();
    props.insert(
        "t".into(),
        json!({"type": "number", "description": "s from the plan's start"}),
    );
    props.insert("segment".into(), json!({"type": "integer"}));
    for f in STATE_FIELDS {
        props.insert(f.into(), json!({"type": "number"}));
    }
    json!({"title": "quadplan.State", "type": "object", "properties": props,
        "description": "position (world, m), roll pitch yaw (rad), body velocity (m/s), body rates (rad/s), rotor commands"})
}

fn stamp(t: f64) -> Value {
    let ns = (t * 1e9).round().max(0.0) as u64;
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn v3(x: f64, y: f64, z: f64) -> Value {
    json!({"x": x, "y": y, "z": z})
}

fn quat(rotation: &quadplan_core::math::Vec3) -> Value {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        world_from_body(rotation),
    ));
    json!({"x": q.i, "y": q.j, "z": q.k, "w": q.w})
}

fn identity_pose() -> Value {
    json!({"position": v3(0.0, 0.0, 0.0), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

fn scene_update(problem: &Problem, path: &[[f64; 3]]) -> Value {
    let mut cubes = Vec::new();
    let mut spheres = Vec::new();
    let mut triangles = Vec::new();
    let grey = json!({"r": 0.6, "g": 0.6, "b": 0.65, "a": 0.8});
    for o in problem.scene.obstacles() {
        match &o.shape {
            ObstacleShape::Box(b) => cubes.push(json!({
                "pose": {"position": v3((b.min[0] + b.max[0]) / 2.0, (b.min[1] + b.max[1]) / 2.0, (b.min[2] + b.max[2]) / 2.0),
                         "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                "size": v3(b.max[0] - b.min[0], b.max[1] - b.min[1], b.max[2] - b.min[2]),
                "color": grey,
            })),
            ObstacleShape::Mesh {
                vertices,
                triangles: tris,
            } => {
                let points: Vec<Value> = tris
                    .iter()
                    .flatten()
                    .map(|&i| {
                        let v = vertices[i as usize];
                        v3(v[0], v[1], v[2])
                    })
                    .collect();
                triangles.push(json!({"pose": identity_pose(), "points": points, "color": grey,
                    "colors": [], "indices": []}));
            }
            ObstacleShape::Balls {
                centres, radius, ..
            } => spheres.extend(centres.iter().map(|c| {
                json!({"pose": {"position": v3(c[0], c[1], c[2]),
                                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                       "size": v3(2.0 * radius, 2.0 * radius, 2.0 * radius), "color": grey})
            })),
            ObstacleShape::Leaves { boxes, transform } => {
                // Each leaf is axis-aligned in the map's frame: its centre
                // and size scaled, its centre moved by the transform, its
                // cube turned with it.
                let r = quadplan_core::math::Vec3::from(transform.rotation);
                let turn = world_from_body(&r);
                let shift = quadplan_core::math::Vec3::from(transform.translation);
                let s = transform.scale;
                for b in boxes {
                    let c = quadplan_core::math::Vec3::new(
                        (b.min[0] + b.max[0]) / 2.0 * s[0],
                        (b.min[1] + b.max[1]) / 2.0 * s[1],
                        (b.min[2] + b.max[2]) / 2.0 * s[2],
                    );
                    let w = turn * c + shift;
                    let size = |k: usize| (b.max[k] - b.min[k]) * s[k];
                    cubes.push(json!({
                        "pose": {"position": v3(w.x, w.y, w.z), "orientation": quat(&r)},
                        "size": v3(size(0), size(1), size(2)),
                        "color": grey,
                    }));
                }
            }
        }
    }
    let line = json!({"type": 0, "pose": identity_pose(), "thickness": 0.02, "scale_invariant": false,
        "points": path.iter().map(|p| v3(p[0], p[1], p[2])).collect::<Vec<_>>(),
        "color": {"r": 1.0, "g": 0.55, "b": 0.0, "a": 1.0}, "colors": [], "indices": []});
    let entity = |id: &str,
                  cubes: Vec<Value>,
                  spheres: Vec<Value>,
                  lines: Vec<Value>,
                  triangles: Vec<Value>| {
        json!({"timestamp": stamp(0.0), "frame_id": "world", "id": id,
            "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": [],
            "arrows": [], "cubes": cubes, "spheres": spheres, "cylinders": [], "lines": lines,
            "triangles": triangles, "texts": [], "models": []})
    };
    json!({"deletions": [], "entities": [
        entity("obstacles", cubes, spheres, vec![], triangles),
        entity("path", vec![], vec![], vec![line], vec![]),
    ]})
}

/// The moving obstacles' colour: purple, as the app draws them.
fn moving_color() -> Value {
    json!({"r": 0.55, "g": 0.25, "b": 0.75, "a": 0.9})
}

/// A `/scene` entity of the moving obstacles' paths, one line strip
/// through each one's waypoints; `None` without moving obstacles.
fn moving_paths(moving: &[MovingObstacle]) -> Option<Value> {
    if moving.is_empty() {
        return None;
    }
    let lines: Vec<Value> = moving
        .iter()
        .map(|o| {
            let points: Vec<Value> = o
                .path
                .iter()
                .map(|w| v3(w.position[0], w.position[1], w.position[2]))
                .collect();
            json!({"type": 0, "pose": identity_pose(), "thickness": 0.01, "scale_invariant": false,
                "points": points, "color": {"r": 0.8, "g": 0.7, "b": 0.88, "a": 0.6},
                "colors": [], "indices": []})
        })
        .collect();
    Some(
        json!({"timestamp": stamp(0.0), "frame_id": "world", "id": "moving_paths",
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": lines,
        "triangles": [], "texts": [], "models": []}),
    )
}

/// A `/moving` message: each moving obstacle where it is at plan time
/// `t`, one entity each (id its name), a cube or a sphere (Foxglove's
/// `SpherePrimitive`: a pose and a size, the diameter on every axis).
pub fn moving_update(moving: &[MovingObstacle], t: f64) -> Value {
    let entities: Vec<Value> = moving
        .iter()
        .map(|o| {
            let c = o.position_at(t);
            let pose = json!({"position": v3(c.x, c.y, c.z),
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}});
            let (cubes, spheres) = match o.shape {
                MovingShape::Box { size } => (
                    vec![json!({"pose": pose, "size": v3(size[0], size[1], size[2]), "color": moving_color()})],
                    vec![],
                ),
                MovingShape::Sphere { radius } => {
                    let d = 2.0 * radius;
                    (
                        vec![],
                        vec![json!({"pose": pose, "size": v3(d, d, d), "color": moving_color()})],
                    )
                }
            };
            json!({"timestamp": stamp(t), "frame_id": "world", "id": o.name,
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false,
                "metadata": [{"key": "repeat", "value": o.repeat.name()}],
                "arrows": [], "cubes": cubes, "spheres": spheres, "cylinders": [], "lines": [],
                "triangles": [], "texts": [], "models": []})
        })
        .collect();
    json!({"deletions": [], "entities": entities})
}

/// A message to write: channel index, time, JSON.
struct Message {
    channel: usize,
    time_secs: f64,
    data: Value,
}

/// The MCAP bytes and the number of messages. `steps`: the lines of a step
/// log (already parsed), each with its `elapsed` seconds.
pub fn export(
    problem: &Problem,
    sim: &dyn Simulator,
    plan: &Plan,
    steps: &[(f64, Value)],
) -> Result<(Vec<u8>, usize)> {
    let samples = flight::sample(problem, sim, plan, 1.0 / RATE_HZ, Tail::End)?;
    let path: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| {
            let p = s.state.pos_in_world;
            [p.x, p.y, p.z]
        })
        .collect();
    let moving = problem.scene.moving();
    let mut scene = scene_update(problem, &path);
    if let (Some(paths), Some(entities)) = (moving_paths(moving), scene["entities"].as_array_mut())
    {
        entities.push(paths);
    }
    let mut messages = vec![Message {
        channel: 0,
        time_secs: 0.0,
        data: scene,
    }];
    let moving_channel = if steps.is_empty() { 4 } else { 5 };
    let mut segment = 0;
    let mut seg_end = plan.segments.first().map_or(0.0, |s| s.duration);
    for s in &samples {
        while segment + 1 < plan.segments.len() && s.time_secs >= seg_end - 1e-9 {
            segment += 1;
            seg_end += plan.segments[segment].duration;
        }
        let p = s.state.pos_in_world;
        let q = quat(&s.state.rotation);
        let ts = stamp(s.time_secs);
        messages.push(Message {
            channel: 1,
            time_secs: s.time_secs,
            data: json!({"timestamp": ts, "frame_id": "world",
                "pose": {"position": v3(p.x, p.y, p.z), "orientation": q}}),
        });
        messages.push(Message {
            channel: 2,
            time_secs: s.time_secs,
            data: json!({"timestamp": ts, "parent_frame_id": "world", "child_frame_id": "body",
                "translation": v3(p.x, p.y, p.z), "rotation": q}),
        });
        let mut state = serde_json::Map::new();
        state.insert("t".into(), json!(s.time_secs));
        state.insert("segment".into(), json!(segment));
        let values = s.state.to_array();
        for (k, f) in STATE_FIELDS.iter().enumerate() {
            let v = if k < 12 {
                values[k]
            } else {
                s.actuators.0[k - 12]
            };
            state.insert((*f).into(), json!(v));
        }
        messages.push(Message {
            channel: 3,
            time_secs: s.time_secs,
            data: Value::Object(state),
        });
        if !moving.is_empty() {
            messages.push(Message {
                channel: moving_channel,
                time_secs: s.time_secs,
                data: moving_update(moving, s.time_secs),
            });
        }
    }
    for (t, step) in steps {
        messages.push(Message {
            channel: 4,
            time_secs: *t,
            data: step.clone(),
        });
    }
    messages.sort_by(|a, b| a.time_secs.total_cmp(&b.time_secs));
    let n = messages.len();
    let channels = channels(!steps.is_empty(), !moving.is_empty());
    Ok((write(&channels, &messages), n))
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

fn schema(out: &mut Vec<u8>, i: usize, c: &Channel) {
    record(
        out,
        op::SCHEMA,
        Body::default()
            .u16((i + 1) as u16)
            .str(c.schema)
            .str("jsonschema")
            .bytes(c.definition.to_string().as_bytes()),
    );
}

/// Channel `i` uses schema `i` (both numbered from 1).
fn channel(out: &mut Vec<u8>, i: usize, c: &Channel) {
    let id = (i + 1) as u16;
    record(
        out,
        op::CHANNEL,
        Body::default()
            .u16(id)
            .u16(id)
            .str(c.topic)
            .str("json")
            .u32(0),
    );
}

fn write(channels: &[Channel], messages: &[Message]) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    record(
        &mut out,
        op::HEADER,
        Body::default().str("").str("quadplan-cli export mcap"),
    );
    for (i, c) in channels.iter().enumerate() {
        schema(&mut out, i, c);
        channel(&mut out, i, c);
    }
    let mut counts = vec![0u64; channels.len()];
    for m in messages {
        let seq = counts[m.channel] as u32;
        counts[m.channel] += 1;
        let t = ns(m.time_secs);
        record(
            &mut out,
            op::MESSAGE,
            Body::default()
                .u16((m.channel + 1) as u16)
                .u32(seq)
                .u64(t)
                .u64(t)
                .raw(m.data.to_string().as_bytes()),
        );
    }
    let data_crc = crc32(&out[MAGIC.len()..]);
    record(&mut out, op::DATA_END, Body::default().u32(data_crc));
    let summary_start = out.len() as u64;
    for (i, c) in channels.iter().enumerate() {
        schema(&mut out, i, c);
    }
    let channels_start = out.len() as u64;
    for (i, c) in channels.iter().enumerate() {
        channel(&mut out, i, c);
    }
    let stats_start = out.len() as u64;
    let mut per_channel = Body::default();
    for (i, n) in counts.iter().enumerate() {
        per_channel = per_channel.u16((i + 1) as u16).u64(*n);
    }
    let (first, last) = (
        messages.first().map_or(0, |m| ns(m.time_secs)),
        messages.last().map_or(0, |m| ns(m.time_secs)),
    );
    record(
        &mut out,
        op::STATISTICS,
        Body::default()
            .u64(messages.len() as u64)
            .u16(channels.len() as u16)
            .u32(channels.len() as u32)
            .u32(0)
            .u32(0)
            .u32(0)
            .u64(first)
            .u64(last)
            .bytes(&per_channel.0),
    );
    let stats_len = out.len() as u64 - stats_start;
    let offsets_start = out.len() as u64;
    for (opcode, start, len) in [
        (op::SCHEMA, summary_start, channels_start - summary_start),
        (op::CHANNEL, channels_start, stats_start - channels_start),
        (op::STATISTICS, stats_start, stats_len),
    ] {
        record(
            &mut out,
            op::SUMMARY_OFFSET,
            Body::default().raw(&[opcode]).u64(start).u64(len),
        );
    }
    // Footer: summary start, summary offset start, then the CRC of the
    // summary section through the footer's fields before it.
    let mut footer = Vec::new();
    footer.push(op::FOOTER);
    footer.extend(20u64.to_le_bytes());
    footer.extend(summary_start.to_le_bytes());
    footer.extend(offsets_start.to_le_bytes());
    let mut crc_input = out[summary_start as usize..].to_vec();
    crc_input.extend(&footer);
    footer.extend(crc32(&crc_input).to_le_bytes());
    out.extend(footer);
    out.extend(MAGIC);
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn crc32_is_the_ieee_one() {
        assert_eq!(super::crc32(b"123456789"), 0xCBF4_3926);
    }
}
