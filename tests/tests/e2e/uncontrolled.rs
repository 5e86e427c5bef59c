//! Uncontrolled bodies through the real processes (issue #13, "Uncontrolled agents"): a
//! scripted intruder crosses a 4-agent swap. The sim mocap source drives it on its script,
//! the coordinator predicts it, every planner keeps clear of it; the launch summary and
//! the MCAP say no agent came within the safety distance of it and every agent arrived.

use std::time::Duration;

use brswarm_e2e::*;

const RUN_TIMEOUT: Duration = Duration::from_secs(90);

#[test]
fn a_scripted_intruder_crossing_a_four_agent_swap_is_avoided_and_every_agent_arrives() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-intruder";
    let sets = vec![scratch.run_dir_set(), "game.samples=2000".into()];
    let child = spawn_launch("configs/intruder4.toml", &sets, &[], run_id);
    let out = wait_output(child, RUN_TIMEOUT);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "launch failed: {stdout}\n{stderr}");
    let run_dir = scratch.path("runs").join(run_id);
    let s = read_json(&run_dir.join("summary.json"));
    let safety = 0.25;
    let nearest = s["min_separation_uncontrolled_m"].as_f64().unwrap_or_else(|| panic!("no intruder seen: {s:#}"));
    assert!(nearest > safety, "an agent came within {nearest:.3} m of the intruder: {s:#}");
    // the intruder really crossed the swap (the planners had to give way): it came within
    // reach of the collision penalty radius (1 m) of some agent
    assert!(nearest < 1.5, "the intruder never came near the swap ({nearest:.3} m): {s:#}");
    assert_eq!(s["uncontrolled_violations"], 0, "{s:#}");
    assert_eq!(s["collisions"], 0, "{s:#}");
    for a in s["agents"].as_array().expect("agents") {
        assert_eq!(a["reached_goal"], true, "agent {} did not reach its goal: {s:#}", a["name"]);
    }
    // the recording: the intruder is in mocap/state and the rounds carry its prediction;
    // analyze recomputes the launch summary and a recorded round re-simulates bit for bit
    let mcap = run_dir.join("run.mcap");
    let counts = mcap_counts(&mcap);
    for topic in ["mocap/state", "ibr/round", "plan", "/tf", "/scene/drones"] {
        assert!(counts.get(topic).copied().unwrap_or(0) > 0, "{topic} recorded: {counts:?}");
    }
    let an_json = scratch.path("an.json");
    let p = |p: &std::path::Path| p.display().to_string();
    let analyzed = brswarm_ok(&["analyze", &p(&mcap), "--json", &p(&an_json), "--resim", "20:0:2"]);
    assert_eq!(read_json(&an_json), s, "analyze == launch summary");
    assert!(String::from_utf8_lossy(&analyzed.stdout).contains("bit-identical"), "{analyzed:?}");
}
