//! What the model must do physically (SPEC, "The model": "What this gives,
//! and tests should show").

mod common;

use common::{at_rest, segment};
use quadplan_core::{Quadrotor, Simulator, State};
use quadplan_sim::Rk45Simulator;

fn hover() -> f64 {
    Quadrotor::default().hover_actuator()
}

fn end(actuators: [f64; 4], duration: f64) -> State {
    Rk45Simulator::default()
        .end_state(
            &Quadrotor::default(),
            &segment(at_rest(), actuators, duration),
        )
        .unwrap()
}

/// Hover uses the total mass (2.20725 with the defaults, not the earlier
/// tool's 0.245) and holds every variable still for 10 s.
#[test]
fn hover_holds_still_for_ten_seconds() {
    assert!((hover() - 2.20725).abs() < 1e-12);
    let samples = Rk45Simulator::default()
        .sample(
            &Quadrotor::default(),
            &segment(at_rest(), [hover(); 4], 10.0),
            0.5,
        )
        .unwrap();
    assert_eq!(samples.len(), 21);
    for s in &samples {
        let drift = s.state.max_abs_diff(&at_rest());
        assert!(drift < 1e-9, "t = {}: drift {drift:e}", s.time_secs);
    }
}

/// With the rotors off: `z = −g t²/2`, `w = −g t`, nothing else moves.
#[test]
fn free_fall_follows_the_parabola() {
    let g = Quadrotor::default().gravity;
    let samples = Rk45Simulator::default()
        .sample(
            &Quadrotor::default(),
            &segment(at_rest(), [0.0; 4], 3.0),
            0.25,
        )
        .unwrap();
    for s in &samples {
        let t = s.time_secs;
        let mut want = at_rest();
        want.pos_in_world.z = -0.5 * g * t * t;
        want.vel_in_body.z = -g * t;
        let gap = s.state.max_abs_diff(&want);
        assert!(gap < 1e-9, "t = {t}: gap {gap:e}");
    }
}

/// All rotors +1%: net acceleration `0.01 g`, so `z = 0.005 g t² = 4.905 m`
/// after 10 s, level and without turning.
#[test]
fn all_rotors_one_percent_up_climbs_4_905_m_in_10_s() {
    let s = end([1.01 * hover(); 4], 10.0);
    let mut want = at_rest();
    want.pos_in_world.z = 4.905;
    want.vel_in_body.z = 0.981;
    assert!(s.max_abs_diff(&want) < 1e-9, "{s:?}");
}

/// Front and back spin one way, right and left the other: raising a pair
/// turns the body (yaw), without roll or pitch.
#[test]
fn front_back_up_yaws_left_and_right_left_up_yaws_right() {
    let (h, hi) = (hover(), 1.01 * hover());
    let left = end([hi, h, hi, h], 4.0);
    let right = end([h, hi, h, hi], 4.0);
    assert!(left.rotation.z > 0.1, "front+back: yaw {}", left.rotation.z);
    assert!(
        right.rotation.z < -0.1,
        "right+left: yaw {}",
        right.rotation.z
    );
    for s in [left, right] {
        assert!(
            s.rotation.x.abs() < 1e-12 && s.rotation.y.abs() < 1e-12,
            "{s:?}"
        );
        assert!(
            s.pos_in_world.x.abs() < 1e-12 && s.pos_in_world.y.abs() < 1e-12,
            "{s:?}"
        );
    }
}

/// Raising two neighbouring rotors tilts the body away from them, so it
/// drifts the other way: front+right → north-west, and so on around.
#[test]
fn neighbouring_pairs_up_move_diagonally_away_from_them() {
    let (h, hi) = (hover(), 1.01 * hover());
    // (name, actuators, sign of x, sign of y)
    let cases = [
        ("front+right: north-west", [hi, hi, h, h], -1.0, 1.0),
        ("right+back: north-east", [h, hi, hi, h], 1.0, 1.0),
        ("back+left: south-east", [h, h, hi, hi], 1.0, -1.0),
        ("front+left: south-west", [hi, h, h, hi], -1.0, -1.0),
    ];
    for (name, d, sx, sy) in cases {
        let p = end(d, 4.0).pos_in_world;
        assert!(
            p.x * sx > 0.01 && p.y * sy > 0.01,
            "{name}: ended at x = {}, y = {}",
            p.x,
            p.y
        );
        // Roll and pitch torques are equal, so the drift is near a diagonal
        // (not exactly: the Euler angles are not symmetric in roll and pitch).
        assert!((p.x.abs() / p.y.abs() - 1.0).abs() < 0.1, "{name}: {p:?}");
    }
}
