//! The standby's pieces that need no bus: the take-over backend, the bridge's pid.

use super::*;

#[test]
fn the_sim_take_over_backend_has_the_landed_drones_down_and_the_others_where_they_were() {
    let config = RunConfig::default();
    let n = config.scenario().agents.len();
    let positions: Vec<Vector3<f64>> = (0..n).map(|i| Vector3::new(i as f64, 0.5, 0.7)).collect();
    let backend = StandbyLink::Sim.into_backend(&config, &positions, &[1, 2]).expect("backend");
    assert_eq!(backend.phase(0), crate::DronePhase::Landed);
    let down = backend.true_state(0).expect("truth").position_m;
    assert_eq!((down.x, down.z), (0.0, 0.0), "on the floor below where it was");
    for i in [1, 2] {
        assert_eq!(backend.phase(i), crate::DronePhase::Flying);
        assert_eq!(backend.true_state(i).expect("truth").position_m, positions[i]);
    }
}

#[test]
fn only_a_running_brswarm_bridge_counts_as_the_bridge() {
    // this test process is not brswarm-bridge; pid 0 and a free pid are nobody
    assert!(!bridge_running(std::process::id()));
    assert!(!bridge_running(0));
    assert!(!bridge_running(u32::MAX));
}

#[test]
fn the_last_known_position_prefers_truth_then_mocap_then_the_setpoint() {
    let starts = vec![Vector3::new(0.0, 0.0, 0.3); 4];
    let mut k = LastKnown::new(starts.clone());
    k.truth[0] = Some(Vector3::new(1.0, 0.0, 0.5));
    k.mocap[0] = Some(Vector3::new(2.0, 0.0, 0.5));
    k.mocap[1] = Some(Vector3::new(2.0, 0.0, 0.5));
    k.setpoint[1] = Some(Vector3::new(3.0, 0.0, 0.5));
    k.setpoint[2] = Some(Vector3::new(3.0, 0.0, 0.5));
    let p = k.positions();
    assert_eq!([p[0].x, p[1].x, p[2].x, p[3].x], [1.0, 2.0, 3.0, 0.0]);
    assert_eq!(finite([0.0, f64::NAN, 1.0]), None);
}
