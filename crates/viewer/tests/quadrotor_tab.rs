//! The Quadrotor tab: presets and the optional keys of a real airframe,
//! with egui_kittest (on Mesa's software Vulkan driver without a GPU, like
//! `ui.rs`).

use eframe::egui;
use eframe::egui_wgpu::wgpu;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use quadplan_core::CollisionShape;
use quadplan_viewer::QuadplanApp;

fn harness() -> Harness<'static, QuadplanApp> {
    let mut setup = egui_kittest::wgpu::default_wgpu_setup();
    if let eframe::egui_wgpu::WgpuSetup::CreateNew(s) = &mut setup {
        s.instance_descriptor.backends =
            wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN);
    }
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .with_pixels_per_point(1.0)
        .wgpu_setup(setup)
        .build_eframe(|cc| QuadplanApp::new(cc));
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
    // The tab says what the preset gives.
    h.get_by_label_contains("rotors up to 0.10840");
    h.get_by_label("Defaults").click();
    h.run_steps(2);
    assert_eq!(
        h.state().problem().quadrotor,
        quadplan_core::Quadrotor::default()
    );
}
