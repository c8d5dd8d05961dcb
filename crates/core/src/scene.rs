//! Obstacles and collision queries against the quadrotor's body.
//!
//! The body is the quadrotor's [collision shape](crate::quadrotor::CollisionShape)
//! (by default SPEC's box of `2l × 2l × h`) centred on the position and
//! turned with the attitude, grown on every side by an optional safety
//! margin (a negative margin shrinks it, which is how "penetrates deeper
//! than a tolerance" is asked). Obstacles are boxes, triangle meshes, point
//! clouds (a ball per point) and OctoMap leaves (a box per occupied leaf),
//! with their real geometry (no bounding box of a whole mesh). All
//! obstacles sit in one bounding-volume hierarchy; meshes carry their own
//! hierarchy inside, and so do clouds and leaves
//! ([`crate::primitive_set::PrimitiveSet`]).

pub mod moving;

use crate::math::{Vec3, from_parry, to_parry};
use crate::primitive_set::PrimitiveSet;
use crate::quadrotor::{CollisionShape, Quadrotor};
use crate::state::State;
use moving::MovingObstacle;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::glamx::{DQuat, EulerRot};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query;
use parry3d_f64::query::Ray;
use parry3d_f64::shape::{Ball, Cuboid, Shape, SharedShape, TriMesh, TriMeshFlags};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Largest coordinate the bounds, a map's points and a transform may have,
/// m (1000 km): far beyond any flight, small enough that volumes, pool
/// sizes and distances stay finite.
pub const MAX_COORDINATE: f64 = 1e6;

/// A transform from a map file's frame to the problem's: first the scale
/// (per axis), then the rotation (roll about x, pitch about y, yaw about z,
/// rad, applied as the body's attitude is: `Rz(yaw) Ry(pitch) Rx(roll)`),
/// then the translation. A file's own unit and up axis (glTF, Collada)
/// are applied by its reader, before this.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transform {
    /// Scale along the file's x, y and z; written as one number when
    /// uniform.
    #[serde(
        default = "unit_scale",
        skip_serializing_if = "is_unit_scale",
        serialize_with = "write_scale",
        deserialize_with = "read_scale"
    )]
    pub scale: [f64; 3],
    /// Translation, m.
    #[serde(default)]
    pub translation: [f64; 3],
    /// Roll, pitch, yaw, rad.
    #[serde(default)]
    pub rotation: [f64; 3],
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            scale: unit_scale(),
            translation: [0.0; 3],
            rotation: [0.0; 3],
        }
    }
}

fn unit_scale() -> [f64; 3] {
    [1.0; 3]
}

fn is_unit_scale(s: &[f64; 3]) -> bool {
    *s == [1.0; 3]
}

fn write_scale<S: serde::Serializer>(s: &[f64; 3], out: S) -> Result<S::Ok, S::Error> {
    if s[0] == s[1] && s[1] == s[2] {
        out.serialize_f64(s[0])
    } else {
        s.serialize(out)
    }
}

fn read_scale<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    Ok(Scale::deserialize(d)?.0)
}

/// A scale as written: one number for every axis, or `[sx, sy, sz]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale(pub [f64; 3]);

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Scale;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a list of three numbers [sx, sy, sz]")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Scale, E> {
                Ok(Scale([v; 3]))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Scale, E> {
                Ok(Scale([v as f64; 3]))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Scale, E> {
                Ok(Scale([v as f64; 3]))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Scale, A::Error> {
                let mut out = [0.0; 3];
                for (k, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element::<f64>()?
                        .ok_or_else(|| serde::de::Error::invalid_length(k, &self))?;
                }
                if seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    return Err(serde::de::Error::invalid_length(4, &self));
                }
                Ok(Scale(out))
            }
        }
        d.deserialize_any(Visit)
    }
}

/// What is wrong with a scale, if anything: each factor must be positive
/// and finite (a negative one would mirror the map and turn its meshes
/// inside out).
pub fn scale_error(s: &[f64; 3]) -> Option<String> {
    s.iter()
        .any(|v| !(v.is_finite() && *v > 0.0))
        .then(|| format!("scene.transform.scale {s:?} must hold positive finite numbers"))
}

impl Transform {
    /// Whether it moves nothing.
    pub fn is_identity(&self) -> bool {
        self.translation == [0.0; 3] && self.rotation == [0.0; 3] && is_unit_scale(&self.scale)
    }

    /// What is wrong with it, if anything.
    pub fn error(&self) -> Option<String> {
        if let Some(e) = scale_error(&self.scale) {
            return Some(e);
        }
        (self.translation.iter().chain(&self.rotation).any(|v| !v.is_finite())
            || self.translation.iter().any(|v| v.abs() > MAX_COORDINATE))
        .then(|| {
            format!(
                "scene.transform {:?} / {:?} must hold finite numbers, the translation within ±{:e} m",
                self.translation,
                self.rotation,
                MAX_COORDINATE
            )
        })
    }

    /// The rotation and translation as a parry pose (the scale comes
    /// before it: see [`Transform::apply`]).
    pub fn pose(&self) -> Pose {
        let r = self.rotation;
        Pose::from_parts(
            Vector::new(
                self.translation[0],
                self.translation[1],
                self.translation[2],
            ),
            DQuat::from_euler(EulerRot::ZYX, r[2], r[1], r[0]),
        )
    }

    /// A point of the file's frame in the problem's: scaled, turned,
    /// moved.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        if self.is_identity() {
            return p;
        }
        let s = self.scale;
        let w = self
            .pose()
            .transform_point(Vector::new(p[0] * s[0], p[1] * s[1], p[2] * s[2]));
        [w.x, w.y, w.z]
    }
}

/// Penetration up to this depth counts as resting contact, not collision, m.
/// It absorbs the plan tolerance: a landing within 1e-6 of a goal that
/// touches a surface may sink that far into it.
pub const CONTACT_TOLERANCE: f64 = 1e-5;

/// An axis-aligned box, given by its min and max corners, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Min corner.
    pub min: [f64; 3],
    /// Max corner.
    pub max: [f64; 3],
}

impl Bounds {
    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: &Vec3) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Bounds) -> Bounds {
        Bounds {
            min: std::array::from_fn(|i| self.min[i].min(other.min[i])),
            max: std::array::from_fn(|i| self.max[i].max(other.max[i])),
        }
    }

    /// Grown by `pad` on every side.
    pub fn padded(&self, pad: f64) -> Bounds {
        Bounds {
            min: self.min.map(|v| v - pad),
            max: self.max.map(|v| v + pad),
        }
    }

    /// Volume, m³.
    pub fn volume(&self) -> f64 {
        (0..3)
            .map(|i| (self.max[i] - self.min[i]).max(0.0))
            .product()
    }

    /// A box around one point.
    pub fn point(p: &Vec3) -> Bounds {
        Bounds {
            min: [p.x, p.y, p.z],
            max: [p.x, p.y, p.z],
        }
    }
}

/// The geometry of one obstacle, in world coordinates.
#[derive(Clone, Debug, PartialEq)]
pub enum ObstacleShape {
    /// An axis-aligned box.
    Box(Bounds),
    /// A triangle mesh.
    Mesh {
        /// Vertex positions, m.
        vertices: Vec<[f64; 3]>,
        /// Vertex indices, three per triangle.
        triangles: Vec<[u32; 3]>,
    },
    /// A point cloud: a ball of `radius` around each point.
    Balls {
        /// The points (already in the problem's frame), m.
        centres: Vec<[f64; 3]>,
        /// The balls' radius, m.
        radius: f64,
        /// Points of the file skipped for a NaN or infinite coordinate.
        skipped: usize,
    },
    /// Boxes in a frame of their own, as an OctoMap's occupied leaves.
    Leaves {
        /// The boxes, in the map's frame (before the transform's scale).
        boxes: Vec<Bounds>,
        /// From the map's frame to the problem's.
        transform: Transform,
    },
}

/// What answers an obstacle's queries.
#[derive(Clone)]
enum Collider {
    /// One parry shape at a pose.
    Shape { shape: SharedShape, pose: Pose },
    /// Many balls or boxes in a hierarchy of their own.
    Set(Arc<PrimitiveSet>),
}

/// A contact: distance, normal from the obstacle towards the body, point
/// on the body, point on the obstacle (world).
type Touch = (f64, Vector, Vector, Vector);

/// An obstacle: where it came from, and its geometry.
#[derive(Clone)]
pub struct Obstacle {
    /// Where it came from, e.g. `"boxes[2]"` or `"room.obj: walls"`.
    pub name: String,
    /// Its geometry.
    pub shape: ObstacleShape,
    collider: Collider,
    /// Whether a mesh is closed, so its inside is solid.
    closed: bool,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("name", &self.name)
            .field("closed", &self.closed)
            .finish_non_exhaustive()
    }
}

impl Obstacle {
    /// A box obstacle. Fails on a non-finite or inverted box.
    pub fn new_box(name: impl Into<String>, b: Bounds) -> Result<Self, String> {
        let name = name.into();
        if b.min.iter().chain(&b.max).any(|v| !v.is_finite()) {
            return Err(format!("{name}: corners must be finite numbers"));
        }
        if (0..3).any(|i| b.max[i] <= b.min[i]) {
            return Err(format!(
                "{name}: max {:?} must exceed min {:?} on every axis",
                b.max, b.min
            ));
        }
        let half = Vector::new(
            (b.max[0] - b.min[0]) / 2.0,
            (b.max[1] - b.min[1]) / 2.0,
            (b.max[2] - b.min[2]) / 2.0,
        );
        let centre = Vector::new(
            (b.max[0] + b.min[0]) / 2.0,
            (b.max[1] + b.min[1]) / 2.0,
            (b.max[2] + b.min[2]) / 2.0,
        );
        Ok(Self {
            name,
            shape: ObstacleShape::Box(b),
            collider: Collider::Shape {
                shape: SharedShape::new(Cuboid::new(half)),
                pose: Pose::from_translation(centre),
            },
            closed: true,
        })
    }

    /// A mesh obstacle. Fails on no triangles, non-finite vertices or bad
    /// indices.
    pub fn new_mesh(
        name: impl Into<String>,
        vertices: Vec<[f64; 3]>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Self, String> {
        let name = name.into();
        if triangles.is_empty() {
            return Err(format!("{name}: the mesh has no triangles"));
        }
        // Beyond ±1e6 m parry's penetration queries break down (an index
        // out of bounds in its EPA, found by fuzzing STL files).
        if vertices
            .iter()
            .flatten()
            .any(|v| !v.is_finite() || v.abs() > MAX_COORDINATE)
        {
            return Err(format!(
                "{name}: a vertex is not finite or lies beyond ±{:e} m",
                MAX_COORDINATE
            ));
        }
        if let Some(t) = triangles
            .iter()
            .find(|t| t.iter().any(|&i| i as usize >= vertices.len()))
        {
            return Err(format!(
                "{name}: triangle {t:?} refers to a vertex beyond the {} given",
                vertices.len()
            ));
        }
        let closed = is_closed(&weld(&vertices, &triangles));
        let points = vertices
            .iter()
            .map(|v| Vector::new(v[0], v[1], v[2]))
            .collect();
        let flags = if closed {
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES
        } else {
            TriMeshFlags::empty()
        };
        let mesh = TriMesh::with_flags(points, triangles.clone(), flags)
            .map_err(|e| format!("{name}: {e}"))?;
        Ok(Self {
            name,
            shape: ObstacleShape::Mesh {
                vertices,
                triangles,
            },
            collider: Collider::Shape {
                shape: SharedShape::new(mesh),
                pose: Pose::IDENTITY,
            },
            closed,
        })
    }

    /// A point cloud obstacle: a ball of `radius` around each point (in
    /// the problem's frame). `skipped` counts the file's points left out
    /// for a NaN or infinite coordinate. Fails on no points, a radius that
    /// is not a positive length, or a point that is not finite.
    pub fn new_balls(
        name: impl Into<String>,
        centres: Vec<[f64; 3]>,
        radius: f64,
        skipped: usize,
    ) -> Result<Self, String> {
        let name = name.into();
        if !(radius > 0.0 && radius <= MAX_COORDINATE) {
            return Err(format!(
                "{name}: the radius {radius} must be a length above 0 and at most {:e}, m",
                MAX_COORDINATE
            ));
        }
        if centres.is_empty() {
            return Err(format!(
                "{name}: the cloud has no finite points ({skipped} skipped as NaN or infinite)"
            ));
        }
        if let Some(p) = centres
            .iter()
            .find(|p| p.iter().any(|v| !v.is_finite() || v.abs() > MAX_COORDINATE))
        {
            return Err(format!(
                "{name}: the point {p:?} is not finite or lies beyond ±{:e} m",
                MAX_COORDINATE
            ));
        }
        let set = PrimitiveSet::balls(centres.clone(), radius);
        Ok(Self {
            name,
            shape: ObstacleShape::Balls {
                centres,
                radius,
                skipped,
            },
            collider: Collider::Set(Arc::new(set)),
            closed: true,
        })
    }

    /// Boxes in a frame placed by `transform` (an OctoMap's occupied
    /// leaves). Fails on no boxes or a bad box.
    pub fn new_leaves(
        name: impl Into<String>,
        boxes: Vec<Bounds>,
        transform: Transform,
    ) -> Result<Self, String> {
        let name = name.into();
        if boxes.is_empty() {
            return Err(format!("{name}: the map has no occupied leaves"));
        }
        if let Some(e) = transform.error() {
            return Err(format!("{name}: {e}"));
        }
        let mut centres = Vec::with_capacity(boxes.len());
        let mut halves = Vec::with_capacity(boxes.len());
        for b in &boxes {
            if b.min
                .iter()
                .chain(&b.max)
                .any(|v| !v.is_finite() || v.abs() > MAX_COORDINATE)
                || (0..3).any(|i| b.max[i] <= b.min[i])
            {
                return Err(format!(
                    "{name}: the leaf {:?}–{:?} is not a finite box",
                    b.min, b.max
                ));
            }
            // The scale (positive: checked above) sizes each box; the
            // pose turns and moves them all.
            let s = transform.scale;
            centres.push(std::array::from_fn(|k| (b.min[k] + b.max[k]) / 2.0 * s[k]));
            halves.push(std::array::from_fn(|k| (b.max[k] - b.min[k]) / 2.0 * s[k]));
        }
        let set = PrimitiveSet::boxes(centres, halves, transform.pose());
        Ok(Self {
            name,
            shape: ObstacleShape::Leaves { boxes, transform },
            collider: Collider::Set(Arc::new(set)),
            closed: true,
        })
    }

    fn aabb(&self) -> Aabb {
        match &self.collider {
            Collider::Shape { shape, pose } => shape.compute_aabb(pose),
            Collider::Set(set) => {
                let (min, max) = set.world_bounds().unwrap_or(([0.0; 3], [0.0; 3]));
                Aabb::new(
                    Vector::new(min[0], min[1], min[2]),
                    Vector::new(max[0], max[1], max[2]),
                )
            }
        }
    }

    /// Its bounding box.
    pub fn bounds(&self) -> Bounds {
        let a = self.aabb();
        Bounds {
            min: [a.mins.x, a.mins.y, a.mins.z],
            max: [a.maxs.x, a.maxs.y, a.maxs.z],
        }
    }

    /// How many primitives (triangles, balls or boxes) it is made of.
    pub fn primitive_count(&self) -> usize {
        match &self.shape {
            ObstacleShape::Box(_) => 1,
            ObstacleShape::Mesh { triangles, .. } => triangles.len(),
            ObstacleShape::Balls { centres, .. } => centres.len(),
            ObstacleShape::Leaves { boxes, .. } => boxes.len(),
        }
    }

    /// Whether the body (`body` at `pose`, reaching `radius` from its
    /// centre) meets it.
    fn touches_body(&self, body: &dyn Shape, pose: &Pose, radius: f64) -> bool {
        match &self.collider {
            Collider::Shape { shape, pose: at } => {
                query::intersection_test(pose, body, at, shape.as_ref())
                    .map_or(true, |r| r.intersecting)
                    || self.contains_point(pose.translation)
            }
            Collider::Set(set) => set.touches(body, pose, radius),
        }
    }

    /// The body's contact with it within `max_distance`.
    fn contact_body(
        &self,
        body: &dyn Shape,
        pose: &Pose,
        radius: f64,
        max_distance: f64,
    ) -> Option<Touch> {
        match &self.collider {
            Collider::Shape { shape, pose: at } => {
                let Ok(Some(c)) = query::contact(pose, body, at, shape.as_ref(), max_distance)
                else {
                    return None;
                };
                let mut distance = c.dist;
                let mut normal = -c.normal1;
                if self.contains_point(pose.translation) && distance > 0.0 {
                    // Inside a closed mesh: the surface is `distance` away,
                    // but the body is buried; point out through the nearest
                    // surface.
                    distance = -distance;
                    normal = -normal;
                }
                Some((distance, normal, c.point1, c.point2))
            }
            Collider::Set(set) => set
                .nearest(body, pose, radius, max_distance)
                .map(|h| (h.distance, h.normal, h.point_on_body, h.point_on_obstacle)),
        }
    }

    /// Its surface as triangles in world coordinates (for drawing).
    pub fn triangles(&self) -> Vec<[[f64; 3]; 3]> {
        match &self.shape {
            ObstacleShape::Box(b) => box_triangles(b),
            ObstacleShape::Mesh {
                vertices,
                triangles,
            } => triangles
                .iter()
                .map(|t| t.map(|i| vertices[i as usize]))
                .collect(),
            ObstacleShape::Balls {
                centres, radius, ..
            } => centres
                .iter()
                .flat_map(|c| octahedron(c, *radius))
                .collect(),
            ObstacleShape::Leaves { boxes, transform } => boxes
                .iter()
                .flat_map(box_triangles)
                .map(|t| t.map(|p| transform.apply(p)))
                .collect(),
        }
    }

    /// Where the ray (unit `dir`) first meets it within `max_distance`:
    /// distance along the ray and the surface's unit normal (world).
    fn cast_ray(&self, ray: &Ray, max_distance: f64) -> Option<(f64, Vector)> {
        match &self.collider {
            Collider::Shape { shape, pose } => {
                // Not solid: from inside a closed room the inner surface is
                // what the ray meets.
                let hit = shape.cast_ray_and_get_normal(pose, ray, max_distance, false)?;
                Some((hit.time_of_impact, hit.normal))
            }
            Collider::Set(set) => set.cast_ray(ray.origin, ray.dir, max_distance),
        }
    }

    fn contains_point(&self, p: Vector) -> bool {
        match &self.collider {
            Collider::Shape { shape, pose } => self.closed && shape.contains_point(pose, p),
            Collider::Set(_) => false,
        }
    }
}

/// The triangles with vertices at the same position given one index
/// (OBJ files often repeat vertices per face).
fn weld(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut first = std::collections::HashMap::new();
    let canon: Vec<u32> = vertices
        .iter()
        .enumerate()
        .map(|(i, v)| *first.entry(v.map(f64::to_bits)).or_insert(i as u32))
        .collect();
    triangles
        .iter()
        .map(|t| t.map(|i| canon[i as usize]))
        .collect()
}

/// Whether every edge is shared by exactly two triangles.
fn is_closed(triangles: &[[u32; 3]]) -> bool {
    let mut edges = std::collections::HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0u32) += 1;
        }
    }
    edges.values().all(|&n| n == 2)
}

/// The 8 triangles of an octahedron of `radius` around `c` (how a cloud's
/// ball is drawn).
pub fn octahedron(c: &[f64; 3], radius: f64) -> Vec<[[f64; 3]; 3]> {
    let p = |k: usize, s: f64| {
        let mut v = *c;
        v[k] += s * radius;
        v
    };
    let mut out = Vec::with_capacity(8);
    for sx in [1.0, -1.0] {
        for sy in [1.0, -1.0] {
            for sz in [1.0, -1.0] {
                let t = [p(0, sx), p(1, sy), p(2, sz)];
                // Outward: flip the winding where an odd number of axes is negative.
                if sx * sy * sz > 0.0 {
                    out.push(t);
                } else {
                    out.push([t[0], t[2], t[1]]);
                }
            }
        }
    }
    out
}

/// The 12 triangles of a box, outward-facing.
pub fn box_triangles(b: &Bounds) -> Vec<[[f64; 3]; 3]> {
    let c = |i: usize| -> [f64; 3] {
        [
            if i & 1 == 0 { b.min[0] } else { b.max[0] },
            if i & 2 == 0 { b.min[1] } else { b.max[1] },
            if i & 4 == 0 { b.min[2] } else { b.max[2] },
        ]
    };
    const QUADS: [[usize; 4]; 6] = [
        [0, 2, 3, 1], // z min
        [4, 5, 7, 6], // z max
        [0, 1, 5, 4], // y min
        [2, 6, 7, 3], // y max
        [0, 4, 6, 2], // x min
        [1, 3, 7, 5], // x max
    ];
    QUADS
        .iter()
        .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
        .collect()
}

/// Distance and direction from the body to the nearest obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Signed distance, m: positive apart, negative = penetration depth.
    pub distance: f64,
    /// Unit direction, in world, in which moving the body increases the
    /// distance (from the obstacle towards the body).
    pub normal: Vec3,
    /// The closest point on the body, in world.
    pub point_on_body: Vec3,
    /// The closest point on the obstacle, in world.
    pub point_on_obstacle: Vec3,
    /// Index of the obstacle in [`Scene::obstacles`].
    pub obstacle: usize,
}

/// Where a ray first meets an obstacle ([`Scene::ray_cast`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Distance from the ray's origin, m.
    pub distance: f64,
    /// The point met, world.
    pub point: Vec3,
    /// Unit normal of the surface there, facing the ray's origin.
    pub normal: Vec3,
    /// Index of the obstacle in [`Scene::obstacles`].
    pub obstacle: usize,
}

/// The obstacles of a problem in one acceleration structure.
#[derive(Clone, Debug)]
pub struct Scene {
    obstacles: Vec<Obstacle>,
    bvh: Bvh,
    moving: Vec<MovingObstacle>,
}

impl Default for Scene {
    fn default() -> Self {
        Self::new(Vec::new())
    }
}

impl Scene {
    /// A scene of these obstacles.
    pub fn new(obstacles: Vec<Obstacle>) -> Self {
        let aabbs: Vec<Aabb> = obstacles.iter().map(Obstacle::aabb).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &aabbs);
        Self {
            obstacles,
            bvh,
            moving: Vec::new(),
        }
    }

    /// This scene with these obstacles moving through it (see
    /// [`moving`]).
    pub fn with_moving(mut self, moving: Vec<MovingObstacle>) -> Self {
        self.moving = moving;
        self
    }

    /// The moving obstacles. The queries without a time ([`Self::touches`],
    /// [`Self::clearance`]…) are about the obstacles that stand still; the
    /// ones with `_at` add these where they are at that time.
    pub fn moving(&self) -> &[MovingObstacle] {
        &self.moving
    }

    /// The largest speed of any moving obstacle at any time in
    /// `[from, to]`, m/s (0 without moving obstacles).
    pub fn moving_speed_over(&self, from: f64, to: f64) -> f64 {
        self.moving
            .iter()
            .map(|o| o.max_speed_over(from, to))
            .fold(0.0, f64::max)
    }

    /// [`Self::touches`] with the moving obstacles where they are at plan
    /// time `t`.
    pub fn touches_at(&self, quad: &Quadrotor, state: &State, margin: f64, t: f64) -> bool {
        self.touches(quad, state, margin) || self.touches_moving_at(quad, state, margin, t)
    }

    /// Whether the body at `state`, grown by `margin`, touches a moving
    /// obstacle where it is at plan time `t` (the ones that stand still
    /// are not looked at).
    pub fn touches_moving_at(&self, quad: &Quadrotor, state: &State, margin: f64, t: f64) -> bool {
        if self.moving.is_empty() {
            return false;
        }
        let (body, pose) = body_shape(quad, state, margin);
        self.moving.iter().any(|o| {
            let at = Pose::from_translation(to_parry(&o.position_at(t)));
            query::intersection_test(&pose, body.shape(), &at, o.parry_shape().shape())
                .map_or(true, |r| r.intersecting)
        })
    }

    /// [`Self::penetrates`] with the moving obstacles where they are at plan
    /// time `t`.
    pub fn penetrates_at(&self, quad: &Quadrotor, state: &State, t: f64) -> bool {
        self.touches_at(quad, state, -CONTACT_TOLERANCE, t)
    }

    /// [`Self::clearance`] with the moving obstacles where they are at plan
    /// time `t`; a moving obstacle's [`Clearance::obstacle`] is
    /// `obstacles().len()` plus its index in [`Self::moving`].
    pub fn clearance_at(
        &self,
        quad: &Quadrotor,
        state: &State,
        margin: f64,
        max_distance: f64,
        t: f64,
    ) -> Option<Clearance> {
        let mut best = self.clearance(quad, state, margin, max_distance);
        if self.moving.is_empty() {
            return best;
        }
        let (body, pose) = body_shape(quad, state, margin);
        for (i, o) in self.moving.iter().enumerate() {
            let at = Pose::from_translation(to_parry(&o.position_at(t)));
            let Ok(Some(c)) = query::contact(
                &pose,
                body.shape(),
                &at,
                o.parry_shape().shape(),
                max_distance,
            ) else {
                continue;
            };
            if best.is_none_or(|b| c.dist < b.distance) {
                best = Some(Clearance {
                    distance: c.dist,
                    normal: -from_parry(c.normal1),
                    point_on_body: from_parry(c.point1),
                    point_on_obstacle: from_parry(c.point2),
                    obstacle: self.obstacles.len() + i,
                });
            }
        }
        best
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// One line per map of the scene (a cloud or an OctoMap): its
    /// obstacle's name, which says what its reader read, e.g. "scan.mcap
    /// /points: 1352 points (3 skipped as NaN or infinite) from 1 message,
    /// frame `map`". What `plan`, `check` and the app print of the maps.
    pub fn map_lines(&self) -> Vec<String> {
        self.obstacles
            .iter()
            .filter(|o| {
                matches!(
                    o.shape,
                    ObstacleShape::Balls { .. } | ObstacleShape::Leaves { .. }
                )
            })
            .map(|o| o.name.clone())
            .collect()
    }

    /// The bounding box of all obstacles (the moving ones over their whole
    /// paths), if there are any.
    pub fn bounds(&self) -> Option<Bounds> {
        self.obstacles
            .iter()
            .map(Obstacle::bounds)
            .chain(self.moving.iter().map(MovingObstacle::swept_bounds))
            .reduce(|a, b| a.union(&b))
    }

    /// Number of triangles to draw (boxes and leaves count 12, a cloud's
    /// balls 8).
    pub fn triangle_count(&self) -> usize {
        self.obstacles
            .iter()
            .map(|o| match &o.shape {
                ObstacleShape::Box(_) => 12,
                ObstacleShape::Mesh { triangles, .. } => triangles.len(),
                ObstacleShape::Balls { centres, .. } => 8 * centres.len(),
                ObstacleShape::Leaves { boxes, .. } => 12 * boxes.len(),
            })
            .sum()
    }

    fn candidates(&self, centre: &Vec3, radius: f64) -> impl Iterator<Item = usize> + '_ {
        let r = Vector::splat(radius);
        let p = to_parry(centre);
        let aabb = Aabb::new(p - r, p + r);
        self.bvh
            .intersect_aabb(&aabb)
            .map(|i| i as usize)
            .collect::<Vec<_>>()
            .into_iter()
    }

    /// Whether the body at `state` penetrates an obstacle deeper than
    /// [`CONTACT_TOLERANCE`] (the state validity rule at margin 0).
    pub fn penetrates(&self, quad: &Quadrotor, state: &State) -> bool {
        self.touches(quad, state, -CONTACT_TOLERANCE)
    }

    /// Whether the body at `state`, grown by `margin` metres, touches an
    /// obstacle (surfaces meeting, or the body inside a closed one).
    pub fn touches(&self, quad: &Quadrotor, state: &State, margin: f64) -> bool {
        let (body, pose) = body_shape(quad, state, margin);
        let radius = body.radius();
        self.candidates(&state.pos_in_world, radius)
            .any(|i| self.obstacles[i].touches_body(body.shape(), &pose, body.radius()))
    }

    /// The nearest obstacle within `max_distance` of the body at `state`
    /// (grown by `margin`), with distance and direction; `None` when there
    /// is none that close.
    pub fn clearance(
        &self,
        quad: &Quadrotor,
        state: &State,
        margin: f64,
        max_distance: f64,
    ) -> Option<Clearance> {
        let (body, pose) = body_shape(quad, state, margin);
        let radius = body.radius() + max_distance;
        let mut best: Option<Clearance> = None;
        for i in self.candidates(&state.pos_in_world, radius) {
            let o = &self.obstacles[i];
            let Some((distance, normal, on_body, on_obstacle)) =
                o.contact_body(body.shape(), &pose, body.radius(), max_distance)
            else {
                continue;
            };
            if best.is_none_or(|b| distance < b.distance) {
                best = Some(Clearance {
                    distance,
                    normal: from_parry(normal),
                    point_on_body: from_parry(on_body),
                    point_on_obstacle: from_parry(on_obstacle),
                    obstacle: i,
                });
            }
        }
        best
    }

    /// Where the ray from `origin` along `dir` (any length, not zero)
    /// first meets an obstacle's surface within `max_distance` m, if it
    /// does (how the app finds the surface under the pointer). `None` for a
    /// zero or non-finite direction.
    pub fn ray_cast(&self, origin: &Vec3, dir: &Vec3, max_distance: f64) -> Option<RayHit> {
        let norm = dir.norm();
        if !(norm > 0.0 && norm.is_finite() && origin.iter().all(|v| v.is_finite())) {
            return None;
        }
        let unit = dir / norm;
        let ray = Ray::new(to_parry(origin), to_parry(&unit));
        let (i, _) = self.bvh.cast_ray(&ray, max_distance, |i, best| {
            self.obstacles[i as usize].cast_ray(&ray, best).map(|h| h.0)
        })?;
        let obstacle = i as usize;
        let (distance, normal) = self.obstacles[obstacle].cast_ray(&ray, max_distance)?;
        let mut normal = from_parry(normal);
        if normal.dot(&unit) > 0.0 {
            normal = -normal;
        }
        Some(RayHit {
            distance,
            point: origin + unit * distance,
            normal,
            obstacle,
        })
    }

    /// Distance from the point `p` to the nearest obstacle, m: 0 or less
    /// inside a solid (a box, a closed mesh, a cloud's ball, a leaf), `cap`
    /// when nothing is nearer than `cap`. A ball of radius `ρ` at `p`
    /// touches an obstacle exactly when this is at most `ρ` (the test
    /// [`Self::touches`] makes for a spherical body), and it is 1-Lipschitz
    /// in `p`, so it bounds what a ball can do anywhere near `p`: the
    /// passage analysis of the planners builds its proofs on both facts.
    pub fn point_distance(&self, p: &Vec3, cap: f64) -> f64 {
        let body = Ball::new(MIN_BODY_SIZE);
        let pose = Pose::from_translation(to_parry(p));
        let mut best = cap;
        for i in self.candidates(p, cap + MIN_BODY_SIZE) {
            if best <= 0.0 {
                return best;
            }
            if let Some((distance, ..)) =
                self.obstacles[i].contact_body(&body, &pose, MIN_BODY_SIZE, best)
            {
                best = best.min(distance + MIN_BODY_SIZE);
            } else if self.obstacles[i].contains_point(pose.translation) {
                // Deep inside a closed mesh: its surface is beyond the cap.
                return 0.0;
            }
        }
        best
    }
}

/// Smallest size a shrunk body keeps, m (a negative margin larger than the
/// body leaves this much).
const MIN_BODY_SIZE: f64 = 1e-9;

/// The body's collision shape, grown by a margin.
#[derive(Clone, Copy, Debug)]
pub enum BodyShape {
    /// A turned box.
    Cuboid(Cuboid),
    /// A ball.
    Ball(Ball),
}

impl BodyShape {
    /// As a parry shape, for queries.
    pub fn shape(&self) -> &dyn Shape {
        match self {
            BodyShape::Cuboid(c) => c,
            BodyShape::Ball(b) => b,
        }
    }

    /// Distance from the centre to the farthest point, m.
    pub fn radius(&self) -> f64 {
        match self {
            BodyShape::Cuboid(c) => c.half_extents.length(),
            BodyShape::Ball(b) => b.radius,
        }
    }
}

/// The body's collision shape (see [`Quadrotor::collision_shape`]) grown by
/// `margin` on every side, and its pose in world.
pub fn body_shape(quad: &Quadrotor, state: &State, margin: f64) -> (BodyShape, Pose) {
    let shape = match quad.collision_shape() {
        CollisionShape::Sphere(r) => BodyShape::Ball(Ball::new((r + margin).max(MIN_BODY_SIZE))),
        CollisionShape::Box(sides) => {
            let h = sides.map(|v| (v / 2.0 + margin).max(MIN_BODY_SIZE));
            BodyShape::Cuboid(Cuboid::new(Vector::new(h[0], h[1], h[2])))
        }
    };
    let r = &state.rotation;
    let rotation = DQuat::from_euler(EulerRot::ZYX, r.z, r.y, r.x);
    (
        shape,
        Pose::from_parts(to_parry(&state.pos_in_world), rotation),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::world_from_body;

    fn wall() -> Scene {
        Scene::new(vec![
            Obstacle::new_box(
                "wall",
                Bounds {
                    min: [4.0, 0.0, 0.0],
                    max: [4.1, 2.0, 2.0],
                },
            )
            .unwrap(),
        ])
    }

    #[test]
    fn point_distance_is_the_distance_to_the_nearest_obstacle_and_zero_inside() {
        let w = wall();
        assert!((w.point_distance(&Vec3::new(3.0, 1.0, 1.0), 5.0) - 1.0).abs() < 1e-9);
        // Past the wall's end the nearest point is its edge.
        let d = w.point_distance(&Vec3::new(3.0, 3.0, 1.0), 5.0);
        assert!((d - 2f64.sqrt()).abs() < 1e-9, "{d}");
        assert_eq!(w.point_distance(&Vec3::new(3.0, 1.0, 1.0), 0.5), 0.5);
        assert!(w.point_distance(&Vec3::new(4.05, 1.0, 1.0), 1.0) <= 0.0);
        // A ball of radius ρ at p touches exactly when the distance is <= ρ.
        let q = Quadrotor {
            collision: Some(CollisionShape::Sphere(0.3)),
            ..Quadrotor::default()
        };
        for x in [3.65, 3.69, 3.71, 3.75] {
            let p = Vec3::new(x, 1.0, 1.0);
            let touches = w.touches(&q, &State::at_rest(p), 0.0);
            assert_eq!(touches, w.point_distance(&p, 5.0) <= 0.3, "{x}");
        }
    }

    #[test]
    fn a_ray_meets_the_nearest_surface_of_boxes_meshes_clouds_and_leaves() {
        let down = Vec3::new(0.0, 0.0, -1.0);
        // The wall's top face from above, its side face from the west.
        let hit = wall()
            .ray_cast(&Vec3::new(4.05, 1.0, 5.0), &(down * 3.0), 10.0)
            .unwrap();
        assert!((hit.distance - 3.0).abs() < 1e-9, "{hit:?}");
        assert!((hit.point - Vec3::new(4.05, 1.0, 2.0)).norm() < 1e-9);
        assert!((hit.normal - Vec3::z()).norm() < 1e-9);
        let side = wall()
            .ray_cast(&Vec3::new(0.0, 1.0, 1.0), &Vec3::x(), 10.0)
            .unwrap();
        assert!((side.point.x - 4.0).abs() < 1e-9 && (side.normal + Vec3::x()).norm() < 1e-9);
        // Beyond the reach, beside the wall, or no direction: nothing.
        assert!(
            wall()
                .ray_cast(&Vec3::new(0.0, 1.0, 1.0), &Vec3::x(), 3.9)
                .is_none()
        );
        assert!(
            wall()
                .ray_cast(&Vec3::new(0.0, 5.0, 1.0), &Vec3::x(), 10.0)
                .is_none()
        );
        assert!(
            wall()
                .ray_cast(&Vec3::new(0.0, 1.0, 1.0), &Vec3::zeros(), 10.0)
                .is_none()
        );
        // A floor mesh under a cloud's ball under an octomap leaf: each
        // ray meets the first thing on its way, and names it.
        let floor = Bounds {
            min: [0.0, 0.0, -0.1],
            max: [4.0, 4.0, 0.0],
        };
        let tris = box_triangles(&floor);
        let vertices: Vec<[f64; 3]> = tris.iter().flatten().copied().collect();
        let triangles = (0..tris.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        let leaf = Bounds {
            min: [0.0, 0.0, 0.0],
            max: [1.0, 1.0, 1.0],
        };
        let moved = Transform {
            translation: [2.5, 2.5, 0.0],
            ..Transform::default()
        };
        let scene = Scene::new(vec![
            Obstacle::new_mesh("floor", vertices, triangles).unwrap(),
            Obstacle::new_balls("cloud", vec![[1.0, 1.0, 0.5]], 0.25, 0).unwrap(),
            Obstacle::new_leaves("map", vec![leaf], moved).unwrap(),
        ]);
        let at = |x: f64, y: f64| scene.ray_cast(&Vec3::new(x, y, 10.0), &down, 20.0).unwrap();
        let (on_floor, on_ball, on_leaf) = (at(0.5, 3.0), at(1.0, 1.0), at(3.0, 3.0));
        assert_eq!(on_floor.obstacle, 0);
        assert!(on_floor.point.z.abs() < 1e-9 && (on_floor.normal - Vec3::z()).norm() < 1e-9);
        assert_eq!(on_ball.obstacle, 1);
        assert!((on_ball.point.z - 0.75).abs() < 1e-9, "{on_ball:?}");
        assert_eq!(on_leaf.obstacle, 2);
        assert!((on_leaf.point.z - 1.0).abs() < 1e-9, "{on_leaf:?}");
        // A ray from below meets the floor's lower face, the normal facing
        // the ray.
        let below = scene
            .ray_cast(&Vec3::new(0.5, 3.0, -2.0), &Vec3::z(), 20.0)
            .unwrap();
        assert!((below.point.z + 0.1).abs() < 1e-9 && (below.normal + Vec3::z()).norm() < 1e-9);
    }

    #[test]
    fn body_rotation_matches_the_model_convention() {
        let state = State {
            rotation: Vec3::new(0.3, -0.5, 1.2),
            ..State::default()
        };
        let (_, pose) = body_shape(&Quadrotor::default(), &state, 0.0);
        let forward = pose.rotation * Vector::X;
        let expected = world_from_body(&state.rotation) * Vec3::x();
        assert!((from_parry(forward) - expected).norm() < 1e-12);
    }

    #[test]
    fn arm_reaching_the_wall_touches_and_centre_alone_would_not() {
        let q = Quadrotor::default();
        // Centre 0.1 m from the wall face, arms 0.15 m long.
        let s = State::at_rest(Vec3::new(3.9, 1.0, 1.0));
        assert!(wall().touches(&q, &s, 0.0));
        let s = State::at_rest(Vec3::new(3.8, 1.0, 1.0));
        assert!(!wall().touches(&q, &s, 0.0));
        assert!(wall().touches(&q, &s, 0.06), "a margin grows the body");
    }

    #[test]
    fn a_collision_sphere_replaces_the_box() {
        // Centre 0.2 m from the wall face: the default box (arms 0.15 m)
        // is clear, a sphere of radius 0.25 reaches the wall.
        let s = State::at_rest(Vec3::new(3.8, 1.0, 1.0));
        let ball = Quadrotor {
            collision: Some(CollisionShape::Sphere(0.25)),
            ..Quadrotor::default()
        };
        assert!(!wall().touches(&Quadrotor::default(), &s, 0.0));
        assert!(wall().touches(&ball, &s, 0.0));
        let c = wall().clearance(&ball, &State::at_rest(Vec3::new(3.0, 1.0, 1.0)), 0.0, 5.0);
        assert!((c.unwrap().distance - 0.75).abs() < 1e-9);
        // A box given by its sides, long along body x: turning it by 90°
        // of yaw takes its tip away from the wall.
        let long = Quadrotor {
            collision: Some(CollisionShape::Box([0.6, 0.1, 0.1])),
            ..Quadrotor::default()
        };
        assert!(wall().touches(&long, &State::at_rest(Vec3::new(3.75, 1.0, 1.0)), 0.0));
        let turned = State {
            rotation: Vec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            ..State::at_rest(Vec3::new(3.75, 1.0, 1.0))
        };
        assert!(!wall().touches(&long, &turned, 0.0));
    }

    #[test]
    fn clearance_gives_distance_and_outward_direction() {
        let q = Quadrotor::default();
        let s = State::at_rest(Vec3::new(3.0, 1.0, 1.0));
        let c = wall().clearance(&q, &s, 0.0, 5.0).unwrap();
        assert!((c.distance - 0.85).abs() < 1e-9, "{c:?}");
        assert!(
            (c.normal - Vec3::new(-1.0, 0.0, 0.0)).norm() < 1e-9,
            "{c:?}"
        );
        assert!(wall().clearance(&q, &s, 0.0, 0.5).is_none());
        let inside = State::at_rest(Vec3::new(3.95, 1.0, 1.0));
        assert!(wall().clearance(&q, &inside, 0.0, 1.0).unwrap().distance < 0.0);
    }

    #[test]
    fn l_shaped_mesh_is_not_its_bounding_box() {
        // An L of two boxes as one closed mesh would need care; two boxes
        // as mesh obstacles show the point: the empty corner of the L is free.
        let l1 = Bounds {
            min: [0.0, 0.0, 0.0],
            max: [4.0, 1.0, 2.0],
        };
        let l2 = Bounds {
            min: [0.0, 0.0, 0.0],
            max: [1.0, 4.0, 2.0],
        };
        let mesh = |b: &Bounds, name: &str| {
            let tris = box_triangles(b);
            let vertices: Vec<[f64; 3]> = tris.iter().flatten().copied().collect();
            let triangles = (0..tris.len() as u32)
                .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                .collect();
            Obstacle::new_mesh(name, vertices, triangles).unwrap()
        };
        let scene = Scene::new(vec![mesh(&l1, "a"), mesh(&l2, "b")]);
        let q = Quadrotor::default();
        assert!(!scene.touches(&q, &State::at_rest(Vec3::new(3.0, 3.0, 1.0)), 0.0));
        assert!(scene.touches(&q, &State::at_rest(Vec3::new(3.0, 0.5, 1.0)), 0.0));
        // Deep inside the solid: no surface near, still touching.
        assert!(scene.touches(&q, &State::at_rest(Vec3::new(2.0, 0.5, 1.0)), 0.0));
    }
}
