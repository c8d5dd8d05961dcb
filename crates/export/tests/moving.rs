//! The moving obstacles in the exports: `/moving` of `export mcap` and
//! `/quadplan/moving_obstacles` of `export ros2` carry each obstacle where
//! [`MovingObstacle::position_at`] puts it at the message's time, read back
//! with the `mcap` crate's reader (and, for the bag, the CDR bytes read by
//! hand here); a scene without moving obstacles has neither.

use quadplan_core::{Actuators, MovingObstacle, Plan, Problem, Segment};
use quadplan_export::{Format, Options, export, ros2};
use quadplan_sim::Rk45Simulator;
use serde_json::Value;
use std::path::Path;

/// The sliding door of `tests/data/door.toml` and a ball going back and
/// forth (`reverse`) above the goal.
fn door() -> Problem {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut text = std::fs::read_to_string(dir.join("door.toml")).unwrap();
    text.push_str(
        "\n[[scene.moving]]\nsphere = 0.2\nrepeat = \"reverse\"\n\
         path = [ { t = 0.5, position = [5.0, -2.0, 1.8] }, { t = 2.0, position = [5.0, 2.0, 1.8] } ]\n",
    );
    Problem::from_toml_str(&text, &dir.join("door.toml")).unwrap()
}

/// Hovering at the start for `secs`.
fn hover(problem: &Problem, secs: f64) -> Plan {
    Plan {
        segments: vec![Segment {
            start: problem.start,
            actuators: Actuators::uniform(problem.quadrotor.hover_actuator()),
            duration: secs,
        }],
        ..Plan::default()
    }
}

fn bytes(format: Format, problem: &Problem, plan: &Plan) -> Vec<u8> {
    let sim = Rk45Simulator::default();
    export(format, problem, &sim, plan, &Options::default())
        .unwrap()
        .bytes
}

fn f3(v: &Value) -> [f64; 3] {
    ["x", "y", "z"].map(|k| v[k].as_f64().unwrap())
}

fn near(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() < 1e-6)
}

fn obstacle<'a>(problem: &'a Problem, name: &str) -> &'a MovingObstacle {
    problem
        .scene
        .moving()
        .iter()
        .find(|o| o.name == name)
        .unwrap_or_else(|| panic!("no moving obstacle {name}"))
}

#[test]
fn mcap_moving_poses_are_where_the_obstacles_are_at_their_times() {
    let problem = door();
    let plan = hover(&problem, 4.0);
    let data = bytes(Format::Mcap, &problem, &plan);
    let mut times = Vec::new();
    let mut poses = 0;
    let mut paths = None;
    for m in mcap::MessageStream::new(&data).unwrap() {
        let m = m.unwrap();
        let json: Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/pose" => poses += 1,
            "/scene" => {
                paths = json["entities"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|e| e["id"] == "moving_paths")
                    .cloned();
            }
            "/moving" => {
                let schema = m.channel.schema.as_ref().unwrap();
                assert_eq!(schema.name, "foxglove.SceneUpdate");
                let t = m.log_time as f64 / 1e9;
                times.push(t);
                let entities = json["entities"].as_array().unwrap();
                assert_eq!(entities.len(), 2, "both obstacles at {t} s");
                for e in entities {
                    let o = obstacle(&problem, e["id"].as_str().unwrap());
                    let shapes: Vec<&Value> = ["cubes", "spheres"]
                        .iter()
                        .flat_map(|k| e[*k].as_array().unwrap())
                        .collect();
                    assert_eq!(shapes.len(), 1, "{e}");
                    let at = f3(&shapes[0]["pose"]["position"]);
                    let expected: [f64; 3] = o.position_at(t).into();
                    assert!(
                        near(at, expected),
                        "{} at {t} s: {at:?} vs {expected:?}",
                        o.name
                    );
                    let half = o.half_extents();
                    assert!(near(f3(&shapes[0]["size"]), half.map(|h| 2.0 * h)));
                    assert_eq!(e["timestamp"]["sec"], (m.log_time / 1_000_000_000) as i64);
                }
            }
            _ => {}
        }
    }
    assert_eq!(times.len(), poses, "one /moving message per /pose time");
    assert_eq!(times.first(), Some(&0.0));
    assert!((times.last().unwrap() - 4.0).abs() < 1e-9);
    // The door opens between 2 and 3 s: the messages see it move.
    let door = obstacle(&problem, "scene.moving[0]");
    assert_ne!(door.position_at(2.0), door.position_at(3.0));
    let lines = paths.expect("/scene has the paths")["lines"].clone();
    let lines = lines.as_array().unwrap();
    assert_eq!(lines.len(), 2);
    let first: Vec<[f64; 3]> = lines[0]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(f3)
        .collect();
    let waypoints: Vec<[f64; 3]> = door.path.iter().map(|w| w.position).collect();
    assert_eq!(first, waypoints);

    // With a step log the /steps channel comes before /moving.
    let options = Options {
        steps: vec![(0.25, serde_json::json!({"kind": "progress"}))],
        ..Options::default()
    };
    let sim = Rk45Simulator::default();
    let data = export(Format::Mcap, &problem, &sim, &plan, &options)
        .unwrap()
        .bytes;
    let mut count = std::collections::BTreeMap::<String, usize>::new();
    for m in mcap::MessageStream::new(&data).unwrap() {
        let m = m.unwrap();
        let json: Value = serde_json::from_slice(&m.data).unwrap();
        if m.channel.topic == "/moving" {
            assert!(json["entities"].as_array().is_some_and(|e| e.len() == 2));
        }
        *count.entry(m.channel.topic.clone()).or_default() += 1;
    }
    assert_eq!((count["/steps"], count["/moving"]), (1, poses));
}

/// A little-endian CDR reader over a message's bytes (after the 4-byte
/// encapsulation header; alignment counts from there).
struct Cdr<'a> {
    data: &'a [u8],
    at: usize,
}

impl Cdr<'_> {
    fn align(&mut self, n: usize) {
        self.at = (self.at - 4).next_multiple_of(n) + 4;
    }
    fn u32(&mut self) -> u32 {
        self.align(4);
        let v = u32::from_le_bytes(self.data[self.at..self.at + 4].try_into().unwrap());
        self.at += 4;
        v
    }
    fn f64(&mut self) -> f64 {
        self.align(8);
        let v = f64::from_le_bytes(self.data[self.at..self.at + 8].try_into().unwrap());
        self.at += 8;
        v
    }
    fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let s = String::from_utf8(self.data[self.at..self.at + n - 1].to_vec()).unwrap();
        self.at += n;
        s
    }
}

/// The first marker of a `MarkerArray`: (stamp ns, namespace, id, type,
/// position, scale), and the number of markers.
fn first_marker(data: &[u8]) -> (u64, String, u32, u32, [f64; 3], [f64; 3], u32) {
    let mut r = Cdr { data, at: 4 };
    let count = r.u32();
    let (sec, nsec) = (r.u32(), r.u32());
    let frame = r.string();
    assert_eq!(frame, ros2::FRAME);
    let ns = r.string();
    let (id, kind, _action) = (r.u32(), r.u32(), r.u32());
    let position = [r.f64(), r.f64(), r.f64()];
    let _orientation = [r.f64(), r.f64(), r.f64(), r.f64()];
    let scale = [r.f64(), r.f64(), r.f64()];
    let stamp = u64::from(sec) * 1_000_000_000 + u64::from(nsec);
    (stamp, ns, id, kind, position, scale, count)
}

#[test]
fn ros2_moving_markers_are_where_the_obstacles_are_at_their_times() {
    let problem = door();
    let plan = hover(&problem, 3.5);
    let data = bytes(Format::Ros2, &problem, &plan);
    let door = obstacle(&problem, "scene.moving[0]");
    let flight_start = (ros2::LEAD_IN_SECS * 1e9) as u64;
    let mut n = 0;
    let mut opened = false;
    for m in mcap::MessageStream::new(&data).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != ros2::MOVING_TOPIC {
            continue;
        }
        n += 1;
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.name, "visualization_msgs/msg/MarkerArray");
        assert_eq!(m.channel.message_encoding, "cdr");
        let (stamp, ns, id, kind, position, scale, count) = first_marker(&m.data);
        assert_eq!(
            (stamp, ns.as_str(), id, count),
            (m.log_time, "moving", 0, 2)
        );
        assert_eq!(kind, 1, "the door is a CUBE");
        assert_eq!(scale, [0.1, 1.2, 2.2]);
        let t = (m.log_time.saturating_sub(flight_start)) as f64 / 1e9;
        let expected: [f64; 3] = door.position_at(t).into();
        assert!(
            near(position, expected),
            "at {t} s: {position:?} vs {expected:?}"
        );
        opened |= position[1] > 1.0;
    }
    // 100 lead-in times and the 100 Hz grid of 3.5 s.
    assert_eq!(n, 100 + 351);
    assert!(opened, "the bag sees the door open");
}

#[test]
fn a_scene_without_moving_obstacles_has_no_moving_topics() {
    let text = "[start]\nposition = [0.5, 0.0, 1.0]\n[goal]\nposition = [2.0, 0.0, 1.0]\n\
                [scene]\nboxes = [ { min = [1.0, 1.0, 0.0], max = [1.2, 2.0, 2.0] } ]\n";
    let problem = Problem::from_toml_str(text, Path::new("p.toml")).unwrap();
    let plan = hover(&problem, 1.0);
    for format in [Format::Mcap, Format::Ros2] {
        let data = bytes(format, &problem, &plan);
        let summary = mcap::Summary::read(&data).unwrap().unwrap();
        let topics: Vec<&str> = summary
            .channels
            .values()
            .map(|c| c.topic.as_str())
            .collect();
        assert!(
            !topics.iter().any(|t| t.contains("moving")),
            "{format:?}: {topics:?}"
        );
    }
    let data = bytes(Format::Mcap, &problem, &plan);
    for m in mcap::MessageStream::new(&data).unwrap() {
        let m = m.unwrap();
        assert!(!String::from_utf8_lossy(&m.data).contains("moving_paths"));
    }
}
