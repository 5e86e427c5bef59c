//! Where the launcher's messages go while a run flies: plain lines (no terminal); on a
//! terminal, the lines with one live status line redrawn in place under them; or, with
//! `--monitor`, the `brswarm top` view, which shows the messages in a pane of its own.

use std::io::IsTerminal as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::output::{err_line, out_line};
use crate::top::{CtrlC, RunTarget, Watch};

/// Redraws of the status line per second at most.
const STATUS_HZ: u8 = 5;

/// The `--monitor` view, running on a thread of the launcher.
struct Monitor {
    /// The messages since the view opened (shown in its pane, printed when it closes).
    log: Arc<Mutex<Vec<String>>>,
    /// Set to close the view.
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<anyhow::Result<()>>>,
}

enum Mode {
    /// No terminal: every message is a line, nothing else is drawn.
    Plain,
    /// A terminal: the messages, and one status line under them.
    Status(ProgressBar),
    /// `--monitor`: the view, while it is open.
    Monitor(Mutex<Monitor>),
}

/// The launcher's output (see the module docs).
pub struct Console {
    mode: Mode,
}

/// Whether stdout and stderr are both terminals (the status line and the view need one;
/// a launch whose output goes to a file or a pipe draws nothing).
pub fn on_terminal() -> bool {
    std::io::stdout().is_terminal() && std::io::stderr().is_terminal()
}

/// [`Mode::Status`] on a terminal, else [`Mode::Plain`].
fn status_mode() -> Mode {
    if !on_terminal() {
        return Mode::Plain;
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr_with_hz(STATUS_HZ));
    bar.set_style(ProgressStyle::with_template("{wide_msg}").expect("a valid template"));
    Mode::Status(bar)
}

impl Console {
    /// Plain lines only.
    pub fn plain() -> Self {
        Self { mode: Mode::Plain }
    }

    /// The status line when stdout and stderr are terminals ([`on_terminal`]), else
    /// [`plain`](Self::plain).
    pub fn status_line() -> Self {
        Self { mode: status_mode() }
    }

    /// The `brswarm top` view of `target` on this terminal, watched from a thread of this
    /// process at low priority; [`status_line`](Self::status_line) without a terminal
    /// (stdin too: the view reads keys), saying so. Ctrl-c in the view is the
    /// launcher's (land; twice: emergency stop); `q` closes the view, the run goes on with
    /// the status line.
    pub fn monitor(target: RunTarget) -> Self {
        if !(on_terminal() && std::io::stdin().is_terminal()) {
            err_line("--monitor needs a terminal: showing no view");
            return Self::status_line();
        }
        let log = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (l, s) = (Arc::clone(&log), Arc::clone(&stop));
        let thread = std::thread::Builder::new().name("monitor".into()).spawn(move || {
            crate::top::lower_priority();
            let mut watch = Watch::open(&target, &format!("monitor-{}", std::process::id()))?;
            crate::top::interactive(&mut watch, CtrlC::Signals, Some(&l), Some(&s))
        });
        match thread {
            Ok(t) => Self { mode: Mode::Monitor(Mutex::new(Monitor { log, stop, thread: Some(t) })) },
            Err(e) => {
                err_line(&format!("--monitor: could not start the view ({e}): showing the status line"));
                Self::status_line()
            }
        }
    }

    /// Closes the view when it was closed by its user (`q`) or failed: prints what it
    /// held and what went wrong, and goes on with the status line. True while it is open.
    fn monitor_open(&mut self) -> bool {
        let Mode::Monitor(m) = &self.mode else { return false };
        let finished = m.lock().unwrap_or_else(|e| e.into_inner()).thread.as_ref().is_none_or(|t| t.is_finished());
        if !finished {
            return true;
        }
        self.close_monitor();
        self.mode = status_mode();
        false
    }

    /// Stops the view, restores the terminal and prints the messages it held.
    fn close_monitor(&mut self) {
        let Mode::Monitor(m) = &self.mode else { return };
        let mut m = m.lock().unwrap_or_else(|e| e.into_inner());
        m.stop.store(true, Ordering::Relaxed);
        let outcome = m.thread.take().map(|t| t.join());
        for line in m.log.lock().unwrap_or_else(|e| e.into_inner()).drain(..) {
            err_line(&line);
        }
        match outcome {
            Some(Ok(Err(e))) => err_line(&format!("--monitor: the view failed: {e:#}")),
            Some(Err(_)) => err_line("--monitor: the view panicked"),
            _ => {}
        }
    }

    fn say(&mut self, text: &str, to_stdout: bool) {
        if self.monitor_open() {
            if let Mode::Monitor(m) = &self.mode {
                let m = m.lock().unwrap_or_else(|e| e.into_inner());
                m.log.lock().unwrap_or_else(|e| e.into_inner()).push(text.to_string());
            }
            return;
        }
        let print = || {
            if to_stdout {
                out_line(text);
            } else {
                err_line(text);
            }
        };
        match &self.mode {
            Mode::Status(bar) => bar.suspend(print),
            _ => print(),
        }
    }

    /// A message for stdout (what the run does).
    pub fn out(&mut self, text: &str) {
        self.say(text, true);
    }

    /// A message for stderr (faults, restarts).
    pub fn err(&mut self, text: &str) {
        self.say(text, false);
    }

    /// Replaces the status line (drawn at most [`STATUS_HZ`] times a second; nothing
    /// without a terminal or while the view is open).
    pub fn status(&mut self, line: &str) {
        if self.monitor_open() {
            return;
        }
        if let Mode::Status(bar) = &self.mode {
            bar.set_message(line.to_string());
        }
    }

    /// True when a status line is drawn.
    pub fn draws_status(&self) -> bool {
        matches!(self.mode, Mode::Status(_))
    }

    /// Ends the live output: clears the status line, or closes the view and prints the
    /// messages it held. Later messages are plain lines.
    pub fn finish(&mut self) {
        match &self.mode {
            Mode::Status(bar) => bar.finish_and_clear(),
            Mode::Monitor(_) => self.close_monitor(),
            Mode::Plain => {}
        }
        self.mode = Mode::Plain;
    }
}

impl Drop for Console {
    /// [`finish`](Self::finish): the terminal is restored even when the launch fails.
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_a_terminal_nothing_is_drawn() {
        if on_terminal() {
            eprintln!("SKIPPED: this test needs stdout or stderr not to be a terminal (cargo test captures them)");
            return;
        }
        let mut c = Console::status_line();
        assert!(!c.draws_status(), "no status line without a terminal");
        c.status("cycle 1 · t 0.1 s");
        c.out("a message");
        c.finish();
    }
}
