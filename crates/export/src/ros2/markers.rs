//! `/quadplan/obstacles`: the scene as one `visualization_msgs/MarkerArray`
//! in frame `map`: a `CUBE` per box, a `TRIANGLE_LIST` per mesh (three
//! points a triangle, every triangle), `POINTS` for a point cloud (each
//! point as wide as its ball) and, for an OctoMap's leaves, a `CUBE_LIST`
//! per leaf size posed by the map's transform. A cloud or a leaf list of
//! more than [`MAX_MARKER_POINTS`] keeps every k-th, the fewest k that fit.
//! Each moving obstacle's path is a `LINE_STRIP` there (namespace
//! `moving_paths`); the obstacles themselves, where they are at a time, are
//! [`moving`]'s `/quadplan/moving_obstacles` arrays.

use super::messages::{
    ColorRgba, Header, Marker, MarkerArray, Point, Pose, Quaternion, Vector3, marker,
};
use super::quaternion;
use quadplan_core::math::Vec3;
use quadplan_core::{Bounds, MovingObstacle, MovingShape, ObstacleShape, Problem};

/// Most points one `POINTS` or `CUBE_LIST` marker carries.
pub const MAX_MARKER_POINTS: usize = 100_000;

/// The obstacles' colour (as the other exports').
const GREY: ColorRgba = ColorRgba {
    r: 0.6,
    g: 0.6,
    b: 0.65,
    a: 0.8,
};

/// The markers, and a line per kind for the report.
pub struct Obstacles {
    /// The message.
    pub array: MarkerArray,
    /// What it holds, in words.
    pub report: Vec<String>,
}

fn point(p: [f64; 3]) -> Point {
    Point {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn centre(b: &Bounds) -> [f64; 3] {
    std::array::from_fn(|i| (b.min[i] + b.max[i]) / 2.0)
}

fn size(b: &Bounds) -> Vector3 {
    point(std::array::from_fn(|i| b.max[i] - b.min[i]))
}

/// Every `k`-th of `items`, the fewest `k` that leaves at most
/// [`MAX_MARKER_POINTS`]; and `k`.
fn decimate<T: Copy>(items: &[T]) -> (Vec<T>, usize) {
    let k = items.len().div_ceil(MAX_MARKER_POINTS).max(1);
    (items.iter().step_by(k).copied().collect(), k)
}

/// Words for a decimation of `n` to `kept`, every `k`-th.
fn kept(n: usize, kept: usize, k: usize) -> String {
    if k == 1 {
        format!("{n}")
    } else {
        format!("{kept} of {n} (every {k}th, at most {MAX_MARKER_POINTS} a marker)")
    }
}

/// The scene's markers, stamped `header`.
pub fn obstacles(problem: &Problem, header: &Header) -> Obstacles {
    let mut markers: Vec<Marker> = Vec::new();
    let mut report = Vec::new();
    let mut add = |kind: i32, pose: Pose, scale: Vector3, points: Vec<Point>| {
        markers.push(Marker {
            header: header.clone(),
            ns: "obstacles".into(),
            id: markers.len() as i32,
            kind,
            action: marker::ADD,
            pose,
            scale,
            color: GREY,
            points,
            ..Default::default()
        });
    };
    let mut boxes = 0;
    for o in problem.scene.obstacles() {
        match &o.shape {
            ObstacleShape::Box(b) => {
                boxes += 1;
                let pose = Pose {
                    position: point(centre(b)),
                    orientation: Quaternion::default(),
                };
                add(marker::CUBE, pose, size(b), Vec::new());
            }
            ObstacleShape::Mesh {
                vertices,
                triangles,
            } => {
                let points = triangles
                    .iter()
                    .flatten()
                    .map(|&i| point(vertices[i as usize]))
                    .collect();
                let one = point([1.0; 3]);
                add(marker::TRIANGLE_LIST, Pose::default(), one, points);
                report.push(format!("a TRIANGLE_LIST of {} triangles", triangles.len()));
            }
            ObstacleShape::Balls {
                centres, radius, ..
            } => {
                let (points, k) = decimate(centres);
                let n = points.len();
                let width = point([2.0 * radius, 2.0 * radius, 0.0]);
                add(
                    marker::POINTS,
                    Pose::default(),
                    width,
                    points.into_iter().map(point).collect(),
                );
                report.push(format!("POINTS: {} points", kept(centres.len(), n, k)));
            }
            ObstacleShape::Leaves {
                boxes: leaves,
                transform,
            } => {
                // One list per leaf size (an octree's are few), in the map's
                // frame, posed by its transform.
                let mut sizes: Vec<[u64; 3]> = leaves
                    .iter()
                    .map(|b| std::array::from_fn(|i| (b.max[i] - b.min[i]).to_bits()))
                    .collect();
                sizes.sort_unstable();
                sizes.dedup();
                let pose = Pose {
                    position: point(transform.translation),
                    orientation: quaternion(&Vec3::from(transform.rotation)),
                };
                for s in sizes {
                    let centres: Vec<[f64; 3]> = leaves
                        .iter()
                        .filter(|b| (0..3).all(|i| (b.max[i] - b.min[i]).to_bits() == s[i]))
                        .map(centre)
                        .collect();
                    let (points, k) = decimate(&centres);
                    let n = points.len();
                    let scale = point(s.map(f64::from_bits));
                    add(
                        marker::CUBE_LIST,
                        pose,
                        scale,
                        points.into_iter().map(point).collect(),
                    );
                    report.push(format!(
                        "a CUBE_LIST of {} leaves of {} m",
                        kept(centres.len(), n, k),
                        f64::from_bits(s[0])
                    ));
                }
            }
        }
    }
    if boxes > 0 {
        report.insert(0, format!("{boxes} CUBEs"));
    }
    let moving = problem.scene.moving();
    if !moving.is_empty() {
        markers.extend(moving_paths(moving, header));
        report.push(format!(
            "the paths of {} moving obstacle(s) as LINE_STRIP markers (namespace moving_paths)",
            moving.len()
        ));
    }
    Obstacles {
        array: MarkerArray { markers },
        report,
    }
}

/// The moving obstacles' colour: purple, as the app draws them.
const PURPLE: ColorRgba = ColorRgba {
    r: 0.55,
    g: 0.25,
    b: 0.75,
    a: 0.9,
};

/// A `LINE_STRIP` per moving obstacle through its waypoints, 1 cm wide,
/// pale (namespace `moving_paths`, id its index).
fn moving_paths(moving: &[MovingObstacle], header: &Header) -> Vec<Marker> {
    moving
        .iter()
        .enumerate()
        .map(|(i, o)| Marker {
            header: header.clone(),
            ns: "moving_paths".into(),
            id: i as i32,
            kind: marker::LINE_STRIP,
            action: marker::ADD,
            pose: Pose::default(),
            scale: point([0.01, 0.0, 0.0]),
            color: ColorRgba {
                r: 0.8,
                g: 0.7,
                b: 0.88,
                a: 0.6,
            },
            points: o.path.iter().map(|w| point(w.position)).collect(),
            ..Default::default()
        })
        .collect()
}

/// The moving obstacles where they are at plan time `t`, stamped
/// `header`: a `CUBE` or a `SPHERE` each (namespace `moving`, id its
/// index, so each array replaces the one before in RViz).
pub fn moving(moving: &[MovingObstacle], t: f64, header: &Header) -> MarkerArray {
    let markers = moving
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let (kind, scale) = match o.shape {
                MovingShape::Box { size } => (marker::CUBE, point(size)),
                MovingShape::Sphere { radius } => (marker::SPHERE, point([2.0 * radius; 3])),
            };
            let c = o.position_at(t);
            Marker {
                header: header.clone(),
                ns: "moving".into(),
                id: i as i32,
                kind,
                action: marker::ADD,
                pose: Pose {
                    position: point([c.x, c.y, c.z]),
                    orientation: Quaternion::default(),
                },
                scale,
                color: PURPLE,
                ..Default::default()
            }
        })
        .collect();
    MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_over_the_limit_keeps_every_kth_for_the_fewest_k_that_fit() {
        let small: Vec<usize> = (0..MAX_MARKER_POINTS).collect();
        assert_eq!(decimate(&small), (small.clone(), 1));
        let big: Vec<usize> = (0..2 * MAX_MARKER_POINTS + 1).collect();
        let (kept, k) = decimate(&big);
        assert_eq!(k, 3);
        assert!(kept.len() <= MAX_MARKER_POINTS && kept[1] == 3);
        assert_eq!(decimate::<usize>(&[]), (vec![], 1));
    }
}
