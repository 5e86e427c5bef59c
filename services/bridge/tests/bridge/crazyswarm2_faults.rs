//! The crazyswarm2 backend against a faulty Crazyswarm2 stand-in (PyPI `cyclonedds`,
//! `tests/peers/crazyswarm2_server.py` with `--delay` / `--drop` / `--refuse` /
//! `--exit-after`), real DDS over loopback, one ROS domain per test:
//!
//! - (a) a slow `land` (2 s) of a streaming drone: the hand-over does not wait for it
//!   (one attempt, [`HANDOVER_S`]); the drone is landed by streamed setpoints that go
//!   down to the floor, then `notify_setpoints_stop`; the other drone's stream never
//!   stops, and the landing drone counts `Landed` only after the streamed descent;
//! - (b) a `notify_setpoints_stop` that is never answered: the same streamed landing;
//! - (c) a `land` of a drone under the high-level commander answered only from its 3rd
//!   request is retried until answered; one never answered is reported after the
//!   bounded attempts; `emergency` is not stuck behind it;
//! - (c') a hold of a streaming drone streams the hold point (no service call) and a
//!   `land` after it hands over: `land`, then `notify_setpoints_stop`;
//! - (d) the server disappearing mid-stream sets `lost` within 2 s;
//! - (e) a take-off that is never answered lands the drone (it may have lifted);
//! - (f) a server that still subscribes but answers nothing is `lost` after two
//!   unanswered calls in a row;
//! - (g) the lander's take-over (`assume_airborne`) makes `land` reach a drone this
//!   backend did not fly up;
//! - (h) the bridge service with no server at all exits with a clear error (no python
//!   needed).
//!
//! Needs the python venv (`BRSWARM_PYTHON`); without it a developer's run skips loudly
//! (`SKIPPED:`), under CI (`CI` set) it fails.

use std::sync::MutexGuard;
use std::time::{Duration, Instant};

use brswarm_bridge::crazyswarm2_fallback::{BELOW_FLOOR_M, HANDOVER_S};
use brswarm_bridge::{Backend, BackendError, Crazyswarm2Backend, Crazyswarm2Params, DronePhase, Setpoint};
use brswarm_ros2::{CallPolicy, DdsOptions};
use brswarm_test_kit::{Crazyswarm2Peer, TestRun, install_signal_handler, peer_python};
use nalgebra::Vector3;
use serde_json::Value;

/// The setpoint rate of the tests, Hz (`bridge.setpoint_hz` default).
const HZ: f64 = 50.0;
/// Take-off height, m; the drones sit at 0.45 m so a take-off lasts its 1 s minimum.
const HEIGHT_M: f64 = 0.5;

/// How long the Crazyswarm2 stand-in runs at most, s.
const PEER_TIMEOUT_S: u32 = 40;

use crate::SERIAL;

/// A domain of its own per test (`k` < 8), 20..=99: away from the other peer tests'
/// 100..=220.
fn domain(k: u16) -> u16 {
    20 + (std::process::id() % 10) as u16 * 8 + k
}

fn params(robots: &[&str], domain: u16, attempts: u32, timeout_ms: u64) -> Crazyswarm2Params {
    let xy = |i: usize| Vector3::new(i as f64, 0.0, 0.0);
    Crazyswarm2Params {
        names: robots.iter().map(|s| s.to_string()).collect(),
        initial_m: (0..robots.len()).map(|i| xy(i) + Vector3::new(0.0, 0.0, 0.45)).collect(),
        starts_m: (0..robots.len()).map(|i| xy(i) + Vector3::new(0.0, 0.0, HEIGHT_M)).collect(),
        floor_z_m: 0.0,
        group_mask: 0,
        policy: CallPolicy { attempts, attempt_timeout: Duration::from_millis(timeout_ms) },
        server_timeout: Duration::from_secs(20),
        dds: DdsOptions {
            domain_id: domain,
            only_networks: vec!["127.0.0.1".parse().unwrap()],
            ..DdsOptions::default()
        },
        publish_poses: false,
    }
}

/// The backend at 50 Hz on a clock starting at its creation.
struct Driver {
    backend: Crazyswarm2Backend,
    t0: Instant,
    ticks: u64,
}

impl Driver {
    fn connect(params: Crazyswarm2Params, peer: &Crazyswarm2Peer) -> Self {
        let backend = Crazyswarm2Backend::connect(params)
            .unwrap_or_else(|e| panic!("connect: {e}; peer log: {:?}", peer.events()));
        Self { backend, t0: Instant::now(), ticks: 0 }
    }

    fn now_s(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    /// One setpoint period: poll, then a hover setpoint for every drone in `stream`.
    fn tick(&mut self, stream: &[bool]) {
        self.ticks += 1;
        let next = self.t0 + Duration::from_secs_f64(self.ticks as f64 / HZ);
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let t = self.now_s();
        self.backend.poll(t).expect("poll");
        let sps: Vec<Option<Setpoint>> = stream
            .iter()
            .enumerate()
            .map(|(i, on)| {
                on.then(|| Setpoint {
                    position_m: Vector3::new(i as f64, 0.0, HEIGHT_M),
                    velocity_m_s: Vector3::zeros(),
                    acceleration_m_s2: Vector3::zeros(),
                })
            })
            .collect();
        self.backend.send_setpoints(&sps).expect("send_setpoints");
    }

    /// Ticks until `done` holds, at most `timeout_s`; false on timeout.
    fn tick_until(
        &mut self,
        stream: &[bool],
        timeout_s: f64,
        mut done: impl FnMut(&Crazyswarm2Backend) -> bool,
    ) -> bool {
        let t = Instant::now();
        while t.elapsed().as_secs_f64() < timeout_s {
            self.tick(stream);
            if done(&self.backend) {
                return true;
            }
        }
        false
    }

    /// Takes every drone off and ticks until all are flying, streaming setpoints from
    /// the tick they are (the drones are then under the low-level commander).
    fn fly_all(&mut self) {
        self.fly_all_streaming(true);
    }

    /// Takes every drone off and ticks until all are flying; `stream`: setpoints from
    /// then on, else none (the drones stay under the high-level commander).
    fn fly_all_streaming(&mut self, stream: bool) {
        let n = self.backend.agent_count();
        for a in 0..n {
            self.backend.takeoff(a, HEIGHT_M).unwrap();
            assert_eq!(self.backend.phase(a), DronePhase::TakingOff, "a queued take-off is TakingOff");
        }
        let all = vec![stream; n];
        let ok = self.tick_until(&all, 8.0, |b| (0..n).all(|a| b.phase(a) == DronePhase::Flying));
        assert!(ok, "drones not flying after take-off: {:?}", self.backend.link());
    }
}

/// One fault test's set-up, or `None` without the python venv (see [`peer_python`]):
/// the lock of the timed tests, the stand-in for `robots` with `faults` on test `k`'s
/// domain, and the backend connected to it with `attempts` per call of `timeout_ms` (ms)
/// each. (Bind them in this order: the backend is dropped first, landing what flies.)
fn start(
    k: u16,
    robots: &[&str],
    faults: &[&str],
    attempts: u32,
    timeout_ms: u64,
) -> Option<(MutexGuard<'static, ()>, Crazyswarm2Peer, Driver)> {
    let python = peer_python("cyclonedds")?;
    let serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let d = domain(k);
    let peer = Crazyswarm2Peer::start(&python, robots, d, PEER_TIMEOUT_S, faults);
    let drv = Driver::connect(params(robots, d, attempts, timeout_ms), &peer);
    Some((serial, peer, drv))
}

fn services<'a>(ev: &'a [Value], name: &str) -> Vec<&'a Value> {
    ev.iter().filter(|e| e["kind"] == "service" && e["service"] == name).collect()
}

fn t(e: &Value) -> f64 {
    e["t"].as_f64().unwrap()
}

/// Asserts that `robot` was handed over once: one `land`, then one
/// `notify_setpoints_stop`; the `land`.
fn handed_over_once<'a>(ev: &'a [Value], robot: &str) -> Vec<&'a Value> {
    let notify = services(ev, &format!("/{robot}/notify_setpoints_stop"));
    let land = services(ev, &format!("/{robot}/land"));
    assert!(notify.len() == 1 && land.len() == 1, "{robot}: {notify:?} {land:?}");
    assert!(t(notify[0]) > t(land[0]), "{robot}: notify_setpoints_stop before land");
    land
}

/// `robot`'s streamed setpoints at the server after time `from` (s, its log): their
/// times and heights.
fn stream_after(ev: &[Value], robot: &str, from: f64) -> Vec<(f64, f64)> {
    ev.iter()
        .filter(|e| e["kind"] == "full_state" && e["robot"] == robot && t(e) > from)
        .map(|e| (t(e), e["pos"][2].as_f64().unwrap()))
        .collect()
}

/// Asserts that `robot` was landed by streamed setpoints after its `land` request:
/// heights that never rise, from the flight height down to [`BELOW_FLOOR_M`] under the
/// floor, the stream's first setpoint before the firmware's 0.5 s level-out counted from
/// the `land` request (the stand-in's receive times: what a Crazyflie lives through; the
/// backend's own deadline is [`HANDOVER_S`]), then `notify_setpoints_stop` after the last
/// one. Returns the streamed count.
fn streamed_landing(ev: &[Value], robot: &str) -> usize {
    let land = services(ev, &format!("/{robot}/land"));
    assert!(!land.is_empty(), "{robot}: no land");
    let from = t(land[0]);
    let stream = stream_after(ev, robot, from);
    assert!(stream.len() >= 50, "{robot}: {} streamed setpoints after land", stream.len());
    let gap = stream[0].0 - from;
    eprintln!("{robot}: the streamed landing began {gap:.3} s after land (deadline {HANDOVER_S} s)");
    assert!(gap < 0.5, "{robot}: the streamed landing began {gap:.3} s after land: a level-out");
    assert!(stream.windows(2).all(|w| w[1].1 <= w[0].1 + 1e-9), "{robot}: the descent rose: {stream:?}");
    assert!((stream[0].1 - HEIGHT_M).abs() < 0.05, "{robot}: starts at {:.3} m", stream[0].1);
    let last = stream.last().unwrap();
    assert!((last.1 + BELOW_FLOOR_M).abs() < 1e-6, "{robot}: ends at {:.3} m", last.1);
    let notify = services(ev, &format!("/{robot}/notify_setpoints_stop"));
    assert!(notify.iter().any(|n| t(n) > last.0), "{robot}: no notify_setpoints_stop after the stream");
    stream.len()
}

#[test]
fn a_slow_land_falls_back_to_a_streamed_landing_and_never_slows_the_stream() {
    let Some((_serial, mut peer, mut drv)) = start(0, &["cf1", "cf2"], &["--delay", "/cf1/land=2"], 5, 500) else {
        return;
    };
    drv.fly_all();
    let both = [true, true];
    for _ in 0..15 {
        drv.tick(&both);
    }
    // cf1 lands (land answered after 2 s at the server) while cf2 keeps streaming.
    let answered_before = drv.backend.link().answered_calls;
    let t_land = Instant::now();
    drv.backend.land(0).unwrap();
    // land() does not wait for the server: nothing was answered when it returned
    assert_eq!(drv.backend.link().answered_calls, answered_before, "land() waited for an answer");
    assert_eq!(drv.backend.phase(0), DronePhase::Landing);
    let cf2_only = [false, true];
    let mut landed_at: Option<Instant> = None;
    while t_land.elapsed() < Duration::from_secs(9) && landed_at.is_none() {
        drv.tick(&cf2_only);
        match drv.backend.phase(0) {
            DronePhase::Landing => {}
            DronePhase::Landed => landed_at = Some(Instant::now()),
            p => panic!("cf1 is {p:?} while landing"),
        }
        assert_eq!(drv.backend.phase(1), DronePhase::Flying);
    }
    let link = drv.backend.link();
    let landed = landed_at.unwrap_or_else(|| panic!("cf1 not landed: {link:?}"));
    // One failure, the hand-over's (its deadline, not the call's timeout, decides).
    assert_eq!(link.failed_calls, 1, "{link:?}");
    assert!(link.last_error.as_deref().is_some_and(|e| e.contains("land of cf1")), "{link:?}");
    let mut reports = Vec::new();
    drv.backend.take_reports(&mut reports);
    assert!(reports.iter().any(|r| r.contains("cf1") && r.contains("streamed setpoints")), "{reports:?}");
    // Landed only after the streamed descent: 0.25 s hand-over, (0.5 + 0.05) / 0.25 m/s
    // = 2.2 s down, 0.3 s on the floor, 0.2 s settle (a lower bound: no machine is faster).
    let landing_s = landed.duration_since(t_land).as_secs_f64();
    assert!(landing_s >= HANDOVER_S + 2.2 + 0.3 + 0.2 - 0.05, "Landed after {landing_s:.2} s");
    // Dropping the backend lands cf2, still flying, and waits for the answers.
    drop(drv);
    let ev = peer.stop();
    handed_over_once(&ev, "cf2"); // by the drop
    let n = streamed_landing(&ev, "cf1");
    eprintln!("cf1: {n} streamed landing setpoints");
    assert_eq!(services(&ev, "/cf1/land").len(), 1, "the hand-over's land has one attempt");
    // cf2's setpoints kept arriving at the server while cf1's land was pending there.
    let land = t(services(&ev, "/cf1/land")[0]);
    let reply = ev.iter().find(|e| e["kind"] == "reply" && e["service"] == "/cf1/land").expect("land answered late");
    let during = stream_after(&ev, "cf2", land).iter().filter(|(x, _)| *x < t(reply)).count();
    assert!(during >= 10, "{during} cf2 setpoints while cf1's land was pending");
}

#[test]
fn a_hold_of_a_streaming_drone_is_streamed_and_a_land_after_it_hands_over() {
    let Some((_serial, mut peer, mut drv)) = start(7, &["cf1"], &[], 3, 300) else { return };
    drv.fly_all();
    for _ in 0..10 {
        drv.tick(&[true]);
    }
    let hold_m = Vector3::new(0.1, 0.2, HEIGHT_M + 0.1);
    let streamed = drv.backend.stats().full_states;
    drv.backend.hold(0, hold_m).unwrap();
    assert_eq!(drv.backend.link().pending_calls, 0, "a streamed hold calls no service");
    for _ in 0..25 {
        drv.tick(&[false]); // the bridge sends nothing: the backend streams the hold
    }
    assert!(drv.backend.stats().full_states >= streamed + 25, "{:?}", drv.backend.stats());
    assert_eq!(drv.backend.phase(0), DronePhase::Flying);
    drv.backend.land(0).unwrap();
    let landed = drv.tick_until(&[false], 6.0, |b| b.phase(0) == DronePhase::Landed);
    assert!(landed, "cf1 did not land: {:?}", drv.backend.link());
    assert_eq!(drv.backend.link().failed_calls, 0, "{:?}", drv.backend.link());
    drop(drv);
    let ev = peer.stop();
    let land = handed_over_once(&ev, "cf1");
    assert!(
        services(&ev, "/cf1/go_to").iter().all(|g| t(g) < t(land[0]) - 0.5),
        "a hold of a streaming drone calls no go_to"
    );
    let held: Vec<&Value> = ev
        .iter()
        .filter(|e| e["kind"] == "full_state" && e["robot"] == "cf1" && e["pos"][0].as_f64() == Some(0.1))
        .collect();
    assert!(held.len() >= 24, "{} hold setpoints streamed", held.len());
    assert!(held.iter().all(|e| e["pos"][2].as_f64() == Some(HEIGHT_M + 0.1) && e["vel"][2].as_f64() == Some(0.0)));
    assert!(stream_after(&ev, "cf1", t(land[0])).is_empty(), "nothing streamed after the hand-over's land");
}

#[test]
fn an_unanswered_notify_falls_back_to_a_streamed_landing() {
    let Some((_serial, mut peer, mut drv)) = start(1, &["cf1"], &["--drop", "notify_setpoints_stop"], 3, 300) else {
        return;
    };
    drv.fly_all();
    for _ in 0..10 {
        drv.tick(&[true]);
    }
    drv.backend.land(0).unwrap();
    let landed = drv.tick_until(&[false], 6.0, |b| b.phase(0) == DronePhase::Landed);
    let link = drv.backend.link();
    let mut reports = Vec::new();
    drv.backend.take_reports(&mut reports);
    assert!(landed, "cf1 did not land: {link:?} {reports:?}");
    assert!(link.failed_calls >= 1, "{link:?}");
    assert!(
        reports.iter().any(|r| r.contains("notify_setpoints_stop unanswered") && r.contains("streamed setpoints")),
        "{reports:?}"
    );
    drop(drv);
    let ev = peer.stop();
    assert_eq!(services(&ev, "/cf1/land").len(), 1, "land called once, answered: {ev:?}");
    streamed_landing(&ev, "cf1");
}

#[test]
fn land_is_retried_and_its_failure_reported() {
    // cf1's land answers from its 3rd request on; cf2's never.
    let Some((_serial, mut peer, mut drv)) =
        start(2, &["cf1", "cf2"], &["--refuse", "/cf1/land=2", "--drop", "/cf2/land"], 4, 300)
    else {
        return;
    };
    drv.fly_all_streaming(false); // under the high-level commander: land alone, retried
    drv.backend.land(0).unwrap();
    drv.backend.land(1).unwrap();
    let ok = drv.tick_until(&[false, false], 6.0, |b| b.phase(0) == DronePhase::Landed && b.link().failed_calls >= 1);
    let link = drv.backend.link();
    assert!(ok, "{link:?}");
    assert_eq!(drv.backend.phase(1), DronePhase::Landing, "an unanswered land is not Landed");
    assert_eq!(link.failed_calls, 1, "{link:?}");
    let err = link.last_error.clone().unwrap();
    assert!(err.contains("land of cf2") && err.contains("4 attempts"), "{err}");
    assert!(link.lost.is_none(), "{link:?}");
    let mut reports = Vec::new();
    drv.backend.take_reports(&mut reports);
    assert!(reports.iter().any(|r| r.contains("land of cf2")), "{reports:?}");

    // Land cf2 again (its land pending at the server) and stop everything: the
    // emergency is not queued behind it.
    drv.backend.land(1).unwrap();
    assert!(drv.backend.link().pending_calls >= 1);
    drv.backend.emergency().expect("emergency answered");
    assert_eq!(drv.backend.link().pending_calls, 0);
    drop(drv);
    let ev = peer.stop();
    assert_eq!(services(&ev, "/cf1/land").len(), 3, "cf1: two unanswered lands, then the answered one");
    // The emergency was not queued behind cf2's pending land: that land made one attempt
    // of its bounded 4 (queued, it would have made them all before the emergency).
    assert_eq!(services(&ev, "/cf2/land").len(), 4 + 1, "cf2: the bounded 4 attempts, then the second land");
    assert_eq!(services(&ev, "/all/emergency").len(), 1);
}

#[test]
fn server_disappearing_mid_stream_sets_lost() {
    let Some((_serial, mut peer, mut drv)) = start(3, &["cf1"], &["--exit-after", "4"], 2, 300) else { return };
    drv.fly_all();
    assert!(drv.backend.link().lost.is_none());
    // Stream until the server is gone and the backend says so.
    let (mut gone_at, mut lost_at) = (None, None);
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(10) && lost_at.is_none() {
        drv.tick(&[true]);
        if gone_at.is_none() && peer.exited() {
            gone_at = Some(Instant::now());
        }
        if drv.backend.link().lost.is_some() {
            lost_at = Some(Instant::now());
        }
    }
    let link = drv.backend.link();
    let gone = gone_at.expect("the peer exits after 4 s");
    let lost = lost_at.unwrap_or_else(|| panic!("lost not set: {link:?}"));
    // The peer deletes its participant 0.1 s before it exits. (How soon the loss is seen
    // is this machine's: the test waits up to 10 s for it, and prints it.)
    let detect_s = lost.saturating_duration_since(gone).as_secs_f64() + 0.1;
    eprintln!("server loss detected {detect_s:.2} s after it left: {:?}", link.lost);
    assert!(link.lost.as_deref().unwrap().contains("cmd_full_state"), "{link:?}");
    let mut reports = Vec::new();
    drv.backend.take_reports(&mut reports);
    assert!(reports.iter().any(|r| r.contains("link lost")), "{reports:?}");
    // Landing without a server: bounded (it returns), and reported.
    let e = drv.backend.shutdown().expect_err("no server to land with");
    assert!(matches!(&e, BackendError::LandUnconfirmed { drones, .. } if drones == &["cf1".to_string()]), "{e}");
}

#[test]
fn unanswered_takeoff_lands_the_drone() {
    let Some((_serial, mut peer, mut drv)) = start(4, &["cf1"], &["--drop", "takeoff"], 2, 300) else { return };
    drv.backend.takeoff(0, HEIGHT_M).unwrap();
    let mut phases = vec![drv.backend.phase(0)];
    let landed = drv.tick_until(&[true], 6.0, |b| {
        let p = b.phase(0);
        if phases.last() != Some(&p) {
            phases.push(p);
        }
        p == DronePhase::Landed
    });
    let link = drv.backend.link();
    assert!(landed, "{phases:?} {link:?}");
    assert_eq!(phases, [DronePhase::TakingOff, DronePhase::Landing, DronePhase::Landed], "{link:?}");
    assert_eq!(link.failed_calls, 1);
    let err = link.last_error.unwrap();
    assert!(err.contains("takeoff of cf1") && err.contains("landing the drone"), "{err}");
    assert_eq!(drv.backend.stats().full_states, 0, "no setpoint to a drone that never flew");
    drop(drv);
    let ev = peer.stop();
    assert_eq!(services(&ev, "/cf1/takeoff").len(), 2);
    let land = services(&ev, "/cf1/land");
    assert_eq!(land.len(), 1);
    assert!(services(&ev, "/cf1/notify_setpoints_stop").is_empty(), "nothing was streamed: no notify");
}

#[test]
fn a_server_that_answers_nothing_is_lost() {
    let Some((_serial, mut peer, mut drv)) = start(5, &["cf1", "cf2"], &["--drop", "land"], 2, 200) else {
        return;
    };
    drv.fly_all_streaming(false);
    let t = Instant::now();
    drv.backend.land(0).unwrap();
    drv.backend.land(1).unwrap();
    let lost = drv.tick_until(&[false, false], 3.0, |b| b.link().lost.is_some());
    let link = drv.backend.link();
    assert!(lost, "{link:?}");
    eprintln!("silent server lost after {:.2} s: {:?}", t.elapsed().as_secs_f64(), link.lost);
    // each land: 2 × 0.2 s; lost at the second failure in a row
    assert!(t.elapsed() >= Duration::from_millis(350), "{:?}", t.elapsed());
    assert_eq!(link.failed_calls, 2);
    let why = link.lost.unwrap();
    assert!(why.contains("2 service calls in a row") && why.contains("land of cf"), "{why}");
    assert_eq!(drv.backend.phase(0), DronePhase::Landing, "never Landed without an answer");
    drop(drv);
    let ev = peer.stop();
    assert!(services(&ev, "/cf1/land").len() >= 2);
}

#[test]
fn a_drone_taken_over_as_airborne_is_landed() {
    let Some((_serial, mut peer, mut drv)) = start(6, &["cf1"], &[], 3, 300) else { return };
    assert_eq!(drv.backend.phase(0), DronePhase::Landed);
    assert!(drv.backend.assume_airborne(0, Vector3::new(0.5, 0.0, f64::NAN)).is_err(), "NaN is an error");
    assert!(drv.backend.assume_airborne(3, Vector3::zeros()).is_err(), "unknown agent is an error");
    drv.backend.assume_airborne(0, Vector3::new(0.5, 0.0, 1.0)).unwrap();
    assert_eq!(drv.backend.phase(0), DronePhase::Flying);
    drv.backend.land(0).unwrap();
    let landed = drv.tick_until(&[false], 6.0, |b| b.phase(0) == DronePhase::Landed);
    assert!(landed, "{:?}", drv.backend.link());
    drop(drv);
    let ev = peer.stop();
    let land = handed_over_once(&ev, "cf1");
    // From 1.0 m at 0.25 m/s: (1.0 - 0.04) / 0.25 = 3.84 s.
    let dur = &land[0]["request"]["duration"];
    assert_eq!((dur["sec"].as_i64(), dur["nanosec"].as_i64().map(|n| n / 10_000_000)), (Some(3), Some(84)), "{dur}");
}

#[test]
fn a_crazyswarm2_backend_without_a_server_exits_with_a_clear_error() {
    install_signal_handler();
    let run = TestRun::new("test-bridge-noserver");
    let sets = [
        "bridge.backend=crazyswarm2",
        "mocap.source=poses",
        "bridge.server_timeout_s=1",
        "bridge.dds_interface=\"127.0.0.1\"",
    ];
    let err = brswarm_bridge::run(&run.args(&run.write_config(""), &sets)).unwrap_err();
    assert!(err.to_string().contains("/all/emergency did not appear"), "{err}");
}
