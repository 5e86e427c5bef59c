//! The bridge integration tests, one binary (one link, one harness: the tests of every
//! file below share its threads). Each module is one file of tests.

/// The tests that fly the Crazyswarm2 stand-in, one at a time across the modules: they
/// read rates and gaps from the stand-in's log, which another stand-in's load would skew.
pub static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The robots of the firmware stand-in tests that fly three drones.
pub const THREE: [&str; 3] = ["cf1", "cf2", "cf3"];

/// [`THREE`] on the floor at x = 0, 1, 2 m, started 0.5 m above, behind the stand-in on
/// `domain` over loopback: their backend's parameters (5 attempts of 500 ms, the server
/// waited for 20 s, no `/poses`) and the stand-in's `--initial` values.
pub fn three_on_the_floor(domain: u16) -> (brswarm_bridge::Crazyswarm2Params, Vec<String>) {
    use brswarm_ros2::{CallPolicy, DdsOptions};
    use nalgebra::Vector3;
    use std::time::Duration;
    let at = |i: usize| Vector3::new(i as f64, 0.0, 0.0);
    let params = brswarm_bridge::Crazyswarm2Params {
        names: THREE.iter().map(|s| s.to_string()).collect(),
        initial_m: (0..3).map(at).collect(),
        starts_m: (0..3).map(|i| at(i) + Vector3::new(0.0, 0.0, 0.5)).collect(),
        floor_z_m: 0.0,
        group_mask: 0,
        policy: CallPolicy { attempts: 5, attempt_timeout: Duration::from_millis(500) },
        server_timeout: Duration::from_secs(20),
        dds: DdsOptions {
            domain_id: domain,
            only_networks: vec!["127.0.0.1".parse().unwrap()],
            ..DdsOptions::default()
        },
        publish_poses: false,
    };
    let initial = (0..3).map(|i| format!("{}={i},0,0", THREE[i])).collect();
    (params, initial)
}

mod conformance;
mod crazyswarm2_faults;
mod poses_out;
mod robot_status;
mod standby_lander;
