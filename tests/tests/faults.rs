//! Every fault ends on the ground: the fault matrix (`brswarm chaos`) and the emergency
//! stop, end to end with real processes (docs/safety.md).

use std::time::Duration;

use brswarm_e2e::*;

/// The 4-agent swap of the fault runs: 5 m circle, 2000 samples, 16 s at most.
fn fault_swap(scratch: &Scratch) -> Vec<String> {
    vec![scratch.run_dir_set(), "scenario.diameter_m=5.0".into(), "game.samples=2000".into(), "game.steps=80".into()]
}

#[test]
fn every_process_fault_ends_with_every_drone_on_the_ground() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let json = scratch.path("chaos.json");
    let mut cmd = std::process::Command::new(brswarm());
    cmd.current_dir(workspace()).arg("chaos").arg("configs/swap4.toml");
    for s in fault_swap(&scratch) {
        cmd.arg("--set").arg(s);
    }
    cmd.arg("--out").arg(scratch.path("chaos")).arg("--json").arg(&json).env("RUST_BACKTRACE", "0");
    if peer_python("mcap").is_none() {
        cmd.env_remove("BRSWARM_PYTHON");
    }
    let child = cmd.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().expect("chaos");
    let out = wait_output(child, Duration::from_secs(600));
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}");
    assert!(out.status.success(), "fault matrix failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    let rows = read_json(&json);
    let rows = rows.as_array().expect("rows");
    assert_eq!(rows.len(), 10, "every process kind, SIGKILL and SIGSTOP");
    for r in rows {
        let case = r["case"].as_str().expect("case");
        assert_eq!(r["pass"], true, "{case}: {r:#}");
        let down = r["down_after_s"].as_f64().expect("down time");
        assert!(down > 0.0 && down <= r["bound_s"].as_f64().expect("bound"), "{case}: {r:#}");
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
    let last_truth = last_truth_heights(&dir.join("run.mcap"));
    assert!(last_truth.iter().all(|z| *z <= 0.05), "drones not on the floor: {last_truth:?}");
}
