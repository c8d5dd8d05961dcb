//! Planning problems and the problem file format (TOML).
//!
//! ```toml
//! name = "wall between start and goal"
//! [quadrotor]             # defaults as in crate::Quadrotor
//! arm_length = 0.15
//! [start]
//! position = [6.0, 1.0, 1.0]
//! rotation = [0.0, 0.0, 0.0]          # roll, pitch, yaw, rad; default 0
//! velocity = [0.0, 0.0, 0.0]          # body frame; default 0
//! angular_velocity = [0.0, 0.0, 0.0]  # default 0
//! [goal]
//! position = [1.0, 1.0, 1.0]
//! [scene]
//! file = "room.obj"                   # relative to this file: .obj, .stl, .ply, .gltf, .glb, .dae
//! files = ["hall.stl", "shelf.glb"]   # several meshes
//! points = { file = "scan.pcd", radius = 0.05 }  # .pcd, .ply, .xyz: a ball per point
//! # points = { bag = "scan.mcap", topic = "/points", radius = 0.05, messages = "first" }  # ROS 2 PointCloud2
//! octomap = "map.bt"                  # OctoMap binary tree: a box per occupied leaf
//! # octomap = { bag = "map.mcap", topic = "/octomap_binary" }  # ROS 2 octomap_msgs/Octomap
//! transform = { scale = 1.0, translation = [0.0, 0.0, 0.0], rotation = [0.0, 0.0, 0.0] }  # files' frame to this one
//! boxes = [ { min = [4.0, 0.0, 0.0], max = [4.1, 2.0, 2.0] } ]
//! bounds = { min = [-1.0, -3.0, 0.0], max = [7.0, 7.0, 3.0] }
//! ```

use crate::limits::Limits;
use crate::maps;
pub use crate::maps::bag::{BagTopic, Messages};
use crate::math::Vec3;
use crate::params::nearest;
use crate::quadrotor::Quadrotor;
use crate::scene::moving::{MovingObstacle, MovingShape, Repeat, Waypoint};
use crate::scene::{Bounds, Obstacle, Scale, Scene, Transform, scale_error};
use crate::state::State;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Padding of the default workspace around the scene, start and goal, m.
pub const DEFAULT_BOUNDS_PADDING: f64 = 1.0;

/// A file could not be used: which file, where in it, and what is wrong.
/// Holds every problem found, not only the first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoadError {
    /// The file.
    pub file: PathBuf,
    /// Each problem: its place (line and column, from 1) where known, and
    /// what is wrong.
    pub errors: Vec<(Option<(usize, usize)>, String)>,
}

impl LoadError {
    /// One problem at one place.
    pub fn at(file: &Path, place: Option<(usize, usize)>, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            errors: vec![(place, message.into())],
        }
    }
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (place, message)) in self.errors.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{}", self.file.display())?;
            if let Some((line, column)) = place {
                write!(f, ":{line}:{column}")?;
            }
            write!(f, ": {message}")?;
        }
        Ok(())
    }
}

impl std::error::Error for LoadError {}

/// A planning problem: go from `start` to `goal` through `scene` inside
/// `bounds`, with this quadrotor.
#[derive(Clone, Debug)]
pub struct Problem {
    /// A one-line name.
    pub name: String,
    /// Physical properties.
    pub quadrotor: Quadrotor,
    /// Start state.
    pub start: State,
    /// Goal state.
    pub goal: State,
    /// Obstacles.
    pub scene: Scene,
    /// The workspace: positions must stay inside.
    pub bounds: Bounds,
    /// How the scene was written, so the problem can be saved again.
    pub source: SceneSource,
    /// The limits every moment of a plan must hold (`[limits]`; none by
    /// default).
    pub limits: Limits,
}

/// How a problem's scene was given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneSource {
    /// The mesh file (`file`) as written in the problem (relative to it).
    pub file: Option<PathBuf>,
    /// More mesh files (`files`).
    pub files: Vec<PathBuf>,
    /// A point cloud (a file or a bag's topic) and its balls' radius
    /// (`points`).
    pub points: Option<PointsSource>,
    /// An OctoMap binary tree: a `.bt` file or a bag's topic (`octomap`).
    pub octomap: Option<MapSource>,
    /// From the files' frame to the problem's (`transform`); boxes are not
    /// moved.
    pub transform: Option<Transform>,
    /// The directory relative paths start from.
    pub base_dir: PathBuf,
    /// Inline boxes.
    pub boxes: Vec<Bounds>,
    /// Bounds as written, if they were.
    pub bounds: Option<Bounds>,
    /// Obstacles moving on known paths (`[[scene.moving]]`; see
    /// [`moving`](crate::scene::moving)); the scene holds the same.
    pub moving: Vec<MovingObstacle>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProblem {
    name: Option<String>,
    quadrotor: Option<Spanned<Quadrotor>>,
    start: Spanned<RawState>,
    goal: Spanned<RawState>,
    limits: Option<Spanned<Limits>>,
    scene: Option<RawScene>,
}

#[derive(Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
struct RawState {
    position: [f64; 3],
    #[serde(default)]
    rotation: [f64; 3],
    #[serde(default)]
    velocity: [f64; 3],
    #[serde(default)]
    angular_velocity: [f64; 3],
}

impl RawState {
    fn to_state(&self) -> State {
        State {
            pos_in_world: Vec3::from(self.position),
            rotation: Vec3::from(self.rotation),
            vel_in_body: Vec3::from(self.velocity),
            ang_vel_in_body: Vec3::from(self.angular_velocity),
        }
    }

    fn from_state(s: &State) -> Self {
        let a = |v: &Vec3| [v.x, v.y, v.z];
        Self {
            position: a(&s.pos_in_world),
            rotation: a(&s.rotation),
            velocity: a(&s.vel_in_body),
            angular_velocity: a(&s.ang_vel_in_body),
        }
    }
}

/// A point cloud named by a problem: `points = { file = "scan.pcd",
/// radius = 0.05 }`, or a ROS 2 bag's topic: `points = { bag =
/// "scan.mcap", topic = "/points", radius = 0.05, messages = "first" }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawPoints", into = "RawPoints")]
pub struct PointsSource {
    /// The file or the bag's topic, relative to the problem.
    pub from: MapSource,
    /// Radius of the ball around each point, m.
    pub radius: f64,
}

/// Where a map is read from: a file, or a topic of a ROS 2 bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MapSource {
    /// A map file, relative to the problem.
    File(PathBuf),
    /// A topic of a rosbag2 bag (an `.mcap` file or a bag directory).
    Bag(BagTopic),
}

impl MapSource {
    /// The file or the bag, as written (relative to the problem).
    pub fn path(&self) -> &Path {
        match self {
            MapSource::File(f) => f,
            MapSource::Bag(b) => &b.bag,
        }
    }

    /// The file or the bag, to rewrite it.
    pub fn path_mut(&mut self) -> &mut PathBuf {
        match self {
            MapSource::File(f) => f,
            MapSource::Bag(b) => &mut b.bag,
        }
    }
}

/// `points = { ... }` as written.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPoints {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    file: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bag: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    topic: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    messages: Option<Messages>,
    radius: f64,
}

impl TryFrom<RawPoints> for PointsSource {
    type Error = String;

    fn try_from(r: RawPoints) -> Result<Self, String> {
        let from = match (r.file, r.bag) {
            (Some(_), Some(_)) => Err("give `file` or `bag`, not both".to_string()),
            (Some(_), None) if r.topic.is_some() || r.messages.is_some() => {
                Err("`topic` and `messages` go with `bag`, not `file`".into())
            }
            (Some(f), None) => Ok(MapSource::File(f)),
            (None, Some(bag)) => match r.topic {
                Some(topic) => Ok(MapSource::Bag(BagTopic {
                    bag,
                    topic,
                    messages: r.messages.unwrap_or_default(),
                })),
                None => Err(
                    "`bag` needs `topic` (its sensor_msgs/msg/PointCloud2 topic, e.g. \"/points\")"
                        .into(),
                ),
            },
            (None, None) => Err(
                "needs `file` (a .pcd, .ply or .xyz cloud) or `bag` (a ROS 2 bag, with `topic`)"
                    .into(),
            ),
        };
        Ok(Self {
            from: from.map_err(|m| format!("scene.points: {m}"))?,
            radius: r.radius,
        })
    }
}

impl From<PointsSource> for RawPoints {
    fn from(p: PointsSource) -> Self {
        let mut raw = RawPoints {
            file: None,
            bag: None,
            topic: None,
            messages: None,
            radius: p.radius,
        };
        match p.from {
            MapSource::File(f) => raw.file = Some(f),
            MapSource::Bag(b) => {
                raw.bag = Some(b.bag);
                raw.topic = Some(b.topic);
                raw.messages = (b.messages != Messages::First).then_some(b.messages);
            }
        }
        raw
    }
}

/// A bag's topic as written: `{ bag = "map.mcap", topic = "/octomap_binary" }`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBagTopic {
    bag: PathBuf,
    topic: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    messages: Option<Messages>,
}

/// A `MapSource` is written as a path (`"map.bt"`) or a bag's topic
/// (`{ bag = ..., topic = ..., messages = ... }`).
impl Serialize for MapSource {
    fn serialize<S: serde::Serializer>(&self, out: S) -> Result<S::Ok, S::Error> {
        match self {
            MapSource::File(f) => f.serialize(out),
            MapSource::Bag(b) => RawBagTopic {
                bag: b.bag.clone(),
                topic: b.topic.clone(),
                messages: (b.messages != Messages::First).then_some(b.messages),
            }
            .serialize(out),
        }
    }
}

impl<'de> Deserialize<'de> for MapSource {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = MapSource;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a file name, or a bag's topic { bag = \"map.mcap\", topic = \"/octomap_binary\" }")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<MapSource, E> {
                Ok(MapSource::File(PathBuf::from(v)))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<MapSource, A::Error> {
                let raw =
                    RawBagTopic::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(MapSource::Bag(BagTopic {
                    bag: raw.bag,
                    topic: raw.topic,
                    messages: raw.messages.unwrap_or_default(),
                }))
            }
        }
        d.deserialize_any(V)
    }
}

/// Which map key of `[scene]` a loading error belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MapKey {
    File,
    Files(usize),
    Points,
    Octomap,
}

impl SceneSource {
    /// Loads every map file the source names (not the boxes), with the
    /// key each error belongs to.
    fn load_maps(&self) -> (Vec<Obstacle>, Vec<(MapKey, String)>) {
        let t = self.transform.unwrap_or_default();
        let mut obstacles = Vec::new();
        let mut errors = Vec::new();
        let meshes = self
            .file
            .iter()
            .map(|f| (MapKey::File, "scene.file", f))
            .chain(
                self.files
                    .iter()
                    .enumerate()
                    .map(|(i, f)| (MapKey::Files(i), "scene.files", f)),
            );
        for (key, name, f) in meshes {
            match crate::maps::mesh_obstacles(&self.base_dir.join(f), &t) {
                Ok(mut list) => obstacles.append(&mut list),
                Err(m) => errors.push((key, format!("{name}: {m}"))),
            }
        }
        if let Some(p) = &self.points {
            let path = self.base_dir.join(p.from.path());
            let read = match &p.from {
                MapSource::File(_) => maps::cloud_obstacle(&path, p.radius, &t),
                MapSource::Bag(topic) => maps::bag_cloud_obstacle(&path, topic, p.radius, &t),
            };
            match read {
                Ok(o) => obstacles.push(o),
                Err(m) => errors.push((MapKey::Points, format!("scene.points: {m}"))),
            }
        }
        if let Some(f) = &self.octomap {
            let path = self.base_dir.join(f.path());
            let read = match f {
                MapSource::File(_) => maps::octomap_obstacle(&path, &t),
                MapSource::Bag(topic) => maps::bag_octomap_obstacle(&path, topic, &t),
            };
            match read {
                Ok(o) => obstacles.push(o),
                Err(m) => errors.push((MapKey::Octomap, format!("scene.octomap: {m}"))),
            }
        }
        (obstacles, errors)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    file: Option<Spanned<String>>,
    #[serde(default)]
    files: Vec<Spanned<String>>,
    points: Option<Spanned<PointsSource>>,
    octomap: Option<Spanned<MapSource>>,
    transform: Option<Spanned<RawTransform>>,
    #[serde(default)]
    boxes: Vec<Spanned<Bounds>>,
    bounds: Option<Spanned<Bounds>>,
    #[serde(default)]
    moving: Vec<Spanned<RawMoving>>,
}

/// One `[[scene.moving]]` as written, each key with its place.
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawMoving {
    #[serde(rename = "box", skip_serializing_if = "Option::is_none")]
    box_shape: Option<Spanned<RawMovingBox>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sphere: Option<Spanned<f64>>,
    path: Spanned<Vec<Spanned<Waypoint>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    repeat: Option<Spanned<Repeat>>,
}

/// `box = { size = [x, y, z] }` of a moving obstacle.
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawMovingBox {
    size: [f64; 3],
}

impl RawMoving {
    /// As written, for saving.
    fn from_obstacle(o: &MovingObstacle) -> Self {
        let (box_shape, sphere) = match o.shape {
            MovingShape::Box { size } => (Some(Spanned::new(0..0, RawMovingBox { size })), None),
            MovingShape::Sphere { radius } => (None, Some(Spanned::new(0..0, radius))),
        };
        Self {
            box_shape,
            sphere,
            path: Spanned::new(
                0..0,
                o.path.iter().map(|w| Spanned::new(0..0, *w)).collect(),
            ),
            repeat: (o.repeat != Repeat::Hold).then(|| Spanned::new(0..0, o.repeat)),
        }
    }

    /// The obstacle it describes (named `name`), or each problem with the
    /// place of the value it is about.
    fn obstacle(
        &self,
        name: String,
        whole: Range<usize>,
    ) -> Result<MovingObstacle, Vec<(Range<usize>, String)>> {
        let shape = match (&self.box_shape, &self.sphere) {
            (Some(b), None) => MovingShape::Box {
                size: b.get_ref().size,
            },
            (None, Some(r)) => MovingShape::Sphere {
                radius: *r.get_ref(),
            },
            (Some(_), Some(_)) => {
                return Err(vec![(
                    whole,
                    format!("{name}: give either box or sphere, not both"),
                )]);
            }
            (None, None) => {
                return Err(vec![(
                    whole,
                    format!(
                        "{name}: give its shape: box = {{ size = [x, y, z] }} or sphere = radius"
                    ),
                )]);
            }
        };
        let path = self.path.get_ref().iter().map(|w| *w.get_ref()).collect();
        let repeat = self.repeat.as_ref().map_or(Repeat::Hold, |r| *r.get_ref());
        MovingObstacle::new(name.clone(), shape, path, repeat).map_err(|errors| {
            errors
                .into_iter()
                .map(|m| (self.span_of(&m, &whole), format!("{name}.{m}")))
                .collect()
        })
    }

    /// Where the value an error message of [`MovingObstacle::errors`] is
    /// about was written (its message starts with the key).
    fn span_of(&self, message: &str, whole: &Range<usize>) -> Range<usize> {
        let waypoint = |i: usize| self.path.get_ref().get(i).map(Spanned::span);
        let index = |m: &str| -> Option<usize> { m.split(']').next()?.parse().ok() };
        let found = if message.starts_with("box") {
            self.box_shape.as_ref().map(Spanned::span)
        } else if message.starts_with("sphere") {
            self.sphere.as_ref().map(Spanned::span)
        } else if message.starts_with("repeat") {
            self.repeat.as_ref().map(Spanned::span)
        } else if let Some(rest) = message.strip_prefix("path[") {
            // "path[i] to path[j]" is about the later waypoint.
            let i = match rest.find("to path[") {
                Some(k) => index(&rest[k + "to path[".len()..]),
                None => index(rest),
            };
            i.and_then(waypoint)
        } else if message.starts_with("path") {
            Some(self.path.span())
        } else {
            None
        };
        found.unwrap_or_else(|| whole.clone())
    }
}

/// `[scene] transform` as written, each key with its place.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTransform {
    scale: Option<Spanned<Scale>>,
    translation: Option<[f64; 3]>,
    rotation: Option<[f64; 3]>,
}

impl RawTransform {
    fn transform(&self) -> Transform {
        let d = Transform::default();
        Transform {
            scale: self.scale.as_ref().map_or(d.scale, |s| s.get_ref().0),
            translation: self.translation.unwrap_or(d.translation),
            rotation: self.rotation.unwrap_or(d.rotation),
        }
    }
}

/// Where the key whose value starts at `value` begins (`key = value`, the
/// key `key`), or `value` itself when it is not written just before.
fn key_before(text: &str, value: usize, key: &str) -> usize {
    let before = &text[..value.min(text.len())];
    let Some(eq) = before.trim_end().strip_suffix('=') else {
        return value;
    };
    match eq.trim_end().strip_suffix(key) {
        Some(rest) => rest.len(),
        None => value,
    }
}

/// Line and column (from 1) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// The span of the key a `"TABLE.KEY ..."` message names (`prefix` is
/// `"TABLE."`), found in the table that starts at `table`; `table` itself
/// when the key is not written there.
fn key_span(text: &str, table: Range<usize>, message: &str, prefix: &str) -> Range<usize> {
    let Some(key) = message.strip_prefix(prefix).and_then(|m| {
        m.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .next()
    }) else {
        return table;
    };
    // The span may cover only the `[quadrotor]` header: read on to the
    // next table header.
    let body = &text[table.start.min(text.len())..];
    let mut offset = 0;
    for (i, line) in body.split_inclusive('\n').enumerate() {
        let trimmed = line.trim_start();
        if i > 0 && trimmed.starts_with('[') {
            break;
        }
        if let Some(rest) = trimmed.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            let start = table.start + offset + (line.len() - trimmed.len());
            return start..start + key.len();
        }
        offset += line.len();
    }
    table
}

/// serde's "unknown field `x`, expected one of `a`, `b`" with a hint.
fn with_suggestion(message: &str) -> String {
    let message = message.trim_end();
    let Some(rest) = message.strip_prefix("unknown field `") else {
        return message.to_string();
    };
    let Some((field, expected)) = rest.split_once('`') else {
        return message.to_string();
    };
    let valid: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    match nearest(field, &valid) {
        Some(n) => format!(
            "unknown key `{field}`; did you mean `{n}`? (valid: {})",
            valid.join(", ")
        ),
        None => format!("unknown key `{field}` (valid: {})", valid.join(", ")),
    }
}

pub use crate::scene::MAX_COORDINATE;

/// What is wrong with `b` as a problem's bounds, if anything.
fn bounds_error(b: &Bounds) -> Option<String> {
    let bad = b
        .min
        .iter()
        .chain(&b.max)
        .any(|v| !v.is_finite() || v.abs() > MAX_COORDINATE)
        || (0..3).any(|i| b.max[i] <= b.min[i]);
    bad.then(|| {
        format!(
            "scene.bounds {:?}–{:?} must be finite, within ±{MAX_COORDINATE:e} m, with max above min on every axis",
            b.min, b.max
        )
    })
}

/// Errors with their place (line and column) in the problem file.
type Errors = Vec<(Option<(usize, usize)>, String)>;

/// The start's and goal's numbers checked, and the `[quadrotor]` and
/// `[limits]` tables read and validated, each error at its key.
fn read_tables(raw: &RawProblem, text: &str) -> (Quadrotor, Limits, Errors) {
    let mut errors: Errors = Vec::new();
    let place = |span: Range<usize>| Some(line_col(text, span.start));
    for (which, s) in [("start", &raw.start), ("goal", &raw.goal)] {
        let r = s.get_ref();
        for (key, v) in [
            ("position", r.position),
            ("rotation", r.rotation),
            ("velocity", r.velocity),
            ("angular_velocity", r.angular_velocity),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                errors.push((
                    place(s.span()),
                    format!("{which}.{key} {v:?} holds a NaN or infinite number"),
                ));
            }
        }
    }
    let quadrotor = raw
        .quadrotor
        .as_ref()
        .map(|q| *q.get_ref())
        .unwrap_or_default();
    if let Some(q) = &raw.quadrotor {
        let list = quadrotor.validate().err().unwrap_or_default();
        errors.extend(
            list.into_iter()
                .chain(quadrotor.planning_errors())
                .map(|m| (place(key_span(text, q.span(), &m, "quadrotor.")), m)),
        );
    }

    let limits = raw
        .limits
        .as_ref()
        .map(|l| *l.get_ref())
        .unwrap_or_default();
    if let Some(l) = &raw.limits {
        errors.extend(
            limits
                .validate()
                .into_iter()
                .map(|m| (place(key_span(text, l.span(), &m, "limits.")), m)),
        );
    }
    (quadrotor, limits, errors)
}

impl Problem {
    /// A problem built in code. `bounds: None` takes the scene, start and
    /// goal padded by [`DEFAULT_BOUNDS_PADDING`]. Fails with every problem
    /// found (see [`Problem::validate`]).
    pub fn new(
        name: impl Into<String>,
        quadrotor: Quadrotor,
        start: State,
        goal: State,
        boxes: Vec<Bounds>,
        bounds: Option<Bounds>,
    ) -> Result<Self, Vec<String>> {
        let obstacles = boxes
            .iter()
            .enumerate()
            .map(|(i, b)| Obstacle::new_box(format!("scene.boxes[{i}]"), *b))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| vec![e])?;
        let source = SceneSource {
            boxes,
            bounds,
            ..SceneSource::default()
        };
        let problem = Self::assemble(
            name.into(),
            quadrotor,
            start,
            goal,
            Scene::new(obstacles),
            source,
            Limits::default(),
        );
        let errors = problem.validate();
        if errors.is_empty() {
            Ok(problem)
        } else {
            Err(errors)
        }
    }

    /// This problem with `limits`; fails with every problem found (see
    /// [`Problem::validate`]: bad values, a start or goal beyond a limit).
    pub fn with_limits(mut self, limits: Limits) -> Result<Self, Vec<String>> {
        self.limits = limits;
        let errors = self.validate();
        if errors.is_empty() {
            Ok(self)
        } else {
            Err(errors)
        }
    }

    fn assemble(
        name: String,
        quadrotor: Quadrotor,
        start: State,
        goal: State,
        scene: Scene,
        source: SceneSource,
        limits: Limits,
    ) -> Self {
        let scene = scene.with_moving(source.moving.clone());
        let bounds = source.bounds.unwrap_or_else(|| {
            let ends = Bounds::point(&start.pos_in_world).union(&Bounds::point(&goal.pos_in_world));
            scene
                .bounds()
                .map_or(ends, |b| b.union(&ends))
                .padded(DEFAULT_BOUNDS_PADDING)
        });
        Self {
            name,
            quadrotor,
            start,
            goal,
            scene,
            bounds,
            source,
            limits,
        }
    }

    /// Every reason this problem cannot be planned: bad quadrotor
    /// properties, non-finite start or goal, start or goal outside the
    /// bounds or penetrating an obstacle (resting on a surface or standing
    /// close to one is fine; see [`crate::validity`]), a moving obstacle's
    /// bad value or one in the start's way at t = 0.
    pub fn validate(&self) -> Vec<String> {
        let mut errors = self.quadrotor.validate().err().unwrap_or_default();
        errors.extend(self.quadrotor.planning_errors());
        errors.extend(bounds_error(&self.bounds));
        errors.extend(self.limits.validate());
        for o in self.scene.moving() {
            errors.extend(o.errors().into_iter().map(|e| format!("{}.{e}", o.name)));
        }
        for (which, s) in [("start", &self.start), ("goal", &self.goal)] {
            errors.extend(self.check_state(which, s));
        }
        errors
    }

    /// What [`Problem::validate`] finds wrong with the start alone
    /// (outside the bounds, penetrating an obstacle, beyond a limit…).
    pub fn start_errors(&self) -> Vec<String> {
        self.check_state("start", &self.start)
    }

    /// What [`Problem::validate`] finds wrong with the goal alone.
    pub fn goal_errors(&self) -> Vec<String> {
        self.check_state("goal", &self.goal)
    }

    fn check_state(&self, which: &str, s: &State) -> Vec<String> {
        if !s.is_finite() {
            return vec![format!("{which} has a number that is NaN or infinite")];
        }
        let p = s.pos_in_world;
        let mut errors = Vec::new();
        if !self.bounds.contains(&p) {
            errors.push(format!(
                "{which} position [{}, {}, {}] is outside the bounds {:?}–{:?}",
                p.x, p.y, p.z, self.bounds.min, self.bounds.max
            ));
        }
        if s.rotation.y.abs() >= crate::state::MAX_ABS_PITCH {
            errors.push(format!(
                "{which} pitch {} must lie strictly between -(π/2 − 1e-9) and π/2 − 1e-9, where the simulators are defined",
                s.rotation.y
            ));
        }
        if self.limits.validate().is_empty() {
            errors.extend(self.limits.state_errors(which, s));
        }
        if self.quadrotor.validate().is_ok() && self.scene.penetrates(&self.quadrotor, s) {
            errors.push(format!(
                "{which} at [{}, {}, {}]: the body penetrates an obstacle (touching is allowed)",
                p.x, p.y, p.z
            ));
        }
        if self.quadrotor.validate().is_ok() {
            errors.extend(self.moving_errors(which, s));
        }
        errors
    }

    /// Where a moving obstacle makes the start or the goal impossible: the
    /// start overlapping one at t = 0, a goal that no arrival time leaves
    /// clear (one sits on it for ever after its last waypoint, or passes
    /// through it in every period; see [`crate::moving`]).
    fn moving_errors(&self, which: &str, s: &State) -> Vec<String> {
        let moving = self.scene.moving();
        if moving.is_empty() {
            return Vec::new();
        }
        let p = s.pos_in_world;
        if which == "start" {
            let Some(c) = self.scene.clearance_at(&self.quadrotor, s, 0.0, 0.0, 0.0) else {
                return Vec::new();
            };
            let Some(o) = c.obstacle.checked_sub(self.scene.obstacles().len()) else {
                return Vec::new();
            };
            if c.distance >= -crate::scene::CONTACT_TOLERANCE {
                return Vec::new();
            }
            return vec![format!(
                "start at [{}, {}, {}]: the body overlaps the moving obstacle {} at t = 0 by {:.4} m (its centre is then at {:?})",
                p.x,
                p.y,
                p.z,
                moving[o].name,
                -c.distance,
                moving[o].position_at(0.0).as_slice()
            )];
        }
        let latest = moving
            .iter()
            .filter_map(|o| o.path.last().map(|w| w.t))
            .fold(0.0, f64::max);
        match crate::scene::moving::goal_hover_conflict(&self.quadrotor, s, moving, latest) {
            Some((o, t)) => vec![format!(
                "goal at [{}, {}, {}]: the moving obstacle {} comes onto it at t = {t:.3} s and again in every {}, so no arrival leaves the hover there clear",
                p.x,
                p.y,
                p.z,
                moving[o].name,
                match moving[o].period() {
                    Some(period) => format!("period of {period:.3} s"),
                    None => "moment after (it holds its last position)".into(),
                }
            )],
            None => Vec::new(),
        }
    }

    /// Parses a problem from TOML text. `file` names it in errors;
    /// relative OBJ paths start from `file`'s directory.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self, LoadError> {
        let err = |span: Option<Range<usize>>, message: String| LoadError {
            file: file.to_path_buf(),
            errors: vec![(span.map(|s| line_col(text, s.start)), message)],
        };
        let raw: RawProblem =
            toml::from_str(text).map_err(|e| err(e.span(), with_suggestion(e.message())))?;

        let (quadrotor, limits, mut errors) = read_tables(&raw, text);
        let place = |span: Range<usize>| Some(line_col(text, span.start));

        let base_dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut source = SceneSource {
            base_dir: base_dir.clone(),
            ..SceneSource::default()
        };
        let mut obstacles = Vec::new();
        if let Some(scene) = &raw.scene {
            errors.extend(read_map_keys(scene, &mut source, &mut obstacles, text));
            for (i, b) in scene.boxes.iter().enumerate() {
                match Obstacle::new_box(format!("scene.boxes[{i}]"), *b.get_ref()) {
                    Ok(o) => obstacles.push(o),
                    Err(message) => errors.push((place(b.span()), message)),
                }
                source.boxes.push(*b.get_ref());
            }
            for (i, m) in scene.moving.iter().enumerate() {
                match m.get_ref().obstacle(format!("scene.moving[{i}]"), m.span()) {
                    Ok(o) => source.moving.push(o),
                    Err(list) => errors.extend(list.into_iter().map(|(at, e)| (place(at), e))),
                }
            }
            if let Some(b) = &scene.bounds {
                let v = b.get_ref();
                if let Some(e) = bounds_error(v) {
                    errors.push((place(b.span()), e));
                }
                source.bounds = Some(*v);
            }
        }
        if !errors.is_empty() {
            return Err(LoadError {
                file: file.to_path_buf(),
                errors,
            });
        }

        let name = raw.name.clone().unwrap_or_else(|| {
            file.file_stem()
                .map_or("problem".into(), |s| s.to_string_lossy().into_owned())
        });
        let source_bounds_missing = source.bounds.is_none();
        let problem = Self::assemble(
            name,
            quadrotor,
            raw.start.get_ref().to_state(),
            raw.goal.get_ref().to_state(),
            Scene::new(obstacles),
            source,
            limits,
        );
        if source_bounds_missing {
            // Bounds derived from the scene (padded) must be sane too; the
            // error is placed at what lies that far.
            errors.extend(bounds_error(&problem.bounds).map(|e| {
                (
                    place(derived_bounds_culprit(&raw)),
                    format!("{e} (derived)"),
                )
            }));
        }
        for (which, s) in [("start", &raw.start), ("goal", &raw.goal)] {
            for m in problem.check_state(which, &problem.start_or_goal(which)) {
                errors.push((place(s.span()), m));
            }
        }
        if errors.is_empty() {
            Ok(problem)
        } else {
            Err(LoadError {
                file: file.to_path_buf(),
                errors,
            })
        }
    }

    fn start_or_goal(&self, which: &str) -> State {
        if which == "start" {
            self.start
        } else {
            self.goal
        }
    }

    /// The problem as TOML, in the format [`Problem::from_toml_str`] reads.
    /// The OBJ path is written as it was read (relative to the problem).
    pub fn to_toml(&self) -> String {
        #[derive(Serialize)]
        struct OutScene<'a> {
            #[serde(skip_serializing_if = "Option::is_none")]
            file: Option<String>,
            #[serde(skip_serializing_if = "<[PathBuf]>::is_empty")]
            files: &'a [PathBuf],
            #[serde(skip_serializing_if = "Option::is_none")]
            points: Option<&'a PointsSource>,
            #[serde(skip_serializing_if = "Option::is_none")]
            octomap: Option<&'a MapSource>,
            #[serde(skip_serializing_if = "Option::is_none")]
            transform: Option<Transform>,
            boxes: &'a [Bounds],
            #[serde(skip_serializing_if = "Option::is_none")]
            bounds: Option<Bounds>,
            #[serde(skip_serializing_if = "Vec::is_empty")]
            moving: Vec<RawMoving>,
        }
        #[derive(Serialize)]
        struct Out<'a> {
            name: &'a str,
            quadrotor: &'a Quadrotor,
            start: RawState,
            goal: RawState,
            #[serde(skip_serializing_if = "Option::is_none")]
            limits: Option<Limits>,
            scene: OutScene<'a>,
        }
        let out = Out {
            name: &self.name,
            quadrotor: &self.quadrotor,
            start: RawState::from_state(&self.start),
            goal: RawState::from_state(&self.goal),
            limits: (self.limits != Limits::default()).then_some(self.limits),
            scene: OutScene {
                file: self
                    .source
                    .file
                    .as_ref()
                    .map(|p| p.to_string_lossy().into_owned()),
                files: &self.source.files,
                points: self.source.points.as_ref(),
                octomap: self.source.octomap.as_ref(),
                transform: self.source.transform,
                boxes: &self.source.boxes,
                bounds: self.source.bounds,
                moving: self
                    .source
                    .moving
                    .iter()
                    .map(RawMoving::from_obstacle)
                    .collect(),
            },
        };
        toml::to_string(&out).expect("a problem always serialises")
    }

    /// Reloads the scene after `source` changed (new map files or boxes),
    /// keeping everything else. Errors name the problem's place by key.
    pub fn rebuild_scene(&mut self) -> Result<(), String> {
        let (mut obstacles, errors) = self.source.load_maps();
        if !errors.is_empty() {
            let lines: Vec<String> = errors.into_iter().map(|(_, m)| m).collect();
            return Err(lines.join("\n"));
        }
        for (i, b) in self.source.boxes.iter().enumerate() {
            obstacles.push(Obstacle::new_box(format!("scene.boxes[{i}]"), *b)?);
        }
        let rebuilt = Self::assemble(
            self.name.clone(),
            self.quadrotor,
            self.start,
            self.goal,
            Scene::new(obstacles),
            self.source.clone(),
            self.limits,
        );
        *self = rebuilt;
        Ok(())
    }

    /// Replaces the inline boxes (`scene.boxes`) and rebuilds the scene
    /// from the map obstacles already loaded (no file is read again, so an
    /// editor may call it on every change); the default bounds follow.
    /// Fails on a bad box, naming it, and then nothing changes.
    pub fn set_boxes(&mut self, boxes: Vec<Bounds>) -> Result<(), String> {
        let new = boxes
            .iter()
            .enumerate()
            .map(|(i, b)| Obstacle::new_box(format!("scene.boxes[{i}]"), *b))
            .collect::<Result<Vec<_>, _>>()?;
        // Every constructor puts the boxes after the maps' obstacles.
        let maps = (self.scene.obstacles().len()).saturating_sub(self.source.boxes.len());
        let mut obstacles = self.scene.obstacles()[..maps].to_vec();
        obstacles.extend(new);
        self.source.boxes = boxes;
        let rebuilt = Self::assemble(
            std::mem::take(&mut self.name),
            self.quadrotor,
            self.start,
            self.goal,
            Scene::new(obstacles),
            std::mem::take(&mut self.source),
            self.limits,
        );
        *self = rebuilt;
        Ok(())
    }
}

/// Where to place an error in bounds derived from the scene: the first box
/// reaching beyond ±[`MAX_COORDINATE`] (less the padding), else the first
/// map key, else the start or goal that lies that far.
fn derived_bounds_culprit(raw: &RawProblem) -> Range<usize> {
    let far = |p: &[f64; 3]| {
        p.iter()
            .any(|v| !v.is_finite() || v.abs() + DEFAULT_BOUNDS_PADDING > MAX_COORDINATE)
    };
    let scene = raw.scene.as_ref();
    let boxes = scene.into_iter().flat_map(|s| &s.boxes);
    let maps = scene.into_iter().flat_map(|s| {
        s.file
            .iter()
            .chain(&s.files)
            .map(Spanned::span)
            .chain(s.octomap.as_ref().map(Spanned::span))
            .chain(s.points.as_ref().map(Spanned::span))
    });
    boxes
        .filter(|b| far(&b.get_ref().min) || far(&b.get_ref().max))
        .map(Spanned::span)
        .chain(maps)
        .next()
        .unwrap_or_else(|| {
            if far(&raw.start.get_ref().position) {
                raw.start.span()
            } else {
                raw.goal.span()
            }
        })
}

/// Reads the map keys of `[scene]` (`file`, `files`, `points`, `octomap`,
/// `transform`) into `source`, loads the files into `obstacles`, and
/// returns each problem at the key it belongs to.
fn read_map_keys(
    scene: &RawScene,
    source: &mut SceneSource,
    obstacles: &mut Vec<Obstacle>,
    text: &str,
) -> Vec<(Option<(usize, usize)>, String)> {
    let place = |span: Range<usize>| Some(line_col(text, span.start));
    let mut errors = Vec::new();
    source.file = scene.file.as_ref().map(|f| PathBuf::from(f.get_ref()));
    source.files = scene
        .files
        .iter()
        .map(|f| PathBuf::from(f.get_ref()))
        .collect();
    source.octomap = scene.octomap.as_ref().map(|f| f.get_ref().clone());
    source.points = scene.points.as_ref().map(|p| p.get_ref().clone());
    source.transform = scene.transform.as_ref().map(|t| t.get_ref().transform());
    if let Some(t) = &scene.transform {
        if let Some(s) = &t.get_ref().scale
            && let Some(e) = scale_error(&s.get_ref().0)
        {
            let at = key_before(text, s.span().start, "scale");
            errors.push((place(at..at), e));
            return errors;
        }
        if let Some(e) = t.get_ref().transform().error() {
            errors.push((place(t.span()), e));
            return errors;
        }
    }
    let (mut list, failures) = source.load_maps();
    obstacles.append(&mut list);
    for (key, m) in failures {
        let span = match key {
            MapKey::File => scene.file.as_ref().map(Spanned::span),
            MapKey::Files(i) => scene.files.get(i).map(Spanned::span),
            MapKey::Points => scene.points.as_ref().map(Spanned::span),
            MapKey::Octomap => scene.octomap.as_ref().map(Spanned::span),
        };
        errors.push((span.and_then(place), m));
    }
    errors
}

/// Reads a problem file.
pub fn load_problem(path: &Path) -> Result<Problem, LoadError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| LoadError::at(path, None, format!("cannot read: {e}")))?;
    Problem::from_toml_str(&text, path)
}

pub use crate::maps::obj::{load_obj, parse_obj};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrotor::CollisionShape;

    fn parse(text: &str) -> Result<Problem, LoadError> {
        Problem::from_toml_str(text, Path::new("quad.toml"))
    }

    #[test]
    fn physical_quadrotor_keys_are_read_and_written_back() {
        let text = r#"
[quadrotor]
center_mass = 0.034
rotor_mass = 0.0
inertia = [1.657171e-5, 1.6655602e-5, 2.9261652e-5]
max_actuator = 0.1084005
collision = { sphere = 0.25 }
[start]
position = [0.0, 0.0, 1.0]
[goal]
position = [0.0, 0.0, 2.0]
"#;
        let p = parse(text).unwrap();
        assert_eq!(
            p.quadrotor.inertia,
            Some([1.657171e-5, 1.6655602e-5, 2.9261652e-5])
        );
        assert_eq!(p.quadrotor.max_actuator, Some(0.1084005));
        assert_eq!(p.quadrotor.collision, Some(CollisionShape::Sphere(0.25)));
        let again = parse(&p.to_toml()).unwrap();
        assert_eq!(again.quadrotor, p.quadrotor);
        let boxed = parse(&text.replace("{ sphere = 0.25 }", "{ box = [0.3, 0.3, 0.1] }")).unwrap();
        assert_eq!(
            boxed.quadrotor.collision,
            Some(CollisionShape::Box([0.3, 0.3, 0.1]))
        );
        // Without the keys nothing changes.
        let plain =
            parse("[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n")
                .unwrap();
        assert_eq!(plain.quadrotor, Quadrotor::default());
    }

    #[test]
    fn a_transform_scale_is_one_number_or_three_and_positive() {
        let base =
            "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n[scene]\n";
        let p = parse(&format!("{base}transform = {{ scale = 2 }}\n")).unwrap();
        assert_eq!(p.source.transform.unwrap().scale, [2.0; 3]);
        let p = parse(&format!(
            "{base}transform = {{ scale = [1.0, 2.0, 0.5], rotation = [0.0, 0.0, 1.0] }}\n"
        ))
        .unwrap();
        let t = p.source.transform.unwrap();
        assert_eq!(t.scale, [1.0, 2.0, 0.5]);
        // Scaled first, then turned a radian in yaw.
        let w = t.apply([1.0, 1.0, 0.0]);
        let (c, s) = (1.0f64.cos(), 1.0f64.sin());
        assert!((w[0] - (c - 2.0 * s)).abs() < 1e-12 && (w[1] - (s + 2.0 * c)).abs() < 1e-12);
        assert_eq!(parse(&p.to_toml()).unwrap().source, p.source);
        let uniform = parse(&format!("{base}transform = {{ scale = 0.0254 }}\n")).unwrap();
        assert!(
            uniform.to_toml().contains("scale = 0.0254"),
            "{}",
            uniform.to_toml()
        );
        let line = "transform = { translation = [1.0, 0.0, 0.0], scale = -1.0 }";
        let e = parse(&format!("{base}{line}\n")).unwrap_err().to_string();
        let column = line.find("scale").unwrap() + 1;
        assert!(
            e.contains(&format!(
                "quad.toml:6:{column}: scene.transform.scale [-1.0, -1.0, -1.0] must hold positive finite numbers"
            )),
            "{e}"
        );
        let e = parse(&format!(
            "{base}[scene.transform]\nscale = [1.0, nan, 1.0]\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("quad.toml:7:1: scene.transform.scale [1.0, NaN, 1.0]"),
            "{e}"
        );
        let e = parse(&format!("{base}transform = {{ scale = [1.0, 2.0] }}\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("quad.toml:6:") && e.contains("a number or a list of three numbers"),
            "{e}"
        );
        let e = parse(&format!("{base}transform = {{ scal = 2.0 }}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean `scale`"), "{e}");
    }

    #[test]
    fn bad_physical_keys_name_their_line_and_column() {
        let text = "[quadrotor]\narm_length = 0.15\n  max_actuator = 1.0\ninertia = [1.0, 1.0, 5.0]\n[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n";
        let e = parse(text).unwrap_err();
        let shown = e.to_string();
        assert!(
            shown.contains("quad.toml:3:3: quadrotor.max_actuator is 1"),
            "{shown}"
        );
        assert!(shown.contains("cannot lift"), "{shown}");
        assert!(
            shown.contains("quad.toml:4:1: quadrotor.inertia"),
            "{shown}"
        );
        let e = parse(&text.replace("  max_actuator = 1.0\n", "collision = { cone = 1.0 }\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("quad.toml:3:") && e.contains("cone"), "{e}");
    }

    #[test]
    fn a_pitch_the_simulator_rejects_does_not_validate() {
        let at = |pitch: f64| {
            parse(&format!(
                "[start]\nposition = [0.0, 0.0, 1.0]\nrotation = [0.0, {pitch:?}, 0.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n"
            ))
        };
        let just_inside = crate::state::MAX_ABS_PITCH - 1e-12;
        assert!(at(just_inside).is_ok());
        assert!(at(-just_inside).is_ok());
        // Between π/2 − 1e-9 and π/2: the simulators call it diverged.
        for pitch in [
            std::f64::consts::FRAC_PI_2 - 5e-10,
            crate::state::MAX_ABS_PITCH,
            -(std::f64::consts::FRAC_PI_2 - 5e-10),
        ] {
            let e = at(pitch).unwrap_err().to_string();
            assert!(e.contains("quad.toml:1:1: start pitch"), "{e}");
        }
    }

    #[test]
    fn no_or_tiny_gravity_is_rejected_at_its_key() {
        let with = |g: &str| {
            parse(&format!(
                "[quadrotor]\narm_length = 0.15\ngravity = {g}\n[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n"
            ))
        };
        assert!(with("9.81").is_ok());
        assert!(with("1.62").is_ok());
        for g in ["0.0", "-9.81", "1e-300", "0.001"] {
            let e = with(g).unwrap_err().to_string();
            assert!(e.contains("quad.toml:3:1: quadrotor.gravity"), "{g}: {e}");
        }
    }

    #[test]
    fn obj_errors_name_the_file_and_line() {
        let file = Path::new("scene.obj");
        let e = parse_obj(b"o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", file).unwrap_err();
        assert!(e.starts_with("scene.obj:5: cannot load OBJ file"), "{e}");
        let e = parse_obj(b"# nothing\n", file).unwrap_err();
        assert!(e.contains("scene.obj has no triangles"), "{e}");
        let e = parse_obj(b"o a\nv 0 0 NaN\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", file).unwrap_err();
        assert!(e.contains("scene.obj: a: a vertex is not finite"), "{e}");
        // Indices tobj's arithmetic overflows on (found by fuzzing).
        for (face, what) in [
            ("f 1/-9/1 2/-9/1 3/-9/1", "texture coordinate index -9"),
            ("f -4 -2 -1", "vertex index -4"),
            ("f 1/0 2/0 3/0", "texture coordinate index 0"),
            ("f 1//7 2//7 3//7", "normal index 7"),
        ] {
            let text = format!("o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n{face}\n");
            let e = parse_obj(text.as_bytes(), file).unwrap_err();
            assert!(e.starts_with("scene.obj:7: cannot load OBJ file"), "{e}");
            assert!(e.contains(what), "{e}");
        }
        let ok = parse_obj(b"o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", file).unwrap();
        assert_eq!(ok.len(), 1);
    }

    #[test]
    fn set_boxes_keeps_the_maps_and_matches_a_scene_rebuilt_from_the_files() {
        let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems");
        let mut p = load_problem(&assets.join("room.toml")).unwrap();
        let maps = p.scene.obstacles().len();
        assert!(p.start_errors().is_empty() && p.goal_errors().is_empty());
        let around_start = Bounds {
            min: [1.0, 2.3, 0.8],
            max: [1.4, 2.7, 1.2],
        };
        p.set_boxes(vec![around_start]).unwrap();
        assert_eq!(p.scene.obstacles().len(), maps + 1);
        assert_eq!(p.source.boxes, vec![around_start]);
        let errors = p.start_errors();
        assert!(
            errors.len() == 1 && errors[0].contains("start at [1.2, 2.5, 1]: the body penetrates"),
            "{errors:?}"
        );
        assert_eq!(p.validate(), errors, "the goal is still fine");
        let mut reloaded = p.clone();
        reloaded.rebuild_scene().unwrap();
        for x in [0.5, 1.0, 1.2, 2.5, 3.8] {
            let s = State::at_rest(Vec3::new(x, 2.5, 1.0));
            assert_eq!(
                p.scene.penetrates(&p.quadrotor, &s),
                reloaded.scene.penetrates(&p.quadrotor, &s),
                "{x}"
            );
        }
        // A bad box changes nothing; no boxes leaves the maps.
        let inverted = Bounds {
            min: [1.0, 1.0, 1.0],
            max: [0.0, 2.0, 2.0],
        };
        let e = p.set_boxes(vec![around_start, inverted]).unwrap_err();
        assert!(e.starts_with("scene.boxes[1]: max"), "{e}");
        assert_eq!(p.source.boxes.len(), 1);
        p.set_boxes(Vec::new()).unwrap();
        assert_eq!(p.scene.obstacles().len(), maps);
        assert!(p.validate().is_empty());
    }

    #[test]
    fn a_start_resting_on_a_surface_validates_and_one_inside_does_not() {
        let at = |z: f64| {
            format!(
                "[start]\nposition = [0.0, 0.0, {z}]\n[goal]\nposition = [0.0, 0.0, 1.0]\n[scene]\nboxes = [ {{ min = [-1.0, -1.0, -0.1], max = [1.0, 1.0, 0.0] }} ]\n"
            )
        };
        // Body half height 0.05: resting exactly, and 1 mm above.
        assert!(parse(&at(0.05)).is_ok());
        assert!(parse(&at(0.051)).is_ok());
        let e = parse(&at(0.04)).unwrap_err().to_string();
        assert!(
            e.contains("quad.toml:1:1: start") && e.contains("penetrates"),
            "{e}"
        );
    }

    #[test]
    fn absurd_bounds_are_rejected_at_load() {
        let text = "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n[scene]\nbounds = { min = [-1e300, -1.0, 0.0], max = [1e300, 1.0, 2.0] }\n";
        let e = parse(text).unwrap_err().to_string();
        assert!(
            e.contains("quad.toml") && e.contains("scene.bounds") && e.contains("within"),
            "{e}"
        );
        assert!(parse(&text.replace("1e300", "1e5")).is_ok());
        // Bounds derived from a box that far: the error is at the box.
        let far = "[start]\nposition = [0.0, 0.0, 1.0]\n[goal]\nposition = [1.0, 0.0, 1.0]\n[scene]\nboxes = [\n  { min = [2.0, 0.0, 0.0], max = [3.0, 1.0, 1.0] },\n  { min = [2.0, 0.0, 0.0], max = [3.0, 1.0, 5e18] },\n]\n";
        let e = parse(far).unwrap_err().to_string();
        assert!(
            e.contains("quad.toml:8:3: scene.bounds") && e.contains("(derived)"),
            "{e}"
        );
    }
}
