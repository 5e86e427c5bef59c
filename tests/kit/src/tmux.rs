//! Terminal programs under tmux: run them in windows of a private tmux server, type
//! into them (`send-keys`), read their screens (`capture-pane`).

use std::path::Path;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

/// A tmux server of this test alone (its own socket, no config file), windows kept on
/// screen after their program exits (`remain-on-exit`), killed on drop. Panics when
/// tmux is missing (`.ci/run` installs it).
pub struct Tmux {
    socket: String,
    /// Where each window's shell writes its program's exit status (tmux's own
    /// `pane_dead_status` is at times left empty).
    statuses: tempfile::TempDir,
}

impl Tmux {
    /// A server whose windows are `width` × `height` characters.
    pub fn new(width: u16, height: u16) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let socket = format!("brswarm-test-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed));
        let t = Self { socket, statuses: tempfile::tempdir().expect("temp dir") };
        let (w, h) = (width.to_string(), height.to_string());
        t.ok(&["-f", "/dev/null", "new-session", "-d", "-s", "test", "-n", "idle", "-x", &w, "-y", &h, "sleep 3600"]);
        t.ok(&["set-option", "-g", "remain-on-exit", "on"]);
        t.ok(&["set-option", "-g", "history-limit", "5000"]);
        t
    }

    fn run(&self, args: &[&str]) -> Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("tmux {args:?} did not run (apt-get install tmux): {e}"))
    }

    fn ok(&self, args: &[&str]) -> String {
        let out = self.run(args);
        assert!(out.status.success(), "tmux {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// Starts `command` (a shell command line) in a new window `name`, in folder `cwd`.
    /// A shell runs it and writes its exit status for [`exit_status`](Self::exit_status)
    /// (a ctrl-c typed into the window reaches the program, the shell lives on).
    pub fn window(&self, name: &str, cwd: &Path, command: &str) {
        let status = self.statuses.path().join(name);
        let script = format!("trap : INT; {command}; echo $? > '{}'", status.display());
        let cwd = cwd.display().to_string();
        self.ok(&["new-window", "-d", "-t", "test", "-n", name, "-c", &cwd, "sh", "-c", &script]);
    }

    fn target(name: &str) -> String {
        format!("test:{name}")
    }

    /// Closes window `name` as a closed terminal does: tmux kills the pane, the kernel
    /// hangs up its terminal and its processes get SIGHUP.
    pub fn close_window(&self, name: &str) {
        self.ok(&["kill-window", "-t", &Self::target(name)]);
    }

    /// What window `name` shows now, one line per row.
    pub fn screen(&self, name: &str) -> String {
        self.ok(&["capture-pane", "-p", "-t", &Self::target(name)])
    }

    /// Everything window `name` printed, scrolled-off lines included.
    pub fn history(&self, name: &str) -> String {
        self.ok(&["capture-pane", "-p", "-S", "-", "-t", &Self::target(name)])
    }

    /// Types `keys` into window `name` (tmux key names: `q`, `C-c`, `Escape`).
    pub fn send_keys(&self, name: &str, keys: &str) {
        self.ok(&["send-keys", "-t", &Self::target(name), keys]);
    }

    /// The exit status of window `name`'s program once it exited (`None`: running).
    pub fn exit_status(&self, name: &str) -> Option<i32> {
        std::fs::read_to_string(self.statuses.path().join(name)).ok()?.trim().parse().ok()
    }

    /// Polls window `name`'s screen until `ok` holds (returns that screen) or `timeout`
    /// passes (panics with the last screen and `what`).
    pub fn wait_screen(&self, name: &str, timeout: Duration, what: &str, ok: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        loop {
            let screen = self.screen(name);
            if ok(&screen) {
                return screen;
            }
            if start.elapsed() > timeout {
                panic!("window {name} did not show {what} within {timeout:?}; it shows:\n{screen}");
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// Waits up to `timeout` for window `name`'s program to exit; its status.
    pub fn wait_exit(&self, name: &str, timeout: Duration) -> i32 {
        let start = Instant::now();
        loop {
            if let Some(code) = self.exit_status(name) {
                return code;
            }
            if start.elapsed() > timeout {
                panic!("window {name} still runs after {timeout:?}; it shows:\n{}", self.screen(name));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}
