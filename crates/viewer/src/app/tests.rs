//! The app driven through its methods, without a window.
use super::*;
use crate::demo::DEMO_TOML;

fn app() -> QuadplanApp {
    QuadplanApp::with_problem(demo_problem(), false)
}

#[test]
fn a_problem_file_that_cannot_be_read_shows_the_cli_error_and_keeps_the_problem() {
    let dir = std::env::temp_dir().join(format!("quadplan-viewer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[start]\nposition = [1, 2]\n[goal]\nposition = [0, 0, 0]\n",
    )
    .unwrap();
    let mut a = app();
    a.open_problem_file(&bad);
    let expected = load_problem(&bad).unwrap_err().to_string();
    assert_eq!(a.message(), Some((expected.as_str(), true)));
    assert!(expected.contains("bad.toml:2:"), "{expected}");
    assert_eq!(a.problem().start.pos_in_world.x, 6.0, "demo kept");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn editing_then_opening_asks_first_and_save_round_trips() {
    let dir = std::env::temp_dir().join(format!("quadplan-viewer-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut a = app();
    a.shared.doc.problem.start.pos_in_world.z = 1.5;
    a.problem_edited();
    assert!(a.is_dirty());
    let other = dir.join("other.toml");
    std::fs::write(&other, DEMO_TOML).unwrap();
    a.open_problem_file(&other);
    assert_eq!(a.confirming(), Some(&Discarding::Open(other.clone())));
    assert_eq!(
        a.problem().start.pos_in_world.z,
        1.5,
        "nothing thrown away yet"
    );
    a.answer_confirm(false, &egui::Context::default());
    assert_eq!(a.problem().start.pos_in_world.z, 1.5);
    let saved = dir.join("saved.toml");
    a.save_problem_to(&saved);
    assert!(!a.is_dirty());
    let back = load_problem(&saved).unwrap();
    assert_eq!(back.start.pos_in_world.z, 1.5);
    assert_eq!(back.scene.obstacles().len(), 4);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn moving_the_start_outside_the_bounds_refuses_start() {
    let mut a = app();
    assert!(a.start_blockers().is_empty(), "{:?}", a.start_blockers());
    a.shared.doc.problem.start.pos_in_world.x = 100.0;
    a.problem_edited();
    let b = a.start_blockers();
    assert!(b.iter().any(|e| e.contains("outside the bounds")), "{b:?}");
}

#[test]
fn without_a_sampling_thread_a_plan_is_shown_at_once_and_nothing_waits() {
    let mut a = app();
    a.pending = PendingSamples::in_place();
    let hover = a.shared.doc.problem.quadrotor.hover_actuator();
    let plan = Plan::from_segments(vec![quadplan_core::Segment {
        start: a.shared.doc.problem.start,
        actuators: quadplan_core::Actuators::uniform(hover),
        duration: 0.5,
    }]);
    a.show_plan("here".into(), plan.clone(), None, OnArrival::Keep);
    assert_eq!(
        a.shown().expect("shown at once").plan.segments,
        plan.segments
    );
    assert!(
        !a.is_sampling(),
        "a plan sampled in place leaves nothing pending"
    );
    assert!(a.wait_for_samples(std::time::Duration::ZERO));
}

/// The demo app showing (sampled) a one-second hover from the start, and
/// that plan.
fn app_showing_a_hover() -> (QuadplanApp, Plan) {
    let mut a = app();
    let hover = a.shared.doc.problem.quadrotor.hover_actuator();
    let plan = Plan::from_segments(vec![quadplan_core::Segment {
        start: a.shared.doc.problem.start,
        actuators: quadplan_core::Actuators::uniform(hover),
        duration: 1.0,
    }]);
    a.show_plan("test".into(), plan.clone(), None, OnArrival::Keep);
    assert!(a.wait_for_samples(std::time::Duration::from_secs(30)));
    (a, plan)
}

#[test]
fn a_plan_saved_and_opened_again_is_the_same_plan() {
    let dir = std::env::temp_dir().join(format!("quadplan-viewer-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut a, plan) = app_showing_a_hover();
    let path = dir.join("p.json");
    a.save_plan_to(&path);
    a.shared.shown.plan = None;
    a.open_plan_file(&path);
    assert!(a.wait_for_samples(std::time::Duration::from_secs(30)));
    let shown = a.shown().expect("shown");
    assert_eq!(shown.plan.segments, plan.segments);
    assert!((shown.duration_secs() - 1.0).abs() < 1e-9);
    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\"segments\": 3}").unwrap();
    a.open_plan_file(&bad);
    let (m, err) = a.message().unwrap();
    assert!(err && m.starts_with(&bad.display().to_string()), "{m}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn choosing_a_scene_file_loads_its_meshes_and_a_missing_one_changes_nothing() {
    let obj = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems/rooms.obj");
    let mut a = QuadplanApp::with_problem(
        Problem::from_toml_str(
            "[start]\nposition = [1.2, 2.5, 1.0]\n[goal]\nposition = [1.2, 2.5, 1.5]\n",
            Path::new("inline.toml"),
        )
        .unwrap(),
        false,
    );
    assert_eq!(a.problem().scene.triangle_count(), 0);
    a.set_scene_file(Some(&obj));
    assert!(a.message().is_none(), "{:?}", a.message());
    assert!(a.problem().scene.triangle_count() > 12);
    assert!(a.is_dirty());
    let rev = a.shared.doc.rev;
    let tris = a.problem().scene.triangle_count();
    a.set_scene_file(Some(Path::new("/nonexistent/scene.obj")));
    let (m, err) = a.message().unwrap();
    assert!(err && m.contains("/nonexistent/scene.obj"), "{m}");
    assert_eq!(a.problem().scene.triangle_count(), tris);
    assert_eq!(a.problem().source.file.as_deref(), Some(obj.as_path()));
    assert_eq!(a.shared.doc.rev, rev);
}

#[test]
fn save_plan_as_writes_what_quadplan_cli_export_writes_and_refuses_with_the_reason() {
    let dir = std::env::temp_dir().join(format!("quadplan-viewer-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut a, plan) = app_showing_a_hover();

    let px4 = dir.join("flight.csv");
    a.file_chosen(FileRequest::ExportPlan(quadplan_export::Format::Px4), &px4);
    let (m, err) = a.message().unwrap();
    assert!(!err && m.contains("px4: 51 setpoints at 50 Hz"), "{m}");
    let sim = quadplan_builtin::builtin_registry()
        .simulator("rk45", &Default::default())
        .unwrap();
    let expected = quadplan_export::export(
        quadplan_export::Format::Px4,
        a.problem(),
        sim.as_ref(),
        &plan,
        &Default::default(),
    )
    .unwrap();
    assert_eq!(
        std::fs::read(&px4).unwrap(),
        expected.bytes,
        "as the CLI writes it"
    );

    let yaml = dir.join("result.yaml");
    a.file_chosen(
        FileRequest::ExportPlan(quadplan_export::Format::Dynobench),
        &yaml,
    );
    let (m, err) = a.message().unwrap();
    assert!(
        err && m.contains("not a problem imported from dynobench"),
        "{m}"
    );
    assert!(!yaml.exists(), "nothing written");
    std::fs::remove_dir_all(&dir).ok();
}
