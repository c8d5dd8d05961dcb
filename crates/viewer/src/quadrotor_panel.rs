//! The Quadrotor tab: the physical properties of the problem's quadrotor,
//! a preset picker, and the optional keys (inertia, rotor limit, collision
//! body) that describe a real airframe.

use eframe::egui;
use quadplan_core::{CollisionShape, Quadrotor};

/// A named airframe the picker offers.
pub struct Preset {
    /// What the picker shows.
    pub name: &'static str,
    /// Where the numbers come from.
    pub source: &'static str,
    /// The properties.
    pub quadrotor: Quadrotor,
}

/// The presets: SPEC's default quadrotor and a Crazyflie 2.1.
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
    vec![
        Preset {
            name: "SPEC default",
            source: "SPEC 'The model': sphere and point masses, rotors up to 2 × hover, the turned 2l × 2l × h box",
            quadrotor: Quadrotor::default(),
        },
        Preset {
            name: "Crazyflie 2.1",
            source: "dynobench quad3d_v0 (iDb-A*, arXiv 2311.03553): 34 g with its deck, arm 46 mm, inertia from Förster's system identification, thrust-to-torque 0.006 m, each rotor up to 1.3 × hover thrust (actuator = thrust in N), a 0.25 m safety sphere",
            quadrotor: crazyflie,
        },
    ]
}

/// The whole tab: [`show`] and a Defaults button; whether the quadrotor
/// changed.
pub fn tab_ui(ui: &mut egui::Ui, q: &mut Quadrotor) -> bool {
    let mut changed = show(ui, q);
    if ui.button("Defaults").clicked() {
        *q = Quadrotor::default();
        changed = true;
    }
    changed
}

/// Draws the tab; returns whether the quadrotor changed.
pub fn show(ui: &mut egui::Ui, q: &mut Quadrotor) -> bool {
    let mut changed = false;
    let all = presets();
    let current = all.iter().find(|p| p.quadrotor == *q).map(|p| p.name);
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
        }
        let cf = presets().remove(1).quadrotor;
        assert!((4.0 * cf.hover_actuator() - 0.034 * 9.81).abs() < 1e-12);
        assert!((cf.actuator_limit() / cf.hover_actuator() - 1.3).abs() < 1e-12);
    }
}
