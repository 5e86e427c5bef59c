//! The run's child processes: spawn, supervise, stop.

use std::fs::File;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::PathBuf;
use std::process::{ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;

/// How to start one process.
#[derive(Debug, Clone)]
pub struct ChildSpec {
    /// Process name (`planner-2`, `coordinator`, ...).
    pub name: String,
    /// The binary.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<String>,
    /// Where its stdout and stderr go.
    pub log: Option<PathBuf>,
    /// Cores the process may run on (its affinity from the start); empty: any.
    pub cores: Vec<usize>,
}

impl ChildSpec {
    /// A process `name` running `program`.
    pub fn new(name: &str, program: PathBuf) -> Self {
        Self { name: name.to_string(), program, args: Vec::new(), log: None, cores: Vec::new() }
    }

    /// Adds an argument.
    pub fn arg(mut self, a: impl Into<String>) -> Self {
        self.args.push(a.into());
        self
    }

    /// Sends stdout and stderr to `path`.
    pub fn log(mut self, path: PathBuf) -> Self {
        self.log = Some(path);
        self
    }

    /// Runs the process on `cores` only (set before it executes).
    pub fn cores(mut self, cores: &[usize]) -> Self {
        self.cores = cores.to_vec();
        self
    }
}

/// A running (or finished) child.
#[derive(Debug)]
pub struct Child {
    /// How it was started.
    pub spec: ChildSpec,
    process: std::process::Child,
    status: Option<ExitStatus>,
    /// True once the launcher asked it to stop (an exit after that is expected).
    pub stopping: bool,
    /// When this incarnation was started.
    pub started: Instant,
    /// Times it was restarted.
    pub restarts: u32,
}

impl Child {
    /// Its PID.
    pub fn pid(&self) -> u32 {
        self.process.id()
    }

    /// Its exit status, once it exited.
    pub fn exit_status(&self) -> Option<ExitStatus> {
        self.status
    }

    fn poll(&mut self) {
        if self.status.is_none()
            && let Ok(Some(s)) = self.process.try_wait()
        {
            self.status = Some(s);
        }
    }

    /// What its log says last, at most `n` lines (empty without a log): from its last
    /// `Error:` report up to a stack backtrace when there is one (a backtrace names no
    /// cause), else the last lines.
    pub fn log_tail(&self, n: usize) -> Vec<String> {
        let Some(path) = &self.spec.log else { return Vec::new() };
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        let pick: &[&str] = match lines.iter().rposition(|l| l.starts_with("Error:")) {
            Some(start) => {
                let end = lines[start..]
                    .iter()
                    .position(|l| l.starts_with("Stack backtrace"))
                    .map_or(lines.len(), |e| start + e);
                &lines[start..end.min(start + n)]
            }
            None => &lines[lines.len().saturating_sub(n)..],
        };
        pick.iter().map(|l| l.to_string()).collect()
    }

    /// Sends `sig` to it if it still runs (SIGKILL also ends a stopped process).
    pub fn signal(&self, sig: i32) {
        if self.status.is_none() {
            // SAFETY: kill(2) on our own child's pid; no memory is touched.
            unsafe {
                libc::kill(self.process.id() as i32, sig);
            }
        }
    }
}

/// All children of a run.
#[derive(Debug, Default)]
pub struct Children {
    list: Vec<Child>,
}

/// `exit code N` or `killed by signal N`.
pub fn describe(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => format!("killed by signal {s}"),
        _ => status.to_string(),
    }
}

impl Children {
    /// Starts every process in order. Each gets its own process group (so a terminal
    /// ctrl-c reaches only the launcher, which then shuts the run down in order) and
    /// SIGTERM when the launcher dies.
    pub fn spawn_all(specs: Vec<ChildSpec>) -> anyhow::Result<Self> {
        let mut me = Self::default();
        for spec in specs {
            me.spawn(spec)?;
        }
        Ok(me)
    }

    /// Starts one more process (its log is truncated).
    pub fn spawn(&mut self, spec: ChildSpec) -> anyhow::Result<()> {
        let process = start(&spec, false)?;
        self.list.push(Child { spec, process, status: None, stopping: false, started: Instant::now(), restarts: 0 });
        Ok(())
    }

    /// Starts `spec` in place of the exited process of the same name (a lander after the
    /// standby lander is gone: one entry per name, its restarts counted), or as a new one.
    pub fn replace(&mut self, spec: ChildSpec) -> anyhow::Result<()> {
        let Some(c) = self.list.iter_mut().find(|c| c.spec.name == spec.name) else { return self.spawn(spec) };
        anyhow::ensure!(c.status.is_some(), "{} still runs", spec.name);
        c.process = start(&spec, true)?;
        c.spec = spec;
        c.status = None;
        c.stopping = false;
        c.started = Instant::now();
        c.restarts += 1;
        Ok(())
    }

    /// Starts `name` again with the same arguments (its log is appended to); the
    /// previous incarnation must have exited.
    pub fn respawn(&mut self, name: &str) -> anyhow::Result<()> {
        let Some(c) = self.list.iter_mut().find(|c| c.spec.name == name) else {
            anyhow::bail!("no process named {name}");
        };
        anyhow::ensure!(c.status.is_some(), "{name} still runs");
        c.process = start(&c.spec, true)?;
        c.status = None;
        c.started = Instant::now();
        c.restarts += 1;
        Ok(())
    }

    /// The child with process id `pid`.
    pub fn by_pid(&self, pid: u32) -> Option<&Child> {
        self.list.iter().find(|c| c.process.id() == pid)
    }

    /// Updates every child's exit status.
    pub fn poll(&mut self) {
        for c in &mut self.list {
            c.poll();
        }
    }

    /// The child named `name`.
    pub fn get(&self, name: &str) -> Option<&Child> {
        self.list.iter().find(|c| c.spec.name == name)
    }

    /// Every child.
    pub fn iter(&self) -> impl Iterator<Item = &Child> {
        self.list.iter()
    }

    /// A vital process (recorder, mocap, bridge) that exited before being asked to stop.
    pub fn first_failed_vital(&self) -> Option<String> {
        self.list
            .iter()
            .filter(|c| matches!(c.spec.name.as_str(), "recorder" | "mocap" | "bridge"))
            .find_map(|c| c.status.map(|s| format!("{} exited early ({})", c.spec.name, describe(s))))
    }

    /// Marks every child as asked to stop (an exit from now on is expected).
    pub fn mark_stopping(&mut self) {
        for c in &mut self.list {
            c.stopping = true;
        }
    }

    /// Asks every child to stop and waits up to `timeout`; then SIGTERM, then SIGKILL.
    pub fn wait_all(&mut self, timeout: Duration) {
        for c in &mut self.list {
            c.stopping = true;
        }
        let deadline = Instant::now() + timeout;
        for sig in [None, Some(libc::SIGTERM), Some(libc::SIGKILL)] {
            if let Some(s) = sig {
                for c in &self.list {
                    c.signal(s);
                }
            }
            let until = if sig.is_none() { deadline } else { Instant::now() + Duration::from_secs(3) };
            while Instant::now() < until {
                self.poll();
                if self.list.iter().all(|c| c.status.is_some()) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    }

    /// Processes that did not end cleanly (non-zero exit or a signal), with why.
    pub fn failures(&self) -> Vec<String> {
        self.list
            .iter()
            .filter_map(|c| match c.status {
                Some(s) if !s.success() => Some(format!("{} ({})", c.spec.name, describe(s))),
                None => Some(format!("{} (still running)", c.spec.name)),
                _ => None,
            })
            .collect()
    }
}

/// `spec`'s program and arguments, stdin closed, in its own process group. Unless the
/// user set `RUST_LIB_BACKTRACE`, it is `0` for the child: an error a service returns is
/// logged as its message and causes without a backtrace (anyhow captures one when
/// `RUST_BACKTRACE` is set, and the log tail a failed run prints would be the backtrace),
/// while a panic still prints its backtrace as `RUST_BACKTRACE` asks.
fn command(spec: &ChildSpec) -> std::process::Command {
    let mut cmd = std::process::Command::new(&spec.program);
    cmd.args(&spec.args).stdin(Stdio::null()).process_group(0);
    if std::env::var_os("RUST_LIB_BACKTRACE").is_none() {
        cmd.env("RUST_LIB_BACKTRACE", "0");
    }
    cmd
}

/// Spawns `spec` in its own process group with SIGTERM on the launcher's death.
fn start(spec: &ChildSpec, append: bool) -> anyhow::Result<std::process::Child> {
    let mut cmd = command(spec);
    if let Some(log) = &spec.log {
        let f = File::options()
            .create(true)
            .write(true)
            .append(append)
            .truncate(!append)
            .open(log)
            .with_context(|| format!("creating {}", log.display()))?;
        cmd.stdout(f.try_clone()?).stderr(f);
    }
    // The affinity mask is built here, before the fork: the child only makes syscalls.
    // SAFETY: cpu_set_t is plain data; all-zero is a valid (empty) set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let max = 8 * size_of::<libc::cpu_set_t>();
    for &c in spec.cores.iter().filter(|&&c| c < max) {
        // SAFETY: c is below the set's capacity (filtered above).
        unsafe { libc::CPU_SET(c, &mut set) };
    }
    let pin = !spec.cores.is_empty();
    // SAFETY: prctl and sched_setaffinity are async-signal-safe syscalls; they only set this
    // child's parent-death signal and its CPU affinity (`set` was built before the fork).
    unsafe {
        cmd.pre_exec(move || {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            if pin && libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &set) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    cmd.spawn().with_context(|| {
        format!(
            "starting {} ({}); install the binaries first (tools/install), or name their folder with \
             --bin-dir or $BRSWARM_BIN_DIR",
            spec.name,
            spec.program.display()
        )
    })
}

impl Drop for Children {
    /// Whatever still runs gets SIGTERM — "land and finish": a bridge lands its drones, the
    /// recorder and mocap outlive the landing ([`brswarm_service::ServiceContext::outlive_flight`]).
    /// Planners, the coordinator and other helpers that do not end within 2 s are
    /// SIGKILLed; a process that flies drones (bridge, lander) or records them never is.
    fn drop(&mut self) {
        for c in &mut self.list {
            c.poll();
            c.signal(libc::SIGTERM);
        }
        let until = Instant::now() + Duration::from_secs(2);
        while Instant::now() < until
            && self.list.iter_mut().any(|c| {
                c.poll();
                c.status.is_none() && !keeps_running(&c.spec.name)
            })
        {
            std::thread::sleep(Duration::from_millis(20));
        }
        for c in &mut self.list {
            c.poll();
            if !keeps_running(&c.spec.name) {
                c.signal(libc::SIGKILL);
                let _ = c.process.wait();
            }
        }
    }
}

/// The processes the launcher never SIGKILLs on its way out: they land drones or record
/// the landing, and end by themselves once every drone is down.
fn keeps_running(name: &str) -> bool {
    matches!(name, "bridge" | "bridge-lander" | "recorder" | "mocap")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::OsStr;

    #[test]
    fn children_log_errors_without_a_backtrace_unless_asked() {
        let cmd = command(&ChildSpec::new("mocap", PathBuf::from("brswarm-mocap")));
        let env: Vec<_> = cmd.get_envs().collect();
        let ours = env.iter().find(|(k, _)| *k == OsStr::new("RUST_LIB_BACKTRACE")).map(|(_, v)| *v);
        match std::env::var_os("RUST_LIB_BACKTRACE") {
            None => assert_eq!(ours, Some(Some(OsStr::new("0"))), "{env:?}"),
            Some(_) => assert_eq!(ours, None, "the user's RUST_LIB_BACKTRACE is left alone: {env:?}"),
        }
    }
}
