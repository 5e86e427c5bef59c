//! Acceptance of issue #6: `brswarm launch configs/lab-6cf-swap.toml --set
//! bridge.backend=crazyswarm2 --dry-run` against a Crazyswarm2 stand-in written with
//! PyPI `cyclonedds` (`tests/peers/crazyswarm2_server.py`, not our code) performs the
//! whole flight sequence on the wire: wait for `/all/emergency`, per robot take-off and
//! go_to its start, `cmd_full_state` streamed at `bridge.setpoint_hz`, then the
//! hand-over `land`, `notify_setpoints_stop`; every high-level command to the dry-run group.

use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::time::Duration;

use brswarm_e2e::{Crazyswarm2Peer, Scratch, brswarm, peer_python, realtime_lock, ros_domain, wait_output, workspace};
use serde_json::Value;

const ROBOTS: [&str; 6] = ["cf1", "cf2", "cf3", "cf4", "cf5", "cf6"];
/// The lab-6cf-swap starts.
const STARTS: [[f64; 3]; 6] =
    [[-1.0, -1.5, 0.5], [0.0, -1.5, 0.5], [1.0, -1.5, 0.5], [-1.0, 1.5, 0.5], [0.0, 1.5, 0.5], [1.0, 1.5, 0.5]];

/// Checks one robot's wire sequence (its service calls by short name, runs of
/// `full_state` collapsed into one) against the whole dry-run flight:
///
/// ```text
/// takeoff [go_to]  go_to*  full_state  land notify_setpoints_stop
/// ```
///
/// The take-off, the `go_to` to its start when the drone sits away from it
/// (`to_start`), maybe hold `go_to`s before the stream starts (the drone is under the
/// high-level commander then), the stream — a hold of a streaming drone is streamed
/// (docs/safety.md), so it calls nothing — and at the end the hand-over: `land`, then
/// `notify_setpoints_stop`. Returns the number of hold `go_to`s before the stream, or
/// what is wrong.
fn flight_holds(seq: &[String], to_start: bool) -> Result<usize, String> {
    let mut rest: Vec<&str> = seq.iter().map(String::as_str).collect();
    fn expect(what: &str, rest: &mut Vec<&str>) -> Result<(), String> {
        if rest.first() == Some(&what) {
            rest.remove(0);
            Ok(())
        } else {
            Err(format!("expected {what}, found {:?}", rest.first()))
        }
    }
    expect("takeoff", &mut rest)?;
    if to_start {
        expect("go_to", &mut rest).map_err(|e| format!("{e} (it starts away from its start)"))?;
    }
    let mut holds = 0;
    while rest.first() == Some(&"go_to") {
        rest.remove(0); // held before streaming
        holds += 1;
    }
    expect("full_state", &mut rest)?;
    expect("land", &mut rest).map_err(|e| format!("{e} after streaming (the hand-over starts with land)"))?;
    expect("notify_setpoints_stop", &mut rest).map_err(|e| format!("{e} after land"))?;
    match rest.first() {
        None => Ok(holds),
        Some(x) => Err(format!("{x} after the hand-over")),
    }
}

#[test]
fn the_flight_sequence_check_accepts_holds_and_rejects_anything_else() {
    let seq = |s: &str| s.split(' ').map(String::from).collect::<Vec<_>>();
    let end = "full_state land notify_setpoints_stop";
    assert_eq!(flight_holds(&seq(&format!("takeoff go_to {end}")), true), Ok(0));
    assert_eq!(flight_holds(&seq(&format!("takeoff {end}")), false), Ok(0));
    assert_eq!(flight_holds(&seq(&format!("takeoff go_to go_to go_to {end}")), true), Ok(2), "held before streaming");
    for wrong in [
        format!("takeoff {end}"),                                              // no go_to to its start
        format!("go_to takeoff {end}"),                                        // not the take-off first
        format!("takeoff go_to {end} go_to"),                                  // a call after the landing
        "takeoff go_to full_state notify_setpoints_stop land".to_string(),     // notify first: motors off
        "takeoff go_to full_state land".to_string(),                           // never handed over
        format!("takeoff go_to full_state go_to {end}"),                       // a go_to while streaming
        format!("takeoff go_to full_state notify_setpoints_stop go_to {end}"), // an old-style hold
        format!("takeoff go_to full_state takeoff {end}"),                     // a second take-off
        format!("takeoff go_to full_state emergency {end}"),                   // an emergency
        "takeoff go_to land notify_setpoints_stop".to_string(),                // nothing streamed
        format!("takeoff go_to {end} full_state"),                             // a stream after the hand-over
    ] {
        assert!(flight_holds(&seq(&wrong), true).is_err(), "{wrong}");
    }
}

#[test]
fn dry_run_flies_the_whole_sequence_on_the_crazyswarm2_wire() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    // crazyflies.yaml: cf1 sits 0.3 m off its start (so it must go_to it), cf7 is disabled.
    let mut yaml = String::from("robots:\n");
    for (i, name) in ROBOTS.iter().enumerate() {
        let dx = if i == 0 { 0.3 } else { 0.0 };
        yaml += &format!(
            "  {name}:\n    enabled: true\n    uri: radio://0/80/2M/E7E7E7E70{i}\n    initial_position: [{}, {}, 0.0]\n    type: cf21\n",
            STARTS[i][0] + dx,
            STARTS[i][1]
        );
    }
    yaml += "  cf7:\n    enabled: false\n    initial_position: [0.0, 0.0, 0.0]\n";
    let yaml_path = scratch.path("crazyflies.yaml");
    std::fs::write(&yaml_path, yaml).unwrap();

    let domain = ros_domain();
    let mut peer = Crazyswarm2Peer::start(&python, &ROBOTS, domain, 150, &[]);

    let mut cmd = Command::new(brswarm());
    cmd.current_dir(workspace())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["launch", "configs/lab-6cf-swap.toml", "--set", "bridge.backend=crazyswarm2", "--dry-run"])
        .args(["--run-id", "e2e-cs2-dry-run"])
        .arg("--set")
        .arg(format!("bridge.crazyflies_yaml={}", yaml_path.display()))
        .args(["--set", "bridge.dds_interface=127.0.0.1"])
        // Shorter and lighter than the lab run: the wire sequence is the point.
        .args(["--set", "game.steps=60", "--set", "game.samples=2000"])
        .arg("--set")
        .arg(scratch.run_dir_set())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let out = wait_output(cmd.spawn().expect("start brswarm launch"), Duration::from_secs(180));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let bridge_log = std::fs::read_to_string(scratch.path("runs/e2e-cs2-dry-run/logs/bridge.log")).unwrap_or_default();
    assert!(out.status.success(), "launch failed\nstdout:\n{stdout}\nstderr:\n{stderr}\nbridge log:\n{bridge_log}");
    assert!(stdout.contains("dry run"), "{stdout}");
    std::thread::sleep(Duration::from_millis(300));
    let events = peer.stop();
    assert!(
        !events.iter().any(|e| e["kind"] == "service" && e["service"].as_str().unwrap().ends_with("/emergency")),
        "no emergency stop on a clean run"
    );
    let mut per_robot: BTreeMap<&str, Vec<&Value>> = BTreeMap::new();
    for e in &events {
        let robot = match e["kind"].as_str() {
            Some("full_state") => e["robot"].as_str().unwrap(),
            Some("service") => e["service"].as_str().unwrap().split('/').nth(1).unwrap(),
            _ => continue,
        };
        per_robot.entry(robot).or_default().push(e);
    }
    assert!(!per_robot.contains_key("all"), "only per-robot services are used: {:?}", per_robot.get("all"));
    for (i, name) in ROBOTS.iter().enumerate() {
        let ev = per_robot.get(name).unwrap_or_else(|| panic!("{name}: nothing on the wire"));
        // The sequence of kinds, consecutive full states collapsed.
        let mut seq: Vec<String> = Vec::new();
        for e in ev {
            let k = if e["kind"] == "full_state" {
                "full_state".to_string()
            } else {
                e["service"].as_str().unwrap().rsplit('/').next().unwrap().to_string()
            };
            if seq.last() != Some(&k) || k != "full_state" {
                seq.push(k);
            }
        }
        let holds = flight_holds(&seq, i == 0).unwrap_or_else(|e| panic!("{name}: {e}: {seq:?}"));
        eprintln!("{name}: {} wire events, {holds} hold go_to(s) before the stream", seq.len());

        let svc = |s: &str| -> Vec<&Value> {
            let full = format!("/{name}/{s}");
            ev.iter().copied().filter(|e| e["kind"] == "service" && e["service"] == full.as_str()).collect()
        };
        let takeoffs = svc("takeoff");
        let takeoff = &takeoffs[0]["request"];
        assert_eq!(takeoff["group_mask"], 128, "dry run: group 8 ({name})");
        assert!((takeoff["height"].as_f64().unwrap() - 0.5).abs() < 1e-6, "{name}: {takeoff}");
        assert!(takeoff["duration"]["sec"].as_i64().unwrap() >= 1, "{name}: {takeoff}");
        let lands = svc("land");
        let land = &lands.last().unwrap()["request"];
        assert_eq!(land["group_mask"], 128);
        assert!((land["height"].as_f64().unwrap() - 0.04).abs() < 1e-6, "{name}: {land}");
        let notifies = svc("notify_setpoints_stop");
        let notify = &notifies.last().unwrap()["request"];
        assert_eq!(notify["remain_valid_millisecs"], 100);
        if i == 0 {
            let gotos = svc("go_to");
            let goal = &gotos[0]["request"]["goal"];
            assert_eq!(
                (goal["x"].as_f64(), goal["y"].as_f64(), goal["z"].as_f64()),
                (Some(-1.0), Some(-1.5), Some(0.5))
            );
        }

        let fs: Vec<&&Value> = ev.iter().filter(|e| e["kind"] == "full_state").collect();
        assert!(fs.len() >= 100, "{name}: only {} FullState samples", fs.len());
        let first = fs[0]["pos"].as_array().unwrap();
        let d: f64 = (0..3).map(|k| (first[k].as_f64().unwrap() - STARTS[i][k]).powi(2)).sum::<f64>().sqrt();
        assert!(d < 0.3, "{name}: first setpoint {first:?} is {d} m from its start");
        for f in &fs {
            assert_eq!(f["frame_id"], "world");
            let p: Vec<f64> = f["pos"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            assert!(
                p[0].abs() <= 2.1 && p[1].abs() <= 2.7 && (0.0..=2.0).contains(&p[2]),
                "{name}: outside the fence {p:?}"
            );
            let v: f64 = f["vel"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap().powi(2)).sum::<f64>().sqrt();
            assert!(v <= 1.5 + 1e-9, "{name}: setpoint speed {v} above bridge.max_speed_mps");
            assert_eq!(f["quat"], serde_json::json!([0.0, 0.0, 0.0, 1.0]));
        }
        // Streamed at bridge.setpoint_hz (50 Hz): the stamps' rate over the stream.
        let stamps: Vec<f64> = fs.iter().map(|f| f["stamp"].as_f64().unwrap()).collect();
        assert!(stamps.windows(2).all(|w| w[1] >= w[0]), "{name}: stamps go back");
        let rate = (stamps.len() - 1) as f64 / (stamps[stamps.len() - 1] - stamps[0]);
        assert!((30.0..=60.0).contains(&rate), "{name}: streamed at {rate:.1} Hz");
        // The travelled direction: towards the goal (y flips sign).
        let last = fs[fs.len() - 1]["pos"].as_array().unwrap();
        let dy = last[1].as_f64().unwrap() - first[1].as_f64().unwrap();
        assert!(dy * -STARTS[i][1].signum() > 0.2, "{name}: moved only {dy} m towards the other side");
    }
}

/// Plan-then-fly on the wire: `brswarm sim --trajectory-csv` writes min-snap CSVs,
/// `brswarm fly --dry-run` uploads and starts them through the Crazyswarm2 stand-in.
#[test]
fn plan_then_fly_uploads_and_starts_the_min_snap_trajectories() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let traj = scratch.path("traj");
    let sets = ["game.steps=15", "game.samples=1000"];
    let mut sim = Command::new(brswarm());
    sim.current_dir(workspace()).args(["sim", "configs/lab-6cf-swap.toml", "--quiet", "--trajectory-csv"]).arg(&traj);
    for s in sets {
        sim.args(["--set", s]);
    }
    let out = sim.output().expect("brswarm sim");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(traj.join("cf3.csv")).expect("cf3.csv");
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with("duration,x^0,") && rows[0].ends_with(",yaw^7"), "{}", rows[0]);
    assert!(rows.len() >= 3 && rows[1].split(',').count() == 33, "{csv}");

    let domain = ros_domain();
    let mut peer = Crazyswarm2Peer::start(&python, &ROBOTS, domain, 120, &[]);
    let mut fly = Command::new(brswarm());
    fly.current_dir(workspace())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["fly", "configs/lab-6cf-swap.toml", "--dry-run", "--trajectories"])
        .arg(&traj)
        .args(["--set", "bridge.dds_interface=127.0.0.1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let out = wait_output(fly.spawn().expect("brswarm fly"), Duration::from_secs(120));
    assert!(out.status.success(), "fly failed: {}", String::from_utf8_lossy(&out.stderr));
    std::thread::sleep(Duration::from_millis(300));
    let events = peer.stop();
    for name in ROBOTS {
        let seq: Vec<&Value> = events
            .iter()
            .filter(|e| e["kind"] == "service" && e["service"].as_str().unwrap().starts_with(&format!("/{name}/")))
            .collect();
        let kinds: Vec<&str> = seq.iter().map(|e| e["service"].as_str().unwrap().rsplit('/').next().unwrap()).collect();
        assert_eq!(kinds, ["takeoff", "go_to", "upload_trajectory", "start_trajectory", "land"], "{name}");
        let up = &seq[2]["request"];
        assert_eq!(up["trajectory_id"], 1);
        let pieces = up["pieces"].as_array().unwrap();
        let csv = std::fs::read_to_string(traj.join(format!("{name}.csv"))).unwrap();
        assert_eq!(pieces.len(), csv.lines().count() - 1, "{name}: every CSV row uploaded");
        for p in pieces {
            for axis in ["poly_x", "poly_y", "poly_z", "poly_yaw"] {
                assert_eq!(p[axis].as_array().unwrap().len(), 8, "{name}: 8 coefficients per axis");
            }
        }
        // The first piece starts at the agent's start (c_0 of each axis).
        let i = ROBOTS.iter().position(|r| *r == name).unwrap();
        for (k, axis) in ["poly_x", "poly_y", "poly_z"].iter().enumerate() {
            let c0 = pieces[0][axis][0].as_f64().unwrap();
            assert!((c0 - STARTS[i][k]).abs() < 0.05, "{name} {axis}: starts at {c0}");
        }
        let st = &seq[3]["request"];
        assert_eq!((st["group_mask"].as_u64(), st["trajectory_id"].as_u64()), (Some(128), Some(1)));
        assert_eq!((st["relative"].as_bool(), st["reversed"].as_bool()), (Some(false), Some(false)));
    }
}
