//! The standby lander (`brswarm-bridge --standby`) against the Crazyswarm2 stand-in
//! (`tests/peers/crazyswarm2_server.py`, PyPI `cyclonedds`) in a **dry run**
//! (`configs/lab-6cf-swap.toml`, `bridge.backend = "crazyswarm2"`, `bridge.dry_run`): the
//! bridge and the standby lander run as real processes, this test publishes hover plans
//! so that the bridge streams `cmd_full_state` to all six robots, then the bridge is
//! SIGKILLed (or SIGSTOPped) mid-stream.
//!
//! Checked from the stand-in's log: every robot's `land`, then its `notify_setpoints_stop`
//! (the hand-over to that landing), come within 0.4 s of its last `cmd_full_state` (issue
//! #22's acceptance; the firmware levels a drone out after 500 ms without setpoints), and
//! no further setpoint (no streamed fallback was needed), no `takeoff` or `go_to` after the stream
//! stopped, every high-level command to the dry-run group. Those are the **recorded
//! timestamps of a peer** (the stand-in's receive times), not a timing assertion on the
//! speed of our code: they state what a Crazyflie would have lived through. From the bus:
//! the lander's `bridge/safety` names `bridge-lost` and ends with every drone landed. The
//! SIGSTOP case also checks the fencing: the stopped bridge dies of the lander's SIGKILL.
//!
//! The sim backend (no python): a SIGKILLed bridge's simulated drones are landed by the
//! standby from their last truth (reason `bridge-lost`, on the floor in the lander's
//! `sim/truth`), and a bridge that lands everything on `control` Stop and exits leaves
//! the standby nothing to do (it exits 0, never publishing `bridge/safety`).
//!
//! Needs the built binaries (`cargo build --workspace --bins`); the dry-run tests need
//! the python venv (`BRSWARM_PYTHON`) and skip loudly (`SKIPPED:`) without it.

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::process::{Child, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use brswarm_msgs::{Bus, Health, Plan, ProcessKind, SafetyReason, SafetyReport, SafetyState, monotonic_ns, topic};
use brswarm_test_kit::{Crazyswarm2Peer, KillOnDrop, TestRun, bin_dir, peer_python, service_command, workspace};
use serde_json::Value;

const ROBOTS: [&str; 6] = ["cf1", "cf2", "cf3", "cf4", "cf5", "cf6"];
/// The lab-6cf-swap starts, m.
const STARTS: [[f64; 3]; 6] =
    [[-1.0, -1.5, 0.5], [0.0, -1.5, 0.5], [1.0, -1.5, 0.5], [-1.0, 1.5, 0.5], [0.0, 1.5, 0.5], [1.0, 1.5, 0.5]];
/// Issue #22: the landing reaches every robot within this of its last setpoint, s.
const HANDOVER_BOUND_S: f64 = 0.4;

use crate::SERIAL;

/// One ROS domain per test, 100..=119 (the dry-run tests use 150..=220, the fault tests 20..=99).
fn domain(k: u16) -> u16 {
    100 + (std::process::id() % 10) as u16 * 2 + k
}

/// Publishes a hover plan (every agent at its start) every 100 ms until told to stop.
fn plan_publisher(run_id: String, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let bus = Bus::open(&run_id, "test-planner").expect("bus");
        let plans = bus.publisher(topic::PLAN).expect("plan publisher");
        let mut cycle = 0;
        while !stop.load(Ordering::SeqCst) {
            cycle += 1;
            let mut plan = Plan { n_agents: 6, horizon: 10, snapshot_mono_ns: monotonic_ns(), ..Plan::ZERO };
            plan.header = bus.header(cycle);
            for (i, s) in STARTS.iter().enumerate() {
                plan.state_valid[i] = true;
                for k in 0..10 {
                    plan.trajectories[i].points[k] = *s;
                }
            }
            let _ = plans.publish(&plan);
            std::thread::sleep(Duration::from_millis(100));
        }
    })
}

/// Every `bridge/safety` report and `health` message while the test runs, on a thread.
struct BusLog {
    safety: Arc<Mutex<Vec<SafetyReport>>>,
    health: Arc<Mutex<Vec<Health>>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl BusLog {
    fn start(run_id: String) -> Self {
        let safety = Arc::new(Mutex::new(Vec::new()));
        let health = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (s, h, st) = (safety.clone(), health.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            let bus = Bus::open(&run_id, "test-observer").expect("bus");
            let safety = bus.subscriber(topic::BRIDGE_SAFETY).expect("safety");
            let health = bus.subscriber(topic::HEALTH).expect("health");
            while !st.load(Ordering::SeqCst) {
                safety.drain_with(|r| s.lock().expect("lock").push(*r)).expect("safety");
                health.drain_with(|m| h.lock().expect("lock").push(*m)).expect("health");
                std::thread::sleep(Duration::from_millis(5));
            }
        });
        Self { safety, health, stop, thread: Some(thread) }
    }

    fn lander_says(&self, what: &str) -> bool {
        self.health
            .lock()
            .expect("lock")
            .iter()
            .any(|h| h.kind() == Ok(ProcessKind::Bridge) && h.message().contains(what))
    }

    fn stop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            t.join().expect("observer thread");
        }
    }
}

fn spawn(run: &TestRun, domain: u16, extra: &[&str], log: &str) -> Child {
    let sets = [
        "bridge.backend=\"crazyswarm2\"",
        "bridge.dry_run=true",
        "bridge.dds_interface=\"127.0.0.1\"",
        "bridge.server_timeout_s=20.0",
    ];
    spawn_with(run, domain, &sets, extra, log)
}

fn spawn_with(run: &TestRun, domain: u16, sets: &[&str], extra: &[&str], log: &str) -> Child {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let mut cmd = service_command(
        &bin_dir().join("brswarm-bridge"),
        &run.id,
        &workspace().join("configs/lab-6cf-swap.toml"),
        &sets,
    );
    let log = std::fs::File::create(run.path(log)).expect("log file");
    cmd.current_dir(workspace()).env("ROS_DOMAIN_ID", domain.to_string()).args(extra).stdout(Stdio::null()).stderr(log);
    cmd.spawn().expect("start brswarm-bridge")
}

fn t(e: &Value) -> f64 {
    e["t"].as_f64().expect("t")
}

/// One robot's hand-over in the stand-in's time, s: its last `cmd_full_state`, the first
/// `notify_setpoints_stop` and `land` after it, and every service called after it.
type Handover = (f64, Option<f64>, Option<f64>, Vec<String>);

/// Every robot's [`Handover`].
fn handover(events: &[Value]) -> BTreeMap<String, Handover> {
    let mut out = BTreeMap::new();
    for r in ROBOTS {
        let last_fs = events
            .iter()
            .filter(|e| e["kind"] == "full_state" && e["robot"] == r)
            .map(t)
            .fold(f64::NEG_INFINITY, f64::max);
        let after: Vec<&Value> = events
            .iter()
            .filter(|e| {
                e["kind"] == "service"
                    && e["service"].as_str().is_some_and(|s| s.starts_with(&format!("/{r}/")))
                    && t(e) >= last_fs
            })
            .collect();
        let first =
            |name: &str| after.iter().find(|e| e["service"].as_str().is_some_and(|s| s.ends_with(name))).map(|e| t(e));
        let names = after.iter().map(|e| e["service"].as_str().unwrap_or("?").to_string()).collect();
        out.insert(r.to_string(), (last_fs, first("/notify_setpoints_stop"), first("/land"), names));
    }
    out
}

/// Flies the bridge with a standby lander beside it, faults the bridge with `signal`
/// once every robot has streamed for 1 s, and checks the hand-over; returns the
/// per-robot gaps (last setpoint → land, s).
fn bridge_fault_is_landed_by_the_standby(k: u16, signal: i32) -> Option<Vec<f64>> {
    let python = peer_python("cyclonedds")?;
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let run = TestRun::new("bridge-standby");
    let d = domain(k);
    let mut peer = Crazyswarm2Peer::start(&python, &ROBOTS, d, 120, &[]);
    let mut obs = BusLog::start(run.id.clone());
    let mut bridge = KillOnDrop(spawn(&run, d, &[], "bridge.log"));
    let mut lander = KillOnDrop(spawn(&run, d, &["--standby"], "lander.log"));
    let logs = |run: &TestRun| {
        let read = |f: &str| std::fs::read_to_string(run.path(f)).unwrap_or_default();
        format!("bridge log:\n{}\nlander log:\n{}", read("bridge.log"), read("lander.log"))
    };
    let stop_plans = Arc::new(AtomicBool::new(false));
    let planner = plan_publisher(run.id.clone(), stop_plans.clone());

    // every robot streamed for 1 s, the lander standing by
    let t0 = Instant::now();
    let streaming = loop {
        let ev = peer.events();
        let ok = ROBOTS.iter().all(|r| {
            let fs: Vec<f64> = ev.iter().filter(|e| e["kind"] == "full_state" && e["robot"] == *r).map(t).collect();
            fs.len() >= 50 && fs.last().copied().unwrap_or(0.0) - fs[0] >= 1.0
        });
        if ok && obs.lander_says("standby: watching bridge") {
            break true;
        }
        if t0.elapsed() > Duration::from_secs(60) || bridge.exited() || lander.exited() {
            break false;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(streaming, "the bridge never streamed to every robot with the lander standing by\n{}", logs(&run));
    let bridge_pid = bridge.0.id() as i32;
    // SAFETY: kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(bridge_pid, signal) }, 0);
    let fault_at = Instant::now();

    let lander_status = lander.wait_exit(Duration::from_secs(45));
    stop_plans.store(true, Ordering::SeqCst);
    planner.join().expect("planner thread");
    let bridge_status = bridge.wait_exit(Duration::from_secs(5));
    std::thread::sleep(Duration::from_millis(300));
    let events = peer.stop();
    obs.stop();
    let landed_in = fault_at.elapsed();
    assert!(lander_status.success(), "the lander lands everything and exits 0: {lander_status:?}\n{}", logs(&run));
    assert_eq!(bridge_status.signal(), Some(libc::SIGKILL), "the bridge died of SIGKILL (fenced after a SIGSTOP)");
    let lander_log = std::fs::read_to_string(run.path("lander.log")).unwrap_or_default();
    if signal == libc::SIGSTOP {
        assert!(lander_log.contains(&format!("fenced the bridge: SIGKILL to pid {bridge_pid}: done")), "{lander_log}");
    }
    assert!(lander_log.contains("bridge lost"), "{lander_log}");

    let mut gaps = Vec::new();
    for (robot, (last_fs, notify, land, after)) in handover(&events) {
        let notify =
            notify.unwrap_or_else(|| panic!("{robot}: no notify_setpoints_stop after its last setpoint: {after:?}"));
        let land = land.unwrap_or_else(|| panic!("{robot}: no land after its last setpoint: {after:?}"));
        assert!(land < notify, "{robot}: notify_setpoints_stop before land (the drone would idle, motors off)");
        let gap = land - last_fs;
        eprintln!("{robot}: last cmd_full_state → land {gap:.3} s, notify {:.3} s (stand-in log)", notify - last_fs);
        assert!(gap <= HANDOVER_BOUND_S, "{robot}: land {gap:.3} s after its last setpoint\n{}", logs(&run));
        let handed = notify - last_fs;
        assert!(
            handed <= HANDOVER_BOUND_S,
            "{robot}: handed over {handed:.3} s after its last setpoint\n{}",
            logs(&run)
        );
        assert!(
            after.iter().all(|s| s.ends_with("/notify_setpoints_stop") || s.ends_with("/land")),
            "{robot}: only what a landing needs (no takeoff, no go_to): {after:?}"
        );
        gaps.push(gap);
    }
    for e in events.iter().filter(|e| e["kind"] == "service") {
        let mask = &e["request"]["group_mask"];
        assert!(mask.is_null() || *mask == 128, "every high-level command to the dry-run group: {e}");
    }

    let reports = obs.safety.lock().expect("lock").clone();
    // the newest (the dead bridge's last samples may be taken after the lander's)
    let last = reports.iter().max_by_key(|r| r.header.mono_ns).expect("safety reports");
    assert!(last.all_down(), "every drone down at the end: {last:?}");
    for i in 0..6 {
        assert_eq!(last.state(i), Ok(SafetyState::Landed), "drone {i}");
        assert_eq!(last.reason(i), Ok(SafetyReason::BridgeLost), "drone {i}");
    }
    assert!(obs.lander_says("took over: "), "the lander's health says it took over");
    eprintln!("lander exited {:.1} s after the fault", landed_in.as_secs_f64());
    Some(gaps)
}

#[test]
fn a_sigkilled_bridge_is_landed_by_the_standby_lander_within_its_setpoint_gap() {
    let Some(gaps) = bridge_fault_is_landed_by_the_standby(0, libc::SIGKILL) else { return };
    assert_eq!(gaps.len(), 6);
}

#[test]
fn a_sigstopped_bridge_is_fenced_and_landed_by_the_standby_lander() {
    let Some(gaps) = bridge_fault_is_landed_by_the_standby(1, libc::SIGSTOP) else { return };
    assert_eq!(gaps.len(), 6);
}

/// The sim backend: bridge and standby as processes, the bridge streaming its waiting
/// drones' hover points; returns the run, both children and the observer once the
/// standby stands by.
fn sim_pair(name: &str) -> (TestRun, KillOnDrop, KillOnDrop, BusLog) {
    let run = TestRun::new(name);
    let obs = BusLog::start(run.id.clone());
    let sets = ["bridge.sim_noise_m=0.0"];
    let bridge = KillOnDrop(spawn_with(&run, 0, &sets, &[], "bridge.log"));
    let lander = KillOnDrop(spawn_with(&run, 0, &sets, &["--standby"], "lander.log"));
    let t0 = Instant::now();
    while !obs.lander_says("standby: watching bridge") {
        assert!(t0.elapsed() < Duration::from_secs(30), "the standby never watched the bridge");
        std::thread::sleep(Duration::from_millis(50));
    }
    (run, bridge, lander, obs)
}

#[test]
fn a_sigkilled_sim_bridge_is_landed_by_the_standby_from_its_last_truth() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (run, mut bridge, mut lander, mut obs) = sim_pair("bridge-standby-sim");
    let bus = Bus::open(&run.id, "test-truth").expect("bus");
    let truths = bus.subscriber(topic::SIM_TRUTH).expect("truth");
    std::thread::sleep(Duration::from_millis(500));
    // SAFETY: kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(bridge.0.id() as i32, libc::SIGKILL) }, 0);
    let status = lander.wait_exit(Duration::from_secs(30));
    let lander_log = std::fs::read_to_string(run.path("lander.log")).unwrap_or_default();
    assert!(status.success(), "{status:?}\n{lander_log}");
    bridge.wait_exit(Duration::from_secs(5));
    // the newest (samples of the dead bridge's publisher may come after the lander's)
    let last_truth =
        truths.drain().expect("truth").into_iter().max_by_key(|t| t.header.mono_ns).expect("truth from the lander");
    obs.stop();
    let last =
        *obs.safety.lock().expect("lock").iter().max_by_key(|r| r.header.mono_ns).expect("safety from the lander");
    for i in 0..6 {
        assert_eq!(
            (last.state(i), last.reason(i)),
            (Ok(SafetyState::Landed), Ok(SafetyReason::BridgeLost)),
            "drone {i}"
        );
        assert!(last_truth.position_m[i][2] <= 0.01, "drone {i} on the floor: {:?}", last_truth.position_m[i]);
    }
    assert!(
        lander_log.contains("bridge lost") && lander_log.contains("landing drones [0, 1, 2, 3, 4, 5]"),
        "{lander_log}"
    );
}

#[test]
fn a_bridge_that_landed_everything_and_exited_leaves_the_standby_nothing_to_do() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (run, mut bridge, mut lander, mut obs) = sim_pair("bridge-standby-end");
    std::thread::sleep(Duration::from_millis(300));
    let bus = Bus::open(&run.id, "test-launcher").expect("bus");
    let control = bus.publisher(topic::CONTROL).expect("control");
    control.publish(&brswarm_msgs::Control::new(bus.header(0), 1, brswarm_msgs::Command::Stop)).expect("stop");
    assert!(bridge.wait_exit(Duration::from_secs(30)).success(), "the bridge lands and exits 0");
    let status = lander.wait_exit(Duration::from_secs(10));
    let lander_log = std::fs::read_to_string(run.path("lander.log")).unwrap_or_default();
    assert!(status.success(), "{status:?}\n{lander_log}");
    assert!(lander_log.contains("nothing to do") && !lander_log.contains("bridge lost"), "{lander_log}");
    obs.stop();
    let reports = obs.safety.lock().expect("lock").clone();
    assert!(reports.last().is_some_and(|r| r.all_down()), "the bridge's last report");
    assert!(
        reports.iter().all(|r| (0..6).all(|i| r.reason(i) != Ok(SafetyReason::BridgeLost))),
        "the standby never published bridge/safety"
    );
}
