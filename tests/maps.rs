//! Real maps as scenes: every format reads what an independent writer
//! wrote (`scripts/make_map_data.py`: trimesh, plyfile, pypcd4, OctoMap's
//! own library, pycollada, pygltflib; the writers' numbers are in
//! `tests/data/maps/expected.json`, in each file's own frame and unit, so
//! that the tests here turn them to quadplan's Z up in metres themselves),
//! global-local plans through a wall given in each format, and the plan is
//! checked against the map itself (every ball, leaf or triangle, by brute
//! force, not through the scene's hierarchy). ROS 2 bags
//! (`scripts/make_bag_data.py`: rosbags) give the PCD's points and the
//! `.bt`'s leaves, plan the same plans, and every bad one names the bag,
//! the topic and the message.

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Cuboid, Shape, Triangle};
use quadplan_core::maps;
use quadplan_core::maps::bag::{self, BagTopic, Messages};
use quadplan_core::problem::MapSource;
use quadplan_core::scene::body_shape;
use quadplan_core::{ObstacleShape, ParamValues, Plan, Problem, load_problem};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/maps")
        .join(name)
}

fn expected(name: &str) -> Value {
    let text = std::fs::read_to_string(data("expected.json")).unwrap();
    let all: Value = serde_json::from_str(&text).unwrap();
    all[name].clone()
}

fn triple(v: &Value) -> [f64; 3] {
    std::array::from_fn(|k| v[k].as_f64().unwrap())
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
}

#[test]
fn meshes_read_what_trimesh_and_plyfile_wrote() {
    for name in [
        "wall_ascii.stl",
        "wall_binary.stl",
        "wall_mesh.ply",
        "wall.glb",
        "wall.gltf",
    ] {
        let e = expected(name);
        let ext = Path::new(name).extension().unwrap().to_str().unwrap();
        let bytes = std::fs::read(data(name)).unwrap();
        let meshes = maps::parse_mesh(&bytes, &data(name), ext).unwrap_or_else(|m| panic!("{m}"));
        let triangles: usize = meshes.iter().map(|m| m.triangles.len()).sum();
        assert_eq!(triangles as u64, e["triangles"].as_u64().unwrap(), "{name}");
        let all: Vec<[f64; 3]> = meshes.iter().flat_map(|m| m.vertices.clone()).collect();
        let min = std::array::from_fn(|k| all.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min));
        let max =
            std::array::from_fn(|k| all.iter().map(|v| v[k]).fold(f64::NEG_INFINITY, f64::max));
        let (mut want_min, mut want_max) = (triple(&e["min"]), triple(&e["max"]));
        if ext.starts_with("gl") {
            // trimesh's bounds are glTF's, Y up: quadplan's (x, y, z) is
            // glTF's (x, −z, y).
            let (lo, hi) = (want_min, want_max);
            want_min = [lo[0], -hi[2], lo[1]];
            want_max = [hi[0], -lo[2], hi[1]];
        }
        // f32 data: a few ulps of 2 m.
        assert!(close(min, want_min, 1e-6), "{name}: {min:?}");
        assert!(close(max, want_max, 1e-6), "{name}: {max:?}");
    }
}

/// A point of a file's frame and unit in quadplan's (Z up, metres): the
/// COLLADA specification's axes (`X_UP`: right −Y, up +X, in +Z; `Y_UP`:
/// right +X, up +Y, in +Z; `Z_UP`: right +X, up +Z, in −Y), glTF's Y up.
fn to_quadplan(p: [f64; 3], up: &str, meter: f64) -> [f64; 3] {
    let [x, y, z] = p.map(|v| v * meter);
    match up {
        "Z_UP" => [x, y, z],
        "Y_UP" => [x, -z, y],
        "X_UP" => [-y, -z, x],
        other => panic!("{other}"),
    }
}

/// Whether two triangles have the same corners (in any order) within
/// `tol`.
fn same_triangle(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3], tol: f64) -> bool {
    let within = |x: &[[f64; 3]; 3], y: &[[f64; 3]; 3]| {
        x.iter().all(|p| y.iter().any(|q| close(*p, *q, tol)))
    };
    within(a, b) && within(b, a)
}

/// The corners expected.json gives for `name` (the writer's own reading,
/// in the file's frame), in quadplan's frame.
fn written_triangles(name: &str) -> Vec<[[f64; 3]; 3]> {
    let e = expected(name);
    let (up, meter) = match e["up_axis"].as_str() {
        Some(up) => (up, e["meter"].as_f64().unwrap()),
        None => ("Y_UP", 1.0), // glTF
    };
    e["triangles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| std::array::from_fn(|k| to_quadplan(triple(&t[k]), up, meter)))
        .collect()
}

#[test]
fn collada_and_quantized_gltf_read_what_pycollada_and_pygltflib_wrote() {
    // Z up without <unit>; Y up in inches with a <matrix>; X up in
    // decimetres, a <polylist> under nested nodes and <instance_node>s;
    // SHORT, UNSIGNED_BYTE and sparse glTF positions, the default of two
    // scenes.
    for name in [
        "wall_zup.dae",
        "wall_yup_inch.dae",
        "wall_nodes.dae",
        "wall_quantized.glb",
    ] {
        let ext = Path::new(name).extension().unwrap().to_str().unwrap();
        let bytes = std::fs::read(data(name)).unwrap();
        let meshes = maps::parse_mesh(&bytes, &data(name), ext).unwrap_or_else(|m| panic!("{m}"));
        let read: Vec<[[f64; 3]; 3]> = meshes
            .iter()
            .flat_map(|m| {
                m.triangles
                    .iter()
                    .map(|t| t.map(|i| m.vertices[i as usize]))
            })
            .collect();
        let want = written_triangles(name);
        assert_eq!(read.len(), want.len(), "{name}");
        // Each written triangle read once (pycollada's corners are f32:
        // within a micrometre).
        let mut used = vec![false; read.len()];
        for w in &want {
            let found = (0..read.len()).find(|&i| !used[i] && same_triangle(&read[i], w, 1e-6));
            let i = found.unwrap_or_else(|| panic!("{name}: {w:?} not read"));
            used[i] = true;
        }
        // The wall, x 2.0..2.2, y and z 0..2, in every one of them.
        let all = read.iter().flatten();
        let min = all.clone().fold([f64::INFINITY; 3], |m, p| {
            std::array::from_fn(|k| m[k].min(p[k]))
        });
        let max = all.fold([f64::NEG_INFINITY; 3], |m, p| {
            std::array::from_fn(|k| m[k].max(p[k]))
        });
        assert!(
            close(min, [2.0, 0.0, 0.0], 1e-6) && close(max, [2.2, 2.0, 2.0], 1e-6),
            "{name}: {min:?} {max:?}"
        );
    }
}

#[test]
fn clouds_read_what_pypcd4_plyfile_and_numpy_wrote() {
    for name in [
        "wall_ascii.pcd",
        "wall_binary.pcd",
        "wall_binary_compressed.pcd",
        "wall_cloud.ply",
        "wall.xyz",
    ] {
        let e = expected(name);
        let cloud = maps::load_points(&data(name)).unwrap_or_else(|m| panic!("{m}"));
        assert_eq!(
            cloud.points.len() as u64,
            e["points"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(
            cloud.skipped as u64,
            e["skipped"].as_u64().unwrap(),
            "{name}"
        );
        let sum = std::array::from_fn(|k| cloud.points.iter().map(|p| p[k]).sum::<f64>());
        // The text files hold 7 significant digits.
        assert!(close(sum, triple(&e["sum"]), 1e-3), "{name}: {sum:?}");
    }
}

#[test]
fn octomap_leaves_are_those_octomap_reads_back() {
    let e = expected("wall.bt");
    let bytes = std::fs::read(data("wall.bt")).unwrap();
    let map = maps::octomap::parse(&bytes, &data("wall.bt")).unwrap();
    assert_eq!(map.nodes as u64, e["nodes"].as_u64().unwrap());
    let mut got: Vec<[f64; 4]> = map
        .occupied
        .iter()
        .map(|b| {
            let c: [f64; 3] = std::array::from_fn(|k| (b.min[k] + b.max[k]) / 2.0);
            [c[0], c[1], c[2], b.max[0] - b.min[0]]
        })
        .collect();
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let want: Vec<[f64; 4]> = e["leaves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| std::array::from_fn(|k| l[k].as_f64().unwrap()))
        .collect();
    assert_eq!(got.len(), want.len());
    // OctoMap gives centres as f32.
    for (g, w) in got.iter().zip(&want) {
        assert!((0..4).all(|k| (g[k] - w[k]).abs() < 1e-6), "{g:?} vs {w:?}");
    }
    // Pruned: the 800 cells inserted are 100 cubes of 0.2 m.
    assert_eq!(got.len(), 100);
    assert!(got.iter().all(|l| (l[3] - 0.2).abs() < 1e-9));
}

/// The wall task's wall (x from 2.0 to 2.2, y and z from 0 to 2) given as
/// `scene_keys`; start before it, goal behind it.
fn wall_problem(scene_keys: &str) -> Problem {
    let text = format!(
        "[start]\nposition = [1.0, 1.0, 1.0]\n[goal]\nposition = [3.2, 1.0, 1.0]\n[scene]\n{scene_keys}\nbounds = {{ min = [0.0, -1.0, 0.0], max = [4.0, 3.0, 2.8] }}\n"
    );
    Problem::from_toml_str(&text, &data("wall.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn plan(problem: &Problem) -> Plan {
    quadplan_tests::solve_and_check(problem, 0, 30.0)
}

/// The smallest signed distance (up to 0.5 m) from the body, along the
/// plan sampled every 5 ms, to any of `parts` (each a shape at a pose),
/// asked one by one.
fn min_distance(problem: &Problem, plan: &Plan, parts: &[(Box<dyn Shape>, Pose)]) -> f64 {
    let sim = quadplan_builtin::builtin_registry()
        .simulator("rk45", &ParamValues::default())
        .unwrap();
    let mut best = f64::INFINITY;
    for seg in &plan.segments {
        for s in sim.sample(&problem.quadrotor, seg, 0.005).unwrap() {
            let (body, pose) = body_shape(&problem.quadrotor, &s.state, 0.0);
            for (shape, at) in parts {
                // Signed: negative is the depth of a penetration.
                if let Some(c) =
                    query::contact(&pose, body.shape(), at, shape.as_ref(), 0.5).unwrap()
                {
                    best = best.min(c.dist);
                }
            }
        }
    }
    best
}

fn at(c: [f64; 3]) -> Pose {
    Pose::from_translation(Vector::new(c[0], c[1], c[2]))
}

/// The plan passes the wall: it starts before x = 2 and ends behind 2.2.
fn goes_past_the_wall(plan: &Plan, problem: &Problem) {
    let sim = quadplan_builtin::builtin_registry()
        .simulator("rk45", &ParamValues::default())
        .unwrap();
    let last = plan.segments.last().unwrap();
    let end = sim.sample(&problem.quadrotor, last, last.duration).unwrap();
    assert!(end.last().unwrap().state.pos_in_world.x > 3.0);
}

#[test]
fn global_local_plans_past_a_scanned_wall_and_clears_every_point() {
    for name in ["wall_binary_compressed.pcd", "wall_cloud.ply", "wall.xyz"] {
        let p = wall_problem(&format!("points = {{ file = \"{name}\", radius = 0.05 }}"));
        let plan = plan(&p);
        goes_past_the_wall(&plan, &p);
        let cloud = maps::load_points(&data(name)).unwrap();
        let parts: Vec<(Box<dyn Shape>, Pose)> = cloud
            .points
            .iter()
            .map(|&c| (Box::new(Ball::new(0.05)) as Box<dyn Shape>, at(c)))
            .collect();
        let d = min_distance(&p, &plan, &parts);
        assert!(d > -1e-5, "{name}: the body comes {d} m into a ball");
    }
}

#[test]
fn global_local_plans_past_an_octomap_wall_and_clears_every_leaf() {
    let p = wall_problem("octomap = \"wall.bt\"");
    let plan = plan(&p);
    goes_past_the_wall(&plan, &p);
    // The leaves as OctoMap itself listed them.
    let parts: Vec<(Box<dyn Shape>, Pose)> = expected("wall.bt")["leaves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            let h = l[3].as_f64().unwrap() / 2.0;
            let c = std::array::from_fn(|k| l[k].as_f64().unwrap());
            (
                Box::new(Cuboid::new(Vector::splat(h))) as Box<dyn Shape>,
                at(c),
            )
        })
        .collect();
    let d = min_distance(&p, &plan, &parts);
    assert!(d > -1e-5, "the body comes {d} m into a leaf");
}

#[test]
fn global_local_plans_past_a_mesh_wall_and_clears_every_triangle() {
    for name in [
        "wall_binary.stl",
        "wall_mesh.ply",
        "wall.glb",
        "wall_yup_inch.dae",
        "wall_quantized.glb",
    ] {
        let p = wall_problem(&format!("file = \"{name}\""));
        let plan = plan(&p);
        goes_past_the_wall(&plan, &p);
        let mut parts: Vec<(Box<dyn Shape>, Pose)> = Vec::new();
        for o in p.scene.obstacles() {
            for t in o.triangles() {
                let v = t.map(|c| Vector::new(c[0], c[1], c[2]));
                parts.push((Box::new(Triangle::new(v[0], v[1], v[2])), Pose::IDENTITY));
            }
        }
        let written = &expected(name)["triangles"];
        let count = written
            .as_u64()
            .unwrap_or_else(|| written.as_array().unwrap().len() as u64);
        assert_eq!(parts.len(), count as usize, "{name}");
        if written.is_array() {
            // Checked against the writer's own corners, not the scene's.
            parts = written_triangles(name)
                .into_iter()
                .map(|t| {
                    let v = t.map(|c| Vector::new(c[0], c[1], c[2]));
                    (
                        Box::new(Triangle::new(v[0], v[1], v[2])) as Box<dyn Shape>,
                        Pose::IDENTITY,
                    )
                })
                .collect();
        }
        let d = min_distance(&p, &plan, &parts);
        assert!(d > -1e-5, "{name}: the body comes {d} m into a triangle");
    }
}

#[test]
fn a_transform_moves_every_kind_of_map() {
    let moved = "transform = { translation = [0.5, 0.0, 0.0], rotation = [0.0, 0.0, 0.0] }";
    for keys in [
        "file = \"wall_ascii.stl\"",
        "points = { file = \"wall.xyz\", radius = 0.05 }",
        "octomap = \"wall.bt\"",
    ] {
        let plain = wall_problem(keys).scene.bounds().unwrap();
        let shifted = wall_problem(&format!("{keys}\n{moved}"))
            .scene
            .bounds()
            .unwrap();
        assert!((shifted.min[0] - plain.min[0] - 0.5).abs() < 1e-9, "{keys}");
        assert!((shifted.max[1] - plain.max[1]).abs() < 1e-9, "{keys}");
    }
    // A scale comes before the rotation and translation: halved about the
    // file's origin, then moved 0.5 in x, the wall (x 2.0..2.2, y and z
    // 0..2) is at x 1.5..1.6, y 0..1, z 0.1..1.1; [1, 2, 1] doubles y only.
    let scaled = "transform = { scale = 0.5, translation = [0.5, 0.0, 0.1] }";
    let stretched = "transform = { scale = [1.0, 2.0, 1.0] }";
    for keys in [
        "file = \"wall_ascii.stl\"",
        "file = \"wall_zup.dae\"",
        "points = { file = \"wall.xyz\", radius = 0.05 }",
        "octomap = \"wall.bt\"",
    ] {
        let pad = if keys.starts_with("points") {
            0.05
        } else {
            0.0
        };
        let b = wall_problem(&format!("{keys}\n{scaled}"))
            .scene
            .bounds()
            .unwrap();
        let (lo, hi) = (
            [1.5 - pad, -pad, 0.1 - pad],
            [1.6 + pad, 1.0 + pad, 1.1 + pad],
        );
        assert!(
            close(b.min, lo, 1e-6) && close(b.max, hi, 1e-6),
            "{keys}: {b:?}"
        );
        let b = wall_problem(&format!("{keys}\n{stretched}"))
            .scene
            .bounds()
            .unwrap();
        assert!(
            close(b.max, [2.2 + pad, 4.0 + pad, 2.0 + pad], 1e-6),
            "{keys}: {b:?}"
        );
    }
    // A quarter turn in yaw about the origin takes the wall (x 2.0..2.2,
    // y 0..2) to x -2..0, y 2.0..2.2.
    let turned = wall_problem(
        "octomap = \"wall.bt\"\ntransform = { rotation = [0.0, 0.0, 1.5707963267948966] }",
    );
    let b = turned.scene.bounds().unwrap();
    assert!(
        close(b.min, [-2.0, 2.0, 0.0], 1e-6) && close(b.max, [0.0, 2.2, 2.0], 1e-6),
        "{b:?}"
    );
}

#[test]
fn map_keys_survive_a_save_and_reload() {
    let p = wall_problem(
        "files = [\"wall_binary.stl\", \"wall.glb\"]\npoints = { file = \"wall.xyz\", radius = 0.04 }\noctomap = \"wall.bt\"\ntransform = { translation = [0.0, 0.0, 0.1] }",
    );
    let text = p.to_toml();
    let q =
        Problem::from_toml_str(&text, &data("wall.toml")).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(p.source, q.source);
    assert_eq!(p.scene.obstacles().len(), q.scene.obstacles().len());
    let kinds: Vec<&str> = q
        .scene
        .obstacles()
        .iter()
        .map(|o| match o.shape {
            ObstacleShape::Mesh { .. } => "mesh",
            ObstacleShape::Balls { .. } => "balls",
            ObstacleShape::Leaves { .. } => "leaves",
            ObstacleShape::Box(_) => "box",
        })
        .collect();
    assert_eq!(kinds, ["mesh", "mesh", "mesh", "balls", "leaves"]);
}

#[test]
fn a_bad_map_names_the_key_file_and_place() {
    let dir = std::env::temp_dir().join(format!("quadplan-maps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (
            "cut.pcd",
            "points = { file = \"cut.pcd\", radius = 0.05 }",
            "wall_binary.pcd",
            600,
            "byte ",
        ),
        ("cut.bt", "octomap = \"cut.bt\"", "wall.bt", 300, "byte "),
        (
            "cut.stl",
            "file = \"cut.stl\"",
            "wall_binary.stl",
            300,
            "byte 300",
        ),
        ("cut.glb", "file = \"cut.glb\"", "wall.glb", 700, "cut.glb"),
        (
            "cut.dae",
            "file = \"cut.dae\"",
            "wall_nodes.dae",
            1500,
            "not Collada XML",
        ),
        (
            "cut.ply",
            "points = { file = \"cut.ply\", radius = 0.05 }",
            "wall_cloud.ply",
            3000,
            "cut.ply:",
        ),
    ];
    for (file, keys, source, keep, place) in cases {
        let bytes = std::fs::read(data(source)).unwrap();
        std::fs::write(dir.join(file), &bytes[..keep]).unwrap();
        let text = format!(
            "[start]\nposition = [1.0, 1.0, 1.0]\n[goal]\nposition = [3.2, 1.0, 1.0]\n[scene]\n{keys}\n"
        );
        let e = Problem::from_toml_str(&text, &dir.join("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.toml:6:"), "{file}: {e}");
        assert!(e.contains(file) && e.contains(place), "{file}: {e}");
    }
    let e = load_problem(&dir.join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.toml"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

// ROS 2 bags (scripts/make_bag_data.py: rosbags wrote them; bags.json
// holds its numbers). The wall's points are those of wall_binary.pcd.

fn bag_expected(topic: &str) -> Value {
    let text = std::fs::read_to_string(data("bags.json")).unwrap();
    let all: Value = serde_json::from_str(&text).unwrap();
    all[topic].clone()
}

#[test]
fn bag_clouds_hold_every_point_of_the_pcd_in_both_layouts() {
    let pcd = maps::load_points(&data("wall_binary.pcd")).unwrap();
    for (topic, messages) in [
        ("/wall/f32", Messages::First),
        ("/wall/f32_split", Messages::All),
        ("/wall/f64", Messages::First),
        ("/wall/f64_split", Messages::All),
    ] {
        let e = bag_expected(topic);
        let read = bag::load_cloud(&data("wall_scans.mcap"), topic, messages)
            .unwrap_or_else(|m| panic!("{m}"));
        assert_eq!(read.frame_id, e["frame"].as_str().unwrap(), "{topic}");
        assert_eq!(read.messages as u64, e["messages"].as_u64().unwrap());
        assert_eq!(read.cloud.skipped as u64, e["skipped"].as_u64().unwrap());
        assert_eq!(
            read.cloud.points.len() as u64,
            e["points"].as_u64().unwrap()
        );
        // Every point, in order: the FLOAT32 values exactly (the PCD's are
        // the same float32s), the FLOAT64 ones are those float32s widened.
        assert_eq!(read.cloud.points, pcd.points, "{topic}");
        let sum = std::array::from_fn(|k| read.cloud.points.iter().map(|p| p[k]).sum::<f64>());
        assert!(close(sum, triple(&e["sum"]), 1e-9), "{topic}: {sum:?}");
    }
    // "first" and "last" of a split topic: its first and last message.
    let first =
        bag::load_cloud(&data("wall_scans.mcap"), "/wall/f32_split", Messages::First).unwrap();
    assert_eq!((first.messages, first.cloud.skipped), (1, 3));
    assert_eq!(first.cloud.points[..], pcd.points[..397]);
    let last =
        bag::load_cloud(&data("wall_scans.mcap"), "/wall/f64_split", Messages::Last).unwrap();
    assert_eq!(last.cloud.points.len(), 451);
    assert_eq!(last.cloud.points[..], pcd.points[pcd.points.len() - 451..]);
}

#[test]
fn a_bag_directory_reads_the_files_its_metadata_lists() {
    let pcd = maps::load_points(&data("wall_binary.pcd")).unwrap();
    let read = bag::load_cloud(&data("wall_bag"), "/wall/f32", Messages::First).unwrap();
    assert_eq!(read.cloud.points, pcd.points);
    let p = wall_problem("points = { bag = \"wall_bag\", topic = \"/wall/f32\", radius = 0.05 }");
    let name = &p.scene.obstacles()[0].name;
    assert_eq!(
        name,
        "wall_bag /wall/f32: 1352 points (3 skipped as NaN or infinite) from 1 message, frame `map`"
    );
    // A directory without metadata.yaml, and one listing a missing file.
    let dir = std::env::temp_dir().join(format!("quadplan-bagdir-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let e = bag::load_cloud(&dir, "/wall/f32", Messages::First).unwrap_err();
    assert!(e.contains("a rosbag2 directory needs metadata.yaml"), "{e}");
    let meta = std::fs::read_to_string(data("wall_bag/metadata.yaml")).unwrap();
    std::fs::write(
        dir.join("metadata.yaml"),
        meta.replace("- wall_bag.mcap", "- gone.mcap"),
    )
    .unwrap();
    let e = bag::load_cloud(&dir, "/wall/f32", Messages::First).unwrap_err();
    assert!(e.contains("gone.mcap") && e.contains("cannot read"), "{e}");
    std::fs::write(
        dir.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 9\n",
    )
    .unwrap();
    let e = bag::load_cloud(&dir, "/wall/f32", Messages::First).unwrap_err();
    assert!(
        e.contains("metadata.yaml: no list `relative_file_paths`"),
        "{e}"
    );
    // Compressed by file, or stored in SQLite: refused with what to run.
    for (from, to, want) in [
        (
            "compression_mode: ''",
            "compression_mode: file",
            "compression_mode `file`",
        ),
        (
            "storage_identifier: mcap",
            "storage_identifier: sqlite3",
            "storage_identifier `sqlite3`",
        ),
    ] {
        std::fs::write(dir.join("metadata.yaml"), meta.replace(from, to)).unwrap();
        let e = bag::load_cloud(&dir, "/wall/f32", Messages::First).unwrap_err();
        assert!(e.contains(want) && e.contains("ros2 bag convert"), "{e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_scan_from_a_bag_plans_the_same_plan_as_the_scan_from_pcd() {
    let pcd = wall_problem("points = { file = \"wall_binary.pcd\", radius = 0.05 }");
    let want = plan(&pcd).to_json();
    for keys in [
        "points = { bag = \"wall_scans.mcap\", topic = \"/wall/f32\", radius = 0.05 }",
        "points = { bag = \"wall_scans.mcap\", topic = \"/wall/f64_split\", radius = 0.05, messages = \"all\" }",
    ] {
        let p = wall_problem(keys);
        assert_eq!(plan(&p).to_json(), want, "{keys}");
    }
}

#[test]
fn the_octomap_from_a_bag_gives_the_obstacles_of_the_bt() {
    let bt = wall_problem("octomap = \"wall.bt\"");
    let bag =
        wall_problem("octomap = { bag = \"wall_octomap.mcap\", topic = \"/octomap_binary\" }");
    let (a, b) = (&bt.scene.obstacles()[0], &bag.scene.obstacles()[0]);
    assert_eq!(a.shape, b.shape);
    assert!(matches!(&a.shape, ObstacleShape::Leaves { boxes, .. } if boxes.len() == 100));
    assert_eq!(
        b.name,
        "wall_octomap.mcap /octomap_binary: 100 occupied leaves (resolution 0.1 m), frame `map`"
    );
    let read = bag::load_octomap(
        &data("wall_octomap.mcap"),
        "/octomap_binary",
        Messages::Last,
    )
    .unwrap();
    let bt_map =
        maps::octomap::parse(&std::fs::read(data("wall.bt")).unwrap(), &data("wall.bt")).unwrap();
    assert_eq!(read.map, bt_map);
    assert_eq!(read.frame_id, bag_expected("/octomap_binary")["frame"]);
    // The transform applies as to the file.
    let moved = "\ntransform = { translation = [0.5, 0.0, 0.0] }";
    let shifted = wall_problem(&format!(
        "points = {{ bag = \"wall_scans.mcap\", topic = \"/wall/f32\", radius = 0.05 }}{moved}"
    ));
    let plain = wall_problem(
        "points = { bag = \"wall_scans.mcap\", topic = \"/wall/f32\", radius = 0.05 }",
    );
    let (s, p) = (
        shifted.scene.bounds().unwrap(),
        plain.scene.bounds().unwrap(),
    );
    assert!((s.min[0] - p.min[0] - 0.5).abs() < 1e-9, "{s:?} {p:?}");
}

#[test]
fn each_bad_bag_names_the_bag_the_topic_and_the_message() {
    let scans = data("wall_scans.mcap");
    let bad = data("wall_bad.mcap");
    let cloud = |bag: &Path, topic: &str, m| bag::load_cloud(bag, topic, m).unwrap_err();
    let cases = [
        (
            cloud(&bad, "/cut", Messages::First),
            "wall_bad.mcap: topic `/cut`: message 0: byte ",
            "the message ends inside data",
        ),
        (
            cloud(&bad, "/no_xyz", Messages::First),
            "wall_bad.mcap: topic `/no_xyz`: message 0: ",
            "the cloud's fields have no x, y, z",
        ),
        (
            cloud(&bad, "/short_data", Messages::First),
            "wall_bad.mcap: topic `/short_data`: message 0: byte ",
            "the data holds 100 bytes, but 1 rows of 10 points of 16 bytes (160 bytes apart) need 160: the message is truncated",
        ),
        (
            cloud(&bad, "/late_cut", Messages::All),
            "wall_bad.mcap: topic `/late_cut`: message 1: byte ",
            "the message ends inside data",
        ),
        (
            cloud(&bad, "/late_cut", Messages::Last),
            "wall_bad.mcap: topic `/late_cut`: message 1: byte ",
            "the message ends inside data",
        ),
        (
            cloud(&scans, "/chatter", Messages::First),
            "wall_scans.mcap: topic `/chatter` carries `std_msgs/msg/String`",
            "not `sensor_msgs/msg/PointCloud2`",
        ),
        (
            bag::load_octomap(&scans, "/wall/f32", Messages::First).unwrap_err(),
            "wall_scans.mcap: topic `/wall/f32` carries `sensor_msgs/msg/PointCloud2`",
            "not `octomap_msgs/msg/Octomap`",
        ),
        (
            cloud(&scans, "/points", Messages::First),
            "wall_scans.mcap: no topic `/points` in the bag",
            "`/chatter` (std_msgs/msg/String), `/wall/f32` (sensor_msgs/msg/PointCloud2)",
        ),
        (
            cloud(&data("missing.mcap"), "/points", Messages::First),
            "missing.mcap: no such bag",
            "",
        ),
        (
            cloud(&data("wall_zstd.mcap"), "/wall/f32", Messages::First),
            "wall_zstd.mcap: a chunk is compressed with `zstd`",
            "mcap decompress",
        ),
        (
            bag::load_octomap(&data("wall_octomap.mcap"), "/octomap_full", Messages::First)
                .unwrap_err(),
            "wall_octomap.mcap: topic `/octomap_full`: message 0: binary = false",
            "octomap_binary",
        ),
        (
            cloud(&data("wall.bt"), "/points", Messages::First),
            "wall.bt: not an MCAP file",
            "",
        ),
    ];
    for (e, head, tail) in cases {
        let name = data("").display().to_string();
        let e = e.strip_prefix(&name).unwrap_or(&e).to_string();
        assert!(
            e.starts_with(head) && e.contains(tail),
            "{e}\nwanted: {head} … {tail}"
        );
    }
    // Through a problem file: the key's line and column, then the bag's error.
    let dir = data("p.toml");
    let text = "[start]\nposition = [1.0, 1.0, 1.0]\n[goal]\nposition = [3.2, 1.0, 1.0]\n[scene]\npoints = { bag = \"wall_bad.mcap\", topic = \"/cut\", radius = 0.05 }\n";
    let e = Problem::from_toml_str(text, &dir).unwrap_err().to_string();
    assert!(e.contains("p.toml:6:10: scene.points: "), "{e}");
    assert!(
        e.contains("wall_bad.mcap: topic `/cut`: message 0: byte "),
        "{e}"
    );
}

#[test]
fn bag_keys_are_checked_at_their_line_and_survive_a_save() {
    let head = "[start]\nposition = [1.0, 1.0, 1.0]\n[goal]\nposition = [3.2, 1.0, 1.0]\n[scene]\n";
    let bad = [
        (
            "points = { bag = \"wall_scans.mcap\", radius = 0.05 }",
            "`bag` needs `topic`",
        ),
        (
            "points = { file = \"wall.xyz\", bag = \"wall_scans.mcap\", topic = \"/a\", radius = 0.05 }",
            "give `file` or `bag`, not both",
        ),
        (
            "points = { file = \"wall.xyz\", topic = \"/a\", radius = 0.05 }",
            "`topic` and `messages` go with `bag`",
        ),
        ("points = { radius = 0.05 }", "needs `file`"),
        (
            "points = { bag = \"wall_scans.mcap\", topic = \"/wall/f32\", radius = 0.05, messages = \"most\" }",
            "unknown variant `most`",
        ),
        (
            "octomap = { bag = \"wall_octomap.mcap\", topic = \"/octomap_binary\", messages = \"all\" }",
            "messages = \"all\" is for clouds",
        ),
        (
            "octomap = { bag = \"wall_octomap.mcap\" }",
            "missing field `topic`",
        ),
        (
            "octomap = { bag = \"wall_octomap.mcap\", topic = \"/octomap_binary\", radius = 1.0 }",
            "unknown key `radius`",
        ),
    ];
    for (keys, want) in bad {
        let e = Problem::from_toml_str(&format!("{head}{keys}\n"), &data("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.toml:6:") && e.contains(want), "{keys}: {e}");
    }
    let p = wall_problem(
        "points = { bag = \"wall_scans.mcap\", topic = \"/wall/f64_split\", radius = 0.04, messages = \"last\" }\noctomap = { bag = \"wall_octomap.mcap\", topic = \"/octomap_binary\" }",
    );
    let text = p.to_toml();
    let q =
        Problem::from_toml_str(&text, &data("wall.toml")).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(p.source, q.source);
    assert_eq!(
        p.source.points.as_ref().unwrap().from,
        MapSource::Bag(BagTopic {
            bag: PathBuf::from("wall_scans.mcap"),
            topic: "/wall/f64_split".into(),
            messages: Messages::Last,
        })
    );
}
