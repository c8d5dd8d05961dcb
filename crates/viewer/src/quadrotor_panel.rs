//! The Quadrotor tab: the physical properties of the problem's quadrotor,
//! a preset picker, the optional keys (inertia, rotor limit, collision
//! body) that describe a real airframe, and the limits it flies within
//! (the problem's `[limits]`: velocity, speed, body rates, tilt).

use eframe::egui;
use quadplan_core::{CollisionShape, Limits, Quadrotor};

/// A named airframe the picker offers.
pub struct Preset {
    /// What the picker shows.
    pub name: &'static str,
    /// Where the numbers come from.
    pub source: &'static str,
    /// The properties.
    pub quadrotor: Quadrotor,
    /// The limits it flies within.
    pub limits: Limits,
}

/// dynobench's `quad3d_v0` bounds as `quadplan-cli import dynobench`
/// writes them: `max_vel` 4 m/s per world velocity component,
/// `max_angular_vel` 8 rad/s per rate of its X frame (our diagonal rates
/// `(p ± q)/√2`, and `r`; `|p|, |q| ≤ 8√2` follow from the diagonals).
pub fn dynobench_limits() -> Limits {
    let xy = 8.0 * std::f64::consts::SQRT_2;
    Limits {
        velocity: Some([4.0; 3]),
        angular_velocity: Some([xy, xy, 8.0]),
        diagonal_rate: Some(8.0),
        ..Limits::default()
    }
}

/// PX4's default multicopter limits (PX4 v1.15 parameter defaults):
/// `MPC_TILTMAX_AIR` 45°, `MC_ROLLRATE_MAX` and `MC_PITCHRATE_MAX`
/// 220°/s, `MC_YAWRATE_MAX` 200°/s, `MPC_XY_VEL_MAX` 12 m/s, and the
/// smaller of `MPC_Z_VEL_MAX_UP` (3 m/s) and `MPC_Z_VEL_MAX_DN` (1.5 m/s)
/// vertically, as a symmetric limit must hold both.
pub fn px4_default_limits() -> Limits {
    Limits {
        velocity: Some([12.0, 12.0, 1.5]),
        speed: None,
        angular_velocity: Some([
            220f64.to_radians(),
            220f64.to_radians(),
            200f64.to_radians(),
        ]),
        tilt: Some(45f64.to_radians()),
        diagonal_rate: None,
    }
}

/// The presets: SPEC's default quadrotor, a Crazyflie 2.1 with dynobench's
/// limits, and a mid-size multicopter with PX4's default limits.
pub fn presets() -> Vec<Preset> {
    let crazyflie = Quadrotor {
        arm_length: 0.046,
        height: 0.03,
        center_radius: 0.046,
        center_mass: 0.034,
        rotor_mass: 0.0,
        k1: 1.0,
        k2: 0.006,
        gravity: 9.81,
        inertia: Some([1.6571710e-5, 1.6655602e-5, 2.9261652e-5]),
        max_actuator: Some(1.3 * 0.034 * 9.81 / 4.0),
        collision: Some(CollisionShape::Sphere(0.25)),
    };
    // PX4's x500 airframe as its Gazebo model gives it: 2 kg, rotors at
    // (±0.174, ±0.174) m (arm 0.246 m), J = (0.0217, 0.0217, 0.04) kg m²,
    // thrust 8.54858e-6·ω² up to ω = 1000 rad/s, torque 0.016 m per N.
    let px4_x500 = Quadrotor {
        arm_length: 0.246,
        height: 0.12,
        center_radius: 0.1,
        center_mass: 2.0,
        rotor_mass: 0.0,
        k1: 1.0,
        k2: 0.016,
        gravity: 9.81,
        inertia: Some([0.02166666666666667, 0.02166666666666667, 0.04]),
        max_actuator: Some(8.54858),
        collision: None,
    };
    vec![
        Preset {
            name: "SPEC default",
            source: "SPEC 'The model': sphere and point masses, rotors up to 2 × hover, the turned 2l × 2l × h box; no limits",
            quadrotor: Quadrotor::default(),
            limits: Limits::default(),
        },
        Preset {
            name: "Crazyflie 2.1",
            source: "dynobench quad3d_v0 (iDb-A*, arXiv 2311.03553): 34 g with its deck, arm 46 mm, inertia from Förster's system identification, thrust-to-torque 0.006 m, each rotor up to 1.3 × hover thrust (actuator = thrust in N), a 0.25 m safety sphere; its bounds: 4 m/s per velocity component, 8 rad/s per rate of its X frame",
            quadrotor: crazyflie,
            limits: dynobench_limits(),
        },
        Preset {
            name: "PX4 defaults (x500)",
            source: "A mid-size multicopter: PX4's x500 as its Gazebo model gives it (2 kg, arm 0.246 m, each rotor up to 8.55 N, torque 0.016 m per N), with PX4 v1.15's default limits: tilt 45° (MPC_TILTMAX_AIR), roll and pitch rates 220°/s, yaw rate 200°/s (MC_*RATE_MAX), 12 m/s horizontally (MPC_XY_VEL_MAX), 1.5 m/s vertically (MPC_Z_VEL_MAX_DN)",
            quadrotor: px4_x500,
            limits: px4_default_limits(),
        },
    ]
}

/// The whole tab: [`show`] and a Defaults button (SPEC's quadrotor, no
/// limits); whether the quadrotor or its limits changed.
pub fn tab_ui(ui: &mut egui::Ui, q: &mut Quadrotor, limits: &mut Limits) -> bool {
    let mut changed = show(ui, q, limits);
    if ui.button("Defaults").clicked() {
        *q = Quadrotor::default();
        *limits = Limits::default();
        changed = true;
    }
    changed
}

/// Draws the tab; returns whether the quadrotor or its limits changed.
pub fn show(ui: &mut egui::Ui, q: &mut Quadrotor, limits: &mut Limits) -> bool {
    let mut changed = false;
    let all = presets();
    let current = all
        .iter()
        .find(|p| p.quadrotor == *q && p.limits == *limits)
        .map(|p| p.name);
    ui.horizontal(|ui| {
        let label = ui.label("Preset");
        egui::ComboBox::from_id_salt("quadrotor-preset")
            .selected_text(current.unwrap_or("custom"))
            .show_ui(ui, |ui| {
                for p in &all {
                    if ui
                        .selectable_label(current == Some(p.name), p.name)
                        .on_hover_text(p.source)
                        .clicked()
                    {
                        *q = p.quadrotor;
                        *limits = p.limits;
                        changed = true;
                    }
                }
            })
            .response
            .labelled_by(label.id);
    });
    let units = ["m", "m", "m", "kg", "kg", "", "", "m/s²"];
    egui::Grid::new("quadrotor")
        .num_columns(3)
        .striped(true)
        .show(ui, |ui| {
            for (key, unit) in Quadrotor::KEYS.iter().zip(units) {
                let label = ui.label(*key);
                if let Some(v) = q.value_mut(key) {
                    changed |= ui
                        .add(egui::DragValue::new(v).speed(0.005).max_decimals(5))
                        .labelled_by(label.id)
                        .changed();
                }
                ui.label(unit);
                ui.end_row();
            }
            changed |= optional_keys(ui, q);
        });
    match q.validate() {
        Ok(()) => {
            let j = q.inertia();
            ui.label(format!(
                "total mass {:.4} kg · hover at d = {:.5} · rotors up to {:.5} · J = ({:.4e}, {:.4e}, {:.4e}) kg m² · body radius {:.3} m",
                q.total_mass(),
                q.hover_actuator(),
                q.actuator_limit(),
                j[0],
                j[1],
                j[2],
                q.collision_shape().radius()
            ));
        }
        Err(errors) => {
            for e in errors {
                ui.colored_label(ui.visuals().error_fg_color, e.to_string());
            }
        }
    }
    ui.separator();
    ui.label("Limits (every moment of a plan holds them; unticked: none)");
    egui::Grid::new("limits")
        .num_columns(3)
        .striped(true)
        .show(ui, |ui| changed |= limit_rows(ui, limits));
    for e in limits.validate() {
        ui.colored_label(ui.visuals().error_fg_color, e);
    }
    changed
}

/// The `[limits]` keys, each with a tick box that says whether the problem
/// gives it.
fn limit_rows(ui: &mut egui::Ui, l: &mut Limits) -> bool {
    let mut changed = false;
    let mut triple = |ui: &mut egui::Ui,
                      key: &str,
                      v: &mut Option<[f64; 3]>,
                      default: f64,
                      names: [&str; 3],
                      unit: &str,
                      help: &str| {
        let mut given = v.is_some();
        if ui.checkbox(&mut given, key).on_hover_text(help).changed() {
            *v = given.then_some([default; 3]);
            changed = true;
        }
        ui.horizontal(|ui| {
            let mut values = v.unwrap_or([default; 3]);
            ui.add_enabled_ui(given, |ui| {
                for (k, name) in names.iter().enumerate() {
                    if ui
                        .add(
                            egui::DragValue::new(&mut values[k])
                                .speed(0.01)
                                .max_decimals(4)
                                .prefix(format!("{name} ")),
                        )
                        .changed()
                    {
                        *v = Some(values);
                        changed = true;
                    }
                }
            });
        });
        ui.label(unit);
        ui.end_row();
    };
    triple(
        ui,
        "velocity",
        &mut l.velocity,
        4.0,
        ["vx", "vy", "vz"],
        "m/s",
        "Each world-frame velocity component",
    );
    triple(
        ui,
        "angular_velocity",
        &mut l.angular_velocity,
        8.0,
        ["|p|", "|q|", "|r|"],
        "rad/s",
        "Each body rate",
    );
    let mut single = |ui: &mut egui::Ui,
                      key: &str,
                      v: &mut Option<f64>,
                      default: f64,
                      unit: &str,
                      help: &str| {
        let mut given = v.is_some();
        if ui.checkbox(&mut given, key).on_hover_text(help).changed() {
            *v = given.then_some(default);
            changed = true;
        }
        let mut value = v.unwrap_or(default);
        ui.add_enabled_ui(given, |ui| {
            if ui
                .add(egui::DragValue::new(&mut value).speed(0.01).max_decimals(4))
                .changed()
            {
                *v = Some(value);
                changed = true;
            }
        });
        ui.label(unit);
        ui.end_row();
    };
    single(
        ui,
        "speed",
        &mut l.speed,
        5.0,
        "m/s",
        "The norm of the world-frame velocity",
    );
    single(
        ui,
        "diagonal_rate",
        &mut l.diagonal_rate,
        8.0,
        "rad/s",
        "Each body rate about a horizontal diagonal between the rotors, |p ± q|/√2: an X-frame drone's roll and pitch rates",
    );
    single(
        ui,
        "tilt",
        &mut l.tilt,
        45f64.to_radians(),
        "rad",
        "The angle between the body's z axis and the world's",
    );
    changed
}

/// The optional keys, each with a tick box that says whether the problem
/// gives it (unticked: the derived value, shown greyed).
fn optional_keys(ui: &mut egui::Ui, q: &mut Quadrotor) -> bool {
    let mut changed = false;

    // inertia
    let mut given = q.inertia.is_some();
    if ui.checkbox(&mut given, "inertia").changed() {
        q.inertia = given.then(|| q.derived_inertia());
        changed = true;
    }
    ui.horizontal(|ui| {
        let mut j = q.inertia();
        ui.add_enabled_ui(given, |ui| {
            for (k, axis) in ["Jx", "Jy", "Jz"].iter().enumerate() {
                if ui
                    .add(
                        egui::DragValue::new(&mut j[k])
                            .speed(1e-6)
                            .max_decimals(9)
                            .prefix(format!("{axis} ")),
                    )
                    .changed()
                {
                    q.inertia = Some(j);
                    changed = true;
                }
            }
        });
    });
    ui.label("kg m²");
    ui.end_row();

    // max_actuator
    let mut given = q.max_actuator.is_some();
    if ui.checkbox(&mut given, "max_actuator").changed() {
        q.max_actuator = given.then(|| q.actuator_limit());
        changed = true;
    }
    let mut d = q.actuator_limit();
    ui.add_enabled_ui(given, |ui| {
        if ui
            .add(egui::DragValue::new(&mut d).speed(0.001).max_decimals(7))
            .on_hover_text("Largest actuator value of one rotor; unticked: 2 × hover")
            .changed()
        {
            q.max_actuator = Some(d);
            changed = true;
        }
    });
    ui.label("per rotor");
    ui.end_row();

    // collision
    ui.label("collision");
    ui.horizontal(|ui| {
        let kind = match q.collision {
            None => 0,
            Some(CollisionShape::Sphere(_)) => 1,
            Some(CollisionShape::Box(_)) => 2,
        };
        let names = ["2l × 2l × h box", "sphere", "box"];
        egui::ComboBox::from_id_salt("quadrotor-collision")
            .selected_text(names[kind])
            .show_ui(ui, |ui| {
                for (i, name) in names.iter().enumerate() {
                    if ui.selectable_label(kind == i, *name).clicked() && kind != i {
                        let r = q.collision_shape().radius();
                        let arm = q.arm_length;
                        q.collision = match i {
                            0 => None,
                            1 => Some(CollisionShape::Sphere(r)),
                            _ => Some(CollisionShape::Box([2.0 * arm, 2.0 * arm, q.height])),
                        };
                        changed = true;
                    }
                }
            });
        match &mut q.collision {
            Some(CollisionShape::Sphere(r)) => {
                changed |= ui
                    .add(
                        egui::DragValue::new(r)
                            .speed(0.005)
                            .max_decimals(4)
                            .prefix("r "),
                    )
                    .changed();
            }
            Some(CollisionShape::Box(sides)) => {
                for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut sides[k])
                                .speed(0.005)
                                .max_decimals(4)
                                .prefix(format!("{axis} ")),
                        )
                        .changed();
                }
            }
            None => {}
        }
    });
    ui.label("m");
    ui.end_row();
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_validates_and_the_crazyflie_hovers_at_its_weight() {
        for p in presets() {
            assert!(p.quadrotor.validate().is_ok(), "{}", p.name);
            assert!(p.limits.validate().is_empty(), "{}", p.name);
        }
        // PX4's x500 lifts 1.74 times its weight.
        let x500 = &presets()[2];
        let ratio = x500.quadrotor.actuator_limit() / x500.quadrotor.hover_actuator();
        assert!((ratio - 8.54858 / 4.905).abs() < 1e-12, "{ratio}");
        assert_eq!(x500.limits.tilt, Some(std::f64::consts::FRAC_PI_4));
        let cf = presets().remove(1).quadrotor;
        assert!((4.0 * cf.hover_actuator() - 0.034 * 9.81).abs() < 1e-12);
        assert!((cf.actuator_limit() / cf.hover_actuator() - 1.3).abs() < 1e-12);
    }
}
