//! The mocap's poses to the drones' estimators (`bridge.publish_poses`): with
//! `mocap.source = "natnet"` brswarm reads Motive itself, so the bridge publishes each
//! frame's tracked poses on `/poses` as `motion_capture_tracking` would, for the
//! Crazyswarm2 server to feed the drones' estimators. Against the firmware stand-in
//! reading `/poses` (`tests/peers/crazyswarm2_server.py --firmware --external-poses`:
//! each drone's estimate follows its latest pose), real DDS over loopback, the
//! [`Bridge`] over the [`Crazyswarm2Backend`]: the tracked drones get their poses, the
//! untracked one none; and the config decides when it publishes.
//!
//! Needs the python venv (`BRSWARM_PYTHON`), as `crazyswarm2_faults.rs`.

use std::time::{Duration, Instant};

use brswarm_bridge::{Bridge, BridgeParams, Crazyswarm2Backend, Crazyswarm2Params};
use brswarm_config::{BridgeBackend, MocapSource, RunConfig};
use brswarm_msgs::MocapState;
use brswarm_test_kit::{Crazyswarm2Peer, peer_python, poll_until};

use crate::SERIAL;

use crate::{THREE as ROBOTS, three_on_the_floor};

/// Three drones on the floor at x = 0, 1, 2 m.
fn config(source: MocapSource) -> RunConfig {
    let mut c = RunConfig::default();
    c.scenario.agents = 3;
    c.bridge.backend = BridgeBackend::Crazyswarm2;
    c.mocap.source = source;
    c
}

#[test]
fn the_poses_go_out_only_when_brswarm_reads_natnet_itself_outside_a_dry_run() {
    let publishes = |c: &RunConfig| Crazyswarm2Params::from_config(c).expect("params").publish_poses;
    assert!(publishes(&config(MocapSource::Natnet)));
    // motion_capture_tracking publishes /poses already: brswarm only reads it
    assert!(!publishes(&config(MocapSource::Poses)));
    let mut dry = config(MocapSource::Natnet);
    dry.bridge.dry_run = true; // its mocap is simulated: never to a real drone
    assert!(!publishes(&dry));
    let mut off = config(MocapSource::Natnet);
    off.bridge.publish_poses = false;
    assert!(!publishes(&off));
}

#[test]
fn the_tracked_drones_estimators_get_their_natnet_poses_over_the_server() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let d = 200 + (std::process::id() % 20) as u16;
    let (cs2, initial) = three_on_the_floor(d);
    let mut args: Vec<&str> = vec!["--external-poses"];
    for a in &initial {
        args.extend(["--initial", a.as_str()]);
    }
    let peer = Crazyswarm2Peer::start_firmware(&python, &ROBOTS, d, 60, &args);
    let config = config(MocapSource::Natnet);
    let cs2 = Crazyswarm2Params { publish_poses: true, ..cs2 };
    let backend = Crazyswarm2Backend::connect(cs2).unwrap_or_else(|e| panic!("connect: {e}; {:?}", peer.events()));
    let mut bridge = Bridge::new(backend, BridgeParams::from_config(&config), 0).expect("bridge");
    let t0 = Instant::now();
    // 2 s of NatNet frames at 100 Hz: cf1 and cf2 tracked 2 cm off where they sit (so the
    // estimate visibly follows the pose, not the truth), cf3 not tracked
    let frames = 200u64;
    for k in 0..frames {
        let mut m = MocapState { n_agents: 3, frame: k, ..MocapState::ZERO };
        for i in 0..2 {
            m.valid[i] = true;
            m.position_m[i] = [i as f64 + 0.02, 0.0, 0.0];
        }
        let now = t0.elapsed().as_nanos() as u64;
        m.header.mono_ns = now;
        bridge.on_mocap(&m, now);
        bridge.poll(now).expect("poll");
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(bridge.backend().stats().poses, frames, "one /poses message per frame");
    assert_eq!(bridge.errors(), 0, "{:?}", bridge.last_error());
    // the stand-in's count per robot, each second (a bound on how long the test waits)
    let last =
        |robot: &str| peer.truth().into_iter().rev().find(|l| l["kind"] == "external-poses" && l["robot"] == robot);
    let cf1 = poll_until(Duration::from_secs(10), || last("cf1").filter(|l| l["count"].as_u64() >= Some(frames / 2)))
        .unwrap_or_else(|| panic!("cf1 got too few poses: {:?}", last("cf1")));
    assert_eq!(cf1["last"], serde_json::json!([0.02, 0.0, 0.0]), "{cf1}");
    let cf2 = last("cf2").expect("cf2's line");
    assert!(cf2["count"].as_u64() >= Some(frames / 2), "{cf2}");
    assert_eq!(cf2["last"], serde_json::json!([1.02, 0.0, 0.0]), "{cf2}");
    let cf3 = last("cf3").expect("cf3's line");
    assert_eq!(cf3["count"], 0, "the untracked drone gets no pose: {cf3}");
}
