//! Simulates the default quadrotor from rest: at the hover actuator value it
//! stays put; with every rotor 1% above hover it climbs 4.905 m in 10 s
//! (SPEC, "The model"); and the end state's sensitivity to the start.
//!
//! ```sh
//! cargo run -p quadplan-sim --example hover
//! ```

use quadplan_core::math::Vec3;
use quadplan_core::{Actuators, Quadrotor, Segment, Simulator, State};
use quadplan_sim::Rk45Simulator;

fn main() -> Result<(), quadplan_core::SimError> {
    let quad = Quadrotor::default();
    let sim = Rk45Simulator::default();
    let hover = quad.hover_actuator();
    let start = State::at_rest(Vec3::new(0.0, 0.0, 1.0));
    println!("hover actuator mt·g/(4·k1) = {hover:.5}");

    for (label, d) in [("hover", hover), ("all rotors +1%", 1.01 * hover)] {
        let segment = Segment {
            start,
            actuators: Actuators::uniform(d),
            duration: 10.0,
        };
        let end = sim.end_state(&quad, &segment)?;
        println!(
            "{label:>15}: after 10 s at {d:.5}, z = {:.6} m (climbed {:.6} m)",
            end.pos_in_world.z,
            end.pos_in_world.z - start.pos_in_world.z
        );
    }

    let segment = Segment {
        start,
        actuators: Actuators::uniform(1.01 * hover),
        duration: 2.0,
    };
    let (end, s) = sim.end_state_with_sensitivities(&quad, &segment)?;
    println!(
        "after 2 s: z = {:.6} m; d z_end / d z_start = {:.6}, d z_end / d duration = {:.6} m/s",
        end.pos_in_world.z, s.wrt_start[2][2], s.wrt_duration[2]
    );
    Ok(())
}
