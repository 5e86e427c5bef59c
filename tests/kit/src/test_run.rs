//! One run of one test: a run id nobody else uses, a scratch folder, its config file.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use brswarm_msgs::Bus;
use brswarm_service::ServiceArgs;

/// How often and how long [`TestRun`]'s drop retries removing the run's leftovers while a
/// node of the run (a thread or child still leaving) is alive: 50 × 20 ms.
const LEFTOVER_ATTEMPTS: u32 = 50;
const LEFTOVER_RETRY: Duration = Duration::from_millis(20);

/// A run id no other test (or test process) uses, `<name>-<pid>-<n>`, and a scratch
/// folder; removes the run's iceoryx2 leftovers when dropped.
///
/// Declare it before the buses, threads and children of the run, so that it is dropped
/// after them.
pub struct TestRun {
    /// The run id.
    pub id: String,
    /// The run's scratch folder (deleted on drop).
    pub dir: tempfile::TempDir,
}

impl TestRun {
    /// A new run named after the test (`name` includes the crate's prefix, e.g.
    /// `coord-gs`).
    pub fn new(name: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let id = format!("{name}-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed));
        Self { id, dir: tempfile::tempdir().expect("temp dir") }
    }

    /// Path `p` inside the run's folder.
    pub fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }

    /// Writes `toml` as the run's config file (`run.toml` in its folder); its path.
    pub fn write_config(&self, toml: &str) -> PathBuf {
        let path = self.path("run.toml");
        std::fs::write(&path, toml).expect("config written");
        path
    }

    /// Service arguments for this run with `config` and the `--set` overrides `sets`.
    pub fn args(&self, config: &Path, sets: &[&str]) -> ServiceArgs {
        ServiceArgs {
            run_id: self.id.clone(),
            config: config.to_path_buf(),
            set: sets.iter().map(|s| s.to_string()).collect(),
        }
    }
}

impl Drop for TestRun {
    fn drop(&mut self) {
        for _ in 0..LEFTOVER_ATTEMPTS {
            match Bus::remove_run_leftovers(&self.id) {
                Ok(true) => return,
                Ok(false) => std::thread::sleep(LEFTOVER_RETRY),
                Err(e) => {
                    eprintln!("leftovers of {} not removed: {e}", self.id);
                    return;
                }
            }
        }
        eprintln!("leftovers of {} not removed: a node of the run is still alive", self.id);
    }
}
