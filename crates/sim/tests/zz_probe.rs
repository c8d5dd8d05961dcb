mod common;
use common::segment;
use quadplan_core::{Quadrotor, Simulator, State};
use quadplan_sim::{Rk45Settings, Rk45Simulator};
#[test]
fn probe() {
    let quad = Quadrotor::default();
    let seg = segment(State::default(), [2.0968875000000002; 4], 0.7542898146944833);
    for tol in [1e-8, 1e-10, 1e-12, 1e-13] {
        for sec in [false, true] {
            let sim = Rk45Simulator::new(Rk45Settings { rel_tol: tol, abs_tol: tol, sensitivity_error_control: sec, ..Default::default() }).unwrap();
            let t = sim.simulate(&quad, &seg, true, None).unwrap();
            let s = t.sensitivities.unwrap();
            eprintln!("tol {tol:e} sec {sec}: dx/dd1 {:.12} du/dd1 {:.12} steps {:?}", s.wrt_actuators[0][0], s.wrt_actuators[6][0], t.stats);
        }
    }
    let fd = Rk45Simulator::new(Rk45Settings { rel_tol: 1e-13, abs_tol: 1e-13, ..Default::default() }).unwrap();
    for delta in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
        let mut p = seg; p.actuators.0[0] += delta; let mut m = seg; m.actuators.0[0] -= delta;
        let (a, b) = (fd.end_state(&quad, &p).unwrap().to_array(), fd.end_state(&quad, &m).unwrap().to_array());
        eprintln!("fd {delta:e}: {:.12} {:.12}", (a[0]-b[0])/(2.0*delta), (a[6]-b[6])/(2.0*delta));
    }
}
