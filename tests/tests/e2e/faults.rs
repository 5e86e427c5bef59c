//! Every fault ends on the ground: the fault matrix (`brswarm chaos`) and the emergency
//! stop, end to end with real processes (docs/safety.md).

use std::time::Duration;

use brswarm_e2e::*;

/// The 4-agent swap of the fault runs: 5 m circle, 2000 samples, 16 s at most.
fn fault_swap(scratch: &Scratch) -> Vec<String> {
    vec![scratch.run_dir_set(), "scenario.diameter_m=5.0".into(), "game.samples=2000".into(), "game.steps=80".into()]
}

/// `brswarm ARGS` from the workspace (without backtraces; without `BRSWARM_PYTHON` when
/// the venv is missing on a developer machine), waited for up to `timeout`: its output,
/// stdout printed, and the JSON it wrote to `json`.
fn brswarm_json(
    args: &[String],
    json: &std::path::Path,
    timeout: Duration,
) -> (std::process::Output, serde_json::Value) {
    let mut cmd = std::process::Command::new(brswarm());
    cmd.current_dir(workspace()).args(args).arg("--json").arg(json).env("RUST_BACKTRACE", "0");
    if peer_python("mcap").is_none() {
        cmd.env_remove("BRSWARM_PYTHON");
    }
    let child = cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().expect("brswarm");
    let out = wait_output(child, timeout);
    println!("{}", String::from_utf8_lossy(&out.stdout));
    let value = if json.exists() { read_json(json) } else { serde_json::Value::Null };
    (out, value)
}

/// `--set` arguments.
fn sets(list: &[String]) -> Vec<String> {
    list.iter().flat_map(|s| ["--set".to_string(), s.clone()]).collect()
}

/// Who lands whom in each case, as `bridge/safety` must say (docs/safety.md, the fault
/// table), written here apart from `brswarm chaos`'s own rules: the faulted drone's
/// reason (agent 1 for a planner or a body) or every drone's, and the others' when one is
/// faulted. `None`: the bridge is the faulted process (its lander lands the drones).
fn expected_reasons(case: &str) -> Option<(&'static str, Option<&'static str>)> {
    Some(match case {
        "planner-sigkill" | "planner-sigstop" => ("planner-failed", Some("run-end")),
        "natnet-untracked" => ("mocap-stale", Some("run-end")),
        // the launcher sees a death at once, and a hung recorder after its watchdog
        "coordinator-sigkill" | "mocap-sigkill" | "recorder-sigkill" | "recorder-sigstop" => ("process-fault", None),
        // the bridge's own rules (1.5 s) come before the launcher's watchdog (2 s)
        "coordinator-sigstop" => ("plan-stale", None),
        "mocap-sigstop" | "natnet-silent" | "poses-silent" => ("mocap-silent", None),
        // a frozen stream: every pose stale after mocap.frozen_frames, the mocap rule
        "natnet-frozen" => ("mocap-frozen", None),
        "crazyswarm2-server-exits" => ("link-lost", None),
        "natnet-garbage" => ("run-end", None),
        _ => return None,
    })
}

/// Asserts a chaos row's per-drone landing reasons against [`expected_reasons`].
fn assert_reasons(r: &serde_json::Value) {
    let case = r["case"].as_str().expect("case");
    let Some((faulted, others)) = expected_reasons(case) else { return };
    let reasons: Vec<Option<&str>> = r["reasons"].as_array().expect("reasons").iter().map(|v| v.as_str()).collect();
    assert!(!reasons.is_empty(), "{case}: no bridge/safety seen: {r:#}");
    for (i, reason) in reasons.iter().enumerate() {
        let want = match others {
            Some(o) if i != 1 => o,
            _ => faulted,
        };
        assert_eq!(*reason, Some(want), "{case}: drone {i}: {r:#}");
    }
}

#[test]
fn every_process_fault_ends_with_every_drone_on_the_ground() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let mut args = vec!["chaos".to_string(), "configs/swap4.toml".to_string()];
    args.extend(sets(&fault_swap(&scratch)));
    args.extend(["--out".to_string(), scratch.path("chaos").display().to_string()]);
    // the wall-clock bounds printed (`late`), not judged: this machine's load is not the
    // stack's; every rule's own wait is judged from the bus's timestamps (`why`)
    args.push("--timing-report-only".to_string());
    let (out, rows) = brswarm_json(&args, &scratch.path("chaos.json"), Duration::from_secs(600));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "fault matrix failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let rows = rows.as_array().expect("rows");
    // every process kind (SIGKILL, SIGSTOP), the mocap sources silent, a body untracked,
    // a frozen stream, garbage packets, the Crazyswarm2 server gone
    assert_eq!(rows.len(), 16, "{rows:#?}");
    for r in rows {
        let case = r["case"].as_str().expect("case");
        if r["skipped"] == true {
            assert!(std::env::var_os("BRSWARM_PYTHON").is_none(), "{case} skipped with python: {r:#}");
            continue;
        }
        // every check but the wall-clock bound (a figure of this machine, printed)
        assert_eq!(r["why"], serde_json::json!([]), "{case}: {r:#}");
        assert_reasons(r);
        if case == "natnet-garbage" {
            assert_eq!(r["exit_code"], 0, "garbage is absorbed: {r:#}");
            continue;
        }
        let down = r["down_after_s"].as_f64().expect("down time");
        assert!(down > 0.0, "{case}: down before the fault: {r:#}");
        eprintln!("{case}: down {down:.2} s after the fault (bound {}; {})", r["bound_s"], r["late"]);
        assert!(r["min_separation_m"].as_f64().expect("sep") >= r["safety_distance_m"].as_f64().expect("d"));
        assert_ne!(r["exit_code"], 0, "{case}");
        if std::env::var_os("BRSWARM_PYTHON").is_some() {
            assert!(r["mcap"].as_str().expect("mcap").starts_with("python mcap"), "{case}: {r:#}");
        }
    }
}

/// SIGINT twice to `brswarm launch`: the first lands, the second cuts the motors
/// (`emergency` on `control`); the drones end on the floor in state `emergency`.
#[test]
fn a_second_ctrl_c_sends_the_emergency_stop() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-emergency";
    let mut sets = fault_swap(&scratch);
    // a slow descent so the second ctrl-c comes while the drones are still in the air
    sets.push("scenario.altitude_m=1.2".into());
    sets.push("bridge.takeoff_height_m=1.2".into());
    let child = spawn_launch("configs/swap4.toml", &sets, &[], run_id);
    let pid = child.id() as i32;
    let dir = scratch.path("runs").join(run_id);
    // wait for flight (the first plans), then ctrl-c, and again 0.5 s later
    poll_until(Duration::from_secs(30), || {
        run_processes(run_id).iter().any(|p| p.exe == "brswarm-coordinator").then_some(())
    })
    .expect("the stack starts");
    std::thread::sleep(Duration::from_secs(4));
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(pid, libc::SIGINT) };
    std::thread::sleep(Duration::from_millis(500));
    unsafe { libc::kill(pid, libc::SIGINT) };
    let out = wait_output(child, Duration::from_secs(60));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "an emergency stop is a failed run: {stdout}");
    assert!(stdout.contains("emergency stop sent"), "{stdout}");
    assert!(stderr.contains("emergency stop (second ctrl-c)"), "{stderr}");
    let s = read_json(&dir.join("summary.json"));
    for a in s["agents"].as_array().expect("agents") {
        assert_eq!(a["safety_state"], "emergency", "{a:#}");
        assert_eq!(a["reason"], "emergency", "{a:#}");
    }
    // the recording has the emergency command and every drone on the floor at the end
    let counts = mcap_counts(&dir.join("run.mcap"));
    assert!(counts.get("bridge/safety").copied().unwrap_or(0) > 0, "{counts:?}");
    let mcap = dir.join("run.mcap");
    let last_truth = last_truth_heights(&mcap);
    assert!(last_truth.iter().all(|z| *z <= 0.05), "drones not on the floor: {last_truth:?}");
    // the emergency came while the drones were in the air (landing for the first ctrl-c)
    for (i, d) in safety_timeline(&mcap).iter().enumerate() {
        let states: Vec<&str> = d.transitions.iter().map(|(s, _, _)| s.as_str()).collect();
        let landing = d.transitions.iter().position(|(s, r, _)| s.as_str() == "landing" && r == "operator");
        let cut = d.transitions.iter().position(|(s, _, _)| s.as_str() == "emergency");
        assert!(landing.is_some_and(|l| cut.is_some_and(|c| l < c)), "drone {i}: landing, then emergency: {states:?}");
        let cut_ns = d.transitions[cut.expect("cut")].2;
        let z = truth_heights_at(&mcap, cut_ns)[i];
        assert!(z > 0.05, "drone {i} at {z} m when its motors were cut: not airborne");
    }
}

/// The two cases on the lab config: the NatNet server stops streaming, and the
/// coordinator is stopped (SIGSTOP): every drone lands (the time printed, not asserted), by
/// the bridge's own rule (`mocap-silent`, `plan-stale` in `bridge/safety`, not the
/// launcher's watchdog), the exit is non-zero naming the cause, the MCAP is readable,
/// and every other check of the case passes. (The true separation is asserted for the
/// NatNet case only: a coordinator hung mid-swap holds the drones 0.53–0.59 m apart in
/// this 0.5 m-box room, a margin the sim's lag behind the hold points decides, and the
/// rule that makes it is asserted on the simulated clock:
/// `two_crossing_drones_hold_at_points_kept_the_safety_distance_apart` in the bridge.)
#[test]
fn lab_swap_natnet_stops_and_coordinator_sigstop_land_every_drone() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let mut args = vec!["chaos".to_string(), "configs/lab-6cf-swap.toml".to_string()];
    args.extend(sets(&["game.samples=2000".to_string(), scratch.run_dir_set()]));
    args.extend(["--only", "natnet-silent", "--only", "coordinator-sigstop"].map(String::from));
    args.extend(["--out".to_string(), scratch.path("chaos").display().to_string()]);
    let (out, rows) = brswarm_json(&args, &scratch.path("chaos.json"), Duration::from_secs(300));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let rows = rows.as_array().expect("rows");
    assert_eq!(rows.len(), 2, "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for r in rows {
        assert!(r["all_down_at_end"] == true && r["named"] == true, "{r:#}");
        let down = r["down_after_s"].as_f64().expect("down");
        eprintln!("{}: down {down:.2} s after the fault (bound {}; {})", r["case"], r["bound_s"], r["late"]);
        assert_ne!(r["exit_code"], 0, "{r:#}");
        assert!(!r["mcap"].as_str().expect("mcap").starts_with("unreadable"), "{r:#}");
        assert_reasons(r);
        if r["case"] == "natnet-silent" {
            assert_eq!(r["why"], serde_json::json!([]), "{r:#}");
        } else {
            let why = r["why"].as_array().expect("why");
            assert!(why.iter().all(|w| w.as_str().is_some_and(|w| w.starts_with("separation"))), "{r:#}");
        }
    }
}

/// Mocap integrity's acceptance (docs/safety.md, "Mocap integrity"): a frozen NatNet
/// stream during `lab-6cf-swap` (the stand-in repeats every pose bit for bit from 6 s
/// after streaming began, ≈ 3 s into the flight, while the simulated drones fly on) lands
/// every drone by itself: each holds, then lands for `mocap-frozen` in `bridge/safety`, no
/// sooner than the mocap rule allows after its last fresh pose (`brswarm chaos`'s
/// verdict); every drone is on the ground within 15 s of the first plan by the messages'
/// own stamps; the exit is non-zero naming the reason; the MCAP is readable. (Before, the
/// stack flew on such a stream for as long as the run lasted.)
#[test]
fn a_frozen_natnet_stream_mid_lab_swap_lands_every_drone_for_mocap_frozen() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let mut args = vec!["chaos".to_string(), "configs/lab-6cf-swap.toml".to_string()];
    args.extend(sets(&["game.samples=2000".to_string(), scratch.run_dir_set()]));
    args.extend(["--only", "natnet-frozen"].map(String::from));
    args.extend(["--out".to_string(), scratch.path("chaos").display().to_string()]);
    let (out, rows) = brswarm_json(&args, &scratch.path("chaos.json"), Duration::from_secs(180));
    let rows = rows.as_array().expect("rows");
    assert_eq!(rows.len(), 1, "{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let r = &rows[0];
    assert!(r["all_down_at_end"] == true && r["named"] == true, "{r:#}");
    assert_ne!(r["exit_code"], 0, "{r:#}");
    assert!(!r["mcap"].as_str().expect("mcap").starts_with("unreadable"), "{r:#}");
    assert_reasons(r);
    assert_eq!(r["why"], serde_json::json!([]), "{r:#}");
    let since_start = r["down_after_start_s"].as_f64().unwrap_or_else(|| panic!("never all down: {r:#}"));
    eprintln!(
        "natnet-frozen: every drone down {since_start:.2} s after the first plan, {:.2} s after the first frozen state",
        r["down_after_s"].as_f64().unwrap_or(f64::NAN)
    );
    assert!(since_start <= 15.0, "every drone down {since_start} s after the first plan: {r:#}");
}

/// A dry run without a Crazyswarm2 server never starts: no per-agent table of states that
/// never existed, and the bridge's own error (the `/all/emergency` wait) in the message.
#[test]
fn a_run_that_never_started_says_so_with_the_failing_process_error() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let sets = vec![
        scratch.run_dir_set(),
        "bridge.backend=crazyswarm2".to_string(),
        "bridge.server_timeout_s=2".to_string(),
        "bridge.dds_interface=127.0.0.1".to_string(),
    ];
    let mut child = spawn_launch("configs/lab-6cf-swap.toml", &sets, &["--dry-run"], "e2e-never-started");
    let _ = &mut child;
    let out = wait_output(child, Duration::from_secs(60));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stdout.contains("the run never started"), "{stdout}");
    assert!(!stdout.contains("min separation"), "no metrics of a run that never flew: {stdout}");
    assert!(stderr.contains("bridge died") && stderr.contains("/all/emergency"), "{stderr}");
    let s = read_json(&scratch.path("runs").join("e2e-never-started").join("summary.json"));
    assert_eq!(s["started"], false, "{s:#}");
    assert_eq!(s["agents"].as_array().map(Vec::len), Some(0));
}

/// The soak, 2 minutes judged on three 40 s windows (window 0 the warm-up, window 1 the
/// reference, window 2 compared with it): a planner fault every 60 s (a SIGSTOP at 30 s,
/// whose restart is the processes' one-off growth, in the warm-up; a SIGKILL at 90 s;
/// restarts on): RSS of every process flat and each followed warm for
/// a window, no uncounted loss, and, from the recording's own timestamps, no round of any
/// cycle past its budget through the faults. The cycle p99 is printed, not judged: it is
/// this shared machine's load (`brswarm soak` judges it on a quiet one, over minutes).
#[test]
fn a_two_minute_soak_with_two_planner_faults_stays_flat() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let mut args = ["soak", "configs/swap4.toml", "--minutes", "2", "--window-s", "40", "--fault-every-s", "60"]
        .map(String::from)
        .to_vec();
    args.push("--timing-report-only".into());
    args.extend(sets(&["scenario.diameter_m=5.0".to_string(), "game.samples=2000".to_string()]));
    args.extend(["--out".to_string(), scratch.path("runs").display().to_string()]);
    let (out, r) = brswarm_json(&args, &scratch.path("soak.json"), Duration::from_secs(300));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}\n{}", String::from_utf8_lossy(&out.stdout));
    let windows = r["minutes"].as_array().expect("windows");
    assert_eq!(windows.len(), 3, "{r:#}");
    assert_eq!(r["window_s"], 40, "{r:#}");
    let faults: Vec<&str> =
        windows.iter().flat_map(|m| m["faults"].as_array().into_iter().flatten()).filter_map(|f| f.as_str()).collect();
    assert_eq!(faults.len(), 2, "a fault every 60 s: {r:#}");
    assert!(faults[0].starts_with("SIGSTOP planner-0") && faults[1].starts_with("SIGKILL planner-1"), "{faults:?}");
    for (topic, v) in r["losses"].as_object().expect("losses") {
        assert!(v[0].as_u64() <= v[1].as_u64(), "{topic}: uncounted loss {v}");
    }
    assert!(r["failures"].as_array().is_some_and(Vec::is_empty), "{r:#}");
    // every process followed warm for a window (the soak's own rule, asserted here too)
    let followed = r["rss_followed_s"].as_object().expect("followed");
    for name in ["bridge", "coordinator", "mocap", "recorder", "planner-0", "planner-1", "planner-2", "planner-3"] {
        let s = followed.get(name).and_then(|v| v.as_f64()).unwrap_or(0.0);
        assert!(s >= 35.0, "{name} followed {s} s: {r:#}");
    }
    let p99 = r["cycle_p99_ms"].as_array().expect("the p99 of windows 1 and 2");
    assert_eq!(p99.len(), 2, "{r:#}");
    // launch.restart = "planners": every killed or hung planner came back within
    // safety.planner_land_s, so no drone was landed for its planner
    let runs = std::fs::read_dir(scratch.path("runs")).expect("runs").flatten().next().expect("the soak's run");
    let s = read_json(&runs.path().join("summary.json"));
    for a in s["agents"].as_array().expect("agents") {
        assert_eq!(a["reason"], "run-end", "restarted in time, landed at the end: {a:#}");
    }
    let mcap = runs.path().join("run.mcap");
    let rounds = assert_rounds_within_budget(&mcap);
    assert!(rounds > 1000, "{rounds} rounds checked");
    for (i, d) in safety_timeline(&mcap).iter().enumerate() {
        assert_eq!(d.landing().map(|(_, r)| r), Some("run-end"), "drone {i}: {d:?}");
    }
}

/// The second ctrl-c of `brswarm launch` in a dry run reaches the Crazyswarm2 stand-in's
/// `/all/emergency` (the wire side of the emergency path; the sim side is above).
#[test]
fn a_second_ctrl_c_of_a_dry_run_calls_all_emergency_on_the_crazyswarm2_server() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let domain = ros_domain();
    let mut peer = Crazyswarm2Peer::start(&python, &["cf1", "cf2", "cf3", "cf4"], domain, 120, &[]);
    let run_id = "e2e-cs2-emergency";
    let mut cmd = std::process::Command::new(brswarm());
    cmd.current_dir(workspace()).env("ROS_DOMAIN_ID", domain.to_string()).env("RUST_BACKTRACE", "0");
    cmd.args(["launch", "configs/swap4.toml", "--dry-run", "--run-id", run_id]);
    cmd.args(["--set", "bridge.backend=crazyswarm2", "--set", "bridge.dds_interface=127.0.0.1"]);
    for s in fault_swap(&scratch) {
        cmd.arg("--set").arg(s);
    }
    let child = cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().expect("launch");
    let pid = child.id() as i32;
    // flying: the stand-in receives full states
    poll_until(Duration::from_secs(40), || {
        std::fs::read_to_string(peer.log()).ok().filter(|t| t.matches("\"full_state\"").count() > 50).map(|_| ())
    })
    .expect("the dry run streams full states");
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(pid, libc::SIGINT) };
    std::thread::sleep(Duration::from_millis(400));
    unsafe { libc::kill(pid, libc::SIGINT) };
    let out = wait_output(child, Duration::from_secs(60));
    assert!(!out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
    std::thread::sleep(Duration::from_millis(300));
    let events = peer.stop();
    let emergency = events.iter().filter(|e| e["kind"] == "service" && e["service"] == "/all/emergency").count();
    assert!(emergency >= 1, "the stand-in got /all/emergency: {events:?}");
    let s = read_json(&scratch.path("runs").join(run_id).join("summary.json"));
    for a in s["agents"].as_array().expect("agents") {
        assert_eq!(a["safety_state"], "emergency", "{a:#}");
    }
}
