//! Issue "Every fault ends on the ground", plan-then-fly: against the Crazyswarm2
//! stand-in (`tests/peers/crazyswarm2_server.py`, PyPI `cyclonedds`),
//! (a) `brswarm fly` refuses an unsafe plan before it sends anything, naming the pair,
//! the time and the distance; (b) `brswarm fly --dry-run` interrupted twice mid-flight
//! lands, then calls `/all/emergency` — also when the second ctrl-c comes late in the
//! landing (the old code stopped listening when the landing's nominal 3 s were over).

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use brswarm_e2e::{
    Crazyswarm2Peer, Scratch, brswarm, peer_python, realtime_lock, ros_domain, wait_line, wait_output, workspace,
};
use serde_json::Value;

/// Two drones 2 m apart at 0.5 m in the lab room.
const CONFIG: &str = r#"
[scenario]
kind = "explicit"
agent_size_m = 0.5
[game]
safety_distance_m = 0.5
[workspace]
min_m = [-2.1, -2.7, 0.0]
max_m = [2.1, 2.7, 2.0]
[agent.0]
name = "cf1"
start_m = [-1.0, 0.0, 0.5]
goal_m = [1.0, 0.0, 0.5]
[agent.1]
name = "cf2"
start_m = [1.0, 0.0, 0.5]
goal_m = [-1.0, 0.0, 0.5]
[bridge]
takeoff_height_m = 0.5
server_timeout_s = 10.0
"#;

/// A one-piece Crazyswarm trajectory CSV: a straight line `from → to` at constant
/// speed over `duration_s` (x(t) = x0 + (x1 − x0)/T · t).
fn line_csv(path: &Path, from: [f64; 3], to: [f64; 3], duration_s: f64) {
    let mut header = vec!["duration".to_string()];
    for axis in ["x", "y", "z", "yaw"] {
        header.extend((0..8).map(|k| format!("{axis}^{k}")));
    }
    let mut row = vec![format!("{duration_s}")];
    for a in 0..4 {
        let (c0, c1) = if a < 3 { (from[a], (to[a] - from[a]) / duration_s) } else { (0.0, 0.0) };
        row.push(format!("{c0}"));
        row.push(format!("{c1}"));
        row.extend((2..8).map(|_| "0".to_string()));
    }
    std::fs::write(path, format!("{}\n{}\n", header.join(","), row.join(","))).expect("write csv");
}

fn services(events: &[Value]) -> Vec<String> {
    events.iter().filter(|e| e["kind"] == "service").map(|e| e["service"].as_str().unwrap().to_string()).collect()
}

fn fly_command(scratch: &Scratch, domain: u16) -> Command {
    let config = scratch.path("two.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let mut fly = Command::new(brswarm());
    fly.current_dir(workspace())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .arg("fly")
        .arg(&config)
        .args(["--dry-run", "--trajectories"])
        .arg(scratch.path("traj"))
        .args(["--set", "bridge.dds_interface=127.0.0.1"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    fly
}

#[test]
fn fly_refuses_an_unsafe_plan_before_sending_anything() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    std::fs::create_dir_all(scratch.path("traj")).unwrap();
    // Head-on through the same point at the same time: 0 m apart at t = 2 s.
    line_csv(&scratch.path("traj/cf1.csv"), [-1.0, 0.0, 0.5], [1.0, 0.0, 0.5], 4.0);
    line_csv(&scratch.path("traj/cf2.csv"), [1.0, 0.0, 0.5], [-1.0, 0.0, 0.5], 4.0);
    let domain = ros_domain();
    let mut peer = Crazyswarm2Peer::start(&python, &["cf1", "cf2"], domain, 60, &[]);
    wait_line(peer.log(), "kind", "ready", Duration::from_secs(15));
    let out = wait_output(fly_command(&scratch, domain).spawn().expect("brswarm fly"), Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "an unsafe plan was accepted: {stderr}");
    assert!(
        stderr.contains("cf1 and cf2") && stderr.contains("t = 2.00 s") && stderr.contains("0.000 m"),
        "the error names the pair, the time and the distance: {stderr}"
    );
    assert!(stderr.contains("nothing sent"), "{stderr}");
    // Had anything been sent it would have arrived by now.
    std::thread::sleep(Duration::from_millis(500));
    let seen = peer.stop();
    let calls = services(&seen);
    assert!(calls.is_empty(), "the stand-in received service calls: {calls:?}");
    assert!(!seen.iter().any(|e| e["kind"] == "full_state"), "the stand-in received setpoints");
}

#[test]
fn a_second_ctrl_c_mid_flight_reaches_all_emergency() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    std::fs::create_dir_all(scratch.path("traj")).unwrap();
    // A safe, slow plan: each drone 0.5 m along y in 8 s.
    line_csv(&scratch.path("traj/cf1.csv"), [-1.0, 0.0, 0.5], [-1.0, 0.5, 0.5], 8.0);
    line_csv(&scratch.path("traj/cf2.csv"), [1.0, 0.0, 0.5], [1.0, 0.5, 0.5], 8.0);
    let domain = ros_domain();
    let mut peer = Crazyswarm2Peer::start(&python, &["cf1", "cf2"], domain, 60, &[]);
    wait_line(peer.log(), "kind", "ready", Duration::from_secs(15));
    let mut child = fly_command(&scratch, domain).spawn().expect("brswarm fly");
    let pid = child.id() as i32;
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let mut lines = Vec::new();
    let t = Instant::now();
    loop {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(line) => {
                let started = line.contains("trajectories started");
                lines.push(line);
                if started {
                    break;
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(e) => {
                let out = wait_output(child, Duration::from_secs(20));
                let stderr = String::from_utf8_lossy(&out.stderr);
                panic!("fly ended ({}) before the trajectories started: {e}: {lines:?}\n{stderr}", out.status);
            }
        }
        assert!(t.elapsed() < Duration::from_secs(30), "no 'trajectories started': {lines:?}");
    }
    // Mid-flight: ctrl-c (land), then — late in the 3 s landing, when a drone that does
    // not come down is noticed — ctrl-c again (emergency).
    std::thread::sleep(Duration::from_millis(500));
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(pid, libc::SIGINT) };
    std::thread::sleep(Duration::from_millis(3400));
    // SAFETY: as above.
    unsafe { libc::kill(pid, libc::SIGINT) };
    let out = wait_output(child, Duration::from_secs(20));
    lines.extend(rx.try_iter());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "an emergency stop is an error exit: {lines:?} {stderr}");
    assert!(stderr.contains("emergency stop sent"), "{stderr}");
    std::thread::sleep(Duration::from_millis(300));
    let calls = services(&peer.stop());
    let emergency = calls.iter().position(|c| c == "/all/emergency");
    assert!(emergency.is_some(), "/all/emergency never reached the stand-in: {calls:?}");
    // The first ctrl-c landed both (before the emergency); nothing after the start but that.
    for name in ["cf1", "cf2"] {
        let land = calls.iter().position(|c| *c == format!("/{name}/land"));
        assert!(land.is_some_and(|l| l < emergency.unwrap()), "{name} was told to land first: {calls:?}");
        let mine: Vec<&str> = calls.iter().filter_map(|c| c.strip_prefix(&format!("/{name}/"))).collect();
        assert_eq!(mine, ["takeoff", "go_to", "upload_trajectory", "start_trajectory", "land"], "{name}");
    }
}
