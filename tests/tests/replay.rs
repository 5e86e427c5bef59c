//! `mocap.source = "replay"` end to end: a stack run records `run.mcap`, a second stack
//! run replays that file's `mocap/state` through the real mocap process, and its own
//! recording shows the first run's poses, not those of its own simulated drones.

use std::path::Path;
use std::time::Duration;

use brswarm_e2e::*;
use brswarm_record::Recording;

const RUN_TIMEOUT: Duration = Duration::from_secs(90);

/// Every recorded `mocap/state` as (valid flags, positions) of the first `n` agents.
fn states(mcap: &Path, n: usize) -> Vec<(Vec<bool>, Vec<[f64; 3]>)> {
    let recording = Recording::open(mcap).unwrap_or_else(|e| panic!("{}: {e}", mcap.display()));
    recording
        .decoded_messages()
        .map(|m| m.expect("decodes"))
        .filter(|m| m.topic == "mocap/state")
        .map(|m| {
            let valid = (0..n).map(|i| m.value["valid"][i].as_bool().expect("bool")).collect();
            let pos = (0..n)
                .map(|i| {
                    let p = &m.value["position_m"][i];
                    [0, 1, 2].map(|k| p[k].as_f64().expect("f64"))
                })
                .collect();
            (valid, pos)
        })
        .collect()
}

#[test]
fn a_recorded_run_is_replayed_through_the_mocap_process() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let small = ["game.samples=1000".to_string(), "game.steps=20".into(), scratch.run_dir_set()];

    // Run 1: the 4-agent swap on a 3 m circle (starts at radius 1.5 m), simulated mocap.
    let mut sets = small.to_vec();
    sets.push("scenario.diameter_m=3.0".into());
    let out = wait_output(spawn_launch("configs/swap4.toml", &sets, &[], "e2e-replay-rec"), RUN_TIMEOUT);
    assert!(out.status.success(), "recording run failed: {}", String::from_utf8_lossy(&out.stderr));
    let recorded = scratch.path("runs").join("e2e-replay-rec").join("run.mcap");
    let first = states(&recorded, 4);
    assert!(first.len() > 100, "{} mocap states recorded", first.len());

    // Run 2: its drones start on a 5 m circle, but mocap replays run 1 (radius 1.5 m).
    let mut sets = small.to_vec();
    sets.extend([
        "scenario.diameter_m=5.0".to_string(),
        "mocap.source=replay".into(),
        format!("mocap.replay_file={}", recorded.display()),
    ]);
    let out = wait_output(spawn_launch("configs/swap4.toml", &sets, &[], "e2e-replay-play"), RUN_TIMEOUT);
    assert!(out.status.success(), "replay run failed: {}", String::from_utf8_lossy(&out.stderr));
    let replayed = states(&scratch.path("runs").join("e2e-replay-play").join("run.mcap"), 4);
    let (valid, pos) = replayed.iter().find(|(v, _)| v.iter().all(|v| *v)).expect("a replayed state with all valid");
    assert!(valid.iter().all(|v| *v));
    for (i, p) in pos.iter().enumerate() {
        let r = p[0].hypot(p[1]);
        assert!((r - 1.5).abs() < 0.1, "agent {i} at radius {r} m: run 1's start circle (1.5 m), not run 2's (2.5 m)");
    }
    // The replayed positions are run 1's (through the tracker's filter: within 5 cm).
    let near_recorded = |p: &[f64; 3], i: usize| {
        first.iter().any(|(v, q)| v[i] && (0..3).map(|k| (q[i][k] - p[k]).powi(2)).sum::<f64>().sqrt() < 0.05)
    };
    for (v, p) in replayed.iter().step_by(25) {
        for (i, (valid, p)) in v.iter().zip(p).enumerate() {
            if *valid {
                assert!(near_recorded(p, i), "agent {i} at {p:?} was never near there in run 1");
            }
        }
    }
}
