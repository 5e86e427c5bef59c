//! The real Crazyswarm2 path, not a dry run, against the firmware-faithful stand-in
//! (`tests/peers/crazyswarm2_server.py --firmware`, PyPI `cyclonedds`; the drones are
//! `tests/peers/crazyflie_model.py`): `brswarm launch configs/lab-6cf-swap.toml --set
//! bridge.backend=crazyswarm2 --set mocap.source=poses` flies on the poses the stand-in's
//! drones publish on `/poses`, and the check is the stand-in's truth: every drone took
//! off, flew, and ended on the floor by a landing (no level-out, no watchdog or battery
//! cut, a slow touch-down), the true separation never below `game.safety_distance_m`.
//!
//! Needs `cargo build --workspace --bins` first and the python venv (`BRSWARM_PYTHON`
//! with `cyclonedds` and `yaml`; skipped loudly without it, failed under CI).

use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::time::Duration;

use brswarm_e2e::{
    Crazyswarm2Peer, Scratch, brswarm, peer_python, realtime_lock, ros_domain, wait_line, wait_output, workspace,
};
use serde_json::Value;

const ROBOTS: [&str; 6] = ["cf1", "cf2", "cf3", "cf4", "cf5", "cf6"];
/// `game.safety_distance_m` of configs/lab-6cf-swap.toml, m.
const SAFETY_DISTANCE_M: f64 = 0.5;
/// Longest motors-off gap allowed in the air when the high-level commander takes over
/// (`notify_setpoints_stop` makes it idle until the next command arrives: the firmware
/// gives the null setpoint meanwhile), s. Longer is a fall.
const MAX_HAND_OVER_S: f64 = 0.1;
/// Fastest touch-down of a landing, m/s: the firmware stops the motors at the end of
/// `land` (0.04 m up: a 0.89 m/s drop); a fall from 0.3 m already hits at 2.4 m/s.
const MAX_LANDING_VZ_M_S: f64 = 1.0;

fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().expect("a 3-vector");
    [a[0].as_f64().unwrap(), a[1].as_f64().unwrap(), a[2].as_f64().unwrap()]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// What the truth says of one robot's flight, or what is wrong with it.
#[derive(Debug, Default)]
struct Flight {
    modes: Vec<String>,
    max_z_m: f64,
    hand_overs_s: Vec<f64>,
    landing_vz_m_s: Option<f64>,
}

/// Checks one robot's truth events (`mode`, `touchdown`, `locked` lines, in order) and
/// its final truth sample (`last`): took off (high-level), streamed (low-level), never
/// levelled out, never locked, every motors-off gap in the air a short hand-over, the
/// last mode `landed` on the floor, every touch-down a landing's, slow. The take-off
/// (high-level) comes before the stream (low-level).
fn check_flight(events: &[&Value], last: &Value, max_z_m: f64) -> Result<Flight, String> {
    let mut f = Flight { max_z_m, ..Flight::default() };
    let mut fall_since: Option<f64> = None;
    for e in events {
        let t = e["t"].as_f64().unwrap_or(0.0);
        match e["kind"].as_str() {
            Some("locked") => return Err(format!("locked at {t:.2} s: {}", e["why"])),
            Some("mode") => {
                let mode = e["mode"].as_str().unwrap_or("").to_string();
                if let Some(since) = fall_since.take() {
                    f.hand_overs_s.push(t - since);
                }
                if mode == "free-fall" {
                    if e["cause"] != "hl-idle" {
                        return Err(format!("free fall at {t:.2} s: {e}"));
                    }
                    fall_since = Some(t);
                }
                if mode == "level-out" {
                    return Err(format!("level-out at {t:.2} s (no setpoint for 0.5 s): {e}"));
                }
                f.modes.push(mode);
            }
            Some("touchdown") => {
                let vz = e["vz"].as_f64().unwrap_or(f64::NAN);
                if e["mode"] != "landed" {
                    return Err(format!("touched down at {t:.2} s in mode {} at {vz} m/s", e["mode"]));
                }
                f.landing_vz_m_s = Some(vz);
            }
            _ => {}
        }
    }
    if fall_since.is_some() {
        return Err("ended falling".into());
    }
    if let Some(long) = f.hand_overs_s.iter().find(|s| **s > MAX_HAND_OVER_S) {
        return Err(format!("motors off in the air for {long:.3} s: a fall"));
    }
    let first = |needed: &str| f.modes.iter().position(|m| m == needed);
    match (first("high-level"), first("low-level"), first("landed")) {
        (Some(up), Some(streamed), Some(_)) if up < streamed => {}
        _ => return Err(format!("not a take-off, a stream and a landing: {:?}", f.modes)),
    }
    if f.modes.last().map(String::as_str) != Some("landed") || last["mode"] != "landed" {
        return Err(format!("does not end landed: {:?}, last {last}", f.modes));
    }
    if vec3(&last["pos"])[2] > 0.01 {
        return Err(format!("ends off the floor: {last}"));
    }
    if f.max_z_m < 0.4 {
        return Err(format!("never flew (highest {:.2} m)", f.max_z_m));
    }
    match f.landing_vz_m_s {
        Some(vz) if vz.abs() <= MAX_LANDING_VZ_M_S => Ok(f),
        Some(vz) => Err(format!("touched down at {vz} m/s")),
        None => Err("never touched down".into()),
    }
}

#[test]
fn the_flight_check_accepts_a_landing_and_rejects_level_outs_falls_and_drops() {
    let ev = |kind: &str, t: f64, extra: Value| {
        let mut v = extra;
        v["kind"] = kind.into();
        v["t"] = t.into();
        v
    };
    let mode = |t: f64, m: &str| ev("mode", t, serde_json::json!({"mode": m}));
    let fall = |t: f64, cause: &str| ev("mode", t, serde_json::json!({"mode": "free-fall", "cause": cause}));
    let down = |t: f64, m: &str, vz: f64| ev("touchdown", t, serde_json::json!({"mode": m, "vz": vz}));
    let landed = serde_json::json!({"pos": [1.0, 1.5, 0.0], "mode": "landed"});
    let good = vec![
        mode(1.0, "high-level"),
        mode(5.0, "low-level"),
        fall(9.0, "hl-idle"),
        mode(9.02, "high-level"),
        mode(11.0, "landed"),
        down(11.1, "landed", -0.88),
    ];
    fn refs(v: &[Value]) -> Vec<&Value> {
        v.iter().collect()
    }
    let f = check_flight(&refs(&good), &landed, 0.5).expect("a clean flight");
    assert_eq!(f.hand_overs_s.len(), 1);
    let mut cases: Vec<(&str, Vec<Value>, Value, f64)> = Vec::new();
    let mut level_out = good.clone();
    level_out.insert(2, mode(8.0, "level-out"));
    cases.push(("level-out", level_out, landed.clone(), 0.5));
    let mut watchdog = good.clone();
    watchdog[2] = fall(9.0, "watchdog");
    cases.push(("watchdog fall", watchdog, landed.clone(), 0.5));
    let mut long_gap = good.clone();
    long_gap[3] = mode(9.3, "high-level");
    cases.push(("a 0.3 s gap", long_gap, landed.clone(), 0.5));
    let mut hard = good.clone();
    hard[5] = down(11.1, "landed", -2.5);
    cases.push(("hard touch-down", hard, landed.clone(), 0.5));
    let mut crash = good.clone();
    crash.insert(5, down(10.0, "low-level", -0.5));
    cases.push(("touch-down while streaming", crash, landed.clone(), 0.5));
    let mut locked = good.clone();
    locked.push(ev("locked", 12.0, serde_json::json!({"why": "emergency"})));
    cases.push(("locked", locked, landed.clone(), 0.5));
    cases.push(("never took off", good[1..].to_vec(), landed.clone(), 0.5));
    cases.push(("never flew high", good.clone(), landed.clone(), 0.1));
    cases.push(("ends up", good.clone(), serde_json::json!({"pos": [0.0, 0.0, 0.3], "mode": "landed"}), 0.5));
    cases.push(("no touch-down", good[..5].to_vec(), landed.clone(), 0.5));
    for (what, events, last, z) in cases {
        assert!(check_flight(&refs(&events), &last, z).is_err(), "{what} was accepted");
    }
}

#[test]
fn the_real_path_flies_the_firmware_standin_on_its_own_poses_and_lands_every_drone() {
    let Some(python) = peer_python("cyclonedds") else { return };
    peer_python("yaml");
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let yaml = workspace().join("configs/crazyflies-lab-6cf.yaml");
    let yaml = yaml.to_str().expect("a UTF-8 path");
    let domain = ros_domain();
    let mut peer = Crazyswarm2Peer::start_firmware(&python, &ROBOTS, domain, 300, &["--crazyflies-yaml", yaml]);
    wait_line(peer.log(), "kind", "ready", Duration::from_secs(30));

    let run_id = "e2e-cs2-standin";
    let mut cmd = Command::new(brswarm());
    cmd.current_dir(workspace())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["launch", "configs/lab-6cf-swap.toml", "--set", "bridge.backend=crazyswarm2"])
        .args(["--set", "mocap.source=poses"])
        .arg("--set")
        .arg(format!("mocap.ros_domain_id={domain}"))
        .args(["--run-id", run_id])
        .args(["--set", "bridge.dds_interface=127.0.0.1"])
        // Lighter than the lab run; the flight is the point.
        .args(["--set", "game.steps=60", "--set", "game.samples=2000"])
        .arg("--set")
        .arg(scratch.run_dir_set())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let out = wait_output(cmd.spawn().expect("start brswarm launch"), Duration::from_secs(240));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let logs = scratch.path(&format!("runs/{run_id}/logs"));
    let bridge_log = std::fs::read_to_string(logs.join("bridge.log")).unwrap_or_default();
    let mocap_log = std::fs::read_to_string(logs.join("mocap.log")).unwrap_or_default();
    std::thread::sleep(Duration::from_millis(500)); // the last touch-down
    let truth = peer.truth();
    let requests = peer.stop();
    assert!(
        out.status.success(),
        "launch failed\nstdout:\n{stdout}\nstderr:\n{stderr}\nbridge log:\n{bridge_log}\nmocap log:\n{mocap_log}"
    );
    assert!(
        !requests
            .iter()
            .any(|e| e["kind"] == "service" && e["service"].as_str().is_some_and(|s| s.ends_with("/emergency")))
    );

    let samples: Vec<&Value> = truth.iter().filter(|e| e["kind"] == "truth").collect();
    assert!(samples.len() > 500, "only {} truth samples", samples.len());
    let mut per_robot: BTreeMap<&str, Vec<&Value>> = BTreeMap::new();
    for e in &truth {
        if let Some(r) = e["robot"].as_str() {
            per_robot.entry(r).or_default().push(e);
        }
    }
    let last = samples.last().expect("a truth sample");
    let mut failures = Vec::new();
    let mut hand_overs = Vec::new();
    for name in ROBOTS {
        let max_z = samples.iter().map(|s| vec3(&s["robots"][name]["pos"])[2]).fold(0.0, f64::max);
        let events = per_robot.get(name).cloned().unwrap_or_default();
        match check_flight(&events, &last["robots"][name], max_z) {
            Ok(f) => {
                eprintln!(
                    "{name}: modes {:?}, highest {:.2} m, touch-down {:.2} m/s, hand-overs {:?} s",
                    f.modes,
                    f.max_z_m,
                    f.landing_vz_m_s.unwrap_or(f64::NAN),
                    f.hand_overs_s.iter().map(|s| (s * 1000.0).round() / 1000.0).collect::<Vec<_>>()
                );
                hand_overs.extend(f.hand_overs_s);
            }
            Err(e) => failures.push(format!("{name}: {e}")),
        }
    }
    // The true separation while airborne (both above 5 cm).
    let mut min_sep = (f64::INFINITY, 0.0, "", "");
    for s in &samples {
        for (i, a) in ROBOTS.iter().enumerate() {
            for b in &ROBOTS[i + 1..] {
                let (pa, pb) = (vec3(&s["robots"][a]["pos"]), vec3(&s["robots"][b]["pos"]));
                if pa[2] > 0.05 && pb[2] > 0.05 && dist(pa, pb) < min_sep.0 {
                    min_sep = (dist(pa, pb), s["t"].as_f64().unwrap_or(0.0), a, b);
                }
            }
        }
    }
    // Tracking: each streamed setpoint against the truth at the nearest sample (20 ms).
    let mut errors: Vec<f64> = Vec::new();
    let times: Vec<f64> = samples.iter().map(|s| s["t"].as_f64().unwrap_or(0.0)).collect();
    for e in requests.iter().filter(|e| e["kind"] == "full_state") {
        let t = e["t"].as_f64().unwrap_or(0.0);
        let i = times.partition_point(|x| *x < t).min(times.len() - 1);
        errors.push(dist(vec3(&e["pos"]), vec3(&samples[i]["robots"][e["robot"].as_str().unwrap()]["pos"])));
    }
    errors.sort_by(f64::total_cmp);
    let pct = |q: f64| errors.get(((errors.len() as f64 - 1.0) * q) as usize).copied().unwrap_or(f64::NAN);
    eprintln!(
        "true min separation {:.3} m ({} - {} at {:.2} s); tracking error of {} setpoints: median {:.3} m, p95 {:.3} m, max {:.3} m; longest hand-over {:.3} s",
        min_sep.0,
        min_sep.2,
        min_sep.3,
        min_sep.1,
        errors.len(),
        pct(0.5),
        pct(0.95),
        pct(1.0),
        hand_overs.iter().copied().fold(0.0, f64::max)
    );
    assert!(failures.is_empty(), "{}\nbridge log:\n{bridge_log}", failures.join("\n"));
    assert!(errors.len() > 1000, "only {} setpoints streamed", errors.len());
    assert!(
        min_sep.0 >= SAFETY_DISTANCE_M,
        "true separation {:.3} m < {SAFETY_DISTANCE_M} m ({} - {} at {:.2} s)",
        min_sep.0,
        min_sep.2,
        min_sep.3,
        min_sep.1
    );
}
