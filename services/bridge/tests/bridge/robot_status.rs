//! The drones' own status against the Crazyswarm2 stand-in with its simulated firmware
//! (`tests/peers/crazyswarm2_server.py --firmware`, `/<name>/status` at 1 Hz, the
//! firmware's battery model): the [`Bridge`] over the [`Crazyswarm2Backend`], real DDS
//! over loopback, three robots taken off without plans (they hover at their starts under
//! the high-level commander):
//!
//! - `--battery cf2=3.1` (below `safety.battery_land_v` = 3.2 V): cf2 lands for
//!   `battery-low` before the firmware's own cut-off (the stand-in's truth never has it
//!   shut down); cf1 and cf3 fly on;
//! - `--status-stop cf2=2`: cf2's status stops 2 s after the server is up; it lands for
//!   `status-lost`, no earlier than `safety.link_lost_s` after its last status on the
//!   bridge's clock; cf1 and cf3 fly on.
//!
//! Needs the python venv (`BRSWARM_PYTHON`), as `crazyswarm2_faults.rs`.

use std::time::{Duration, Instant};

use brswarm_bridge::{Backend, Bridge, BridgeParams, Crazyswarm2Backend};
use brswarm_msgs::{BridgeSetpoints, MAX_AGENTS, SafetyReason, SafetyState};
use brswarm_test_kit::{Crazyswarm2Peer, peer_python};

use crate::SERIAL;

use crate::{THREE as ROBOTS, three_on_the_floor};

/// A domain of its own per test (`k` < 2), 4..=17: below every other peer test's.
fn domain(k: u16) -> u16 {
    4 + (std::process::id() % 7) as u16 * 2 + k
}

/// What a run saw: the last safety report, cf2's last status time before its landing
/// (bridge clock, s) and when its landing began (bridge clock, s).
struct Seen {
    report: brswarm_msgs::SafetyReport,
    cf2_last_status_s: Option<f64>,
    cf2_landing_s: Option<f64>,
    truth: Vec<serde_json::Value>,
}

/// The three robots at x = 0, 1, 2 m on the floor, started at 0.5 m; the bridge driven
/// at 50 Hz on its own clock (zero at the connect) for `flight_s` after the take-off.
fn fly(k: u16, options: &[&str], flight_s: f64) -> Option<Seen> {
    let python = peer_python("cyclonedds")?;
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let d = domain(k);
    let (cs2, initial) = three_on_the_floor(d);
    let mut args: Vec<&str> = Vec::new();
    for a in &initial {
        args.extend(["--initial", a.as_str()]);
    }
    args.extend_from_slice(options);
    let mut peer = Crazyswarm2Peer::start_firmware(&python, &ROBOTS, d, 60, &args);
    let mut config = brswarm_config::RunConfig::default();
    config.scenario.agents = 3;
    let mut params = BridgeParams::from_config(&config);
    params.starts = cs2.starts_m.clone();
    params.takeoff_height_m = 0.5;
    let backend = Crazyswarm2Backend::connect(cs2).unwrap_or_else(|e| panic!("connect: {e}; {:?}", peer.events()));
    let t0 = Instant::now();
    let ns = |i: Instant| i.duration_since(t0).as_nanos() as u64;
    let mut bridge = Bridge::new(backend, params, 0).expect("bridge");
    bridge.take_off_waiting().expect("take-off");
    let mut out = BridgeSetpoints::ZERO;
    let (mut cf2_last_status_s, mut cf2_landing_s) = (None, None);
    let mut ticks = 0u64;
    let mut flying_since: Option<Instant> = None;
    loop {
        ticks += 1;
        let next = t0 + Duration::from_secs_f64(ticks as f64 / 50.0);
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let now = ns(Instant::now());
        bridge.poll(now).expect("poll");
        bridge.tick(now, &mut out).expect("tick");
        if cf2_landing_s.is_none() {
            cf2_last_status_s = bridge.backend().robot_status(1).map(|s| s.received_s);
            if bridge.safety().state(1) == Ok(SafetyState::Landing) {
                cf2_landing_s = Some(bridge.time_s(bridge.safety().since_mono_ns[1]));
            }
        }
        let up = [0, 2].iter().all(|i| bridge.backend().phase(*i) == brswarm_bridge::DronePhase::Flying);
        if up {
            flying_since.get_or_insert_with(Instant::now);
        }
        // (a bound on how long the test waits, not a timing of the bridge)
        if flying_since.is_some_and(|t| t.elapsed().as_secs_f64() > flight_s) || t0.elapsed().as_secs() > 40 {
            break;
        }
    }
    let report = *bridge.safety();
    drop(bridge); // lands what flies
    let truth = peer.truth();
    peer.stop();
    Some(Seen { report, cf2_last_status_s, cf2_landing_s, truth })
}

/// cf1 and cf3 flew on: still flying, no reason, statuses with their full batteries.
fn others_flew_on(r: &brswarm_msgs::SafetyReport) {
    for i in [0, 2] {
        assert_eq!(r.state(i), Ok(SafetyState::Flying), "{} flies on", ROBOTS[i]);
        assert_eq!(r.reason(i), Ok(SafetyReason::None), "{}", ROBOTS[i]);
        assert!(r.battery_v[i] > 3.8, "{}: {} V in bridge/safety", ROBOTS[i], r.battery_v[i]);
    }
    assert_eq!(r.battery_v[3..MAX_AGENTS].iter().sum::<f32>(), 0.0);
}

#[test]
fn a_low_battery_at_the_standin_lands_cf2_for_battery_low_while_the_others_fly_on() {
    let Some(seen) = fly(0, &["--battery", "cf2=3.1"], 6.0) else { return };
    let r = &seen.report;
    assert!(seen.cf2_landing_s.is_some(), "cf2 never landed");
    assert_eq!(r.reason(1), Ok(SafetyReason::BatteryLow));
    assert!(matches!(r.state(1), Ok(SafetyState::Landing | SafetyState::Landed)), "{:?}", r.state(1));
    assert!(r.battery_v[1] > 0.0 && r.battery_v[1] < 3.2, "cf2 at {} V in bridge/safety", r.battery_v[1]);
    others_flew_on(r);
    // landed before the firmware shut it down (below 3.0 V for 5 s: it would have fallen)
    let shut_down = seen.truth.iter().any(|e| e["robot"] == "cf2" && e.to_string().contains("shutdown"));
    assert!(!shut_down, "cf2's firmware shut it down: {:?}", seen.truth.iter().filter(|e| e["robot"] == "cf2").count());
}

#[test]
fn a_status_stopping_at_the_standin_lands_cf2_for_status_lost_while_the_others_fly_on() {
    let Some(seen) = fly(1, &["--status-stop", "cf2=2"], 7.0) else { return };
    let r = &seen.report;
    let landing = seen.cf2_landing_s.expect("cf2 landed");
    assert_eq!(r.reason(1), Ok(SafetyReason::StatusLost));
    let last = seen.cf2_last_status_s.expect("cf2 had a status before it stopped");
    // the bridge's own clock: not before safety.link_lost_s (3 s) after its last status
    assert!(landing - last > 3.0, "cf2 landed {:.3} s after its last status", landing - last);
    others_flew_on(r);
}
