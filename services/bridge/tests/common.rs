//! Shared helpers of the bus tests: unique run ids, configs, waiting.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Once;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use brswarm_msgs::{Bus, Payload, Subscriber};
use brswarm_service::ServiceArgs;

/// Installs the process's signal handler once, before any service thread starts
/// (`Shutdown::install` must not race with itself).
pub fn install_signal_handler() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        brswarm_service::Shutdown::install().expect("signal handler");
    });
}

/// A run id no other test uses; removes the run's iceoryx2 leftovers when dropped
/// (declare it before the buses and threads so it is dropped after them).
pub struct TestRun {
    pub id: String,
    pub dir: tempfile::TempDir,
}

impl TestRun {
    pub fn new(test: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let id = format!("test-bridge-{test}-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed));
        Self { id, dir: tempfile::tempdir().expect("a temp dir") }
    }

    /// Service arguments for this run with `toml` as the config file.
    pub fn args(&self, toml: &str, sets: &[&str]) -> ServiceArgs {
        let config: PathBuf = self.dir.path().join("run.toml");
        std::fs::write(&config, toml).expect("config written");
        ServiceArgs { run_id: self.id.clone(), config, set: sets.iter().map(|s| s.to_string()).collect() }
    }
}

impl Drop for TestRun {
    fn drop(&mut self) {
        if let Err(e) = Bus::remove_run_leftovers(&self.id) {
            eprintln!("leftovers of {} not removed: {e}", self.id);
        }
    }
}

/// Waits up to `timeout` for a sample for which `ok` holds; returns it.
pub fn wait_for<T: Payload>(sub: &Subscriber<T>, timeout: Duration, mut ok: impl FnMut(&T) -> bool) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        for sample in sub.wait(Duration::from_millis(50)).expect("wait") {
            if ok(&sample) {
                return Some(sample);
            }
        }
    }
    None
}

/// Collects every sample of `sub` until `thread` has finished (a publisher's unread
/// samples may go with it when its process or thread ends), then joins it.
pub fn collect_until_done<T: Payload, R>(sub: &Subscriber<T>, thread: std::thread::JoinHandle<R>) -> (R, Vec<T>) {
    let mut got = Vec::new();
    while !thread.is_finished() {
        got.extend(sub.wait(Duration::from_millis(20)).expect("wait"));
    }
    got.extend(sub.drain().expect("drain"));
    (thread.join().expect("the thread does not panic"), got)
}
