//! Child processes: started, waited for with a timeout, never left behind.

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

/// A child process killed (SIGKILL) and reaped on drop, so that a failing test leaves
/// nothing running.
pub struct KillOnDrop(pub Child);

impl KillOnDrop {
    /// Sends SIGTERM and waits up to `timeout` for the process to exit; its exit status,
    /// or `None` if it is still running.
    pub fn terminate(&mut self, timeout: Duration) -> Option<ExitStatus> {
        // SAFETY: kill(2) on our own child.
        unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
        self.try_wait_for(timeout)
    }

    /// SIGTERM, then the exit status within 5 s; panics if the process does not stop.
    pub fn stop(mut self) -> ExitStatus {
        self.terminate(Duration::from_secs(5))
            .unwrap_or_else(|| panic!("process {} did not stop on SIGTERM", self.0.id()))
    }

    /// The exit status within `timeout`; panics if the process is still running then.
    pub fn wait_exit(&mut self, timeout: Duration) -> ExitStatus {
        self.try_wait_for(timeout).unwrap_or_else(|| panic!("process {} did not exit within {timeout:?}", self.0.id()))
    }

    /// Whether the process has exited.
    pub fn exited(&mut self) -> bool {
        matches!(self.0.try_wait(), Ok(Some(_)))
    }

    fn try_wait_for(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let t = Instant::now();
        loop {
            if let Ok(Some(status)) = self.0.try_wait() {
                return Some(status);
            }
            if t.elapsed() >= timeout {
                return None;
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

/// Waits for `child` (its stdout and stderr piped) with a timeout; kills it and panics on
/// timeout.
pub fn wait_output(child: Child, timeout: Duration) -> Output {
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(timeout) {
        Ok(out) => out.unwrap_or_else(|e| panic!("waiting for process {pid}: {e}")),
        Err(_) => {
            // SAFETY: kill(2) on our own child.
            unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            panic!("process {pid} did not finish within {timeout:?}");
        }
    }
}

/// A service binary's command line as the launcher builds it: `exe --run-id RUN --config
/// CONFIG [--set KEY=VALUE]...`, stdin closed. The caller adds its own arguments and
/// redirections and spawns it.
pub fn service_command(exe: &Path, run_id: &str, config: &Path, sets: &[String]) -> Command {
    assert!(exe.exists(), "{} is missing: run `cargo build --workspace --bins` first", exe.display());
    let mut cmd = Command::new(exe);
    cmd.args(["--run-id", run_id]).arg("--config").arg(config);
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    cmd.stdin(Stdio::null());
    cmd
}
