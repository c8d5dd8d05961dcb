//! `quadplan-cli import dynobench`: a problem of the dynobench benchmark
//! (quimortiz/dynobench, the suite of iDb-A*) as a quadplan problem file.
//!
//! What it converts:
//!
//! * `environment.min` / `max` become `scene.bounds`; obstacles of `type:
//!   box` (given by `center` and full `size`) become `scene.boxes`.
//! * `robots[0].start` / `goal` (13 numbers: position, quaternion x y z w,
//!   velocity in world, angular velocity in body) become 12-number states:
//!   Euler angles roll, pitch, yaw of `world_from_body`, velocity in body.
//! * The `quad3d` model (`models/quad3d_v0.yaml`, or the values published
//!   with the benchmark when no `--model` is given) becomes `[quadrotor]`:
//!   mass, arm length, inertia, thrust-to-torque ratio as `k2` with `k1 = 1`
//!   (an actuator value is one rotor's thrust in newtons), each rotor's
//!   thrust limit `max_f × m·g/4` as `max_actuator`, and the collision
//!   sphere.
//!
//! dynobench's quadrotor is an X (rotors at ±45° from its body x axis);
//! ours is a + (rotors on the body axes). Turning the body frame by +45°
//! about its z axis makes one the other exactly: our rotors 1, 2, 3, 4 are
//! its motors 4, 1, 2, 3, with the same roll, pitch and yaw torques. States
//! are turned accordingly (so a level goal with yaw 0 there has yaw π/4
//! here). In the turned frame the inertia has an off-diagonal term
//! `(Jy − Jx)/2`; quadplan's model is diagonal, so `Jx` and `Jy` are both
//! set to their mean (they differ by 0.5% in `quad3d_v0`). The model's
//! bounds become `[limits]`: `max_vel` bounds each world-frame velocity
//! component there as here (`velocity`); `max_angular_vel` bounds each of
//! its body rates, in its X body frame, whose x and y rates are
//! `(p ∓ q)/√2` of ours: exactly our `diagonal_rate`, with
//! `|r| ≤ max_angular_vel` (`angular_velocity`, whose `|p|, |q| ≤
//! max_angular_vel·√2` the diagonals imply and so never bind). The acceleration bounds (`max_acc`,
//! `max_angular_acc`) have no counterpart and are reported as notes.
//!
//! What it refuses, with the key path: other robot types, more than one
//! robot, obstacles other than boxes, wrong counts of numbers, a zero
//! quaternion, a pitch at the Euler singularity (±π/2).

use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_4;
use std::fmt::Write as _;
use std::path::Path;
use yaml_rust2::{Yaml, YamlLoader};

/// The quadrotor model of dynobench's `quad3d`.
#[derive(Clone, Debug, PartialEq)]
pub struct Quad3dModel {
    /// Mass, kg.
    pub mass: f64,
    /// Distance from the centre to each motor, m.
    pub arm_length: f64,
    /// Principal moments of inertia in its body frame, kg·m².
    pub inertia: [f64; 3],
    /// Yaw torque per newton of thrust, m.
    pub thrust_to_torque: f64,
    /// Largest thrust of one motor as a multiple of its hover share `m·g/4`.
    pub max_f: f64,
    /// Radius of the collision sphere, m.
    pub radius: f64,
    /// Gravity, m/s².
    pub gravity: f64,
    /// Largest world-frame velocity component (`max_vel`), m/s.
    pub max_vel: Option<f64>,
    /// Largest body rate in its body frame (`max_angular_vel`), rad/s.
    pub max_angular_vel: Option<f64>,
    /// Limits the problem file cannot hold, for the notes.
    pub unrepresented: Vec<String>,
}

impl Default for Quad3dModel {
    /// The values published with the benchmark (iDb-A*, arXiv 2311.03553):
    /// m = 0.034 kg, arm 0.046 m, J = [16.571710, 16.655602, 29.261652]e-6
    /// kg m², thrust-to-torque 0.006 m, each motor at most 1.3 × its hover
    /// share, collision sphere of radius 0.25 m; and the bounds of its
    /// model file `quad3d_v0.yaml`: `max_vel` 4 m/s, `max_angular_vel`
    /// 8 rad/s.
    fn default() -> Self {
        Self {
            mass: 0.034,
            arm_length: 0.046,
            inertia: [16.571710e-6, 16.655602e-6, 29.261652e-6],
            thrust_to_torque: 0.006,
            max_f: 1.3,
            radius: 0.25,
            gravity: 9.81,
            max_vel: Some(4.0),
            max_angular_vel: Some(8.0),
            unrepresented: Vec::new(),
        }
    }
}

/// Errors, each naming the file and the key path.
type Errors = Vec<String>;

fn load_yaml(text: &str, file: &Path) -> Result<Yaml, Errors> {
    let docs = YamlLoader::load_from_str(text).map_err(|e| {
        vec![format!(
            "{}:{}:{}: not YAML: {}",
            file.display(),
            e.marker().line(),
            e.marker().col() + 1,
            e
        )]
    })?;
    docs.into_iter()
        .next()
        .ok_or_else(|| vec![format!("{}: the file is empty", file.display())])
}

fn number(y: &Yaml) -> Option<f64> {
    match y {
        Yaml::Real(_) => y.as_f64(),
        Yaml::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `n` finite numbers at `key` of `node`, or an error naming `path`.
fn numbers(file: &Path, node: &Yaml, path: &str, n: usize) -> Result<Vec<f64>, String> {
    let here = || format!("{}: {path}", file.display());
    let Some(list) = node.as_vec() else {
        return Err(if node.is_badvalue() {
            format!("{}: missing", here())
        } else {
            format!("{}: expected a list of {n} numbers", here())
        });
    };
    if list.len() != n {
        return Err(format!(
            "{}: expected {n} numbers, found {}",
            here(),
            list.len()
        ));
    }
    list.iter()
        .enumerate()
        .map(|(i, v)| match number(v) {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(format!("{}[{i}]: {v:?} is not a finite number", here())),
        })
        .collect()
}

fn scalar(file: &Path, node: &Yaml, path: &str) -> Result<f64, String> {
    match number(node) {
        Some(x) if x.is_finite() => Ok(x),
        _ if node.is_badvalue() => Err(format!("{}: {path}: missing", file.display())),
        _ => Err(format!(
            "{}: {path}: {node:?} is not a finite number",
            file.display()
        )),
    }
}

impl Quad3dModel {
    /// Reads a dynobench `quad3d` model file (`m`, `arm_length`, `J_v`,
    /// `t2t`, `max_f`, `size`; `dynamics: quad3d`).
    pub fn from_yaml(text: &str, file: &Path) -> Result<Self, Errors> {
        let doc = load_yaml(text, file)?;
        let mut errors = Vec::new();
        if let Some(d) = doc["dynamics"].as_str()
            && d != "quad3d"
        {
            errors.push(format!(
                "{}: dynamics: `{d}` is not a quadrotor model (expected `quad3d`)",
                file.display()
            ));
        }
        let mut take = |r: Result<f64, String>| r.map_err(|e| errors.push(e)).unwrap_or(f64::NAN);
        let mass = take(scalar(file, &doc["m"], "m"));
        let arm_length = take(scalar(file, &doc["arm_length"], "arm_length"));
        let thrust_to_torque = take(scalar(file, &doc["t2t"], "t2t"));
        let max_f = take(scalar(file, &doc["max_f"], "max_f"));
        let mut inertia = [f64::NAN; 3];
        match numbers(file, &doc["J_v"], "J_v", 3) {
            Ok(j) => inertia.copy_from_slice(&j),
            Err(e) => errors.push(e),
        }
        let radius = match numbers(file, &doc["size"], "size", 1) {
            Ok(r) => r[0],
            Err(e) => {
                errors.push(format!("{e} (the collision sphere's radius)"));
                f64::NAN
            }
        };
        for (key, v) in [
            ("m", mass),
            ("arm_length", arm_length),
            ("t2t", thrust_to_torque),
            ("max_f", max_f),
            ("size[0]", radius),
        ] {
            if v.is_finite() && v <= 0.0 {
                errors.push(format!("{}: {key} is {v}; it must be > 0", file.display()));
            }
        }
        if max_f.is_finite() && max_f > 0.0 && max_f <= 1.0 {
            errors.push(format!(
                "{}: max_f is {max_f}: motors at most {max_f} × their hover share cannot lift the quadrotor",
                file.display()
            ));
        }
        let mut unrepresented = Vec::new();
        for key in ["max_acc", "max_angular_acc"] {
            if let Some(v) = number(&doc[key]) {
                unrepresented.push(format!("{key} = {v}"));
            }
        }
        let mut bound = |key: &str| {
            let node = &doc[key];
            if node.is_badvalue() {
                return None;
            }
            match number(node) {
                Some(v) if v.is_finite() && v > 0.0 => Some(v),
                _ => {
                    errors.push(format!(
                        "{}: {key}: {node:?} must be a positive number",
                        file.display()
                    ));
                    None
                }
            }
        };
        let max_vel = bound("max_vel");
        let max_angular_vel = bound("max_angular_vel");
        if !errors.is_empty() {
            return Err(errors);
        }
        Ok(Self {
            mass,
            arm_length,
            inertia,
            thrust_to_torque,
            max_f,
            radius,
            gravity: 9.81,
            max_vel,
            max_angular_vel,
            unrepresented,
        })
    }
}

/// A converted problem: the TOML text and notes on what had no counterpart.
#[derive(Clone, Debug)]
pub struct Converted {
    /// The problem file.
    pub toml: String,
    /// What the conversion could not carry over (for stderr).
    pub notes: Vec<String>,
}

/// A dynobench 13-number state as a quadplan state (12 numbers in SPEC
/// order), in quadplan's body frame (turned +45° about body z).
pub fn convert_state(x: &[f64]) -> Result<[f64; 12], String> {
    let q = Quaternion::new(x[6], x[3], x[4], x[5]);
    if q.norm() < 1e-9 {
        return Err("the quaternion is zero".into());
    }
    let world_from_theirs = UnitQuaternion::from_quaternion(q);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_4);
    let ours: Rotation3<f64> = (world_from_theirs * turn).to_rotation_matrix();
    let (roll, pitch, yaw) = ours.euler_angles();
    if (pitch.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-6 {
        return Err(format!(
            "pitch {pitch} is at the Euler-angle singularity (±π/2), which quadplan's state cannot represent"
        ));
    }
    let v_body = ours.inverse() * Vector3::new(x[7], x[8], x[9]);
    let w_body = turn.inverse() * Vector3::new(x[10], x[11], x[12]);
    Ok([
        x[0], x[1], x[2], roll, pitch, yaw, v_body.x, v_body.y, v_body.z, w_body.x, w_body.y,
        w_body.z,
    ])
}

fn toml_list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{:?}", x + 0.0)).collect();
    format!("[{}]", parts.join(", "))
}

/// Converts a dynobench problem file with `model` to a quadplan problem.
pub fn convert(text: &str, file: &Path, model: &Quad3dModel) -> Result<Converted, Errors> {
    let doc = load_yaml(text, file)?;
    let mut errors = Vec::new();
    let env = &doc["environment"];
    let min = numbers(file, &env["min"], "environment.min", 3).map_err(|e| errors.push(e));
    let max = numbers(file, &env["max"], "environment.max", 3).map_err(|e| errors.push(e));
    if let (Ok(a), Ok(b)) = (&min, &max)
        && (0..3).any(|i| b[i] <= a[i])
    {
        errors.push(format!(
            "{}: environment: max {b:?} must exceed min {a:?} on every axis",
            file.display()
        ));
    }
    let boxes = obstacles(file, env, &mut errors);
    let states = robot_states(file, &doc, &mut errors);
    if !errors.is_empty() {
        return Err(errors);
    }
    let (min, max) = (min.expect("checked"), max.expect("checked"));
    let stem = file
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let name = doc["name"].as_str().unwrap_or(&stem).to_string();
    let out = problem_text(&stem, &name, model, &states, &boxes, (&min, &max));
    let mut notes = Vec::new();
    if !model.unrepresented.is_empty() {
        notes.push(format!(
            "the model's limits {} have no counterpart in a problem file and were left out",
            model.unrepresented.join(", ")
        ));
    }
    Ok(Converted { toml: out, notes })
}

/// An axis-aligned box, `(min, max)` corners.
type Aabb = ([f64; 3], [f64; 3]);

/// The boxes of `environment.obstacles`; what is not a box with a
/// positive size goes to `errors`.
fn obstacles(file: &Path, env: &Yaml, errors: &mut Errors) -> Vec<Aabb> {
    let mut boxes = Vec::new();
    match &env["obstacles"] {
        Yaml::Array(list) => {
            for (i, o) in list.iter().enumerate() {
                let path = format!("environment.obstacles[{i}]");
                match o["type"].as_str() {
                    Some("box") => {}
                    Some(t) => {
                        errors.push(format!(
                            "{}: {path}: type `{t}` cannot be represented (quadplan takes boxes and OBJ meshes)",
                            file.display()
                        ));
                        continue;
                    }
                    None => {
                        errors.push(format!("{}: {path}.type: missing", file.display()));
                        continue;
                    }
                }
                let c = numbers(file, &o["center"], &format!("{path}.center"), 3);
                let s = numbers(file, &o["size"], &format!("{path}.size"), 3);
                match (c, s) {
                    (Ok(c), Ok(s)) if s.iter().all(|v| *v > 0.0) => boxes.push((
                        std::array::from_fn::<f64, 3, _>(|k| c[k] - s[k] / 2.0),
                        std::array::from_fn::<f64, 3, _>(|k| c[k] + s[k] / 2.0),
                    )),
                    (Ok(_), Ok(s)) => errors.push(format!(
                        "{}: {path}.size {s:?}: every side must be > 0",
                        file.display()
                    )),
                    (c, s) => errors.extend(c.err().into_iter().chain(s.err())),
                }
            }
        }
        Yaml::BadValue | Yaml::Null => {}
        _ => errors.push(format!(
            "{}: environment.obstacles: expected a list",
            file.display()
        )),
    }
    boxes
}

/// The start and goal of the one quadrotor robot, converted to quadplan
/// states; any other robot list goes to `errors`.
fn robot_states(file: &Path, doc: &Yaml, errors: &mut Errors) -> Vec<[f64; 12]> {
    let robots = doc["robots"].as_vec().cloned().unwrap_or_default();
    let mut states = Vec::new();
    match robots.as_slice() {
        [] => errors.push(format!("{}: robots: missing or empty", file.display())),
        [robot] => {
            match robot["type"].as_str() {
                Some(t) if t.starts_with("quad3d") => {}
                Some(t) => errors.push(format!(
                    "{}: robots[0].type: `{t}` is not a quadrotor (expected quad3d_v0)",
                    file.display()
                )),
                None => errors.push(format!("{}: robots[0].type: missing", file.display())),
            }
            for which in ["start", "goal"] {
                let path = format!("robots[0].{which}");
                match numbers(file, &robot[which], &path, 13).and_then(|x| {
                    convert_state(&x).map_err(|e| format!("{}: {path}: {e}", file.display()))
                }) {
                    Ok(s) => states.push(s),
                    Err(e) => errors.push(e),
                }
            }
        }
        more => errors.push(format!(
            "{}: robots: {} robots; quadplan plans for one",
            file.display(),
            more.len()
        )),
    }
    states
}

/// The problem file's text: the header comment, the quadrotor from
/// `model`, the start and goal `states`, the `boxes` and the `bounds`
/// (min and max corners).
fn problem_text(
    stem: &str,
    name: &str,
    model: &Quad3dModel,
    states: &[[f64; 12]],
    boxes: &[Aabb],
    (min, max): (&[f64], &[f64]),
) -> String {
    let m = model;
    let hover = m.mass * m.gravity / 4.0;
    let j_xy = 0.5 * (m.inertia[0] + m.inertia[1]);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# dynobench {stem} (quimortiz/dynobench, the benchmark of iDb-A*), converted by\n\
         # `quadplan-cli import dynobench`. Its X quadrotor is our + turned 45° about\n\
         # body z (our rotors 1-4 are its motors 4, 1, 2, 3), so yaw here is theirs + π/4;\n\
         # an actuator value is one rotor's thrust in N; Jx = Jy = the mean of theirs."
    );
    let _ = writeln!(out, "name = {:?}", format!("dynobench {stem}: {name}"));
    let _ = writeln!(out, "\n[quadrotor]");
    let _ = writeln!(out, "center_mass = {:?}", m.mass);
    let _ = writeln!(out, "rotor_mass = 0.0");
    let _ = writeln!(out, "center_radius = {:?}", m.arm_length);
    let _ = writeln!(out, "arm_length = {:?}", m.arm_length);
    let _ = writeln!(out, "height = {:?}", m.arm_length / 2.0);
    let _ = writeln!(out, "k1 = 1.0");
    let _ = writeln!(out, "k2 = {:?}", m.thrust_to_torque);
    let _ = writeln!(out, "gravity = {:?}", m.gravity);
    let _ = writeln!(out, "inertia = {}", toml_list(&[j_xy, j_xy, m.inertia[2]]));
    let _ = writeln!(
        out,
        "max_actuator = {:?}  # {} × the hover thrust m·g/4",
        m.max_f * hover,
        m.max_f
    );
    let _ = writeln!(out, "collision = {{ sphere = {:?} }}", m.radius);
    for (which, s) in ["start", "goal"].iter().zip(states) {
        let _ = writeln!(out, "\n[{which}]");
        let _ = writeln!(out, "position = {}", toml_list(&s[0..3]));
        let _ = writeln!(out, "rotation = {}", toml_list(&s[3..6]));
        let _ = writeln!(out, "velocity = {}", toml_list(&s[6..9]));
        let _ = writeln!(out, "angular_velocity = {}", toml_list(&s[9..12]));
    }
    if m.max_vel.is_some() || m.max_angular_vel.is_some() {
        let _ = writeln!(out, "\n[limits]");
    }
    if let Some(v) = m.max_vel {
        let _ = writeln!(
            out,
            "velocity = {:?}  # its max_vel, each world-frame velocity component",
            v
        );
    }
    if let Some(w) = m.max_angular_vel {
        let xy = w * std::f64::consts::SQRT_2;
        let _ = writeln!(
            out,
            "angular_velocity = {}  # its max_angular_vel {w:?} on r; |p|, |q| ≤ {w:?}·√2 follow from the diagonal rates",
            toml_list(&[xy, xy, w])
        );
        let _ = writeln!(
            out,
            "diagonal_rate = {w:?}  # its max_angular_vel on each of its X-frame rates (p ∓ q)/√2, exactly"
        );
    }
    let _ = writeln!(out, "\n[scene]");
    let list: Vec<String> = boxes
        .iter()
        .map(|(a, b)| format!("  {{ min = {}, max = {} }},", toml_list(a), toml_list(b)))
        .collect();
    if list.is_empty() {
        let _ = writeln!(out, "boxes = []");
    } else {
        let _ = writeln!(out, "boxes = [\n{}\n]", list.join("\n"));
    }
    let _ = writeln!(
        out,
        "bounds = {{ min = {}, max = {} }}",
        toml_list(min),
        toml_list(max)
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::Problem;

    const WINDOW: &str = "name: quadrotor_0-window\nenvironment:\n  min: [1, 0.5, 1]\n  max: [5, 5.5, 3]\n  obstacles:\n    - type: box\n      center: [4, 3, 2]\n      size: [2, .3, 2]\nrobots:\n  - type: quad3d_v0\n    start: [\n        4.,\n        1.,\n        2., #p\n        0, 0, 0, 1, #quat\n        0, 0, 0, 0, 0, 0,\n      ]\n    goal: [4., 5., 2., 0, 0, 0, 1, 0, 0, 0, 0, 0, 0]\n";

    #[test]
    fn a_dynobench_problem_becomes_a_valid_quadplan_problem() {
        let c = convert(WINDOW, Path::new("window.yaml"), &Quad3dModel::default()).unwrap();
        let p = Problem::from_toml_str(&c.toml, Path::new("window.toml"))
            .unwrap_or_else(|e| panic!("{e}\n{}", c.toml));
        assert_eq!(p.bounds.min, [1.0, 0.5, 1.0]);
        assert_eq!(p.source.boxes[0].min, [3.0, 2.85, 1.0]);
        assert_eq!(p.source.boxes[0].max, [5.0, 3.15, 3.0]);
        assert_eq!(p.start.pos_in_world.x, 4.0);
        // Level at yaw 0 there is level at yaw π/4 here.
        assert!((p.goal.rotation.z - FRAC_PI_4).abs() < 1e-12);
        assert!(p.goal.rotation.x.abs() < 1e-12 && p.goal.rotation.y.abs() < 1e-12);
        let q = &p.quadrotor;
        assert!((q.total_mass() - 0.034).abs() < 1e-15);
        assert!((q.actuator_limit() - 0.1084005).abs() < 1e-9);
        assert!((q.hover_actuator() - 0.0833850).abs() < 1e-7);
        assert_eq!(
            q.collision,
            Some(quadplan_core::CollisionShape::Sphere(0.25))
        );
    }

    #[test]
    fn an_upside_down_start_is_turned_into_euler_angles() {
        // recovery.yaml: a quaternion of 175° about -x.
        let x = [
            0.0, 0.0, 1.0, -0.9990482, 0.0, 0.0, 0.0436194, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        let s = convert_state(&x).unwrap();
        let ours = quadplan_core::math::world_from_body(&nalgebra::Vector3::new(s[3], s[4], s[5]));
        // Body z points almost straight down.
        assert!(ours[(2, 2)] < -0.99, "{ours}");
        // Same attitude as theirs turned by +45° about body z.
        let theirs = UnitQuaternion::from_quaternion(Quaternion::new(x[6], x[3], x[4], x[5]));
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_4);
        let expected = (theirs * turn).to_rotation_matrix();
        assert!((expected.matrix() - ours).amax() < 1e-12);
        // A velocity in world becomes the body-frame velocity.
        let mut moving = x;
        moving[9] = 1.0;
        let s = convert_state(&moving).unwrap();
        let back = ours * nalgebra::Vector3::new(s[6], s[7], s[8]);
        assert!((back - nalgebra::Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn the_x_layout_turned_by_45_degrees_has_the_same_torques() {
        // dynobench's quad3d mixer (rows: thrust, roll, pitch, yaw torque)
        // for motors 1-4, with arm a = l/√2; our rotors 1-4 are its 4, 1, 2, 3.
        let (l, t2t) = (0.046, 0.006);
        let a = l / 2f64.sqrt();
        let theirs = |f: [f64; 4]| {
            let tau = Vector3::new(
                a * (-f[0] - f[1] + f[2] + f[3]),
                a * (-f[0] + f[1] + f[2] - f[3]),
                t2t * (-f[0] + f[1] - f[2] + f[3]),
            );
            // In our (turned) body frame.
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_4).inverse() * tau
        };
        let ours = |d: [f64; 4]| {
            Vector3::new(
                l * (d[3] - d[1]),
                l * (d[2] - d[0]),
                t2t * (d[0] - d[1] + d[2] - d[3]),
            )
        };
        for f in [[0.1, 0.02, 0.05, 0.07], [0.0, 0.1, 0.0, 0.03]] {
            let d = [f[3], f[0], f[1], f[2]];
            assert!((theirs(f) - ours(d)).norm() < 1e-15, "{f:?}");
        }
    }

    #[test]
    fn what_cannot_be_represented_is_refused_with_its_key_path() {
        let bad = WINDOW.replace("type: box", "type: sphere").replace(
            "goal: [4., 5., 2., 0, 0, 0, 1, 0, 0, 0, 0, 0, 0]",
            "goal: [4., 5., 2.]",
        );
        let e = convert(&bad, Path::new("w.yaml"), &Quad3dModel::default()).unwrap_err();
        assert_eq!(e.len(), 2, "{e:?}");
        assert!(
            e[0].contains("w.yaml: environment.obstacles[0]: type `sphere` cannot be represented")
        );
        assert!(e[1].contains("robots[0].goal: expected 13 numbers, found 3"));
        let e = convert("robots: [", Path::new("w.yaml"), &Quad3dModel::default()).unwrap_err();
        assert!(
            e[0].starts_with("w.yaml:") && e[0].contains("not YAML"),
            "{e:?}"
        );
        let car = WINDOW.replace("quad3d_v0", "unicycle1_v0");
        let e = convert(&car, Path::new("w.yaml"), &Quad3dModel::default()).unwrap_err();
        assert!(
            e[0].contains("robots[0].type: `unicycle1_v0` is not a quadrotor"),
            "{e:?}"
        );
    }

    #[test]
    fn the_models_bounds_become_limits_that_hold_its_x_frame_rates_exactly() {
        use quadplan_core::State;
        let c = convert(WINDOW, Path::new("window.yaml"), &Quad3dModel::default()).unwrap();
        let p = Problem::from_toml_str(&c.toml, Path::new("window.toml")).unwrap();
        assert_eq!(p.limits.velocity, Some([4.0; 3]));
        assert_eq!(p.limits.diagonal_rate, Some(8.0));
        let [_, _, lr] = p.limits.angular_velocity.expect("written");
        assert_eq!(lr, 8.0);
        // A state holds our limits exactly when its rates in their X frame,
        // ((p ∓ q)/√2, r), are within 8: on both sides of their bound,
        // around the circle of (p, q) directions.
        let rates = |w: [f64; 3]| State {
            ang_vel_in_body: w.into(),
            ..State::default()
        };
        for k in 0..24 {
            let a = k as f64 * std::f64::consts::TAU / 24.0;
            let (p_, q_) = (a.cos(), a.sin());
            let theirs = ((p_ - q_).abs().max((p_ + q_).abs())) / std::f64::consts::SQRT_2;
            for f in [0.99, 1.01] {
                let scale = f * 8.0 / theirs;
                let s = rates([scale * p_, scale * q_, 0.0]);
                assert_eq!(p.limits.holds(&s), f < 1.0, "direction {a}, factor {f}");
            }
        }
        assert!(!p.limits.holds(&rates([0.0, 0.0, 8.1])));
    }

    #[test]
    fn a_model_file_is_read_and_checked() {
        let text = "max_vel: 4\nmax_angular_vel: 8\nm: 0.034\nmax_f: 1.4\narm_length: 0.046\nt2t: 0.006\nJ_v: [16.571710e-6, 16.655602e-6, 29.261652e-6]\ndt: .01\nsize: [.1]\ndynamics: quad3d\n";
        let m = Quad3dModel::from_yaml(text, Path::new("quad3d_v0.yaml")).unwrap();
        assert_eq!((m.max_f, m.radius, m.mass), (1.4, 0.1, 0.034));
        assert_eq!((m.max_vel, m.max_angular_vel), (Some(4.0), Some(8.0)));
        assert!(m.unrepresented.is_empty(), "{:?}", m.unrepresented);
        let with_acc = format!("{text}max_acc: 10\n");
        let m = Quad3dModel::from_yaml(&with_acc, Path::new("quad3d_v0.yaml")).unwrap();
        assert_eq!(m.unrepresented, vec!["max_acc = 10"]);
        let e = Quad3dModel::from_yaml(
            &text.replace("max_vel: 4", "max_vel: -4"),
            Path::new("m.yaml"),
        )
        .unwrap_err();
        assert!(e[0].contains("m.yaml: max_vel"), "{e:?}");
        let e = Quad3dModel::from_yaml(
            &text.replace("max_f: 1.4", "max_f: 0.9"),
            Path::new("m.yaml"),
        )
        .unwrap_err();
        assert!(
            e[0].contains("m.yaml: max_f is 0.9") && e[0].contains("cannot lift"),
            "{e:?}"
        );
    }
}
