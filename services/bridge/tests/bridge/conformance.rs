//! The backend conformance suite, run against every backend that is built (now: `sim`).

use brswarm_bridge::SimDroneParams;
use brswarm_bridge::conformance::{self, SimHarness};
use nalgebra::Vector3;

#[test]
fn the_sim_backend_conforms() {
    conformance::run_all(|| SimHarness::default_pair(21));
}

#[test]
fn the_sim_backend_conforms_with_other_dynamics() {
    // a slow, laggy drone on a raised floor, at the lowest allowed rate
    let params = SimDroneParams::new(0.25, 2.0, 0.001, 200.0, 0.5);
    let starts = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.0, 1.0, 1.2), Vector3::new(1.0, 1.0, 0.9)];
    conformance::run_all(|| SimHarness::new(params, &starts, 22));
}
