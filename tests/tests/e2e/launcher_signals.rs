//! A closed terminal, a killed launcher and SIGTERM never drop a drone (issue #22, point
//! 2 and 3; `docs/safety.md`, "Signals"): the launcher and its children outlive the
//! terminal and finish the landing, the recording and the summary; a killed launcher's
//! children land and the recorder records until every drone is down.

use std::path::Path;
use std::time::Duration;

use brswarm_e2e::*;

const RUN_SECONDS: u64 = 60;

fn swap(scratch: &Scratch) -> Vec<String> {
    vec![
        scratch.run_dir_set(),
        "scenario.diameter_m=5.0".into(),
        "game.samples=2000".into(),
        "game.steps=80".into(),
        "launch.live=\"off\"".into(),
    ]
}

/// Waits until the run's coordinator runs and the flight is 3 s old.
fn wait_flight(run_id: &str) {
    poll_until(Duration::from_secs(30), || {
        run_processes(run_id).iter().any(|p| p.exe == "brswarm-coordinator").then_some(())
    })
    .expect("the stack starts");
    std::thread::sleep(Duration::from_secs(3));
}

/// The last `bridge/safety` report of a recording: (state, reason) per drone.
fn last_safety(path: &Path) -> Vec<(String, String)> {
    let recording = brswarm_record::Recording::open(path).expect("the recording opens without --recover");
    let mut last: Option<brswarm_msgs::SafetyReport> = None;
    for m in recording.messages() {
        let m = m.expect("message");
        if m.channel.topic == "bridge/safety" {
            last = Some(postcard::from_bytes(&m.data).expect("bridge/safety"));
        }
    }
    let r = last.expect("bridge/safety recorded");
    (0..r.agent_count())
        .map(|i| {
            let st = r.state(i).map_or_else(|e| e.to_string(), |s| s.as_str().to_string());
            let why = r.reason(i).map_or_else(|e| e.to_string(), |s| s.as_str().to_string());
            (st, why)
        })
        .collect()
}

/// Every drone landed (not an emergency) in the recording, and on the floor by its truth.
fn assert_landed_in_recording(mcap: &Path) {
    for (i, (state, reason)) in last_safety(mcap).iter().enumerate() {
        assert_eq!(state, "landed", "drone {i}: {state} ({reason})");
    }
    let heights = last_truth_heights(mcap);
    assert!(heights.iter().all(|z| *z <= 0.05), "drones not on the floor: {heights:?}");
}

#[test]
fn a_closed_terminal_lands_every_drone_and_the_run_finishes() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-hangup";
    let sets: Vec<String> = swap(&scratch).iter().map(|s| format!("--set '{s}'")).collect();
    let tmux = Tmux::new(160, 40);
    let cmd = format!("{} launch configs/swap4.toml --run-id {run_id} {}", brswarm().display(), sets.join(" "));
    tmux.window("launch", &workspace(), &cmd);
    wait_flight(run_id);
    tmux.close_window("launch");
    // the launcher got SIGHUP: it and its children finish without the terminal (the
    // launcher writes the summary once every child ended)
    let dir = scratch.path("runs").join(run_id);
    poll_until(Duration::from_secs(RUN_SECONDS), || dir.join("summary.json").exists().then_some(()))
        .expect("the launcher writes the summary after the landing");
    poll_until(Duration::from_secs(10), || run_processes(run_id).is_empty().then_some(()))
        .expect("every process of the run ends");
    std::thread::sleep(Duration::from_millis(200)); // the file written whole
    let summary = read_json(&dir.join("summary.json"));
    for a in summary["agents"].as_array().expect("agents") {
        assert_eq!(a["safety_state"], "landed", "{a:#}");
        assert_eq!(a["reason"], "operator", "{a:#}");
    }
    assert!(!dir.join("run.cut.mcap").exists(), "the recorder finished its file itself");
    assert_landed_in_recording(&dir.join("run.mcap"));
}

#[test]
fn sigterm_however_often_lands_and_finishes_without_an_emergency() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-sigterm";
    let child = spawn_launch("configs/swap4.toml", &swap(&scratch), &[], run_id);
    let pid = child.id() as i32;
    wait_flight(run_id);
    for sig in [libc::SIGTERM, libc::SIGHUP, libc::SIGTERM] {
        // SAFETY: kill(2) on our own child.
        unsafe { libc::kill(pid, sig) };
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = wait_output(child, Duration::from_secs(RUN_SECONDS));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "landed and finished: {stdout}\n{stderr}");
    assert!(stdout.contains("run interrupted by SIGTERM (landed and finished)"), "{stdout}");
    assert!(stderr.contains("SIGTERM: landing every drone"), "{stderr}");
    assert!(!stderr.contains("emergency"), "{stderr}");
    let dir = scratch.path("runs").join(run_id);
    let summary = read_json(&dir.join("summary.json"));
    for a in summary["agents"].as_array().expect("agents") {
        assert_eq!(a["safety_state"], "landed", "{a:#}");
    }
    assert_landed_in_recording(&dir.join("run.mcap"));
}

#[test]
fn a_killed_launcher_leaves_its_drones_landed_and_the_landing_recorded() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-launcher-sigkill";
    let mut child = spawn_launch("configs/swap4.toml", &swap(&scratch), &[], run_id);
    wait_flight(run_id);
    child.kill().expect("SIGKILL the launcher");
    let _ = child.wait();
    poll_until(Duration::from_secs(RUN_SECONDS), || run_processes(run_id).is_empty().then_some(()))
        .expect("the children land and end by themselves");
    let dir = scratch.path("runs").join(run_id);
    let recorder = std::fs::read_to_string(dir.join("logs/recorder.log")).expect("recorder log");
    assert!(recorder.contains("stopping after the signal: every drone reported down"), "{recorder}");
    assert_landed_in_recording(&dir.join("run.mcap"));
}

/// A dry run of `configs/swap4.toml` against the Crazyswarm2 stand-in on `domain`, started.
fn dry_run(scratch: &Scratch, run_id: &str, domain: u16) -> std::process::Child {
    let mut cmd = std::process::Command::new(brswarm());
    cmd.current_dir(workspace()).env("ROS_DOMAIN_ID", domain.to_string()).env("RUST_BACKTRACE", "0");
    cmd.args(["launch", "configs/swap4.toml", "--dry-run", "--run-id", run_id]);
    cmd.args(["--set", "bridge.backend=crazyswarm2", "--set", "bridge.dds_interface=127.0.0.1"]);
    for s in swap(scratch) {
        cmd.arg("--set").arg(s);
    }
    cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().expect("launch")
}

fn wait_streaming(peer: &Crazyswarm2Peer) {
    poll_until(Duration::from_secs(40), || {
        std::fs::read_to_string(peer.log()).ok().filter(|t| t.matches("\"full_state\"").count() > 50).map(|_| ())
    })
    .expect("the dry run streams full states");
}

fn emergencies(events: &[serde_json::Value]) -> usize {
    events.iter().filter(|e| e["kind"] == "service" && e["service"] == "/all/emergency").count()
}

/// The launcher's own emergency line: with the bridge hung (SIGSTOP), a second ctrl-c
/// still reaches the server's `/all/emergency`, and the launcher says it was answered.
#[test]
fn the_emergency_gets_through_with_the_bridge_hung() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let domain = ros_domain();
    let mut peer = Crazyswarm2Peer::start(&python, &["cf1", "cf2", "cf3", "cf4"], domain, 120, &[]);
    let run_id = "e2e-emergency-line";
    let child = dry_run(&scratch, run_id, domain);
    let pid = child.id() as i32;
    wait_streaming(&peer);
    let bridge = run_processes(run_id).into_iter().find(|p| p.exe == "brswarm-bridge").expect("the bridge runs");
    // SAFETY: kill(2) on processes of this test's run.
    unsafe { libc::kill(bridge.pid as i32, libc::SIGSTOP) };
    unsafe { libc::kill(pid, libc::SIGINT) };
    std::thread::sleep(Duration::from_millis(300));
    unsafe { libc::kill(pid, libc::SIGINT) };
    let out = wait_output(child, Duration::from_secs(RUN_SECONDS));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "an emergency stop is a failed run");
    assert!(stderr.contains("emergency stop answered by the drones' server"), "{stderr}");
    let events = peer.stop();
    assert!(emergencies(&events) >= 1, "the stand-in got /all/emergency with the bridge stopped: {events:?}");
}

/// `brswarm emergency` from another terminal stops a run: on its bus and straight to the
/// server, each reported.
#[test]
fn brswarm_emergency_stops_a_run_from_another_terminal() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let domain = ros_domain();
    let mut peer = Crazyswarm2Peer::start(&python, &["cf1", "cf2", "cf3", "cf4"], domain, 120, &[]);
    let run_id = "e2e-emergency-cli";
    let child = dry_run(&scratch, run_id, domain);
    wait_streaming(&peer);
    let runs = scratch.path("runs");
    let cli = std::process::Command::new(brswarm())
        .current_dir(workspace())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["emergency", run_id, "--runs", &runs.display().to_string()])
        .args(["--config", &runs.join(run_id).join("config.toml").display().to_string()])
        .output()
        .expect("brswarm emergency");
    let said = String::from_utf8_lossy(&cli.stdout);
    assert!(cli.status.success(), "{said}\n{}", String::from_utf8_lossy(&cli.stderr));
    assert!(said.contains(&format!("✔ emergency sent on the control topic of run {run_id}")), "{said}");
    assert!(said.contains("✔ /all/emergency answered by the Crazyswarm2 server"), "{said}");
    let out = wait_output(child, Duration::from_secs(RUN_SECONDS));
    assert!(!out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
    let s = read_json(&runs.join(run_id).join("summary.json"));
    for a in s["agents"].as_array().expect("agents") {
        assert_eq!(a["safety_state"], "emergency", "{a:#}");
    }
    assert!(emergencies(&peer.stop()) >= 1);
}
