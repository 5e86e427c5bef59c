//! Helpers for the end-to-end tests: find the built binaries, run `brswarm` in a
//! scratch folder, read summaries, look at live processes through `/proc`.
//!
//! The binaries must be built first (`cargo build --workspace --bins`, as the
//! README's test command does); the tests use the ones in the same target profile
//! folder as the test executable.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// The folder holding the built binaries (`target/<profile>`).
pub fn bin_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("BRSWARM_BIN_DIR") {
        return PathBuf::from(d);
    }
    let exe = std::env::current_exe().expect("the test executable has a path");
    // target/<profile>/deps/<test> → target/<profile>
    let dir = exe.parent().and_then(Path::parent).expect("test executable lives in target/<profile>/deps");
    dir.to_path_buf()
}

/// The `brswarm` binary; panics with the build command if it is missing.
pub fn brswarm() -> PathBuf {
    let p = bin_dir().join("brswarm");
    assert!(p.exists(), "{} is missing: run `cargo build --workspace --bins` first", p.display());
    p
}

/// The workspace root (for `configs/`).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ is inside the workspace").to_path_buf()
}

/// Serialises the real-time tests: on a 2-core machine two stacks at once would
/// measure each other, not themselves. Tests that run stacks in parallel on purpose
/// take the lock once for the pair.
pub fn realtime_lock() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// A scratch run folder with `launch.run_dir` pointing into it.
pub struct Scratch {
    /// The temporary folder (deleted on drop).
    pub dir: tempfile::TempDir,
}

impl Scratch {
    /// A new scratch folder.
    pub fn new() -> Self {
        Self { dir: tempfile::tempdir().expect("temp dir") }
    }

    /// The `--set` arguments that put runs into this folder.
    pub fn run_dir_set(&self) -> String {
        format!("launch.run_dir={}", self.dir.path().join("runs").display())
    }

    /// Path inside the folder.
    pub fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Self::new()
    }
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

/// Waits for `child` with a timeout; kills it and panics on timeout.
pub fn wait_output(child: Child, timeout: Duration) -> Output {
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(timeout) {
        Ok(out) => out.expect("waiting for brswarm"),
        Err(_) => {
            // SAFETY: kill(2) on our own child.
            unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            panic!("brswarm (pid {pid}) did not finish within {timeout:?}");
        }
    }
}

/// Reads a summary JSON.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parsing {}: {e}", path.display()))
}

/// A live process of a run found in `/proc`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunProcess {
    /// PID.
    pub pid: u32,
    /// Executable name (`brswarm-planner`, ...).
    pub exe: String,
    /// Full command line.
    pub cmdline: Vec<String>,
    /// `Cpus_allowed_list` from `/proc/<pid>/status` (the main thread).
    pub cpus_allowed: String,
    /// `Cpus_allowed_list` of every thread (`/proc/<pid>/task/*/status`).
    pub thread_cpus: Vec<String>,
}

fn read_cpus_allowed(status_path: &Path) -> String {
    let status = std::fs::read_to_string(status_path).unwrap_or_default();
    status.lines().find_map(|l| l.strip_prefix("Cpus_allowed_list:")).map(|s| s.trim().to_string()).unwrap_or_default()
}

/// Every live process whose command line carries `--run-id <run_id>`.
pub fn run_processes(run_id: &str) -> Vec<RunProcess> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else { return out };
    for e in entries.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else { continue };
        let Ok(raw) = std::fs::read(e.path().join("cmdline")) else { continue };
        let cmdline: Vec<String> =
            raw.split(|b| *b == 0).filter(|s| !s.is_empty()).map(|s| String::from_utf8_lossy(s).into_owned()).collect();
        let has_id = cmdline.windows(2).any(|w| w[0] == "--run-id" && w[1] == run_id);
        if !has_id || cmdline.get(1).is_some_and(|a| a == "launch") {
            continue;
        }
        let exe = cmdline
            .first()
            .map(|c| Path::new(c).file_name().map_or(c.clone(), |f| f.to_string_lossy().into_owned()))
            .unwrap_or_default();
        let cpus_allowed = read_cpus_allowed(&e.path().join("status"));
        let thread_cpus = std::fs::read_dir(e.path().join("task"))
            .map(|tasks| tasks.flatten().map(|t| read_cpus_allowed(&t.path().join("status"))).collect())
            .unwrap_or_default();
        out.push(RunProcess { pid, exe, cmdline, cpus_allowed, thread_cpus });
    }
    out
}

/// Polls `f` every 50 ms until it returns `Some` or `timeout` passes.
pub fn poll_until<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let t = Instant::now();
    while t.elapsed() < timeout {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    None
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

/// The python of the venv with the peers' packages (`BRSWARM_PYTHON`, made by
/// `.ci/run` from `tests/requirements.txt`), or `None` for a developer without it (the
/// caller skips, printing why). Fails when `CI` is set but `BRSWARM_PYTHON` is not, or
/// when `BRSWARM_PYTHON` cannot import `module`.
pub fn peer_python(module: &str) -> Option<PathBuf> {
    match std::env::var_os("BRSWARM_PYTHON") {
        Some(p) => {
            let ok = Command::new(&p).args(["-c", &format!("import {module}")]).status().is_ok_and(|s| s.success());
            assert!(ok, "BRSWARM_PYTHON={p:?} cannot import {module} (pip install -r tests/requirements.txt)");
            Some(PathBuf::from(p))
        }
        None => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI is set but BRSWARM_PYTHON is not: .ci/run must make the venv"
            );
            eprintln!("SKIPPED: BRSWARM_PYTHON is not set (a python venv with {module}; see tests/requirements.txt)");
            None
        }
    }
}

/// A child process killed (SIGKILL) and reaped on drop.
pub struct KillOnDrop(pub Child);

impl KillOnDrop {
    /// Sends SIGTERM and waits up to `timeout` for the process to exit.
    pub fn terminate(&mut self, timeout: Duration) {
        // SAFETY: kill(2) on our own child.
        unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
        let t = Instant::now();
        while t.elapsed() < timeout {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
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
