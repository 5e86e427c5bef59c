//! Helpers shared by the mocap peer tests: child processes, JSON-lines logs, the venv.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::Duration;

use brswarm_e2e::poll_until;

/// A child process killed (and reaped) on drop.
pub struct Killed(pub Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// SIGTERM, then the exit status within 5 s.
pub fn terminate(mut child: Killed) -> std::process::ExitStatus {
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(child.0.id() as i32, libc::SIGTERM) };
    poll_until(Duration::from_secs(5), || child.0.try_wait().ok().flatten())
        .unwrap_or_else(|| panic!("process {} did not stop on SIGTERM", child.0.id()))
}

/// The log's JSON lines (a line still being written is left out).
pub fn log_lines(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect()
}

/// The first log line whose `key` is `value`, within `timeout`.
pub fn wait_line(path: &Path, key: &str, value: &str, timeout: Duration) -> serde_json::Value {
    poll_until(timeout, || log_lines(path).into_iter().find(|l| l[key] == value))
        .unwrap_or_else(|| panic!("no `{key}: {value}` line in {}: {:?}", path.display(), log_lines(path)))
}

/// Whether `p` and `q` are equal to 1e-9 (m).
pub fn at(p: [f64; 3], q: [f64; 3]) -> bool {
    p.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-9)
}

/// The venv python with `cyclonedds` (`BRSWARM_PYTHON`), or `None`: skip loudly on a
/// developer machine; fail under CI ([`brswarm_e2e::peer_python`]).
pub fn python() -> Option<PathBuf> {
    brswarm_e2e::peer_python("cyclonedds")
}
