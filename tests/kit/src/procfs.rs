//! The live processes of a run, seen through `/proc`.

use std::path::Path;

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

/// Every live process whose command line carries `--run-id <run_id>`, but the launcher
/// (`brswarm launch`) itself.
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
