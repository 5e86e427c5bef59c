//! Recordings end to end: `brswarm sim --mcap` files read by the official python `mcap`
//! package (a reader we did not write) with Foxglove's protobuf schemas and JSON Schema
//! validation, `brswarm analyze` recomputing the printed summary, `--resim` bit-identical
//! and able to fail, and a recorder killed by SIGKILL leaving a recoverable file. (The
//! recording of a whole `brswarm launch` is checked the same way by `stack.rs`, on the
//! swap it flies there.)

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use brswarm_e2e::*;
use brswarm_record::Recording;

const RUN_TIMEOUT: Duration = Duration::from_secs(120);

#[test]
fn sim_mcap_analyzes_to_the_sim_summary_resims_bit_identically_and_python_reads_it() {
    let scratch = Scratch::new();
    let (mcap, sim_json, an_json) = (scratch.path("sim.mcap"), scratch.path("sim.json"), scratch.path("an.json"));
    let s = |p: &Path| p.display().to_string();
    brswarm_ok(&[
        "sim",
        "configs/swap4.toml",
        "--set",
        "game.samples=1000",
        "--set",
        "game.steps=25",
        "--seed",
        "3",
        "--quiet",
        "--json",
        &s(&sim_json),
        "--mcap",
        &s(&mcap),
    ]);
    let plots = scratch.path("plots");
    let csv = scratch.path("csv");
    let out = brswarm_ok(&[
        "analyze",
        &s(&mcap),
        "--json",
        &s(&an_json),
        "--csv",
        &s(&csv),
        "--plot",
        &s(&plots),
        "--resim",
        "0:0:0",
        "--resim",
        "12:1:2",
        "--resim",
        "24:1:3",
    ]);
    assert_eq!(read_json(&an_json), read_json(&sim_json), "analyze recomputes exactly what sim printed");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(stdout.matches("bit-identical").count(), 3, "{stdout}");
    for f in ["trajectories.png", "min_distance.png", "ibr.png"] {
        assert!(std::fs::metadata(plots.join(f)).map(|m| m.len() > 1000).unwrap_or(false), "{f} written");
    }
    for f in ["states.csv", "plans.csv", "plan_trajectories.csv", "strategies.csv", "timings.csv"] {
        let text = std::fs::read_to_string(csv.join(f)).expect(f);
        assert!(text.lines().count() > 25, "{f} has rows");
    }
    // 25 steps × the IBR iterations × 4 agents best responses, each with its Gauss-Seidel round.
    let ours = Recording::open(&mcap).expect("open");
    let summary = read_json(&sim_json);
    let steps = summary["steps"].as_f64().expect("steps");
    let iterations = (summary["ibr"]["iterations_mean"].as_f64().expect("iterations_mean") * steps).round();
    let responses = 4 * iterations as u64;
    assert!(responses > 4 * 25, "more than one iteration per step on average: {responses}");
    assert_eq!(ours.message_count("ibr/strategy"), responses);
    assert_eq!(ours.message_count("ibr/round"), responses);
    assert_eq!(ours.message_count("plan"), 25);
    python_mcap_check(&mcap);
}

#[test]
fn resim_detects_a_different_recorded_strategy() {
    // The same recording analysed under another seed's config must not match: --resim can fail.
    let scratch = Scratch::new();
    let mcap = scratch.path("sim.mcap");
    let s = |p: &Path| p.display().to_string();
    brswarm_ok(&[
        "sim",
        "configs/swap4.toml",
        "--set",
        "game.samples=500",
        "--set",
        "game.steps=3",
        "--quiet",
        "--mcap",
        &s(&mcap),
    ]);
    // Rewrite the recording with its rounds intact but every strategy's ESS changed by one ulp.
    let tampered = scratch.path("tampered.mcap");
    brswarm_e2e::rewrite_strategies(&mcap, &tampered, |ess| f64::from_bits(ess.to_bits() + 1));
    let out = Command::new(brswarm())
        .args(["analyze", &s(&tampered), "--resim", "1:1:1"])
        .current_dir(workspace())
        .output()
        .expect("run");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "a differing strategy fails the command: {stdout}");
    assert!(stdout.contains("DIFFERENT"), "{stdout}");
}

#[test]
fn a_recorder_killed_by_sigkill_leaves_a_file_analyze_recovers() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-reckill";
    let sets = vec![scratch.run_dir_set(), "game.samples=2000".into(), "game.steps=80".into()];
    let child = spawn_launch("configs/swap4.toml", &sets, &[], run_id);
    let recorder =
        poll_until(Duration::from_secs(20), || run_processes(run_id).into_iter().find(|p| p.exe == "brswarm-recorder"))
            .expect("the recorder starts");
    // Long enough for several closed chunks (a chunk closes at least once a second).
    std::thread::sleep(Duration::from_secs(5));
    // SAFETY: kill(2) of a process this test's launch started.
    unsafe { libc::kill(recorder.pid as i32, libc::SIGKILL) };
    let out = wait_output(child, RUN_TIMEOUT);
    assert!(!out.status.success(), "a dead recorder fails the launch");
    assert!(String::from_utf8_lossy(&out.stderr).contains("recorder"), "{}", String::from_utf8_lossy(&out.stderr));
    // The launcher moved the cut file aside and recovered it into run.mcap itself.
    let dir = scratch.path("runs").join(run_id);
    let by_launcher = Recording::open(dir.join("run.mcap")).expect("the launcher recovered run.mcap");
    assert!(by_launcher.message_count("plan") >= 10, "{}", by_launcher.message_count("plan"));
    let mcap = dir.join("run.cut.mcap");
    assert!(Recording::open(&mcap).is_err(), "the cut file has no summary");
    let s = |p: &Path| p.display().to_string();
    let an = brswarm_ok(&["analyze", &s(&mcap), "--recover"]);
    let stdout = String::from_utf8_lossy(&an.stdout);
    assert!(stdout.contains("recovered"), "{stdout}");
    let recovered = mcap.with_file_name("run.cut.recovered.mcap");
    let r = Recording::open(&recovered).expect("the recovered file opens");
    assert!(r.message_count("plan") >= 10, "plans of ≥ 1 s survive: {}", r.message_count("plan"));
    assert!(r.message_count("mocap/state") >= 100);
    if let Some(py) = peer_python("mcap") {
        let out = Command::new(py).arg(peer_script("mcap_check.py")).arg(&recovered).output().expect("python");
        assert!(out.status.success(), "python reads the recovered file: {}", String::from_utf8_lossy(&out.stderr));
    }
}
