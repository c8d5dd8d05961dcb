//! The bench family of moving obstacles, assets/bench/moving/ (written by
//! scripts/make_moving_problems.py): every file loads (which checks the
//! start clear at t = 0 and the goal not blocked for ever, as well as the
//! rest of a problem), and each kind is what the script says.

use quadplan_core::{MovingShape, Problem, Repeat, load_problem};
use std::path::PathBuf;

/// The family's problems of `kind`, by file name.
fn family(kind: &str) -> Vec<(String, Problem)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/bench/moving");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "toml")
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with(&format!("{kind}-")))
        })
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let problem = load_problem(&p).unwrap_or_else(|e| panic!("{e}"));
            (name, problem)
        })
        .collect()
}

#[test]
fn crossings_have_one_to_four_boxes_going_back_and_forth_at_half_to_two_metres_a_second() {
    let all = family("crossing");
    assert_eq!(all.len(), 10);
    for (name, p) in &all {
        let moving = p.scene.moving();
        assert!((1..=4).contains(&moving.len()), "{name}");
        for o in moving {
            assert!(matches!(o.shape, MovingShape::Box { .. }), "{name}");
            assert_eq!(o.repeat, Repeat::Loop, "{name}");
            let speed = o.max_speed();
            assert!((0.5..=2.0 + 1e-9).contains(&speed), "{name}: {speed} m/s");
            // From wall to wall: its centre's y spans the corridor less a side.
            let ys: Vec<f64> = o.path.iter().map(|w| w.position[1]).collect();
            let span = ys.iter().cloned().fold(f64::MIN, f64::max)
                - ys.iter().cloned().fold(f64::MAX, f64::min);
            let side = o.half_extents()[1] * 2.0;
            assert!((span - (2.0 - side)).abs() < 2e-3, "{name}: spans {span}");
        }
    }
}

#[test]
fn doors_open_between_one_and_four_seconds() {
    let all = family("door");
    assert_eq!(all.len(), 10);
    for (name, p) in &all {
        let [panel] = p.scene.moving() else {
            panic!("{name}: one panel");
        };
        assert_eq!(panel.repeat, Repeat::Hold, "{name}");
        let opens = panel.path[1].t;
        assert!((1.0..=4.0).contains(&opens), "{name}: opens at {opens}");
        // Closed until then: the door's line is blocked at the wall.
        let at_door = |t: f64| {
            let mut s = p.start;
            s.pos_in_world.x = panel.path[0].position[0];
            p.scene.penetrates_at(&p.quadrotor, &s, t)
        };
        assert!(at_door(0.0) && at_door(opens), "{name}: closed");
        assert!(!at_door(opens + 0.5), "{name}: open");
    }
}

#[test]
fn rooms_have_a_sphere_on_a_loop_that_keeps_off_the_goal() {
    let all = family("room");
    assert_eq!(all.len(), 10);
    for (name, p) in &all {
        let [sphere] = p.scene.moving() else {
            panic!("{name}: one sphere");
        };
        assert!(matches!(sphere.shape, MovingShape::Sphere { .. }), "{name}");
        assert_eq!(sphere.repeat, Repeat::Loop, "{name}");
        assert!((4..=6).contains(&sphere.path.len()), "{name}");
        let moving = std::slice::from_ref(sphere);
        let hit = quadplan_core::moving::goal_hover_conflict(&p.quadrotor, &p.goal, moving, 0.0);
        assert_eq!(
            hit, None,
            "{name}: the goal is clear whenever it is reached"
        );
    }
}
