//! `quadplan-cli export-json`: a problem as JSON with every default
//! applied (bounds, quadrotor constants, collision body, mesh triangles),
//! for planners outside Rust (`peers/ompl/`) that should not re-implement
//! the problem file's rules.

use quadplan_core::{CollisionShape, MovingShape, ObstacleShape, Problem};
use serde_json::{Value, json};

/// The problem as one JSON object: `name`, `start` and `goal` (12 numbers
/// in SPEC order), `bounds` (`min`, `max`), `quadrotor` (`total_mass`,
/// `inertia`, `arm_length`, `k1`, `k2`, `gravity`, `hover_actuator`,
/// `actuator_limit`, `collision`: `{"box": [x, y, z]}` side lengths or
/// `{"sphere": r}`), `boxes` (axis-aligned, `min` and `max`) and
/// `triangles` (three vertices each, from the meshes), and `spheres`
/// (`centre`, `radius`: a point cloud's balls), and `moving` (see
/// [`moving_json`]). OctoMap leaves are boxes when the scene's transform
/// does not turn them, else triangles.
pub fn problem_json(problem: &Problem) -> Value {
    let q = &problem.quadrotor;
    let collision = match q.collision_shape() {
        CollisionShape::Box(sides) => json!({ "box": sides }),
        CollisionShape::Sphere(r) => json!({ "sphere": r }),
    };
    let mut boxes = Vec::new();
    let mut triangles = Vec::new();
    let mut spheres = Vec::new();
    for o in problem.scene.obstacles() {
        match &o.shape {
            ObstacleShape::Box(b) => boxes.push(json!({ "min": b.min, "max": b.max })),
            ObstacleShape::Mesh { .. } => triangles.extend(o.triangles()),
            ObstacleShape::Balls {
                centres, radius, ..
            } => spheres.extend(
                centres
                    .iter()
                    .map(|c| json!({ "centre": c, "radius": radius })),
            ),
            ObstacleShape::Leaves {
                boxes: leaves,
                transform,
            } if transform.rotation == [0.0; 3] => {
                boxes.extend(leaves.iter().map(
                    |b| json!({ "min": transform.apply(b.min), "max": transform.apply(b.max) }),
                ))
            }
            ObstacleShape::Leaves { .. } => triangles.extend(o.triangles()),
        }
    }
    json!({
        "name": problem.name,
        "start": problem.start.to_array(),
        "goal": problem.goal.to_array(),
        "bounds": { "min": problem.bounds.min, "max": problem.bounds.max },
        "quadrotor": {
            "total_mass": q.total_mass(),
            "inertia": q.inertia(),
            "arm_length": q.arm_length,
            "k1": q.k1,
            "k2": q.k2,
            "gravity": q.gravity,
            "hover_actuator": q.hover_actuator(),
            "actuator_limit": q.actuator_limit(),
            "collision": collision,
        },
        "boxes": boxes,
        "triangles": triangles,
        "spheres": spheres,
        "moving": moving_json(problem),
    })
}

/// The moving obstacles as written (`docs/file-formats.md` states how they
/// move): `name`, `box` (side lengths) or `sphere` (radius), `path`
/// (`t`, `position`), `repeat`.
fn moving_json(problem: &Problem) -> Vec<Value> {
    problem
        .scene
        .moving()
        .iter()
        .map(|o| {
            let mut v = json!({
                "name": o.name,
                "path": o.path.iter().map(|w| json!({ "t": w.t, "position": w.position })).collect::<Vec<_>>(),
                "repeat": o.repeat.name(),
            });
            match o.shape {
                MovingShape::Box { size } => v["box"] = json!(size),
                MovingShape::Sphere { radius } => v["sphere"] = json!(radius),
            }
            v
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The wall task: its four boxes, the default bounds written in the
    /// file, SPEC's default body and hover value.
    #[test]
    fn wall_task_exports_its_boxes_and_defaults() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems");
        let problem = quadplan_core::load_problem(&dir.join("wall.toml")).unwrap();
        let v = problem_json(&problem);
        assert_eq!(v["start"][0], 6.0);
        assert_eq!(v["goal"][0], 1.0);
        assert_eq!(v["boxes"].as_array().unwrap().len(), 4);
        assert_eq!(v["boxes"][0]["max"], json!([4.1, 2.0, 2.0]));
        assert_eq!(v["triangles"].as_array().unwrap().len(), 0);
        assert_eq!(v["bounds"]["min"], json!([-1.0, -3.0, -0.5]));
        let q = &v["quadrotor"];
        assert!((q["hover_actuator"].as_f64().unwrap() - 2.20725).abs() < 1e-12);
        assert!((q["actuator_limit"].as_f64().unwrap() - 4.4145).abs() < 1e-12);
        assert_eq!(q["collision"]["box"], json!([0.3, 0.3, 0.1]));
    }

    /// The sliding door's panel is exported with its path and repeat, so a
    /// planner outside Rust sees it move; a static scene exports none.
    #[test]
    fn moving_obstacles_are_exported_as_written() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems");
        let door = quadplan_core::load_problem(&dir.join("moving/sliding_door.toml")).unwrap();
        let v = problem_json(&door);
        let m = &v["moving"][0];
        assert_eq!(m["name"], "scene.moving[0]");
        assert_eq!(m["box"], json!([0.1, 1.2, 2.2]));
        assert_eq!(m["path"][2]["t"], 6.0);
        assert_eq!(m["path"][2]["position"], json!([2.85, 1.3, 1.1]));
        assert_eq!(m["repeat"], "hold");
        let wall = quadplan_core::load_problem(&dir.join("wall.toml")).unwrap();
        assert_eq!(problem_json(&wall)["moving"], json!([]));
    }

    /// A mesh scene's triangles are exported, three vertices each.
    #[test]
    fn room_mesh_exports_triangles() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems");
        let problem = quadplan_core::load_problem(&dir.join("room.toml")).unwrap();
        let v = problem_json(&problem);
        let tris = v["triangles"].as_array().unwrap();
        let in_meshes: usize = problem
            .scene
            .obstacles()
            .iter()
            .map(|o| match &o.shape {
                ObstacleShape::Mesh { triangles, .. } => triangles.len(),
                _ => 0,
            })
            .sum();
        assert_eq!(tris.len(), in_meshes);
        assert!(!tris.is_empty());
        assert_eq!(tris[0].as_array().unwrap().len(), 3);
    }
}
