//! The Quadrotor tab (presets and the optional keys of a real airframe)
//! and degenerate problems in the app, with egui_kittest; no renderer
//! needed.

use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use quadplan_core::CollisionShape;
use quadplan_viewer::QuadplanApp;

/// The app without a GPU renderer (the 3D view draws as lines), so these
/// run on any machine, as `ui.rs`'s flow tests do.
fn harness() -> Harness<'static, QuadplanApp> {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .with_pixels_per_point(1.0)
        // Each frame waits for a plan's samples (made off the UI thread),
        // as in ui.rs's flow tests.
        .build_eframe(|cc| {
            QuadplanApp::new(cc).with_sample_wait(std::time::Duration::from_secs(20))
        });
    h.run_steps(3);
    h
}

#[test]
fn the_crazyflie_preset_sets_mass_rotor_limit_and_collision_sphere() {
    let mut h = harness();
    h.get_by_label("Quadrotor").click();
    h.run_steps(2);
    h.get_by_label("Preset").click();
    h.run_steps(2);
    h.get_by_label("Crazyflie 2.1").click();
    h.run_steps(3);
    let q = h.state().problem().quadrotor;
    assert!((q.total_mass() - 0.034).abs() < 1e-12, "{q:?}");
    assert_eq!(q.collision, Some(CollisionShape::Sphere(0.25)));
    assert!((q.actuator_limit() / q.hover_actuator() - 1.3).abs() < 1e-12);
    // With dynobench's bounds as the problem's limits.
    assert_eq!(
        h.state().problem().limits,
        quadplan_viewer::quadrotor_panel::dynobench_limits()
    );
    // The tab says what the preset gives.
    h.get_by_label_contains("rotors up to 0.10840");
    h.get_by_label("Defaults").click();
    h.run_steps(2);
    assert_eq!(
        h.state().problem().quadrotor,
        quadplan_core::Quadrotor::default()
    );
    assert!(h.state().problem().limits.is_empty());
}

/// Steps the UI until the planner has finished (it runs on its own thread).
fn run_to_end(h: &mut Harness<'_, QuadplanApp>) {
    h.get_by_label(quadplan_viewer::app::START).click();
    let t = std::time::Instant::now();
    h.step();
    while h.state().is_running() && t.elapsed() < std::time::Duration::from_secs(30) {
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(!h.state().is_running(), "the run did not end");
    h.run_steps(2);
}

#[test]
fn degenerate_problems_get_answers_in_the_app() {
    // Start equal to goal: solved at once, a 0 s plan that plays.
    let mut h = harness();
    h.state_mut().edit_problem(|p| p.goal = p.start);
    run_to_end(&mut h);
    let status = h.state().run_status().unwrap().to_string();
    assert!(status.starts_with("Solved"), "{status}");
    assert_eq!(h.state().shown().unwrap().duration_secs(), 0.0);
    h.run_steps(5);

    // An enclosed goal: proved unreachable, and the status line says why.
    let mut h = harness();
    h.state_mut().edit_problem(|p| {
        let (c, r, t) = ([1.0, 1.0, 1.0], 0.5, 0.1);
        let mut boxes = Vec::new();
        for axis in 0..3 {
            for side in [-1.0, 1.0] {
                let mut min = [c[0] - r - t, c[1] - r - t, c[2] - r - t];
                let mut max = [c[0] + r + t, c[1] + r + t, c[2] + r + t];
                if side < 0.0 {
                    max[axis] = c[axis] - r;
                } else {
                    min[axis] = c[axis] + r;
                }
                boxes.push(quadplan_core::Bounds { min, max });
            }
        }
        p.source.boxes = boxes;
        p.rebuild_scene().unwrap();
    });
    h.state_mut().set_time_limit_secs(0.5);
    run_to_end(&mut h);
    let status = h.state().run_status().unwrap().to_string();
    assert!(
        status.starts_with("Infeasible") && status.contains("no path for the grown body"),
        "{status}"
    );
}
