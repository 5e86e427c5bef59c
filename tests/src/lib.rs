//! Helpers for the end-to-end tests: run `brswarm` in a scratch folder, read summaries
//! and recordings, and the in-process coordinator stack ([`coordinator_stack`]). The
//! helpers every test crate shares (processes, runs, peers, waiting) are in
//! `brswarm-test-kit`, re-exported here.
//!
//! The binaries must be built first (`cargo build --workspace --bins`, as the
//! README's test command does); the tests use the ones in the same target profile
//! folder as the test executable.

pub mod coordinator_stack;
mod foxglove_layout;
mod mcap_check;
mod recorded;

pub use foxglove_layout::{LayoutReferences, check_layout, layout_references};
pub use mcap_check::python_mcap_check;
pub use recorded::{DroneSafety, assert_rounds_within_budget, plans_and_rounds, safety_timeline, truth_heights_at};

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Mutex, MutexGuard};

pub use brswarm_test_kit::{
    Crazyswarm2Peer, KillOnDrop, RunProcess, Scratch, TestRun, Tmux, bin_dir, collect_until_done,
    install_signal_handler, log_lines, peer_python, peer_script, poll_until, run_processes, service_command, wait_for,
    wait_line, wait_output, workspace,
};

/// The `brswarm` binary; panics with the build command if it is missing.
pub fn brswarm() -> PathBuf {
    let p = bin_dir().join("brswarm");
    assert!(p.exists(), "{} is missing: run `cargo build --workspace --bins` first", p.display());
    p
}

/// `brswarm ARGS` from the workspace, waited for; panics with its output if it fails.
pub fn brswarm_ok(args: &[&str]) -> Output {
    let out = Command::new(brswarm()).args(args).current_dir(workspace()).output().expect("run brswarm");
    assert!(
        out.status.success(),
        "brswarm {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A ROS 2 domain (`ROS_DOMAIN_ID`) of its own for every call in this test process: the
/// tests of the e2e binary run side by side, and two DDS peers on one domain would hear
/// each other. Domains 100..=229 in turn, starting at an offset from the pid (the bridge's
/// binary uses 20..=99; binaries run one after the other).
pub fn ros_domain() -> u16 {
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    100 + ((std::process::id().wrapping_mul(7) + k) % 130) as u16
}

/// Serialises the real-time tests: on a 2-core machine two stacks at once would
/// measure each other, not themselves. Tests that run stacks in parallel on purpose
/// take the lock once for the pair.
pub fn realtime_lock() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// `brswarm launch CONFIG` with `sets` and extra args, started (not waited for).
pub fn spawn_launch(config: &str, sets: &[String], extra: &[&str], run_id: &str) -> Child {
    let mut cmd = Command::new(brswarm());
    cmd.current_dir(workspace()).arg("launch").arg(config).arg("--run-id").arg(run_id);
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    cmd.args(extra).stdout(Stdio::piped()).stderr(Stdio::piped());
    cmd.spawn().expect("starting brswarm launch")
}

/// Reads a summary JSON.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parsing {}: {e}", path.display()))
}

/// Channel topic → message count of a finalized MCAP file (read through its summary).
pub fn mcap_counts(path: &Path) -> std::collections::BTreeMap<String, u64> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let summary = mcap::Summary::read(&bytes)
        .unwrap_or_else(|e| panic!("{}: not a finalized MCAP: {e}", path.display()))
        .unwrap_or_else(|| panic!("{}: MCAP has no summary section (not finalized)", path.display()));
    let stats = summary.stats.as_ref().expect("MCAP statistics record");
    summary
        .channels
        .values()
        .map(|c| (c.topic.clone(), stats.channel_message_counts.get(&c.id).copied().unwrap_or(0)))
        .collect()
}

/// Copies the recording `input` to `output` (every channel, message and metadata record),
/// with each `ibr/strategy` message's `ess` replaced by `f(ess)`: a tampered recording for
/// checking that `brswarm analyze --resim` can fail.
pub fn rewrite_strategies(input: &Path, output: &Path, f: impl Fn(f64) -> f64) {
    use brswarm_record::{ChannelSpec, McapRecorder, RecorderOptions, Recording};
    let recording = Recording::open(input).expect("open the recording");
    let mut out = McapRecorder::create(output, RecorderOptions::default()).expect("create the copy");
    for m in recording.metadata().expect("metadata") {
        if m.name != brswarm_record::STATS_METADATA {
            out.write_metadata(&m.name, m.metadata).expect("copy metadata");
        }
    }
    let summary = recording.summary();
    let mut ids = std::collections::BTreeMap::new();
    for (id, c) in &summary.channels {
        let (name, encoding, data) = c.schema.as_ref().map_or((String::new(), String::new(), Vec::new()), |s| {
            (s.name.clone(), s.encoding.clone(), s.data.to_vec())
        });
        let mut spec = ChannelSpec::foreign(&c.topic, &name, &encoding, &data, &c.message_encoding);
        spec.metadata = c.metadata.clone();
        ids.insert(*id, out.add_channel(&spec).expect("copy channel"));
    }
    for m in recording.messages() {
        let m = m.expect("message");
        let mut data = m.data.to_vec();
        if m.channel.topic == "ibr/strategy" {
            let mut s: brswarm_msgs::IbrStrategy = postcard::from_bytes(&data).expect("strategy");
            s.ess = f(s.ess);
            data = postcard::to_allocvec(&s).expect("encode");
        }
        out.write(ids[&m.channel.id], m.log_time, m.publish_time, &data).expect("copy message");
    }
    out.finish_file().expect("finish the copy");
}

/// Whether positions `p` and `q` (m) are equal to 1e-9 m.
pub fn at(p: [f64; 3], q: [f64; 3]) -> bool {
    p.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-9)
}

/// The true heights (m) of every drone in the last `sim/truth` message of a recording.
pub fn last_truth_heights(path: &Path) -> Vec<f64> {
    let recording = brswarm_record::Recording::open(path).expect("open the recording");
    let mut last: Option<brswarm_msgs::SimTruth> = None;
    for m in recording.messages() {
        let m = m.expect("message");
        if m.channel.topic == "sim/truth" {
            last = Some(postcard::from_bytes(&m.data).expect("sim/truth"));
        }
    }
    let t = last.expect("sim/truth recorded");
    t.position_m[..t.agent_count()].iter().map(|p| p[2]).collect()
}
