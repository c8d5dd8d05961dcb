//! `export dynobench`: the result YAML that dynobench's `check_trajectory`
//! (quimortiz/dynobench) reads, for a problem written by `quadplan-cli
//! import dynobench`.
//!
//! It inverts the importer's mapping (see [`import`]): dynobench's X
//! quadrotor is our + turned 45° about body z, so its attitude is ours
//! turned back (`R_theirs = R_ours · Rz(π/4)ᵀ`), its body rates are ours
//! turned forward, and its motors 1, 2, 3, 4 are our rotors 2, 3, 4, 1.
//! A state is its 13 numbers `x y z qx qy qz qw vx vy vz wx wy wz`
//! (velocity in world, body rates in its body frame); an action is each
//! motor's thrust divided by the hover share `m·g/4`, so it lies in
//! `[0, max_f]`.
//!
//! The grid is dynobench's `dt` (0.01 s): states at `k·dt` sampled from the
//! re-simulated flight, up to the first grid point at or after the plan's
//! end (hovering after it), and each step's action the time-average of
//! our actuators over that step. The exporter steps dynobench's own model
//! (explicit Euler, the quaternion by the exponential of the body rates)
//! from every state with its action and reports the largest one-step
//! residual in dynobench's distance, beside the goal and start distances
//! and the bounds, against `check_trajectory`'s default thresholds.

use super::flight::{self, Tail};
pub mod import;

use crate::error::{ExportError, Result};
use import::Quad3dModel;
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use quadplan_core::math::world_from_body;
use quadplan_core::{Actuators, Plan, Problem, Simulator, State};
use std::f64::consts::FRAC_PI_4;
use std::fmt::Write as _;

/// `check_trajectory`'s default thresholds (`Feasibility_thresholds`).
pub const TRAJ_TOL: f64 = 1e-2;
/// Goal and start distance threshold.
pub const GOAL_TOL: f64 = 3e-2;
/// Bound threshold (states and actions).
pub const BOUND_TOL: f64 = 1e-2;

/// What dynobench's `quad3d` model needs beyond [`Quad3dModel`]: its time
/// step, state bounds and distance weights (`models/quad3d_v0.yaml`).
#[derive(Clone, Debug)]
pub struct Model {
    /// Mass, arm, inertia, `t2t`, `max_f`, as the importer reads them.
    pub quad: Quad3dModel,
    /// Time step, s.
    pub dt: f64,
    /// Bound of each world velocity component, m/s.
    pub max_vel: f64,
    /// Bound of each body rate, rad/s.
    pub max_angular_vel: f64,
    /// Weights of position, rotation, velocity and rate distances.
    pub distance_weights: [f64; 4],
}

impl Default for Model {
    /// `models/quad3d_v0.yaml` as published.
    fn default() -> Self {
        Self {
            quad: Quad3dModel::default(),
            dt: 0.01,
            max_vel: 4.0,
            max_angular_vel: 8.0,
            distance_weights: [1.0, 0.5, 0.1, 0.05],
        }
    }
}

impl Model {
    /// Reads a `quad3d` model file; `dt`, `max_vel`, `max_angular_vel` and
    /// `distance_weights` default to `quad3d_v0.yaml`'s where absent.
    pub fn from_yaml(text: &str, file: &std::path::Path) -> Result<Self, Vec<String>> {
        let quad = Quad3dModel::from_yaml(text, file)?;
        let doc = yaml_rust2::YamlLoader::load_from_str(text)
            .ok()
            .and_then(|d| d.into_iter().next())
            .ok_or_else(|| vec![format!("{}: the file is empty", file.display())])?;
        let mut m = Self {
            quad,
            ..Self::default()
        };
        let mut errors = Vec::new();
        let num = |y: &yaml_rust2::Yaml| y.as_f64().or_else(|| y.as_i64().map(|i| i as f64));
        for (key, slot) in [
            ("dt", &mut m.dt),
            ("max_vel", &mut m.max_vel),
            ("max_angular_vel", &mut m.max_angular_vel),
        ] {
            match &doc[key] {
                yaml_rust2::Yaml::BadValue => {}
                y => match num(y) {
                    Some(v) if v.is_finite() && v > 0.0 => *slot = v,
                    _ => errors.push(format!(
                        "{}: {key}: {y:?} is not a finite number > 0",
                        file.display()
                    )),
                },
            }
        }
        if let Some(w) = doc["distance_weights"].as_vec() {
            let w: Vec<f64> = w.iter().filter_map(num).collect();
            if w.len() == 4 && w.iter().all(|v| v.is_finite() && *v >= 0.0) {
                m.distance_weights.copy_from_slice(&w);
            } else {
                errors.push(format!(
                    "{}: distance_weights: expected 4 numbers >= 0",
                    file.display()
                ));
            }
        }
        if errors.is_empty() {
            Ok(m)
        } else {
            Err(errors)
        }
    }

    /// One motor's hover share `m·g/4`, N: an action of 1.
    pub fn nominal_force(&self) -> f64 {
        self.quad.mass * self.quad.gravity / 4.0
    }
}

/// Checks that `problem` is one `import dynobench` wrote with `model`.
pub fn check_problem(problem: &Problem, model: &Model, shown: &str) -> Result<(), String> {
    if !problem.name.starts_with("dynobench ") {
        return Err(format!(
            "{shown}: not a problem imported from dynobench (its name {:?} does not begin \
             with `dynobench`, as `quadplan-cli import dynobench` writes it); a dynobench \
             result is only meaningful for dynobench's own problems",
            problem.name
        ));
    }
    let q = &problem.quadrotor;
    let m = &model.quad;
    let pairs = [
        ("mass (center_mass + 4 rotor_mass)", q.total_mass(), m.mass),
        ("arm_length", q.arm_length, m.arm_length),
        ("k1", q.k1, 1.0),
        ("k2 (t2t)", q.k2, m.thrust_to_torque),
        ("gravity", q.gravity, m.gravity),
        (
            "max_actuator (max_f × m·g/4)",
            q.actuator_limit(),
            m.max_f * model.nominal_force(),
        ),
    ];
    let wrong: Vec<String> = pairs
        .iter()
        .filter(|(_, ours, theirs)| (ours - theirs).abs() > 1e-9 * theirs.abs().max(1.0))
        .map(|(k, ours, theirs)| format!("{k} is {ours} here but {theirs} in the model"))
        .collect();
    if wrong.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{shown}: the quadrotor does not match the dynobench model (give the model the \
             problem was imported with as --model): {}",
            wrong.join("; ")
        ))
    }
}

/// The importer's turn: our body frame is theirs turned +45° about z.
fn turn() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_4)
}

/// Our 12-number state as dynobench's 13 (the inverse of
/// `import::convert_state`).
pub fn their_state(s: &State) -> [f64; 13] {
    let ours: Matrix3<f64> = world_from_body(&s.rotation);
    let r = Rotation3::from_matrix_unchecked(ours) * turn().inverse().to_rotation_matrix();
    let q = UnitQuaternion::from_rotation_matrix(&r);
    let v = ours * s.vel_in_body;
    let w = turn() * s.ang_vel_in_body;
    let c = q.coords; // x, y, z, w
    [
        s.pos_in_world.x,
        s.pos_in_world.y,
        s.pos_in_world.z,
        c.x,
        c.y,
        c.z,
        c.w,
        v.x,
        v.y,
        v.z,
        w.x,
        w.y,
        w.z,
    ]
}

/// Our actuators (rotor thrusts, N) as dynobench's action: its motors
/// 1-4 are our rotors 2, 3, 4, 1, each divided by `m·g/4`.
pub fn their_action(d: &Actuators, model: &Model) -> [f64; 4] {
    let f = model.nominal_force();
    [d.0[1] / f, d.0[2] / f, d.0[3] / f, d.0[0] / f]
}

/// dynobench's `Model_quad3d::step`: explicit Euler on position, velocity
/// and rates, the quaternion times the exponential of `w·dt`.
pub fn their_step(model: &Model, x: &[f64; 13], u: &[f64; 4], dt: f64) -> [f64; 13] {
    let m = &model.quad;
    let nominal = model.nominal_force();
    // dynobench's own truncated 1/√2, so the residual is theirs.
    #[allow(clippy::approx_constant)]
    let arm = 0.707106781 * m.arm_length;
    let thrust = nominal * (u[0] + u[1] + u[2] + u[3]);
    let tau = Vector3::new(
        nominal * arm * (-u[0] - u[1] + u[2] + u[3]),
        nominal * arm * (-u[0] + u[1] + u[2] - u[3]),
        nominal * m.thrust_to_torque * (-u[0] + u[1] - u[2] + u[3]),
    );
    let q = UnitQuaternion::from_quaternion(Quaternion::new(x[6], x[3], x[4], x[5]));
    let v = Vector3::new(x[7], x[8], x[9]);
    let w = Vector3::new(x[10], x[11], x[12]);
    let j = Vector3::from(m.inertia);
    let a =
        (Vector3::new(0.0, 0.0, -m.mass * m.gravity) + q * Vector3::new(0.0, 0.0, thrust)) / m.mass;
    let w_dot = (j.component_mul(&w).cross(&w) + tau).component_div(&j);
    let q_next = q * UnitQuaternion::from_scaled_axis(w * dt);
    let c = q_next.coords;
    [
        x[0] + dt * v.x,
        x[1] + dt * v.y,
        x[2] + dt * v.z,
        c.x,
        c.y,
        c.z,
        c.w,
        v.x + dt * a.x,
        v.y + dt * a.y,
        v.z + dt * a.z,
        w.x + dt * w_dot.x,
        w.y + dt * w_dot.y,
        w.z + dt * w_dot.z,
    ]
}

/// dynobench's `Model_quad3d::distance`: the weighted sum of the position,
/// rotation (`acos |q·q'|`, 0 within 1e-5), velocity and rate distances.
pub fn their_distance(model: &Model, x: &[f64; 13], y: &[f64; 13]) -> f64 {
    let norm = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q) * (p - q))
            .sum::<f64>()
            .sqrt()
    };
    let dot: f64 = (3..7).map(|i| x[i] * y[i]).sum::<f64>().abs();
    let rot = if dot > 1.0 - 1e-5 { 0.0 } else { dot.acos() };
    let w = &model.distance_weights;
    w[0] * norm(&x[0..3], &y[0..3])
        + w[1] * rot
        + w[2] * norm(&x[7..10], &y[7..10])
        + w[3] * norm(&x[10..13], &y[10..13])
}

/// What the exporter measured, in `check_trajectory`'s terms.
#[derive(Clone, Debug)]
pub struct Report {
    /// States written (actions are one fewer).
    pub states: usize,
    /// Largest one-step residual, and the step where it is.
    pub max_residual: (f64, usize),
    /// Distance of the last state from the goal.
    pub goal_distance: f64,
    /// Distance of the first state from the start.
    pub start_distance: f64,
    /// Largest excess of a state over the model's bounds.
    pub x_bound_distance: f64,
    /// Largest excess of an action over `[0, max_f]`.
    pub u_bound_distance: f64,
}

impl Report {
    /// Whether `check_trajectory` accepts it at its default thresholds,
    /// collisions aside (`check` proves those).
    pub fn accepted(&self) -> bool {
        self.max_residual.0 < TRAJ_TOL
            && self.goal_distance < GOAL_TOL
            && self.start_distance < GOAL_TOL
            && self.x_bound_distance < BOUND_TOL
            && self.u_bound_distance < BOUND_TOL
    }
}

/// What `r` says, as `quadplan-cli export dynobench` prints it: the
/// counts, each of `check_trajectory`'s measures beside its threshold, and
/// the verdict at its default thresholds.
pub fn report_lines(r: &Report, model: &Model) -> Vec<String> {
    let mut lines = vec![
        format!(
            "dynobench: {} states, {} actions every {} s",
            r.states,
            r.states - 1,
            model.dt
        ),
        format!(
            "largest one-step residual  {:e} (step {}; traj_tol {:e})",
            r.max_residual.0, r.max_residual.1, TRAJ_TOL
        ),
        format!(
            "goal distance              {:e} (goal_tol {:e})",
            r.goal_distance, GOAL_TOL
        ),
        format!("start distance             {:e}", r.start_distance),
        format!(
            "state bounds exceeded by   {:e} (max_vel {}, max_angular_vel {})",
            r.x_bound_distance, model.max_vel, model.max_angular_vel
        ),
        format!(
            "action bounds exceeded by  {:e} ([0, {}])",
            r.u_bound_distance, model.quad.max_f
        ),
    ];
    if r.max_residual.0 > 0.5 * TRAJ_TOL {
        lines.push(format!(
            "note: the residual is near traj_tol; a faster plan than dynobench's Euler step resolves at {} s",
            model.dt
        ));
    }
    lines.push(format!(
        "verdict                    {} at check_trajectory's default thresholds (collisions: see `check`)",
        if r.accepted() {
            "accepted"
        } else {
            "NOT accepted"
        }
    ));
    lines
}

/// The time-average of the plan's actuators over `[a, b]`, hover after
/// the plan's end.
fn average_actuators(plan: &Plan, hover: f64, a: f64, b: f64) -> [f64; 4] {
    let mut sum = [0.0; 4];
    let mut t0 = 0.0;
    for seg in &plan.segments {
        let t1 = t0 + seg.duration;
        let overlap = (t1.min(b) - t0.max(a)).max(0.0);
        for (s, d) in sum.iter_mut().zip(seg.actuators.0) {
            *s += overlap * d;
        }
        t0 = t1;
    }
    let after = (b - t0.max(a)).max(0.0);
    sum.map(|s| (s + after * hover) / (b - a))
}

/// Excess of `v` over `[lo, hi]`, as dynobench's `check_bounds_distance`
/// (the largest).
fn excess(v: &[f64], lo: f64, hi: f64) -> f64 {
    v.iter()
        .map(|x| (lo - x).max(x - hi).max(0.0))
        .fold(0.0, f64::max)
}

fn yaml_list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{:?}", x + 0.0)).collect();
    format!("[{}]", parts.join(", "))
}

/// The result YAML and what was measured.
pub fn export(
    problem: &Problem,
    sim: &dyn Simulator,
    plan: &Plan,
    model: &Model,
) -> Result<(String, Report)> {
    let dt = model.dt;
    let samples = flight::sample(problem, sim, plan, dt, Tail::Hover)?;
    if samples.len() < 2 {
        return Err(ExportError::NothingToFly(
            "the plan is shorter than one dynobench step".into(),
        ));
    }
    let hover = problem.quadrotor.hover_actuator();
    let mut states: Vec<[f64; 13]> = samples.iter().map(|s| their_state(&s.state)).collect();
    // One sign for the quaternions along the way (q and −q are one attitude).
    for k in 1..states.len() {
        let dot: f64 = (3..7).map(|i| states[k][i] * states[k - 1][i]).sum();
        if dot < 0.0 {
            for i in 3..7 {
                states[k][i] = -states[k][i];
            }
        }
    }
    let actions: Vec<[f64; 4]> = samples
        .windows(2)
        .map(|w| {
            let avg = average_actuators(plan, hover, w[0].time_secs, w[1].time_secs);
            // An average of values at a bound is the bound, not a rounding
            // error beyond it.
            their_action(&Actuators(avg), model).map(|u| {
                if u > model.quad.max_f && u - model.quad.max_f < 1e-9 {
                    model.quad.max_f
                } else {
                    u.max(0.0)
                }
            })
        })
        .collect();
    let mut max_residual = (0.0, 0);
    for (k, u) in actions.iter().enumerate() {
        let next = their_step(model, &states[k], u, dt);
        let r = their_distance(model, &next, &states[k + 1]);
        if r > max_residual.0 {
            max_residual = (r, k);
        }
    }
    let goal = their_state(&problem.goal);
    let start = their_state(&problem.start);
    let report = Report {
        states: states.len(),
        max_residual,
        goal_distance: their_distance(model, states.last().expect("two states"), &goal),
        start_distance: their_distance(model, &states[0], &start),
        x_bound_distance: states
            .iter()
            .map(|x| {
                excess(&x[7..10], -model.max_vel, model.max_vel).max(excess(
                    &x[10..13],
                    -model.max_angular_vel,
                    model.max_angular_vel,
                ))
            })
            .fold(0.0, f64::max),
        u_bound_distance: actions
            .iter()
            .map(|u| excess(u, 0.0, model.quad.max_f))
            .fold(0.0, f64::max),
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# A quadplan plan as a dynobench result, by `quadplan-cli export dynobench`.\n\
         # states: x y z qx qy qz qw vx vy vz wx wy wz (velocity in world, rates in body),\n\
         # every {dt} s; actions: each motor's force / (m g / 4), the average over the step.\n\
         # largest one-step residual {:e} (step {}), goal distance {:e}, start distance {:e}",
        report.max_residual.0, report.max_residual.1, report.goal_distance, report.start_distance
    );
    let _ = writeln!(out, "cost: {:?}", (states.len() - 1) as f64 * dt);
    let _ = writeln!(out, "num_states: {}", states.len());
    let _ = writeln!(out, "states:");
    for x in &states {
        let _ = writeln!(out, "  - {}", yaml_list(x));
    }
    let _ = writeln!(out, "num_actions: {}", actions.len());
    let _ = writeln!(out, "actions:");
    for u in &actions {
        let _ = writeln!(out, "  - {}", yaml_list(u));
    }
    Ok((out, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadplan_core::math::Vec3;

    #[test]
    fn their_state_inverts_the_importers_conversion() {
        let s = State {
            pos_in_world: Vec3::new(1.0, 2.0, 3.0),
            rotation: Vec3::new(0.3, -0.2, 1.1),
            vel_in_body: Vec3::new(0.5, -0.4, 0.2),
            ang_vel_in_body: Vec3::new(0.7, 0.1, -0.3),
        };
        let x = their_state(&s);
        let back = super::import::convert_state(&x).unwrap();
        for (a, b) in back.iter().zip(s.to_array()) {
            assert!((a - b).abs() < 1e-12, "{back:?} vs {:?}", s.to_array());
        }
        // A level state with yaw π/4 here is the identity there.
        let level = State {
            rotation: Vec3::new(0.0, 0.0, FRAC_PI_4),
            ..s
        };
        let x = their_state(&level);
        assert!((x[6].abs() - 1.0).abs() < 1e-12, "{x:?}");
    }

    #[test]
    fn hover_is_an_action_of_one_and_a_fixed_point_of_their_step() {
        let m = Model::default();
        let d = Actuators::uniform(m.nominal_force());
        assert_eq!(their_action(&d, &m), [1.0; 4]);
        let x = [
            0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        let next = their_step(&m, &x, &[1.0; 4], 0.01);
        assert!(their_distance(&m, &x, &next) < 1e-15, "{next:?}");
    }
}
