//! Fuzz targets for every input a user hands quadplan: problem files
//! (TOML), scene meshes (OBJ), plan files (JSON), planner or simulator
//! parameters (`--param NAME=VALUE`), and map files (STL, PLY, PCD, XYZ,
//! OctoMap `.bt`, glTF/GLB, Collada `.dae`, ROS 2 bags in MCAP). Shared by the property tests
//! (`tests/fuzz_inputs.rs`, run by `cargo test`) and the long-running
//! driver (`cargo run --release -p quadplan-tests --bin quadplan-fuzz`,
//! see docs/fuzzing.md).
//!
//! Each target takes arbitrary bytes and checks the loader's contract: it
//! never panics, and it either accepts the input (and then the result is
//! consistent: it validates and survives a save and reload) or returns an
//! error naming the file and the place in it. [`Target::check`] returns
//! `Err` with what was wrong when the contract is broken; a panic is the
//! caller's to catch ([`run_caught`]).
//!
//! Mutation is coverage-free (stable Rust has no sanitizer coverage): byte
//! flips, truncations, deleted and duplicated ranges, dictionary tokens
//! (the format's keys, huge, tiny, negative and non-finite numbers),
//! number literals replaced by such numbers, and splices of the seeds,
//! which are the real files in `assets/` and `tests/fuzz/seeds/`.

use quadplan_core::maps;
use quadplan_core::math::Vec3;
use quadplan_core::problem::parse_obj;
use quadplan_core::{
    Actuators, Obstacle, ParamDescriptor, ParamValues, Plan, Problem, Quadrotor, Scene, Segment,
    State, Transform,
};
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// One kind of input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// A problem file: `Problem::from_toml_str`.
    Problem,
    /// A scene mesh: `problem::parse_obj` (what `load_obj` runs on a
    /// file's bytes), then a scene built from it and queried.
    Obj,
    /// A plan file: `Plan::from_json_str`.
    Plan,
    /// `NAME=VALUE` lines against one built-in module's parameters: the
    /// first line names the planner or simulator, each further line is
    /// one `--param`.
    Params,
    /// An STL mesh (ASCII or binary): `maps::parse_mesh`, then a scene.
    Stl,
    /// A PLY file, read both as a mesh and as a cloud.
    Ply,
    /// A PCD point cloud (ascii, binary, binary_compressed).
    Pcd,
    /// An XYZ text cloud.
    Xyz,
    /// An OctoMap binary tree (`.bt`).
    Octomap,
    /// A glTF (JSON) or GLB (binary) model.
    Gltf,
    /// A Collada (`.dae`, XML) scene.
    Collada,
    /// A ROS 2 bag (rosbag2 MCAP): its `PointCloud2` and `Octomap`
    /// topics, the MCAP container and each CDR message.
    Bag,
}

/// The directory of the repository's assets.
fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// The directory of the fuzz seeds and regressions.
pub fn fuzz_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

/// The name the fuzzed problem text is given: beside the demo problems, so
/// that a `scene.file = "rooms.obj"` finds the real mesh.
fn problem_file() -> PathBuf {
    assets().join("problems/fuzzed.toml")
}

const OBJ_FILE: &str = "fuzzed.obj";
const PLAN_FILE: &str = "fuzzed-plan.json";

fn read_dir_sorted(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == ext))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

fn read_all(files: &[PathBuf]) -> Vec<Vec<u8>> {
    files
        .iter()
        .map(|f| std::fs::read(f).unwrap_or_else(|e| panic!("{}: {e}", f.display())))
        .collect()
}

impl Target {
    /// Every target.
    pub const ALL: [Target; 12] = [
        Target::Problem,
        Target::Obj,
        Target::Plan,
        Target::Params,
        Target::Stl,
        Target::Ply,
        Target::Pcd,
        Target::Xyz,
        Target::Octomap,
        Target::Gltf,
        Target::Collada,
        Target::Bag,
    ];

    /// The map-file targets.
    pub const MAPS: [Target; 8] = [
        Target::Stl,
        Target::Ply,
        Target::Pcd,
        Target::Xyz,
        Target::Octomap,
        Target::Gltf,
        Target::Collada,
        Target::Bag,
    ];

    /// Its name on the driver's command line.
    pub fn name(self) -> &'static str {
        match self {
            Target::Problem => "problem",
            Target::Obj => "obj",
            Target::Plan => "plan",
            Target::Params => "params",
            Target::Stl => "stl",
            Target::Ply => "ply",
            Target::Pcd => "pcd",
            Target::Xyz => "xyz",
            Target::Octomap => "octomap",
            Target::Gltf => "gltf",
            Target::Collada => "collada",
            Target::Bag => "bag",
        }
    }

    /// The file extensions of a map target's seeds.
    fn extensions(self) -> &'static [&'static str] {
        match self {
            Target::Stl => &["stl"],
            Target::Ply => &["ply"],
            Target::Pcd => &["pcd"],
            Target::Xyz => &["xyz"],
            Target::Octomap => &["bt"],
            Target::Gltf => &["gltf", "glb"],
            Target::Collada => &["dae"],
            Target::Bag => &["mcap"],
            _ => &[],
        }
    }

    /// The target called `name`.
    pub fn from_name(name: &str) -> Option<Target> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The real inputs mutations start from: the demo and dynobench
    /// problems, the demo scene, real plans written by `quadplan-cli plan`,
    /// every module's parameters at their defaults.
    pub fn seeds(self) -> Vec<Vec<u8>> {
        let a = assets();
        match self {
            Target::Problem => {
                let mut files = read_dir_sorted(&a.join("problems"), "toml");
                files.extend(read_dir_sorted(&a.join("problems/dynobench"), "toml"));
                files.extend(read_dir_sorted(&a.join("problems/moving"), "toml"));
                read_all(&files)
            }
            Target::Obj => {
                let mut seeds = read_all(&read_dir_sorted(&a.join("problems"), "obj"));
                seeds.extend(read_all(&read_dir_sorted(
                    &fuzz_dir().join("seeds/obj"),
                    "obj",
                )));
                seeds
            }
            Target::Plan => read_all(&read_dir_sorted(&fuzz_dir().join("seeds/plan"), "json")),
            Target::Stl
            | Target::Ply
            | Target::Pcd
            | Target::Xyz
            | Target::Octomap
            | Target::Gltf
            | Target::Collada => {
                let mut files = Vec::new();
                for ext in self.extensions() {
                    files.extend(read_dir_sorted(&maps_dir(), ext));
                    files.extend(read_dir_sorted(&a.join("problems"), ext));
                }
                read_all(&files)
            }
            Target::Bag => {
                // The good bags (the bad and the zstd one would not be
                // accepted as seeds are).
                let mut files = read_dir_sorted(&maps_dir(), "mcap");
                files.retain(|f| BAG_SEEDS.iter().any(|n| f.ends_with(n)));
                files.extend(read_dir_sorted(&maps_dir().join("wall_bag"), "mcap"));
                read_all(&files)
            }
            Target::Params => {
                let mut seeds = Vec::new();
                for (name, descriptors) in modules() {
                    let mut text = format!("{name}\n");
                    for d in &descriptors {
                        text.push_str(&format!("{}={}\n", d.name, d.default));
                    }
                    seeds.push(text.into_bytes());
                    let mut edge = format!("{name}\n");
                    for d in &descriptors {
                        edge.push_str(&format!("{} = {:e}\n", d.name, d.max));
                    }
                    seeds.push(edge.into_bytes());
                }
                seeds
            }
        }
    }

    /// Tokens worth inserting: the format's syntax and keys, and numbers
    /// at the edges (huge, tiny, negative, non-finite, not a number).
    pub fn dictionary(self) -> Vec<String> {
        let mut d: Vec<String> = NUMBERS.iter().map(|s| s.to_string()).collect();
        let extra: &[&str] = match self {
            Target::Problem => &[
                "[quadrotor]\n",
                "[start]\n",
                "[goal]\n",
                "[scene]\n",
                "position = [0.0, 0.0, 1.0]\n",
                "rotation = [0.0, 1.5707963258, 0.0]\n",
                "velocity = [1e300, 0.0, 0.0]\n",
                "angular_velocity = [0.0, 0.0, 1e9]\n",
                "boxes = [ { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0] } ]\n",
                "boxes = [ { min = [1.0, 0.0, 0.0], max = [0.0, 1.0, 1.0] } ]\n",
                "bounds = { min = [-1e300, -1e300, -1e300], max = [1e300, 1e300, 1e300] }\n",
                "bounds = { min = [0.0, 0.0, 0.0], max = [0.0, 0.0, 0.0] }\n",
                "[[scene.moving]]\n",
                "box = { size = [0.4, 0.4, 2.0] }\n",
                "sphere = 1e-300\n",
                "path = [ { t = 0.0, position = [1.0, 0.0, 1.0] }, { t = 1e-9, position = [1e6, 0.0, 1.0] } ]\n",
                "path = [ { t = 1.0, position = [0.0, 0.0, 1.0] }, { t = 0.5, position = [0.0, 1.0, 1.0] } ]\n",
                "path = []\n",
                "repeat = \"loop\"\n",
                "repeat = \"reverse\"\n",
                "{ t = 1e300, position = [0.0, 0.0, 0.0] }",
                "file = \"rooms.obj\"\n",
                "file = \"missing.obj\"\n",
                "file = \".\"\n",
                "file = \"building.glb\"\n",
                "points = { bag = \"../../tests/data/maps/wall_bag\", topic = \"/wall/f32\", radius = 0.05 }\n",
                "octomap = { bag = \"../../tests/data/maps/wall_octomap.mcap\", topic = \"/octomap_binary\", messages = \"last\" }\n",
                "messages = \"first\"",
                "topic = \"/chatter\"",
                "transform = { scale = 0.0 }\n",
                "transform = { scale = [1e300, 1.0, 1e-300], rotation = [0.0, 0.0, 1.0] }\n",
                "transform = { scale = -1, translation = [1e6, 0.0, 0.0] }\n",
                "collision = { sphere = 0.25 }\n",
                "collision = { box = [0.3, 0.3, 0.1] }\n",
                "collision = { box = [1e300, 1e-300, 0.1] }\n",
                "inertia = [1.0, 1.0, 1.0]\n",
                "inertia = [1e-300, 1e-300, 1e-300]\n",
                "max_actuator = 1e300\n",
                "gravity = 0.0\n",
                "gravity = 1e-300\n",
                "center_mass = 1e300\n",
                "rotor_mass = 1e300\n",
                "k1 = 1e-300\n",
                "arm_length = 1e300\n",
                "height = 1e-300\n",
                "name = \"x\"\n",
                "name = 1\n",
                "unknown = 1\n",
                "\"\"\"",
                "'''",
                "[[",
                "]]",
                "#",
                "\\u0000",
                "= ",
                ", ",
                "{ ",
                " }",
                "[ ",
                " ]",
                "\n",
                "\r\n",
                "\u{feff}",
                "é",
            ],
            Target::Obj => &[
                "v 0 0 0\n",
                "v 1 0 0\nv 0 1 0\nv 0 0 1\n",
                "f 1 2 3\n",
                "f 1 2 3 4\n",
                "f 1 2 3 4 5 6 7 8\n",
                "f -1 -2 -3\n",
                "f 0 0 0\n",
                "f 1 1 1\n",
                "f 4294967295 1 2\n",
                "f 1/1/1 2/2/2 3/3/3\n",
                "f 1//1 2//2 3//3\n",
                "f 1/1 2/2 3/3\n",
                "o x\n",
                "g y\n",
                "s off\n",
                "vt 0 0\n",
                "vn 0 0 1\n",
                "mtllib x.mtl\n",
                "usemtl m\n",
                "l 1 2\n",
                "p 1\n",
                "v 1e38 1e38 1e38\n",
                "v 3.5e38 0 0\n",
                "v nan 0 0\n",
                "v inf 0 0\n",
                "v 1e-45 1e-45 1e-45\n",
                "v 1 2\n",
                "v 1 2 3 4 5 6 7\n",
                "#",
                " ",
                "\n",
                "\r\n",
                "\\\n",
            ],
            Target::Plan => &[
                "\"segments\"",
                "\"start\"",
                "\"actuators\"",
                "\"duration\"",
                "\"samples\"",
                "\"metrics\"",
                "\"planner\"",
                "\"seed\"",
                "\"time_secs\"",
                "\"segment\"",
                "\"state\"",
                "[]",
                "{}",
                "[0,0,0,0,0,0,0,0,0,0,0,0]",
                "[1e308,1e308,1e308,1e308,1e308,1e308,1e308,1e308,1e308,1e308,1e308,1e308]",
                "[2.2,2.2,2.2,2.2]",
                "{\"start\":[0,0,1,0,0,0,0,0,0,0,0,0],\"actuators\":[2.2,2.2,2.2,2.2],\"duration\":1e308}",
                "null",
                "true",
                "\"\"",
                "\"\\u0000\"",
                "\"\\ud800\"",
                ":",
                ",",
                "[",
                "]",
                "{",
                "}",
                "\n",
            ],
            Target::Stl => &[
                "solid x\n",
                "facet normal 0 0 1\n",
                "outer loop\n",
                "vertex 0 0 0\n",
                "vertex 1e38 nan 0\n",
                "endloop\n",
                "endfacet\n",
                "endsolid\n",
                "\u{ff}\u{ff}\u{ff}\u{ff}",
            ],
            Target::Ply => &[
                "ply\n",
                "format ascii 1.0\n",
                "format binary_little_endian 1.0\n",
                "format binary_big_endian 1.0\n",
                "element vertex 4294967295\n",
                "element face 1\n",
                "property float x\n",
                "property double y\n",
                "property uchar z\n",
                "property list uchar int vertex_indices\n",
                "property list int int vertex_index\n",
                "end_header\n",
                "4 0 1 2 3\n",
                "255 ",
            ],
            Target::Pcd => &[
                "FIELDS x y z\n",
                "FIELDS x y z _\n",
                "SIZE 4 4 4\n",
                "SIZE 8 8 8\n",
                "TYPE F F F\n",
                "TYPE U I F\n",
                "COUNT 1 1 1\n",
                "COUNT 3 1 1\n",
                "WIDTH 4294967295\n",
                "HEIGHT 0\n",
                "POINTS 1\n",
                "DATA ascii\n",
                "DATA binary\n",
                "DATA binary_compressed\n",
                "\u{1f}",
                "\u{e0}\u{ff}",
            ],
            Target::Xyz => &[
                "1 2 3\n",
                "nan nan nan\n",
                "1,2\n",
                "# c\n",
                "1e308 1e308 1e308\n",
            ],
            Target::Octomap => &[
                "# Octomap OcTree binary file\n",
                "id OcTree\n",
                "id ColorOcTree\n",
                "size 0\n",
                "size 17\n",
                "res 0.1\n",
                "res 1e-300\n",
                "data\n",
                "\u{ff}\u{ff}",
                "\u{0}\u{0}",
                "UU",
            ],
            Target::Gltf => &[
                "\"nodes\"",
                "\"children\":[0]",
                "\"mesh\":0",
                "\"matrix\":[0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]",
                "\"rotation\":[0,0,0,0]",
                "\"scale\":[1e308,1e308,1e308]",
                "\"mode\":5",
                "\"mode\":6",
                "\"count\":4294967295",
                "\"byteStride\":0",
                "\"byteOffset\":4294967295",
                "\"componentType\":5121",
                "\"uri\":\"missing.bin\"",
                "\"uri\":\"data:;base64,AAAA\"",
                "\"sparse\":{}",
                "\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":0,\"componentType\":5121},\"values\":{\"bufferView\":0}}",
                "\"componentType\":5122",
                "\"componentType\":5120",
                "\"normalized\":true",
                "\"extensionsRequired\":[\"EXT_meshopt_compression\"]",
                "\"scene\":1",
                "glTF",
            ],
            Target::Collada => &[
                "<node>",
                "</node>",
                "<node id=\"n\"><instance_node url=\"#n\"/></node>",
                "<instance_node url=\"#half-node\"/>",
                "<instance_geometry url=\"#missing\"/>",
                "<matrix>0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0</matrix>",
                "<rotate>0 0 0 90</rotate>",
                "<scale>1e308 1e308 1e308</scale>",
                "<unit meter=\"0\"/>",
                "<unit name=\"furlong\"/>",
                "<unit meter=\"1e-300\"/>",
                "<up_axis>X_UP</up_axis>",
                "<up_axis>Y_UP</up_axis>",
                "<vcount>3 0 1 99</vcount>",
                "<p>0 1 2 4294967295</p>",
                "<polygons count=\"1\"><input semantic=\"VERTEX\" source=\"#half-positions-vertices\" offset=\"0\"/><ph><p>0 1 2</p><h>3 4 5</h></ph></polygons>",
                "<tristrips><input semantic=\"VERTEX\" source=\"#wall-positions-vertices\" offset=\"0\"/><p>0 1 2 3</p></tristrips>",
                "count=\"4294967295\"",
                "stride=\"0\"",
                "offset=\"1023\"",
                "NaN",
                "1.#QNAN",
                "<![CDATA[1 2 3]]>",
                "&amp;",
                "<!DOCTYPE c [<!ENTITY a \"0 0 0 \">]>",
                "&a;",
                "\u{ef}\u{bb}\u{bf}",
            ],
            Target::Bag => &[
                "sensor_msgs/msg/PointCloud2",
                "octomap_msgs/msg/Octomap",
                "std_msgs/msg/String",
                "cdr",
                "ros2msg",
                "ros2",
                "zstd",
                "lz4",
                "/wall/f32",
                "/wall/f64_split",
                "/octomap_binary",
                "OcTree",
                "ColorOcTree",
                "x",
                "y",
                "z",
                "intensity",
                "\0\0\0\0",
                "\0\u{1}\0\0",
                "\u{7f}\u{7f}\u{7f}\u{7f}",
                "\u{1}\0\0\0",
                "\u{7}",
                "\u{8}",
                "\u{10}\0\0\0",
                "\u{89}MCAP0\r\n",
            ],
            Target::Params => &[
                "=",
                " = ",
                "\n",
                "true",
                "false",
                "yes",
                "no",
                "on",
                "off",
                "TRUE",
                "+1",
                "1.",
                ".5",
                "0x10",
                "1_000",
                " ",
                "\t",
                "==",
                "rk45\n",
                "rk4\n",
                "global-local\n",
                "rrt\n",
                "sst\n",
                "rrt+sqp\n",
            ],
        };
        d.extend(extra.iter().map(|s| s.to_string()));
        if self == Target::Problem {
            for k in Quadrotor::KEYS {
                d.push(format!("{k} = "));
            }
        }
        if self == Target::Params {
            for (_, descriptors) in modules() {
                for p in descriptors {
                    d.push(format!("{}=", p.name));
                }
            }
        }
        d
    }

    /// Runs the input through the loader and checks its contract; `Err`
    /// says how it was broken. May panic: see [`run_caught`].
    pub fn check(self, input: &[u8]) -> Result<(), String> {
        self.check_with_signature(input).map(|_| ())
    }

    /// As [`Self::check`], with a signature of what the loader did when
    /// the contract held: "ok" or its error messages with numbers and
    /// quoted text blanked. The driver keeps an input that gives a new
    /// signature (a stand-in for coverage).
    pub fn check_with_signature(self, input: &[u8]) -> Result<String, String> {
        match self {
            Target::Problem => check_problem(input),
            Target::Obj => check_obj(input),
            Target::Plan => check_plan_file(input),
            Target::Params => check_params(input),
            _ => check_map(self, input),
        }
    }
}

/// Numbers at the edges, as text (TOML, JSON, OBJ and Rust's `f64` parser
/// each accept a different subset).
const NUMBERS: &[&str] = &[
    "nan",
    "NaN",
    "+nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "1e308",
    "1.7976931348623157e308",
    "1e309",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e-400",
    "0",
    "0.0",
    "-0.0",
    "-1",
    "-1.0",
    "1e300",
    "-1e300",
    "1e-300",
    "18446744073709551616",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775809",
    "4294967295",
    "4294967296",
    "1.5707963267948966",
    "1.5707963258",
    "-1.5707963258",
    "3.4e38",
    "1e39",
    "1e",
    "1e+",
    ".",
    "-",
    "00",
    "1__0",
    "0b1",
    "0o7",
    "0xff",
    "1979-05-27T07:32:00Z",
];

/// The built-in modules with parameters, by name: every planner and every
/// simulator of the built-in registry.
pub fn modules() -> Vec<(String, Vec<ParamDescriptor>)> {
    let r = quadplan_builtin::builtin_registry();
    let mut out: Vec<(String, Vec<ParamDescriptor>)> = r
        .planners()
        .iter()
        .map(|p| (p.name().to_string(), p.parameters()))
        .collect();
    out.extend(
        r.simulators()
            .iter()
            .map(|s| (s.name.clone(), s.parameters.clone())),
    );
    out
}

/// `LoadError`s name the file, and every problem a place in it (a line
/// and column within the text) or at least a key.
fn check_places(
    e: &quadplan_core::LoadError,
    file: &Path,
    text: &str,
    place_optional: impl Fn(&str) -> bool,
) -> Result<(), String> {
    if e.file != file {
        return Err(format!("the error names {:?}, not {:?}", e.file, file));
    }
    if e.errors.is_empty() {
        return Err("an error with no problem in it".into());
    }
    let lines = text.split('\n').count();
    for (place, message) in &e.errors {
        if message.trim().is_empty() {
            return Err("an empty error message".into());
        }
        match place {
            Some((line, column)) => {
                if *line == 0 || *column == 0 || *line > lines {
                    return Err(format!(
                        "place {line}:{column} is outside the text's {lines} lines: {message}"
                    ));
                }
            }
            None if place_optional(message) => {}
            None => return Err(format!("no line and column for: {message}")),
        }
    }
    let shown = e.to_string();
    if !shown.starts_with(&file.display().to_string()) {
        return Err(format!("the message does not start with the file: {shown}"));
    }
    Ok(())
}

/// A message with its numbers and quoted parts blanked.
fn signature(messages: impl IntoIterator<Item = impl AsRef<str>>) -> String {
    let mut out = String::new();
    for m in messages {
        let mut quoted: Option<char> = None;
        let mut last = ' ';
        for c in m.as_ref().chars() {
            match quoted {
                Some(q) if c == q => quoted = None,
                Some(_) => {}
                None if matches!(c, '"' | '`' | '\'') => {
                    quoted = Some(c);
                    out.push('_');
                }
                None if c.is_ascii_digit() || c == '.' || c == '-' || c == 'e' && last == '#' => {
                    if last != '#' {
                        out.push('#');
                    }
                    last = '#';
                    continue;
                }
                None => out.push(c),
            }
            last = c;
        }
        out.push('|');
    }
    out
}

fn check_problem(input: &[u8]) -> Result<String, String> {
    let text = String::from_utf8_lossy(input);
    let file = problem_file();
    match Problem::from_toml_str(&text, &file) {
        Ok(p) => {
            let errors = p.validate();
            if !errors.is_empty() {
                return Err(format!("loaded, but does not validate: {errors:?}"));
            }
            let saved = p.to_toml();
            let again = Problem::from_toml_str(&saved, &file)
                .map_err(|e| format!("loaded, but its saved form does not load: {e}\n{saved}"))?;
            if again.start != p.start
                || again.goal != p.goal
                || again.quadrotor != p.quadrotor
                || again.bounds != p.bounds
                || again.scene.obstacles().len() != p.scene.obstacles().len()
                || again.scene.moving() != p.scene.moving()
            {
                return Err(format!("saved and reloaded, it changed:\n{saved}"));
            }
            Ok("ok".into())
        }
        Err(e) => check_places(&e, &file, &text, |_| false)
            .map(|()| signature(e.errors.iter().map(|(_, m)| m))),
    }
}

fn check_obj(input: &[u8]) -> Result<String, String> {
    let path = Path::new(OBJ_FILE);
    match parse_obj(input, path) {
        Ok(obstacles) => {
            if obstacles.is_empty() {
                return Err("accepted an OBJ with no obstacle".into());
            }
            for o in &obstacles {
                let b = o.bounds();
                if b.min.iter().chain(&b.max).any(|v| !v.is_finite()) {
                    return Err(format!("{}: bounds not finite: {b:?}", o.name));
                }
            }
            // What a problem does with a scene: build its BVH, ask whether
            // a body at a few places touches it and how far it is.
            let scene = Scene::new(obstacles);
            let quad = Quadrotor::default();
            let centre = scene.bounds().map_or_else(Vec3::zeros, |b| {
                (Vec3::from(b.min) + Vec3::from(b.max)) / 2.0
            });
            for pos in [centre, Vec3::zeros(), Vec3::new(0.5, 0.25, 0.125)] {
                let mut s = State::at_rest(pos);
                s.rotation = Vec3::new(0.3, -0.2, 1.0);
                let _ = scene.touches(&quad, &s, 0.0);
                let _ = scene.touches(&quad, &s, -1e-6);
                if let Some(c) = scene.clearance(&quad, &s, 0.05, 1.0)
                    && c.distance.is_nan()
                {
                    return Err(format!("clearance is NaN at {pos:?}"));
                }
            }
            Ok(format!("ok {}", scene.obstacles().len().min(4)))
        }
        Err(message) => {
            if message.contains(OBJ_FILE) {
                Ok(signature([&message]))
            } else {
                Err(format!("the error does not name the file: {message}"))
            }
        }
    }
}

/// The directory of the map test data.
pub fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/maps")
}

/// A map file's contract: no panic; an accepted map gives obstacles with
/// finite bounds, and a scene of them answers `touches` and `clearance`
/// (no NaN) at a few poses; every error names the file (and, from the
/// readers, a line or a byte offset).
fn check_map(target: Target, input: &[u8]) -> Result<String, String> {
    let ext = match target {
        Target::Gltf if input.starts_with(b"glTF") => "glb",
        t => t.extensions()[0],
    };
    let path = maps_dir().join(format!("fuzzed.{ext}"));
    let name = format!("fuzzed.{ext}");
    let mut results: Vec<Result<Vec<Obstacle>, String>> = Vec::new();
    let as_mesh = |input: &[u8]| {
        maps::parse_mesh(input, &path, ext).and_then(|list| {
            list.into_iter()
                .map(|m| Obstacle::new_mesh(m.name, m.vertices, m.triangles))
                .collect::<Result<Vec<_>, _>>()
        })
    };
    let as_cloud = |input: &[u8]| {
        maps::parse_points(input, &path, ext)
            .and_then(|c| Obstacle::new_balls(name.clone(), c.points, 0.05, c.skipped))
            .map(|o| vec![o])
    };
    match target {
        Target::Bag => results.extend(as_bag(input, &path, &name)),
        Target::Stl | Target::Gltf | Target::Collada => results.push(as_mesh(input)),
        Target::Ply => {
            results.push(as_mesh(input));
            results.push(as_cloud(input));
        }
        Target::Pcd | Target::Xyz => results.push(as_cloud(input)),
        _ => results.push(
            maps::octomap::parse(input, &path)
                .and_then(|m| Obstacle::new_leaves(name.clone(), m.occupied, Transform::default()))
                .map(|o| vec![o]),
        ),
    }
    // Accepted readings first: a PLY is fine as a mesh or as a cloud.
    let mut accepted = Vec::new();
    let mut refused = Vec::new();
    for r in results {
        match r {
            Ok(obstacles) => accepted.push(query_scene(obstacles)?),
            Err(m) if m.contains(&name) => refused.push(signature([&m])),
            Err(m) => return Err(format!("the error does not name the file: {m}")),
        }
    }
    accepted.extend(refused);
    Ok(accepted.join(" | "))
}

/// The bag seeds: the clouds, the OctoMap, (and `wall_bag/`'s file).
const BAG_SEEDS: [&str; 2] = ["wall_scans.mcap", "wall_octomap.mcap"];

/// A bag's readings: clouds from three topics (first, all, last), the
/// OctoMap of a fourth, each as its obstacle.
fn as_bag(input: &[u8], path: &Path, name: &str) -> Vec<Result<Vec<Obstacle>, String>> {
    use maps::bag::{self, Messages};
    let label = path.display().to_string();
    let mut out: Vec<Result<Vec<Obstacle>, String>> = [
        ("/wall/f32", Messages::First),
        ("/wall/f64_split", Messages::All),
        ("/wall/f32_split", Messages::Last),
    ]
    .into_iter()
    .map(|(topic, m)| {
        bag::parse_cloud(input, &label, topic, m)
            .and_then(|c| Obstacle::new_balls(name, c.cloud.points, 0.05, c.cloud.skipped))
            .map(|o| vec![o])
    })
    .collect();
    out.push(
        bag::parse_octomap(input, &label, "/octomap_binary", Messages::First)
            .and_then(|m| Obstacle::new_leaves(name, m.map.occupied, Transform::default()))
            .map(|o| vec![o]),
    );
    out
}

/// Builds a scene of `obstacles` and asks it what planners ask.
fn query_scene(obstacles: Vec<Obstacle>) -> Result<String, String> {
    if obstacles.is_empty() {
        return Err("accepted a map with no obstacle".into());
    }
    for o in &obstacles {
        let b = o.bounds();
        if b.min.iter().chain(&b.max).any(|v| !v.is_finite()) {
            return Err(format!("{}: bounds not finite: {b:?}", o.name));
        }
    }
    let scene = Scene::new(obstacles);
    let quad = Quadrotor::default();
    let centre = scene.bounds().map_or_else(Vec3::zeros, |b| {
        (Vec3::from(b.min) + Vec3::from(b.max)) / 2.0
    });
    for pos in [centre, Vec3::zeros(), Vec3::new(2.1, 1.0, 1.0)] {
        let mut s = State::at_rest(pos);
        s.rotation = Vec3::new(0.3, -0.2, 1.0);
        let _ = scene.touches(&quad, &s, 0.0);
        if let Some(c) = scene.clearance(&quad, &s, 0.0, 1.0)
            && c.distance.is_nan()
        {
            return Err(format!("clearance is NaN at {pos:?}"));
        }
    }
    Ok(format!("ok {}", scene.obstacles().len().min(4)))
}

fn check_plan_file(input: &[u8]) -> Result<String, String> {
    let text = String::from_utf8_lossy(input);
    let file = Path::new(PLAN_FILE);
    match Plan::from_json_str(&text, file) {
        Ok(plan) => {
            for (i, s) in plan.segments.iter().enumerate() {
                if !s.start.is_finite()
                    || s.actuators.0.iter().any(|d| !d.is_finite() || *d < 0.0)
                    || !s.duration.is_finite()
                    || s.duration < 0.0
                {
                    return Err(format!("accepted segments[{i}] = {s:?}"));
                }
            }
            let saved = plan.to_json();
            let again = Plan::from_json_str(&saved, file)
                .map_err(|e| format!("accepted, but its saved form does not load: {e}"))?;
            if again.segments != plan.segments {
                return Err("saved and reloaded, its segments changed".into());
            }
            Ok(format!("ok {}", plan.segments.len().min(3)))
        }
        Err(e) => check_places(&e, file, &text, |m| m.starts_with("segments["))
            .map(|()| signature(e.errors.iter().map(|(_, m)| m))),
    }
}

fn check_params(input: &[u8]) -> Result<String, String> {
    let text = String::from_utf8_lossy(input);
    let mut lines = text.split('\n');
    let first = lines.next().unwrap_or_default().trim();
    let all = modules();
    let (name, descriptors) = all
        .iter()
        .find(|(n, _)| n == first)
        .unwrap_or_else(|| &all[first.len() % all.len()]);
    let pairs: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).collect();
    match ParamValues::parse_assignments(&pairs, descriptors) {
        Ok(values) => {
            if let Err(e) = values.validate(descriptors) {
                return Err(format!("parsed, but does not validate: {e:?}"));
            }
            use_params(name, &values).map(|()| format!("ok {name}"))
        }
        Err(errors) => {
            if errors.is_empty() {
                return Err("an error with no problem in it".into());
            }
            for e in &errors {
                let named = e.message.contains(&e.name)
                    || e.message.contains(&format!("{:?}", e.name))
                    || e.message.contains(&format!("{:?}", e.name.trim()));
                if !named {
                    return Err(format!(
                        "the error does not name {:?}: {}",
                        e.name, e.message
                    ));
                }
            }
            Ok(signature(errors.iter().map(|e| &e.message)))
        }
    }
}

/// Builds the module's settings from accepted values, as a run does first:
/// a planner's settings (the generated `from_params` must accept what
/// validated; the planner's own check, across parameters too, may still
/// refuse), a simulator, which then simulates a short segment.
fn use_params(module: &str, values: &ParamValues) -> Result<(), String> {
    use quadplan_planner::{GlobalLocalSettings, RrtSqpSettings, SamplingSettings, SstSettings};
    let registry = quadplan_builtin::builtin_registry();
    fn accepted<T>(read: Result<T, Vec<quadplan_core::ParamError>>) -> Result<(), String> {
        read.map(drop)
            .map_err(|e| format!("validated values, but from_params refused: {e:?}"))
    }
    if let Some(planner) = registry.planner(module) {
        let _ = planner.check_params(values);
    }
    match module {
        "global-local" => accepted(GlobalLocalSettings::from_params(values))?,
        "rrt" => accepted(SamplingSettings::from_params(values))?,
        "sst" => accepted(SstSettings::from_params(values))?,
        "rrt+sqp" => accepted(RrtSqpSettings::from_params(values))?,
        sim if registry.simulator_info(sim).is_some() => {
            let sim = registry
                .simulator(sim, values)
                .map_err(|e| format!("validated values, but the simulator refused: {e:?}"))?;
            let quad = Quadrotor::default();
            let segment = Segment {
                start: State::at_rest(Vec3::new(0.0, 0.0, 1.0)),
                actuators: Actuators([2.3, 2.1, 2.2, 2.25]),
                duration: 0.05,
            };
            let _ = sim.end_state(&quad, &segment);
            let _ = sim.sample(&quad, &segment, 0.01);
            let _ = sim.end_state_with_sensitivities(&quad, &segment);
        }
        other => return Err(format!("no module {other:?}")),
    }
    Ok(())
}

/// What one input did.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// The contract held; the outcome's signature.
    Fine(String),
    /// The loader returned, but broke its contract.
    Violation(String),
    /// The loader panicked (message and place).
    Panic(String),
}

std::thread_local! {
    static LAST_PANIC: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Installs a panic hook that records the panic's message and place for
/// [`run_caught`] instead of printing it (the driver runs millions of
/// inputs).
pub fn quiet_panics() {
    panic::set_hook(Box::new(|info| {
        let place = info
            .location()
            .map_or_else(String::new, |l| format!(" at {}:{}", l.file(), l.line()));
        let payload = info.payload();
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".into());
        LAST_PANIC.with(|p| *p.borrow_mut() = Some(format!("{message}{place}")));
    }));
}

/// Runs `target` on `input`, catching a panic.
pub fn run_caught(target: Target, input: &[u8]) -> Verdict {
    match panic::catch_unwind(AssertUnwindSafe(|| target.check_with_signature(input))) {
        Ok(Ok(signature)) => Verdict::Fine(signature),
        Ok(Err(m)) => Verdict::Violation(m),
        Err(payload) => {
            let recorded = LAST_PANIC.with(|p| p.borrow_mut().take());
            Verdict::Panic(recorded.unwrap_or_else(|| {
                payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "(no message)".into())
            }))
        }
    }
}

/// A small, fast random stream (xorshift64*), seeded from one number.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A stream from `seed` (any value, 0 included).
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15 | 1)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `0..n` (`0` when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }
}

/// Where number literals start and end in `input` (ASCII digits with
/// sign, point and exponent).
fn number_spans(input: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < input.len() {
        if input[i].is_ascii_digit() {
            let mut start = i;
            if start > 0 && input[start - 1] == b'-' {
                start -= 1;
            }
            let mut end = i;
            while end < input.len()
                && (input[end].is_ascii_digit() || matches!(input[end], b'.' | b'e' | b'E'))
                || (end < input.len()
                    && matches!(input[end], b'-' | b'+')
                    && end > 0
                    && matches!(input[end - 1], b'e' | b'E'))
            {
                end += 1;
            }
            spans.push((start, end));
            i = end;
        } else {
            i += 1;
        }
    }
    spans
}

/// Line starts of `input`.
fn line_starts(input: &[u8]) -> Vec<usize> {
    std::iter::once(0)
        .chain(
            input
                .iter()
                .enumerate()
                .filter(|(_, b)| **b == b'\n')
                .map(|(i, _)| i + 1),
        )
        .filter(|&i| i <= input.len())
        .collect()
}

const INTERESTING_BYTES: &[u8] = b"\0\xff\"'[]{}=\n,.-+e#\\ \t\r0123456789";

/// Longest input a mutation makes, bytes.
pub const MAX_LEN: usize = 256 * 1024;

/// One random mutation of `input`; `others` are spliced from, `dictionary`
/// tokens inserted.
pub fn mutate_once(
    rng: &mut Rng,
    input: &[u8],
    others: &[Vec<u8>],
    dictionary: &[String],
) -> Vec<u8> {
    let mut out = input.to_vec();
    let len = out.len();
    let pos = rng.below(len + 1);
    match rng.below(12) {
        0 if len > 0 => {
            let i = rng.below(len);
            out[i] ^= 1 << rng.below(8);
        }
        1 if len > 0 => {
            let i = rng.below(len);
            out[i] = INTERESTING_BYTES[rng.below(INTERESTING_BYTES.len())];
        }
        2 if len > 0 => {
            let n = 1 + rng.below(16.min(len - pos.min(len - 1)));
            let start = pos.min(len - 1);
            out.drain(start..(start + n).min(len));
        }
        3 => {
            let t = &dictionary[rng.below(dictionary.len())];
            out.splice(pos..pos, t.bytes());
        }
        4 => out.truncate(pos),
        5 if len > 0 => {
            let start = rng.below(len);
            let n = 1 + rng.below(64.min(len - start));
            let piece = out[start..start + n].to_vec();
            let at = rng.below(out.len() + 1);
            out.splice(at..at, piece);
        }
        6 | 7 => {
            let spans = number_spans(&out);
            if !spans.is_empty() {
                let (a, b) = spans[rng.below(spans.len())];
                let t = NUMBERS[rng.below(NUMBERS.len())];
                out.splice(a..b, t.bytes());
            }
        }
        8 if !others.is_empty() => {
            let o = &others[rng.below(others.len())];
            if !o.is_empty() {
                let start = rng.below(o.len());
                let n = 1 + rng.below(256.min(o.len() - start));
                out.splice(pos..pos, o[start..start + n].iter().copied());
            }
        }
        9 => {
            // A dictionary line at a line start.
            let starts = line_starts(&out);
            let at = starts[rng.below(starts.len())];
            let t = &dictionary[rng.below(dictionary.len())];
            out.splice(at..at, t.bytes());
        }
        10 => {
            // Delete or duplicate a whole line.
            let starts = line_starts(&out);
            let k = rng.below(starts.len());
            let a = starts[k];
            let b = starts.get(k + 1).copied().unwrap_or(out.len());
            if rng.below(2) == 0 {
                out.drain(a..b);
            } else {
                let line = out[a..b].to_vec();
                out.splice(b..b, line);
            }
        }
        _ => {
            // A whole number replaced by a random float.
            let spans = number_spans(&out);
            if !spans.is_empty() {
                let (a, b) = spans[rng.below(spans.len())];
                let v = f64::from_bits(rng.next_u64());
                let t = match rng.below(3) {
                    0 => format!("{v:?}"),
                    1 => format!(
                        "{:e}",
                        (rng.next_u64() as f64) * if rng.below(2) == 0 { 1.0 } else { -1e-10 }
                    ),
                    _ => format!("{}", rng.next_u64() as i64),
                };
                out.splice(a..b, t.bytes());
            }
        }
    }
    out.truncate(MAX_LEN);
    out
}

/// `rounds` mutations of `input` in a row.
pub fn mutate(
    rng: &mut Rng,
    input: &[u8],
    rounds: usize,
    others: &[Vec<u8>],
    dictionary: &[String],
) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..rounds {
        out = mutate_once(rng, &out, others, dictionary);
    }
    out
}

/// The committed inputs that once broke a target (`tests/fuzz/regressions/TARGET/`).
pub fn regressions(target: Target) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = fuzz_dir().join("regressions").join(target.name());
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.sort();
    files
        .into_iter()
        .filter(|p| {
            p.is_file()
                && !p
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p, bytes)
        })
        .collect()
}
