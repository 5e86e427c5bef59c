//! Replay of files written by the recorder's own writer (`McapRecorder`), with the run
//! config as metadata like the recorder service writes it.

use std::path::Path;

use brswarm_msgs::MocapState;
use brswarm_record::{ChannelSpec, McapRecorder, RecorderOptions, RunMetadata};

use super::*;

const CONFIG: &str = "[scenario]\nagents = 3\n[agent.1]\nname = \"ego\"\n";

/// `n` frames `period_ns` apart: agent 0 moves along x at 1 m/s, agent 1 is valid only in
/// even frames, agent 2 is stale from frame 5.
fn record(path: &Path, n: u64, period_ns: u64, with_config: bool) {
    let mut recorder = McapRecorder::create(path, RecorderOptions::default()).expect("create");
    if with_config {
        recorder.write_run_metadata(&RunMetadata::new("rec-1", 1, CONFIG)).expect("metadata");
    }
    let other = recorder.add_channel(&ChannelSpec::of::<u64>("plan")).expect("channel");
    let channel = recorder.add_channel(&ChannelSpec::of::<MocapState>("mocap/state")).expect("channel");
    for k in 0..n {
        let t = 5_000_000_000 + k * period_ns;
        let mut s = MocapState { n_agents: 3, frame: k, ..MocapState::ZERO };
        s.header.mono_ns = t;
        s.position_m[0] = [k as f64 * period_ns as f64 * 1e-9, 0.0, 0.3];
        s.position_m[1] = [0.0, 1.0, 0.5];
        s.position_m[2] = [2.0, 0.0, 0.5];
        s.valid = [true; 16];
        s.valid[1] = k % 2 == 0;
        s.stale[2] = k >= 5;
        recorder.write_value(channel, t, t, &s).expect("write");
        recorder.write_value(other, t, t, &k).expect("write");
    }
    recorder.finish_file().expect("finish");
}

fn open(path: &Path, speed: f64, looping: bool) -> ReplaySource {
    let params = ReplayParams { file: path.to_path_buf(), speed, looping };
    ReplaySource::open(&params, &["x".into(), "y".into(), "z".into()]).expect("opens")
}

#[test]
fn plays_the_recorded_states_by_name_at_real_time() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("run.mcap");
    record(&file, 20, 10_000_000, true);
    let mut r = open(&file, 1.0, false);
    assert_eq!(r.body_names(), ["cf1", "ego", "cf3"], "names of the recorded config");
    assert_eq!(r.frame_count(), 20);
    assert!((r.duration_s() - 0.19).abs() < 1e-9);
    let mut f = Frame::default();
    let mut got = Vec::new();
    let start = 1_000_000_000u64;
    for ms in 0..300u64 {
        if r.poll_frame(start + ms * 1_000_000, &mut f).expect("never fails") {
            got.push(f.clone());
        }
    }
    assert_eq!(got.len(), 20, "every frame once");
    for (k, f) in got.iter().enumerate() {
        assert_eq!(f.number, k as u64);
        assert_eq!(f.capture_mono_ns, start + k as u64 * 10_000_000, "paced like the recording");
        assert!(f.bodies[0].tracked);
        assert!((f.bodies[0].position_m.x - k as f64 * 0.01).abs() < 1e-12);
        assert_eq!(f.bodies[1].tracked, k % 2 == 0, "recorded validity");
        assert_eq!(f.bodies[2].tracked, k < 5, "stale when recorded = untracked");
    }
    assert!(!r.poll_frame(start + 10_000_000_000, &mut f).expect("ok"), "ended");
    assert!(r.health_note().contains("ended"), "{}", r.health_note());
}

#[test]
fn faster_playback_and_late_polls_skip_instead_of_bursting() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("run.mcap");
    record(&file, 100, 10_000_000, true);
    let mut r = open(&file, 4.0, false);
    let mut f = Frame::default();
    assert!(r.poll_frame(0, &mut f).expect("ok"));
    assert_eq!(r.next_frame_due_ns(), Some(2_500_000), "10 ms at 4x");
    // 0.1 s later: recorded 0.4 s → frame 40 is the newest due
    assert!(r.poll_frame(100_000_000, &mut f).expect("ok"));
    assert!((f.bodies[0].position_m.x - 0.40).abs() < 1e-12, "{}", f.bodies[0].position_m.x);
    assert_eq!(f.number, 1);
    assert!(r.health_note().contains("39 skipped"), "{}", r.health_note());
}

#[test]
fn looping_starts_over_one_period_after_the_end() {
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("run.mcap");
    record(&file, 5, 10_000_000, false);
    let mut r = open(&file, 1.0, true);
    assert_eq!(r.body_names(), ["x", "y", "z"], "no recorded config: the fallback names");
    let mut f = Frame::default();
    let mut captures = Vec::new();
    for ms in 0..200u64 {
        if r.poll_frame(ms * 1_000_000, &mut f).expect("ok") {
            captures.push((f.number, f.capture_mono_ns, f.bodies[0].position_m.x));
        }
    }
    assert_eq!(captures.len(), 20, "5 frames a lap, a lap every 50 ms");
    assert_eq!(captures[5].1, 50_000_000, "second lap one mean period after the 40 ms end");
    assert_eq!(captures[5].2, 0.0, "from the start again");
    assert!(captures.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1));
}

#[test]
fn unreadable_recordings_are_clear_errors() {
    let dir = tempfile::tempdir().expect("tmp");
    let missing = ReplayParams { file: dir.path().join("nope.mcap"), speed: 1.0, looping: false };
    let e = ReplaySource::open(&missing, &[]).expect_err("missing");
    assert!(e.to_string().contains("nope.mcap"), "{e}");

    let garbage = dir.path().join("garbage.mcap");
    std::fs::write(&garbage, b"not an mcap file at all").expect("write");
    let e = ReplaySource::open(&ReplayParams { file: garbage, speed: 1.0, looping: false }, &[]).expect_err("garbage");
    assert!(e.to_string().contains("garbage.mcap"), "{e}");

    let empty = dir.path().join("empty.mcap");
    let mut recorder = McapRecorder::create(&empty, RecorderOptions::default()).expect("create");
    recorder.add_channel(&ChannelSpec::of::<u64>("plan")).expect("channel");
    recorder.finish_file().expect("finish");
    let e = ReplaySource::open(&ReplayParams { file: empty, speed: 1.0, looping: false }, &[]).expect_err("no channel");
    assert!(e.to_string().contains("no mocap/state channel"), "{e}");

    let file = dir.path().join("run.mcap");
    record(&file, 3, 10_000_000, true);
    let e = ReplaySource::open(&ReplayParams { file, speed: 0.0, looping: false }, &[]).expect_err("speed");
    assert!(e.to_string().contains("mocap.replay_speed"), "{e}");
}
