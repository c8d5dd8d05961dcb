//! `quadplan-cli export`: each format read back with code of its own (a
//! polynomial evaluator from the Crazyswarm CSV's definition, NED frames
//! against an independent re-simulation, the `mcap` crate's reader,
//! `rosbags` (PyPI) deserialising the rosbag2 bags by their embedded
//! schemas, dynobench's grid, layout, quaternions, action scaling and Euler
//! step) on the wall task and the six dynobench problems.
//!
//! The plans in `tests/data/plans/` were written by `quadplan-cli plan
//! PROBLEM --seed 0` (segments only kept); see that folder's README.

use quadplan_core::math::world_from_body;
use quadplan_core::{Actuators, Plan, Problem, Segment, Simulator, State, load_problem};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// How closely the exporter's samples (the simulator's dense output) and
/// this test's re-simulation (an integration to each time) agree: the
/// integrator's tolerance, with room.
const SIM_TOL: f64 = 1e-6;

fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadplan-cli"))
        .args(args)
        .output()
        .expect("runs")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn problem_path(name: &str) -> String {
    root()
        .join("assets/problems")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn plan_path(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/plans")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadplan-export-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs `export FORMAT PLAN PROBLEM --out OUT`; the output and stdout.
fn export(format: &str, plan: &str, problem: &str, out: &Path) -> (Vec<u8>, String) {
    let o = cli(&[
        "export",
        format,
        plan,
        problem,
        "--out",
        &out.to_string_lossy(),
    ]);
    assert!(
        o.status.success(),
        "export {format} {plan}: {}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    (std::fs::read(out).unwrap(), text(&o.stdout))
}

/// The flight re-simulated here, from each segment's start to any time
/// (independently of the exporter's sampling): after the end, hover.
struct Flight {
    problem: Problem,
    sim: Box<dyn Simulator>,
    plan: Plan,
}

impl Flight {
    fn new(plan: &str, problem: &str) -> Self {
        let registry = quadplan_builtin::builtin_registry();
        Self {
            problem: load_problem(Path::new(problem)).unwrap(),
            sim: registry
                .simulator("rk45", &Default::default())
                .unwrap_or_else(|_| panic!("rk45")),
            plan: Plan::load(Path::new(plan)).unwrap(),
        }
    }

    fn duration(&self) -> f64 {
        self.plan.segments.iter().map(|s| s.duration).sum()
    }

    /// The state at `t` and the actuators flying then.
    fn at(&self, t: f64) -> (State, Actuators) {
        let q = &self.problem.quadrotor;
        let mut t0 = 0.0;
        for seg in &self.plan.segments {
            if t < t0 + seg.duration {
                let head = Segment {
                    duration: (t - t0).max(0.0),
                    ..*seg
                };
                return (self.sim.end_state(q, &head).unwrap(), seg.actuators);
            }
            t0 += seg.duration;
        }
        let last = self.plan.segments.last().unwrap();
        let end = self.sim.end_state(q, last).unwrap();
        let hover = Actuators::uniform(q.hover_actuator());
        let tail = Segment {
            start: end,
            actuators: hover,
            duration: (t - t0).max(0.0),
        };
        (self.sim.end_state(q, &tail).unwrap(), hover)
    }

    fn world_velocity(&self, t: f64) -> [f64; 3] {
        let (s, _) = self.at(t);
        let v = world_from_body(&s.rotation) * s.vel_in_body;
        [v.x, v.y, v.z]
    }
}

fn numbers(line: &str) -> Vec<f64> {
    line.split(',')
        .map(|v| v.parse().unwrap_or_else(|_| panic!("{v:?} in {line}")))
        .collect()
}

/// Σ c_k τ^k, as the format defines a piece's polynomial, and its first
/// two derivatives.
fn poly(c: &[f64], tau: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, ck) in c.iter().enumerate() {
        let k = k as i32;
        out[0] += ck * tau.powi(k);
        if k >= 1 {
            out[1] += ck * f64::from(k) * tau.powi(k - 1);
        }
        if k >= 2 {
            out[2] += ck * f64::from(k * (k - 1)) * tau.powi(k - 2);
        }
    }
    out
}

#[test]
fn crazyflie_pieces_stay_within_a_centimetre_and_join_smoothly_on_the_wall_task() {
    let (plan, problem) = (plan_path("wall.json"), problem_path("wall.toml"));
    let out = tmp("wall-crazyflie.csv");
    let (bytes, stdout) = export("crazyflie", &plan, &problem, &out);
    assert!(stdout.contains("worst deviation"), "{stdout}");
    let csv = text(&bytes);
    let mut lines = csv.lines();
    let mut expected = String::from("Duration");
    for axis in ["x", "y", "z", "yaw"] {
        for k in 0..8 {
            expected.push_str(&format!(",{axis}^{k}"));
        }
    }
    assert_eq!(lines.next(), Some(expected.as_str()));
    let pieces: Vec<Vec<f64>> = lines.map(numbers).collect();
    assert!(
        !pieces.is_empty() && pieces.len() <= 31,
        "{} pieces",
        pieces.len()
    );
    assert!(pieces.iter().all(|p| p.len() == 33 && p[0] > 0.0));
    let flight = Flight::new(&plan, &problem);
    let total: f64 = pieces.iter().map(|p| p[0]).sum();
    assert!((total - flight.duration()).abs() < 1e-9, "{total}");
    // The trajectory at time t: the piece holding t, in its local time.
    let eval = |t: f64| -> [[f64; 3]; 4] {
        let mut t0 = 0.0;
        for (i, p) in pieces.iter().enumerate() {
            if t <= t0 + p[0] || i + 1 == pieces.len() {
                return std::array::from_fn(|a| poly(&p[1 + 8 * a..9 + 8 * a], t - t0));
            }
            t0 += p[0];
        }
        unreachable!()
    };
    let n = (flight.duration() * 100.0).floor() as usize;
    let mut worst = (0.0_f64, 0.0_f64);
    for t in (0..=n).map(|k| k as f64 * 0.01).chain([flight.duration()]) {
        let (s, _) = flight.at(t);
        let e = eval(t);
        let d = ((e[0][0] - s.pos_in_world.x).powi(2)
            + (e[1][0] - s.pos_in_world.y).powi(2)
            + (e[2][0] - s.pos_in_world.z).powi(2))
        .sqrt();
        worst.0 = worst.0.max(d);
        worst.1 = worst.1.max((e[3][0] - s.rotation.z).abs());
    }
    assert!(worst.0 <= 0.01 + 1e-9, "position off by {} m", worst.0);
    assert!(worst.1 <= 0.02 + 1e-9, "yaw off by {} rad", worst.1);
    // Continuous in position, velocity and acceleration at every join.
    let mut t0 = 0.0;
    for w in pieces.windows(2) {
        for a in 0..4 {
            let end = poly(&w[0][1 + 8 * a..9 + 8 * a], w[0][0]);
            let start = poly(&w[1][1 + 8 * a..9 + 8 * a], 0.0);
            for d in 0..3 {
                assert!(
                    (end[d] - start[d]).abs() < 1e-6 * (1.0 + end[d].abs()),
                    "join at {t0} s, axis {a}, derivative {d}: {} vs {}",
                    end[d],
                    start[d]
                );
            }
        }
        t0 += w[0][0];
    }
    // The start is the start state (6, 1, 1), at rest.
    let e = eval(0.0);
    assert!((e[0][0] - 6.0).abs() < 1e-9 && (e[2][0] - 1.0).abs() < 1e-9);
    assert!((0..3).all(|a| e[a][1].abs() < 1e-9));
}

#[test]
fn a_flight_that_needs_more_than_31_pieces_is_refused_with_what_it_would_take() {
    // 120 half-second segments alternating all rotors 20% up and down:
    // a minute of bouncing that no 31 polynomial pieces follow within 1 cm.
    let problem = problem_path("clear.toml");
    let p = load_problem(Path::new(&problem)).unwrap();
    let h = p.quadrotor.hover_actuator();
    let registry = quadplan_builtin::builtin_registry();
    let sim = registry
        .simulator("rk45", &Default::default())
        .unwrap_or_else(|_| panic!());
    let mut start = p.start;
    let mut segments = Vec::new();
    for k in 0..120 {
        let d = if k % 2 == 0 { 1.2 * h } else { 0.8 * h };
        let seg = Segment {
            start,
            actuators: Actuators::uniform(d),
            duration: 0.5,
        };
        start = sim.end_state(&p.quadrotor, &seg).unwrap();
        segments.push(seg);
    }
    let plan = tmp("bouncing.json");
    std::fs::write(&plan, Plan::from_segments(segments).to_json()).unwrap();
    let out = tmp("bouncing.csv");
    let o = cli(&[
        "export",
        "crazyflie",
        &plan.to_string_lossy(),
        &problem,
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stdout));
    let e = text(&o.stderr);
    assert!(
        e.contains("bouncing.json") && e.contains("pieces") && e.contains("holds 31"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn px4_setpoints_are_the_resimulated_flight_in_ned_at_50_hz() {
    let (plan, problem) = (plan_path("wall.json"), problem_path("wall.toml"));
    let out = tmp("wall-px4.csv");
    let (bytes, _) = export("px4", &plan, &problem, &out);
    let csv = text(&bytes);
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("timestamp_us,x,y,z,vx,vy,vz,ax,ay,az,yaw,yawspeed")
    );
    let rows: Vec<Vec<f64>> = lines.map(numbers).collect();
    let flight = Flight::new(&plan, &problem);
    let t_end = flight.duration();
    assert_eq!(rows.len(), (t_end / 0.02).ceil() as usize + 1);
    let h = 1e-4;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 12);
        assert_eq!(r[0], (k * 20_000) as f64, "row {k}");
        let t = k as f64 * 0.02;
        let (s, _) = flight.at(t);
        let p = s.pos_in_world;
        // North, east, down.
        let ned = [p.y, p.x, -p.z];
        for i in 0..3 {
            assert!((r[1 + i] - ned[i]).abs() < SIM_TOL, "row {k}: {r:?}");
        }
        let v = flight.world_velocity(t);
        for (i, enu) in [1, 0, 2].into_iter().enumerate() {
            let sign = if i == 2 { -1.0 } else { 1.0 };
            assert!(
                (r[4 + i] - sign * v[enu]).abs() < SIM_TOL,
                "row {k} velocity"
            );
        }
        // Acceleration: the velocity's central difference, away from joins.
        let joins: Vec<f64> = flight
            .plan
            .segments
            .iter()
            .scan(0.0, |t0, s| {
                *t0 += s.duration;
                Some(*t0)
            })
            .collect();
        if t > h && joins.iter().all(|j| (j - t).abs() > 2.0 * h) {
            let (a, b) = (flight.world_velocity(t + h), flight.world_velocity(t - h));
            for (i, enu) in [1, 0, 2].into_iter().enumerate() {
                let sign = if i == 2 { -1.0 } else { 1.0 };
                let fd = sign * (a[enu] - b[enu]) / (2.0 * h);
                assert!(
                    (r[7 + i] - fd).abs() < 1e-4,
                    "row {k} acceleration {} vs {fd}",
                    r[7 + i]
                );
            }
        }
        // Yaw: the heading of body x from north towards east.
        let rot = world_from_body(&s.rotation);
        let heading = rot[(0, 0)].atan2(rot[(1, 0)]);
        let diff = (r[10] - heading).rem_euclid(std::f64::consts::TAU);
        assert!(diff.min(std::f64::consts::TAU - diff) < 1e-6, "row {k} yaw");
        assert!(r[10] > -std::f64::consts::PI - 1e-12 && r[10] <= std::f64::consts::PI + 1e-12);
        if t > h {
            let psi = |t: f64| flight.at(t).0.rotation.z;
            let rate = -(psi(t + h) - psi(t - h)) / (2.0 * h);
            assert!((r[11] - rate).abs() < 1e-4, "row {k} yawspeed");
        }
    }
    // The last row is at or after the end, at the goal (1, 1, 1) ENU.
    let last = rows.last().unwrap();
    assert!(last[0] * 1e-6 >= t_end - 1e-9);
    assert!(
        (last[1] - 1.0).abs() < 1e-4
            && (last[2] - 1.0).abs() < 1e-4
            && (last[3] + 1.0).abs() < 1e-4
    );
}

#[test]
fn mcap_reads_back_with_the_mcap_crate_on_the_wall_task() {
    let (plan, problem) = (plan_path("wall.json"), problem_path("wall.toml"));
    let out = tmp("wall.mcap");
    let (bytes, _) = export("mcap", &plan, &problem, &out);
    let flight = Flight::new(&plan, &problem);
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let stats = summary.stats.expect("statistics");
    let mut topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("a schema");
            (
                c.topic.clone(),
                c.message_encoding.clone(),
                s.name.clone(),
                s.encoding.clone(),
            )
        })
        .collect();
    topics.sort();
    let json = |t: &str, s: &str| {
        (
            t.to_string(),
            "json".to_string(),
            s.to_string(),
            "jsonschema".to_string(),
        )
    };
    assert_eq!(
        topics,
        vec![
            json("/pose", "foxglove.PoseInFrame"),
            json("/scene", "foxglove.SceneUpdate"),
            json("/state", "quadplan.State"),
            json("/tf", "foxglove.FrameTransform"),
        ]
    );
    let mut by_topic: std::collections::BTreeMap<String, Vec<(u64, serde_json::Value)>> =
        Default::default();
    let mut count = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        // Each schema is a JSON Schema document.
        let def: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(def["type"], "object");
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        by_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v));
        count += 1;
    }
    assert_eq!(stats.message_count, count);
    // The scene: the four boxes as cubes, the path as one line strip.
    let scene = &by_topic["/scene"];
    assert_eq!(scene.len(), 1);
    let entities = scene[0].1["entities"].as_array().unwrap();
    let cubes: Vec<&serde_json::Value> = entities
        .iter()
        .flat_map(|e| e["cubes"].as_array().unwrap())
        .collect();
    assert_eq!(cubes.len(), 4);
    let wall = cubes
        .iter()
        .find(|c| {
            (c["size"]["x"].as_f64().unwrap() - 0.1).abs() < 1e-12
                && c["pose"]["position"]["x"] == 4.05
        })
        .expect("the wall (4,0,0)-(4.1,2,2)");
    assert_eq!(wall["size"]["z"], 2.0);
    let lines: Vec<&serde_json::Value> = entities
        .iter()
        .flat_map(|e| e["lines"].as_array().unwrap())
        .collect();
    assert_eq!(lines.len(), 1);
    assert_eq!(lines[0]["type"], 0);
    // world -> body at 100 Hz from 0, and at the end.
    let tf = &by_topic["/tf"];
    let n = (flight.duration() * 100.0).floor() as usize + 1;
    assert!(
        tf.len() == n || tf.len() == n + 1,
        "{} transforms",
        tf.len()
    );
    assert_eq!(lines[0]["points"].as_array().unwrap().len(), tf.len());
    for (k, (time, m)) in tf.iter().enumerate() {
        let t = if k < n {
            k as f64 * 0.01
        } else {
            flight.duration()
        };
        assert_eq!(*time, (t * 1e9).round() as u64, "transform {k}");
        assert_eq!(m["parent_frame_id"], "world");
        assert_eq!(m["child_frame_id"], "body");
        let (s, _) = flight.at(t);
        let tr = &m["translation"];
        assert!((tr["x"].as_f64().unwrap() - s.pos_in_world.x).abs() < SIM_TOL);
        assert!((tr["z"].as_f64().unwrap() - s.pos_in_world.z).abs() < SIM_TOL);
        // The rotation's matrix is world_from_body.
        let q = &m["rotation"];
        let (x, y, z, w) = (
            q["x"].as_f64().unwrap(),
            q["y"].as_f64().unwrap(),
            q["z"].as_f64().unwrap(),
            q["w"].as_f64().unwrap(),
        );
        let r = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let ours = world_from_body(&s.rotation);
        for i in 0..3 {
            for j in 0..3 {
                assert!((r[i][j] - ours[(i, j)]).abs() < SIM_TOL, "transform {k}");
            }
        }
    }
    assert_eq!(by_topic["/pose"].len(), tf.len());
    // The state channel: 12 states and 4 actuators.
    let state = &by_topic["/state"][5].1;
    let (s, d) = flight.at(0.05);
    assert!((state["z"].as_f64().unwrap() - s.pos_in_world.z).abs() < SIM_TOL);
    assert!((state["r"].as_f64().unwrap() - s.ang_vel_in_body.z).abs() < SIM_TOL);
    assert_eq!(state["d3"].as_f64().unwrap(), d.0[2]);
}

#[test]
fn mcap_draws_a_mesh_as_a_triangle_list_and_carries_a_step_log() {
    let problem = problem_path("room.toml");
    let p = load_problem(Path::new(&problem)).unwrap();
    let triangles: usize = p
        .scene
        .obstacles()
        .iter()
        .map(|o| match &o.shape {
            quadplan_core::ObstacleShape::Mesh { triangles, .. } => triangles.len(),
            _ => 0,
        })
        .sum();
    assert!(triangles > 0);
    let hover = Plan::from_segments(vec![Segment {
        start: p.start,
        actuators: Actuators::uniform(p.quadrotor.hover_actuator()),
        duration: 0.2,
    }]);
    let plan = tmp("room-hover.json");
    std::fs::write(&plan, hover.to_json()).unwrap();
    let log = tmp("room.log");
    std::fs::write(&log, "{\"kind\": \"init\", \"elapsed_secs\": 0.001, \"description\": \"start\"}\n\n{\"kind\": \"local\", \"elapsed_secs\": 0.5}\n").unwrap();
    let out = tmp("room.mcap");
    let o = cli(&[
        "export",
        "mcap",
        &plan.to_string_lossy(),
        &problem,
        "--out",
        &out.to_string_lossy(),
        "--log",
        &log.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    let mut points = 0;
    let mut steps = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/scene" => {
                for e in v["entities"].as_array().unwrap() {
                    for t in e["triangles"].as_array().unwrap() {
                        points += t["points"].as_array().unwrap().len();
                    }
                }
            }
            "/steps" => steps.push((m.log_time, v["kind"].clone())),
            _ => {}
        }
    }
    assert_eq!(points, 3 * triangles);
    assert_eq!(
        steps,
        vec![(1_000_000, "init".into()), (500_000_000, "local".into())]
    );
    // A step log line that is not JSON is named with its line.
    std::fs::write(&log, "{\"elapsed_secs\": 0.1}\n{oops\n").unwrap();
    let o = cli(&[
        "export",
        "mcap",
        &plan.to_string_lossy(),
        &problem,
        "--out",
        &out.to_string_lossy(),
        "--log",
        &log.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("room.log:2:"),
        "{}",
        text(&o.stderr)
    );
}

/// dynobench's `quad3d` model as published (models/quad3d_v0.yaml).
const MASS: f64 = 0.034;
const ARM: f64 = 0.046;
const T2T: f64 = 0.006;
const J: [f64; 3] = [16.571710e-6, 16.655602e-6, 29.261652e-6];
const MAX_F: f64 = 1.3;

type X = [f64; 13];

/// Hamilton product of (x, y, z, w) quaternions.
fn qmul(p: [f64; 4], q: [f64; 4]) -> [f64; 4] {
    [
        p[3] * q[0] + p[0] * q[3] + p[1] * q[2] - p[2] * q[1],
        p[3] * q[1] - p[0] * q[2] + p[1] * q[3] + p[2] * q[0],
        p[3] * q[2] + p[0] * q[1] - p[1] * q[0] + p[2] * q[3],
        p[3] * q[3] - p[0] * q[0] - p[1] * q[1] - p[2] * q[2],
    ]
}

fn qmatrix(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// `Model_quad3d::step` as in dynobench's src/quadrotor.cpp.
fn step(x: &X, u: &[f64; 4], dt: f64) -> X {
    let nominal = MASS * 9.81 / 4.0;
    // dynobench's own truncated 1/√2, so the residual is theirs.
    #[allow(clippy::approx_constant)]
    let arm = 0.707106781 * ARM;
    let f = nominal * u.iter().sum::<f64>();
    let tau = [
        nominal * arm * (-u[0] - u[1] + u[2] + u[3]),
        nominal * arm * (-u[0] + u[1] + u[2] - u[3]),
        nominal * T2T * (-u[0] + u[1] - u[2] + u[3]),
    ];
    let q = [x[3], x[4], x[5], x[6]];
    let r = qmatrix(q);
    let a = [
        r[0][2] * f / MASS,
        r[1][2] * f / MASS,
        r[2][2] * f / MASS - 9.81,
    ];
    let w = [x[10], x[11], x[12]];
    let jw = [J[0] * w[0], J[1] * w[1], J[2] * w[2]];
    let cross = [
        jw[1] * w[2] - jw[2] * w[1],
        jw[2] * w[0] - jw[0] * w[2],
        jw[0] * w[1] - jw[1] * w[0],
    ];
    let theta = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt() * dt;
    let dq = if theta < 1e-12 {
        [0.0, 0.0, 0.0, 1.0]
    } else {
        let s = (theta / 2.0).sin() / theta * dt;
        [w[0] * s, w[1] * s, w[2] * s, (theta / 2.0).cos()]
    };
    let qn = qmul(q, dq);
    let mut n = [0.0; 13];
    for i in 0..3 {
        n[i] = x[i] + dt * x[7 + i];
        n[7 + i] = x[7 + i] + dt * a[i];
        n[10 + i] = w[i] + dt * (cross[i] + tau[i]) / J[i];
    }
    n[3..7].copy_from_slice(&qn);
    n
}

/// `Model_quad3d::distance` with the default weights [1, .5, .1, .05].
fn distance(x: &X, y: &X) -> f64 {
    let norm = |r: std::ops::Range<usize>| r.map(|i| (x[i] - y[i]).powi(2)).sum::<f64>().sqrt();
    let dot = (3..7).map(|i| x[i] * y[i]).sum::<f64>().abs();
    let rot = if dot > 1.0 - 1e-5 { 0.0 } else { dot.acos() };
    norm(0..3) + 0.5 * rot + 0.1 * norm(7..10) + 0.05 * norm(10..13)
}

fn yaml_rows(doc: &yaml_rust2::Yaml, key: &str, n: usize) -> Vec<Vec<f64>> {
    doc[key]
        .as_vec()
        .unwrap_or_else(|| panic!("{key}"))
        .iter()
        .map(|row| {
            let r: Vec<f64> = row
                .as_vec()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            assert_eq!(r.len(), n, "{key}");
            r
        })
        .collect()
}

fn check_dynobench(name: &str, expect_accepted: bool) {
    let plan = plan_path(&format!("dynobench_{name}.json"));
    let problem = problem_path(&format!("dynobench/{name}.toml"));
    let out = tmp(&format!("{name}.yaml"));
    let (bytes, stdout) = export("dynobench", &plan, &problem, &out);
    let reported: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("largest one-step residual"))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{name}: no residual in {stdout}"));
    let doc = yaml_rust2::YamlLoader::load_from_str(&text(&bytes))
        .unwrap()
        .remove(0);
    let states = yaml_rows(&doc, "states", 13);
    let actions = yaml_rows(&doc, "actions", 4);
    let flight = Flight::new(&plan, &problem);
    // The 0.01 s grid up to the first point at or after the end.
    let n = (flight.duration() / 0.01 - 1e-9).ceil() as usize;
    assert_eq!(states.len(), n + 1, "{name}");
    assert_eq!(actions.len(), n, "{name}");
    assert_eq!(doc["num_states"].as_i64(), Some(states.len() as i64));
    // The X body frame is ours turned back by 45° about z.
    let (c, s) = (
        std::f64::consts::FRAC_PI_4.cos(),
        std::f64::consts::FRAC_PI_4.sin(),
    );
    let turn_back = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]; // Rz(π/4)ᵀ
    let nominal = MASS * 9.81 / 4.0;
    let mut worst = 0.0_f64;
    let mut x_excess = 0.0_f64;
    for (k, x) in states.iter().enumerate() {
        for i in 7..10 {
            x_excess = x_excess.max(x[i].abs() - 4.0); // max_vel
        }
        for i in 10..13 {
            x_excess = x_excess.max(x[i].abs() - 8.0); // max_angular_vel
        }
        let t = k as f64 * 0.01;
        let (st, d) = flight.at(t);
        let p = st.pos_in_world;
        assert!(
            (x[0] - p.x).abs() < SIM_TOL
                && (x[1] - p.y).abs() < SIM_TOL
                && (x[2] - p.z).abs() < SIM_TOL
        );
        let q = [x[3], x[4], x[5], x[6]];
        assert!(
            (q.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12,
            "{name} state {k}"
        );
        let ours = world_from_body(&st.rotation);
        let theirs = qmatrix(q);
        for i in 0..3 {
            for j in 0..3 {
                let expected: f64 = (0..3).map(|m| ours[(i, m)] * turn_back[m][j]).sum();
                assert!(
                    (theirs[i][j] - expected).abs() < SIM_TOL,
                    "{name} state {k}"
                );
            }
        }
        let v = flight.world_velocity(t);
        assert!(
            (0..3).all(|i| (x[7 + i] - v[i]).abs() < SIM_TOL),
            "{name} velocity {k}"
        );
        // Body rates in the X frame: ours turned forward.
        let w = st.ang_vel_in_body;
        let w_theirs = [c * w.x - s * w.y, s * w.x + c * w.y, w.z];
        assert!(
            (0..3).all(|i| (x[10 + i] - w_theirs[i]).abs() < SIM_TOL),
            "{name} rates {k}"
        );
        if k < actions.len() {
            let u = &actions[k];
            assert!(
                u.iter().all(|v| (0.0..=MAX_F).contains(v)),
                "{name} action {k}: {u:?}"
            );
            // A step inside one segment: its motors 1-4 are our rotors 2, 3, 4, 1.
            let (_, d_end) = flight.at(t + 0.01 - 1e-9);
            if d_end == d {
                let expected = [d.0[1], d.0[2], d.0[3], d.0[0]].map(|f| f / nominal);
                assert!(
                    (0..4).all(|i| (u[i] - expected[i]).abs() < 1e-12),
                    "{name} action {k}"
                );
            }
            let next = step(
                &x.clone().try_into().unwrap(),
                &[u[0], u[1], u[2], u[3]],
                0.01,
            );
            worst = worst.max(distance(&next, &states[k + 1].clone().try_into().unwrap()));
        }
    }
    // Below traj_tol, and what the exporter reports.
    assert!(worst < 1e-2, "{name}: largest one-step residual {worst}");
    assert!(
        (reported - worst).abs() <= 1e-9 * worst.max(1e-12),
        "{name}: {reported} vs {worst}"
    );
    // The goal in dynobench's terms (its goal_tol 3e-2): the goal's
    // position and, level at yaw π/4 here, the identity quaternion there.
    let p = load_problem(Path::new(&problem)).unwrap();
    let g = p.goal.pos_in_world;
    let last = states.last().unwrap();
    assert!(
        ((last[0] - g.x).powi(2) + (last[1] - g.y).powi(2) + (last[2] - g.z).powi(2)).sqrt() < 1e-3
    );
    assert!(last[6].abs() > 1.0 - 1e-6, "{name}: {last:?}");
    // The verdict is the thresholds' reading of these numbers (collisions
    // aside): residual, goal, state and action bounds.
    let accepted = worst < 1e-2 && x_excess < 1e-2;
    let verdict = if accepted {
        "verdict                    accepted"
    } else {
        "verdict                    NOT accepted"
    };
    assert!(stdout.contains(verdict), "{name}: {stdout}");
    assert_eq!(
        accepted, expect_accepted,
        "{name}: residual {worst}, bounds exceeded by {x_excess}"
    );
}

#[test]
fn the_six_dynobench_problems_export_to_dynobench_results() {
    for (name, accepted) in [
        ("empty_0_easy", true),
        ("empty_1_easy", true),
        ("quad_one_obs", true),
        // Planned under the problems' `[limits]` (the model's max_vel and
        // max_angular_vel), so every plan stays within dynobench's bounds.
        ("recovery", true),
        ("recovery_with_obs", true),
        ("window", true),
    ] {
        check_dynobench(name, accepted);
    }
}

#[test]
fn dynobench_refuses_a_problem_not_from_dynobench_and_bad_plans_are_named() {
    let out = tmp("wall.yaml");
    let o = cli(&[
        "export",
        "dynobench",
        &plan_path("wall.json"),
        &problem_path("wall.toml"),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("not a problem imported from dynobench"),
        "{}",
        text(&o.stderr)
    );
    let bad = tmp("bad.json");
    std::fs::write(&bad, "{\"segments\": [{\"start\": [0, 0]}]}").unwrap();
    for format in ["crazyflie", "px4", "mcap", "ros2"] {
        let o = cli(&[
            "export",
            format,
            &bad.to_string_lossy(),
            &problem_path("wall.toml"),
            "--out",
            &out.to_string_lossy(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{format}");
        assert!(
            text(&o.stderr).contains("bad.json"),
            "{format}: {}",
            text(&o.stderr)
        );
    }
}

/// The formats `export` takes are the export crate's, named and described
/// as `quadplan_export::Format` declares them: a format added there reaches
/// the command line with nothing else to change.
#[test]
fn export_offers_every_format_the_export_crate_declares() {
    let help = cli(&["export", "--help"]);
    assert!(help.status.success());
    let help = text(&help.stdout);
    for f in quadplan_export::Format::ALL {
        assert!(
            help.contains(f.name()) && help.contains(f.description()),
            "`export --help` lacks {} ({}):\n{help}",
            f.name(),
            f.description()
        );
    }
    let wrong = cli(&[
        "export",
        "no-such-format",
        "plan.json",
        "problem.toml",
        "--out",
        "x",
    ]);
    assert_eq!(wrong.status.code(), Some(2));
    let err = text(&wrong.stderr);
    let names: Vec<&str> = quadplan_export::Format::ALL
        .iter()
        .map(|f| f.name())
        .collect();
    assert!(
        err.contains("invalid value 'no-such-format'") && err.contains(&names.join(", ")),
        "{err}"
    );
}

// ---------------------------------------------------------------------------
// `export ros2`: rosbag2 in MCAP, read back by `rosbags` (PyPI).

/// The plan's time 0 in the bag, after the PX4 lead-in, s.
const LEAD_IN: f64 = 1.0;

/// `rosbags`, pinned as `.ci/run` installs it.
const ROSBAGS: &str = "rosbags==0.11.9";

/// The seven bags of the read-back test: (plan, problem, --start-time).
fn ros2_cases() -> Vec<(String, String, f64)> {
    let mut cases = vec![(plan_path("wall.json"), problem_path("wall.toml"), 1000.25)];
    for name in [
        "empty_0_easy",
        "empty_1_easy",
        "quad_one_obs",
        "recovery",
        "recovery_with_obs",
        "window",
    ] {
        cases.push((
            plan_path(&format!("dynobench_{name}.json")),
            problem_path(&format!("dynobench/{name}.toml")),
            0.0,
        ));
    }
    cases
}

/// Runs `export ros2 PLAN PROBLEM --out OUT --start-time START`.
fn export_ros2(plan: &str, problem: &str, out: &Path, start: f64) -> String {
    let o = cli(&[
        "export",
        "ros2",
        plan,
        problem,
        "--out",
        &out.to_string_lossy(),
        "--start-time",
        &start.to_string(),
    ]);
    assert!(
        o.status.success(),
        "export ros2 {plan}: {}",
        text(&o.stderr)
    );
    text(&o.stdout)
}

/// Whether python3 with `rosbags` is here; why not if not.
fn rosbags_missing() -> Option<String> {
    match Command::new("python3")
        .args(["-c", "import rosbags"])
        .output()
    {
        Err(e) => Some(format!("python3 does not run ({e})")),
        Ok(o) if !o.status.success() => Some(format!(
            "python3 has no rosbags ({})",
            text(&o.stderr).lines().last().unwrap_or("")
        )),
        Ok(_) => None,
    }
}

/// `bags` as `crates/cli/tests/read_rosbag2.py` reads them with rosbags, or
/// `None` (the test skips, saying so in one line) where python3 or rosbags
/// is missing and the variable CI is not set; with CI set that fails.
fn read_with_rosbags(bags: &[PathBuf]) -> Option<Vec<serde_json::Value>> {
    if let Some(why) = rosbags_missing() {
        let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty());
        assert!(
            !ci,
            "CI is set but {why}: `python3 -m pip install {ROSBAGS}` (.ci/run does)"
        );
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "quadplan-cli export test: SKIPPING the rosbags read-back of `export ros2`: {why}; `python3 -m pip install {ROSBAGS}` (with CI set this fails)"
        );
        return None;
    }
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/read_rosbag2.py");
    let o = Command::new("python3")
        .arg(&script)
        .args(bags)
        .output()
        .expect("python3 runs");
    assert!(
        o.status.success(),
        "{}: {}",
        script.display(),
        text(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("the script's JSON");
    Some(v.as_array().unwrap().clone())
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn f3(v: &serde_json::Value) -> [f64; 3] {
    match v {
        serde_json::Value::Array(a) => [f(&a[0]), f(&a[1]), f(&a[2])],
        o => [f(&o["x"]), f(&o["y"]), f(&o["z"])],
    }
}

fn quat_matrix(q: &serde_json::Value) -> [[f64; 3]; 3] {
    qmatrix([f(&q["x"]), f(&q["y"]), f(&q["z"]), f(&q["w"])])
}

/// Nanoseconds of a `builtin_interfaces` Time or Duration.
fn stamp_ns(t: &serde_json::Value) -> u64 {
    t["sec"].as_u64().unwrap() * 1_000_000_000 + t["nanosec"].as_u64().unwrap()
}

fn near3(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() < tol)
}

/// The angle from `a` to `b` wrapped to [0, π].
fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

impl Flight {
    /// The world-frame angular velocity `R·ω` at `t`.
    fn world_rates(&self, t: f64) -> [f64; 3] {
        let (s, _) = self.at(t);
        let w = world_from_body(&s.rotation) * s.ang_vel_in_body;
        [w.x, w.y, w.z]
    }

    /// The times at which the actuators switch.
    fn joins(&self) -> Vec<f64> {
        self.plan
            .segments
            .iter()
            .scan(0.0, |t0, s| {
                *t0 += s.duration;
                Some(*t0)
            })
            .collect()
    }

    /// The central difference of `g` at `t` where no join is near (`None`
    /// near one or at 0).
    fn rate_of(&self, t: f64, g: impl Fn(f64) -> [f64; 3]) -> Option<[f64; 3]> {
        let h = 1e-4;
        let clear = t > 2.0 * h && self.joins().iter().all(|j| (j - t).abs() > 2.0 * h);
        clear.then(|| {
            let (a, b) = (g(t + h), g(t - h));
            std::array::from_fn(|i| (a[i] - b[i]) / (2.0 * h))
        })
    }
}

/// A bag's messages on `topic` as (index in the bag's order, log time, data).
fn on_topic<'a>(
    bag: &'a serde_json::Value,
    topic: &str,
) -> Vec<(usize, u64, &'a serde_json::Value)> {
    bag["messages"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .filter(|(_, m)| m["topic"] == topic)
        .map(|(i, m)| (i, m["time"].as_u64().unwrap(), &m["data"]))
        .collect()
}

/// The channels: types, CDR, QoS as rosbag2 offers them, and every ROS 2
/// type of every schema equal to ROS 2 Jazzy's and Humble's.
fn check_ros2_connections(bag: &serde_json::Value, name: &str) {
    let mut seen = Vec::new();
    for c in bag["connections"].as_array().unwrap() {
        let topic = c["topic"].as_str().unwrap();
        let latched = topic == "/quadplan/path"
            || topic == "/quadplan/trajectory"
            || topic == "/quadplan/obstacles";
        seen.push((topic.to_string(), c["type"].as_str().unwrap().to_string()));
        assert_eq!(c["serialization"], "cdr", "{name} {topic}");
        let qos = c["qos"].as_array().unwrap();
        assert_eq!(qos.len(), 1, "{name} {topic}");
        assert_eq!(qos[0]["reliability"], "RELIABLE");
        assert_eq!(qos[0]["history"], "KEEP_LAST");
        assert_eq!(qos[0]["liveliness"], "AUTOMATIC");
        let durability = if latched {
            "TRANSIENT_LOCAL"
        } else {
            "VOLATILE"
        };
        assert_eq!(qos[0]["durability"], durability, "{name} {topic}");
        for ty in c["types"].as_array().unwrap() {
            let ty = ty.as_str().unwrap();
            if ty.starts_with("px4_msgs/") {
                continue;
            }
            for distro in ["jazzy", "humble"] {
                let key = format!("{distro}:{ty}");
                assert!(
                    c["same_as_ros"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .any(|s| *s == *key),
                    "{name} {topic}: {ty} not checked against ROS 2 {distro}"
                );
            }
        }
    }
    seen.sort();
    let expected = [
        (
            "/fmu/in/offboard_control_mode",
            "px4_msgs/msg/OffboardControlMode",
        ),
        (
            "/fmu/in/trajectory_setpoint",
            "px4_msgs/msg/TrajectorySetpoint",
        ),
        ("/quadplan/obstacles", "visualization_msgs/msg/MarkerArray"),
        ("/quadplan/path", "nav_msgs/msg/Path"),
        (
            "/quadplan/trajectory",
            "trajectory_msgs/msg/MultiDOFJointTrajectory",
        ),
        ("/tf", "tf2_msgs/msg/TFMessage"),
    ];
    let expected: Vec<(String, String)> = expected
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    assert_eq!(seen, expected, "{name}");
}

/// The PX4 topics: a heartbeat before each setpoint at the same time,
/// every 20 ms from the start; the lead-in at the start pose; then the
/// re-simulated flight in NED (float32: 1e-4).
fn check_px4_topics(bag: &serde_json::Value, flight: &Flight, start: u64, name: &str) {
    let beats = on_topic(bag, "/fmu/in/offboard_control_mode");
    let setpoints = on_topic(bag, "/fmu/in/trajectory_setpoint");
    let lead = (LEAD_IN * 50.0) as usize;
    let n = (flight.duration() / 0.02 - 1e-9).ceil() as usize + 1;
    assert_eq!(setpoints.len(), lead + n, "{name}: setpoints");
    assert_eq!(beats.len(), setpoints.len(), "{name}: heartbeats");
    let (s0, _) = flight.at(0.0);
    let p0 = s0.pos_in_world;
    let r0 = world_from_body(&s0.rotation);
    let heading0 = r0[(0, 0)].atan2(r0[(1, 0)]);
    for (k, ((bi, bt, b), (si, st, s))) in beats.iter().zip(&setpoints).enumerate() {
        assert_eq!(
            *st,
            start + k as u64 * 20_000_000,
            "{name}: setpoint {k} at 50 Hz"
        );
        assert!(
            bt == st && bi < si,
            "{name}: heartbeat {k} before its setpoint"
        );
        for key in ["position", "velocity", "acceleration"] {
            assert_eq!(b[key], true, "{name}: {key} on");
        }
        for key in [
            "attitude",
            "body_rate",
            "thrust_and_torque",
            "direct_actuator",
        ] {
            assert_eq!(b[key], false, "{name}: {key} off");
        }
        assert_eq!(s["timestamp"], 0);
        assert_eq!(b["timestamp"], 0);
        assert!(s["jerk"].as_array().unwrap().iter().all(|j| j == "nan"));
        let (p, v, a) = (
            f3(&s["position"]),
            f3(&s["velocity"]),
            f3(&s["acceleration"]),
        );
        let (yaw, yawspeed) = (f(&s["yaw"]), f(&s["yawspeed"]));
        if k < lead {
            assert!(near3(p, [p0.y, p0.x, -p0.z], 1e-4), "{name}: lead-in {k}");
            assert!(v == [0.0; 3] && a == [0.0; 3] && yawspeed == 0.0);
            assert!(angle_between(yaw, heading0) < 1e-4, "{name}: lead-in yaw");
            continue;
        }
        let t = (k - lead) as f64 * 0.02;
        let (st_, _) = flight.at(t);
        let q = st_.pos_in_world;
        assert!(
            near3(p, [q.y, q.x, -q.z], 1e-4),
            "{name}: setpoint {k} {p:?}"
        );
        let w = flight.world_velocity(t);
        assert!(near3(v, [w[1], w[0], -w[2]], 1e-4), "{name}: velocity {k}");
        let r = world_from_body(&st_.rotation);
        assert!(
            angle_between(yaw, r[(0, 0)].atan2(r[(1, 0)])) < 1e-4,
            "{name}: yaw {k}"
        );
        if let Some(d) = flight.rate_of(t, |t| flight.world_velocity(t)) {
            assert!(
                near3(a, [d[1], d[0], -d[2]], 1e-3),
                "{name}: acceleration {k}"
            );
        }
        let psi = |t: f64| [flight.at(t).0.rotation.z; 3];
        if let Some(d) = flight.rate_of(t, psi) {
            assert!((yawspeed + d[0]).abs() < 1e-3, "{name}: yawspeed {k}");
        }
    }
}

/// A `geometry_msgs` pose or transform against the flight at `t` (1e-6).
fn check_pose(
    position: [f64; 3],
    rotation: &serde_json::Value,
    flight: &Flight,
    t: f64,
    what: &str,
) {
    let (s, _) = flight.at(t);
    let p = s.pos_in_world;
    assert!(
        near3(position, [p.x, p.y, p.z], SIM_TOL),
        "{what}: {position:?}"
    );
    let r = quat_matrix(rotation);
    let ours = world_from_body(&s.rotation);
    for i in 0..3 {
        for j in 0..3 {
            assert!((r[i][j] - ours[(i, j)]).abs() < SIM_TOL, "{what}: rotation");
        }
    }
}

/// `/tf` every 10 ms from the start (the start pose in the lead-in), map
/// to base_link, stamped at its log time.
fn check_tf(bag: &serde_json::Value, flight: &Flight, start: u64, name: &str) {
    let tf = on_topic(bag, "/tf");
    let lead = (LEAD_IN * 100.0) as usize;
    let n = (flight.duration() / 0.01 - 1e-9).ceil() as usize + 1;
    assert_eq!(tf.len(), lead + n, "{name}: transforms");
    for (k, (_, time, m)) in tf.iter().enumerate() {
        assert_eq!(
            *time,
            start + k as u64 * 10_000_000,
            "{name}: tf {k} at 100 Hz"
        );
        let ts = m["transforms"].as_array().unwrap();
        assert_eq!(ts.len(), 1);
        let tr = &ts[0];
        assert_eq!(tr["header"]["frame_id"], "map");
        assert_eq!(tr["child_frame_id"], "base_link");
        assert_eq!(stamp_ns(&tr["header"]["stamp"]), *time);
        let t = if k < lead {
            0.0
        } else {
            (k - lead) as f64 * 0.01
        };
        let what = format!("{name}: tf {k}");
        check_pose(
            f3(&tr["transform"]["translation"]),
            &tr["transform"]["rotation"],
            flight,
            t,
            &what,
        );
    }
}

/// `/quadplan/path` and `/quadplan/trajectory`: once at the start, every
/// 10 ms of the flight and its end.
fn check_plan_topics(bag: &serde_json::Value, flight: &Flight, start: u64, name: &str) {
    let flight_start = start + (LEAD_IN * 1e9) as u64;
    let path = on_topic(bag, "/quadplan/path");
    let traj = on_topic(bag, "/quadplan/trajectory");
    assert!(path.len() == 1 && traj.len() == 1, "{name}: once");
    let (path, traj) = (path[0], traj[0]);
    assert!(path.1 == start && traj.1 == start);
    assert_eq!(path.2["header"]["frame_id"], "map");
    assert_eq!(stamp_ns(&path.2["header"]["stamp"]), start);
    assert_eq!(traj.2["header"]["frame_id"], "map");
    assert_eq!(stamp_ns(&traj.2["header"]["stamp"]), flight_start);
    assert_eq!(traj.2["joint_names"], serde_json::json!(["base_link"]));
    let poses = path.2["poses"].as_array().unwrap();
    let points = traj.2["points"].as_array().unwrap();
    let n = (flight.duration() / 0.01 - 1e-9).ceil() as usize;
    assert_eq!(poses.len(), n + 1, "{name}: poses");
    assert_eq!(points.len(), poses.len());
    let end = (flight.duration() * 1e9).round() as u64;
    for (k, (pose, point)) in poses.iter().zip(points).enumerate() {
        let t_ns = if k < n { k as u64 * 10_000_000 } else { end };
        let t = t_ns as f64 * 1e-9;
        assert_eq!(
            stamp_ns(&pose["header"]["stamp"]),
            flight_start + t_ns,
            "{name}: pose {k}"
        );
        assert_eq!(
            stamp_ns(&point["time_from_start"]),
            t_ns,
            "{name}: point {k}"
        );
        let what = format!("{name}: pose {k}");
        check_pose(
            f3(&pose["pose"]["position"]),
            &pose["pose"]["orientation"],
            flight,
            t,
            &what,
        );
        let tr = &point["transforms"][0];
        check_pose(f3(&tr["translation"]), &tr["rotation"], flight, t, &what);
        let (v, a) = (&point["velocities"][0], &point["accelerations"][0]);
        assert!(
            near3(f3(&v["linear"]), flight.world_velocity(t), SIM_TOL),
            "{what}: velocity"
        );
        assert!(
            near3(f3(&v["angular"]), flight.world_rates(t), SIM_TOL),
            "{what}: rates"
        );
        if k < n {
            if let Some(d) = flight.rate_of(t, |t| flight.world_velocity(t)) {
                assert!(near3(f3(&a["linear"]), d, 1e-4), "{what}: acceleration");
            }
            if let Some(d) = flight.rate_of(t, |t| flight.world_rates(t)) {
                assert!(
                    near3(f3(&a["angular"]), d, 1e-3),
                    "{what}: angular acceleration"
                );
            }
        }
    }
    let g = flight.problem.goal.pos_in_world;
    let last = f3(&poses.last().unwrap()["pose"]["position"]);
    assert!(
        near3(last, [g.x, g.y, g.z], 1e-3),
        "{name}: ends at the goal"
    );
}

/// `/quadplan/obstacles`: once at the start, a CUBE per box of the problem.
fn check_box_markers(bag: &serde_json::Value, flight: &Flight, start: u64, name: &str) {
    let m = on_topic(bag, "/quadplan/obstacles");
    assert!(m.len() == 1 && m[0].1 == start, "{name}: once at the start");
    let markers = m[0].2["markers"].as_array().unwrap();
    let boxes: Vec<&quadplan_core::Bounds> = flight
        .problem
        .scene
        .obstacles()
        .iter()
        .filter_map(|o| match &o.shape {
            quadplan_core::ObstacleShape::Box(b) => Some(b),
            _ => None,
        })
        .collect();
    assert_eq!(markers.len(), boxes.len(), "{name}: markers");
    for (m, b) in markers.iter().zip(boxes) {
        assert_eq!(m["type"], 1, "{name}: CUBE");
        assert_eq!(m["header"]["frame_id"], "map");
        assert_eq!(stamp_ns(&m["header"]["stamp"]), start);
        let c: [f64; 3] = std::array::from_fn(|i| (b.min[i] + b.max[i]) / 2.0);
        let s: [f64; 3] = std::array::from_fn(|i| b.max[i] - b.min[i]);
        assert!(near3(f3(&m["pose"]["position"]), c, 1e-12));
        assert!(near3(f3(&m["scale"]), s, 1e-12));
    }
}

#[test]
fn ros2_bags_of_the_wall_task_and_the_six_dynobench_problems_read_back_with_rosbags() {
    let cases = ros2_cases();
    let mut bags = Vec::new();
    for (plan, problem, start) in &cases {
        let stem = Path::new(problem)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let out = tmp(&format!("{stem}-ros2.mcap"));
        let report = export_ros2(plan, problem, &out, *start);
        assert!(report.contains("px4_msgs v1.17.0"), "{report}");
        bags.push(out);
    }
    let Some(read) = read_with_rosbags(&bags) else {
        return;
    };
    for ((plan, problem, start), bag) in cases.iter().zip(&read) {
        let name = Path::new(problem)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let flight = Flight::new(plan, problem);
        let start = (start * 1e9).round() as u64;
        assert_eq!(bag["start_time"].as_u64(), Some(start), "{name}");
        assert_eq!(
            bag["message_count"].as_u64(),
            Some(bag["messages"].as_array().unwrap().len() as u64),
            "{name}: every message read"
        );
        check_ros2_connections(bag, &name);
        check_px4_topics(bag, &flight, start, &name);
        check_tf(bag, &flight, start, &name);
        check_plan_topics(bag, &flight, start, &name);
        check_box_markers(bag, &flight, start, &name);
    }
}

/// A plan hovering at the start of `problem` for 0.2 s, written to a file.
fn hover_plan(problem: &str, name: &str) -> PathBuf {
    let p = load_problem(Path::new(problem)).unwrap();
    let hover = Plan::from_segments(vec![Segment {
        start: p.start,
        actuators: Actuators::uniform(p.quadrotor.hover_actuator()),
        duration: 0.2,
    }]);
    let plan = tmp(name);
    std::fs::write(&plan, hover.to_json()).unwrap();
    plan
}

#[test]
fn ros2_draws_a_mesh_as_a_triangle_list_a_cloud_as_points_and_octomap_leaves_as_cube_lists() {
    let problems = ["room.toml", "scanned_room.toml", "pillars_octomap.toml"];
    let mut bags = Vec::new();
    for name in problems {
        let problem = problem_path(name);
        let plan = hover_plan(&problem, &format!("{name}-hover.json"));
        let out = tmp(&format!("{name}-ros2.mcap"));
        export_ros2(&plan.to_string_lossy(), &problem, &out, 0.0);
        bags.push(out);
    }
    let Some(read) = read_with_rosbags(&bags) else {
        return;
    };
    for (name, bag) in problems.iter().zip(&read) {
        let p = load_problem(Path::new(&problem_path(name))).unwrap();
        let m = on_topic(bag, "/quadplan/obstacles");
        let markers = m[0].2["markers"].as_array().unwrap();
        let of = |kind: i64| -> Vec<&serde_json::Value> {
            markers.iter().filter(|m| m["type"] == kind).collect()
        };
        let points_of = |kind: i64| -> usize {
            of(kind)
                .iter()
                .map(|m| m["points"].as_array().unwrap().len())
                .sum()
        };
        let (mut triangles, mut leaves, mut clouds) = (0, 0, 0);
        for o in p.scene.obstacles() {
            match &o.shape {
                quadplan_core::ObstacleShape::Mesh { triangles: t, .. } => triangles += t.len(),
                quadplan_core::ObstacleShape::Balls {
                    centres, radius, ..
                } => {
                    clouds += 1;
                    let points = of(8);
                    let kept = points[0]["points"].as_array().unwrap();
                    assert_eq!(kept.len(), centres.len().min(100_000), "{name}");
                    assert!(near3(f3(&kept[0]), centres[0], 1e-12));
                    assert_eq!(f(&points[0]["scale"]["x"]), 2.0 * radius);
                }
                quadplan_core::ObstacleShape::Leaves { boxes, .. } => {
                    leaves += boxes.len();
                    for l in of(6) {
                        let s = f(&l["scale"]["x"]);
                        assert!(
                            boxes
                                .iter()
                                .any(|b| (b.max[0] - b.min[0] - s).abs() < 1e-12)
                        );
                    }
                }
                quadplan_core::ObstacleShape::Box(_) => {}
            }
        }
        assert_eq!(points_of(11), 3 * triangles, "{name}: every triangle");
        assert_eq!(points_of(6), leaves, "{name}: every leaf");
        assert_eq!(of(8).len(), clouds, "{name}: a POINTS marker per cloud");
        assert!(triangles + leaves + clouds > 0, "{name}");
        assert!(!markers.is_empty(), "{name}");
    }
}

/// What rosbag2's MCAP storage needs of the file, read with the `mcap`
/// crate (no Python): the ros2 profile, ros2msg schemas, CDR channels with
/// rosbag2's QoS YAML, and message and chunk indexes (rosbag2 reads in time
/// order through them; Humble's MCAP storage finds no message without).
#[test]
fn ros2_bags_have_the_profile_schemas_qos_and_indexes_rosbag2_reads() {
    let out = tmp("wall-structure-ros2.mcap");
    export_ros2(
        &plan_path("wall.json"),
        &problem_path("wall.toml"),
        &out,
        0.0,
    );
    let bytes = std::fs::read(&out).unwrap();
    let header = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Header(h) => Some(h),
            _ => None,
        })
        .expect("a header");
    assert_eq!(header.profile, "ros2");
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert!(!summary.chunk_indexes.is_empty());
    let mut indexed = std::collections::BTreeSet::new();
    for c in &summary.chunk_indexes {
        assert_eq!(c.compression, "");
        indexed.extend(c.message_index_offsets.keys().copied());
    }
    assert_eq!(
        indexed.len(),
        summary.channels.len(),
        "every channel indexed"
    );
    let keys = [
        "history",
        "depth",
        "reliability",
        "durability",
        "deadline",
        "lifespan",
        "liveliness",
        "liveliness_lease_duration",
        "avoid_ros_namespace_conventions",
    ];
    for c in summary.channels.values() {
        let s = c.schema.as_ref().unwrap();
        assert_eq!(c.message_encoding, "cdr");
        assert_eq!(s.encoding, "ros2msg");
        assert!(s.name.contains("/msg/"), "{}", s.name);
        assert_eq!(
            c.metadata.keys().collect::<Vec<_>>(),
            ["offered_qos_profiles"]
        );
        let yaml = &c.metadata["offered_qos_profiles"];
        let doc = yaml_rust2::YamlLoader::load_from_str(yaml)
            .unwrap()
            .remove(0);
        let offer = doc[0].as_hash().expect("a list of one offer");
        let order: Vec<&str> = offer.keys().map(|k| k.as_str().unwrap()).collect();
        assert_eq!(order, keys, "{}", c.topic);
        assert_eq!(doc[0]["deadline"]["sec"].as_i64(), Some(9_223_372_036));
        assert_eq!(doc[0]["deadline"]["nsec"].as_i64(), Some(854_775_807));
        let text = std::str::from_utf8(&s.data).unwrap();
        if s.name == "px4_msgs/msg/TrajectorySetpoint" {
            assert_eq!(c.topic, "/fmu/in/trajectory_setpoint");
            assert!(text.starts_with("uint32 MESSAGE_VERSION = 0\n"));
            assert!(!text.contains("MSG: "), "no dependencies");
        }
        if s.name == "nav_msgs/msg/Path" {
            let sep = "=".repeat(80);
            assert!(
                text.starts_with(&format!(
                    "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n\n{sep}\nMSG: geometry_msgs/PoseStamped\n"
                )),
                "{text}"
            );
        }
    }
    let stats = summary.stats.unwrap();
    assert_eq!(stats.message_start_time, 0);
    for bad in ["-1", "NaN"] {
        let o = cli(&[
            "export",
            "ros2",
            &plan_path("wall.json"),
            &problem_path("wall.toml"),
            "--out",
            &out.to_string_lossy(),
            "--start-time",
            bad,
        ]);
        assert_eq!(o.status.code(), Some(2), "--start-time {bad}");
        assert!(
            text(&o.stderr).contains("--start-time"),
            "{}",
            text(&o.stderr)
        );
    }
}
