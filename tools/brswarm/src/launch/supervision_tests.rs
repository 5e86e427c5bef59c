//! The launcher's supervision rules (`docs/safety.md`, "The launcher"): the watchdog (a
//! process is watched from its second heartbeat and hung once silent for longer than
//! `launch.watchdog_s`) and the landing wait.

use std::time::{Duration, Instant};

use brswarm_msgs::Health;

use super::{Watchdog, land_wait};

fn beat(pid: u32) -> Health {
    Health { pid, ..Health::ZERO }
}

const MS: Duration = Duration::from_millis(1);

#[test]
fn a_process_with_one_heartbeat_is_never_hung() {
    let mut w = Watchdog::new(2000 * MS);
    let t0 = Instant::now();
    w.on_health_at(&beat(7), t0);
    for s in [1, 2, 3, 30, 3600] {
        assert!(!w.is_hung(7, t0 + Duration::from_secs(s)), "hung after {s} s of one beat");
    }
    assert_eq!(w.silent_for(7, t0 + Duration::from_secs(5)), None, "not watched yet");
}

#[test]
fn from_the_second_heartbeat_silence_longer_than_the_timeout_is_hung() {
    let mut w = Watchdog::new(2000 * MS);
    let t0 = Instant::now();
    w.on_health_at(&beat(7), t0);
    w.on_health_at(&beat(7), t0 + 200 * MS);
    assert_eq!(w.silent_for(7, t0 + 1200 * MS), Some(1000 * MS));
    assert!(!w.is_hung(7, t0 + 2200 * MS), "exactly the timeout is not hung yet");
    assert!(w.is_hung(7, t0 + 2201 * MS));
    // a third beat starts the silence again
    w.on_health_at(&beat(7), t0 + 2100 * MS);
    assert!(!w.is_hung(7, t0 + 4000 * MS));
    assert!(w.is_hung(7, t0 + 4101 * MS));
}

#[test]
fn processes_are_watched_apart_and_a_forgotten_one_needs_two_beats_again() {
    let mut w = Watchdog::new(2000 * MS);
    let t0 = Instant::now();
    for pid in [7, 8] {
        w.on_health_at(&beat(pid), t0);
        w.on_health_at(&beat(pid), t0 + 100 * MS);
    }
    w.on_health_at(&beat(8), t0 + 3000 * MS);
    assert!(w.is_hung(7, t0 + 3000 * MS));
    assert!(!w.is_hung(8, t0 + 3000 * MS));
    w.forget(7);
    assert!(!w.is_hung(7, t0 + 3000 * MS), "forgotten");
    w.on_health_at(&beat(7), t0 + 3000 * MS);
    assert!(!w.is_hung(7, t0 + 9000 * MS), "one beat after a restart: not watched yet");
    assert!(!w.is_hung(99, t0 + 9000 * MS), "never heard of");
}

#[test]
fn the_landing_wait_is_the_bridges_own_limit_plus_5_s() {
    assert_eq!(land_wait(), Duration::from_secs_f64(brswarm_bridge::LAND_TIMEOUT_S + 5.0));
    assert_eq!(land_wait(), Duration::from_secs(35));
}
