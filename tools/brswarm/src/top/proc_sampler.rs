//! A process as `/proc` shows it: scheduler state, CPU use, the core it ran on last and
//! the cores it may run on (read with the `procfs` crate, never written).

use std::collections::HashMap;
use std::time::Instant;

/// One `/proc` sample of a process.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcStat {
    /// The scheduler state of its main thread (`R` running, `S` sleeping, `D` disk
    /// wait, `T` stopped, `Z` zombie, ...; `/proc/<pid>/stat` field 3).
    pub state: char,
    /// CPU use since the previous sample, % of one core, all threads together (`None`
    /// on the first sample).
    pub cpu_pct: Option<f64>,
    /// The core its main thread ran on last (`stat` field 39).
    pub core: Option<i32>,
    /// The cores it may run on (`Cpus_allowed_list` of `/proc/<pid>/status`, e.g.
    /// `0-1` or `1`).
    pub cpus: String,
}

/// Samples processes in `/proc`, remembering each one's CPU ticks to turn the next
/// sample into a CPU share.
#[derive(Debug, Default)]
pub struct ProcSampler {
    last: HashMap<u32, (u64, Instant)>,
}

impl ProcSampler {
    /// A sampler that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// The sample of `pid` now; `None` when there is no such process (or it is not
    /// readable).
    ///
    /// ```
    /// let mut s = brswarm::top::ProcSampler::new();
    /// let me = s.sample(std::process::id()).expect("this process is in /proc");
    /// assert_eq!(me.cpu_pct, None); // first sample
    /// assert!(me.state == 'R' || me.state == 'S');
    /// assert!(s.sample(std::process::id()).unwrap().cpu_pct.is_some());
    /// ```
    pub fn sample(&mut self, pid: u32) -> Option<ProcStat> {
        let process = procfs::process::Process::new(i32::try_from(pid).ok()?).ok()?;
        let stat = process.stat().ok()?;
        let now = Instant::now();
        let ticks = stat.utime + stat.stime;
        let cpu_pct = self.last.insert(pid, (ticks, now)).and_then(|(before, at)| {
            let dt = now.duration_since(at).as_secs_f64();
            (dt > 0.0).then(|| 100.0 * ticks.saturating_sub(before) as f64 / procfs::ticks_per_second() as f64 / dt)
        });
        let cpus = std::fs::read_to_string(format!("/proc/{pid}/status"))
            .ok()
            .and_then(|s| s.lines().find_map(|l| l.strip_prefix("Cpus_allowed_list:")).map(|c| c.trim().to_string()))
            .unwrap_or_default();
        Some(ProcStat { state: stat.state, cpu_pct, core: stat.processor, cpus })
    }

    /// Forgets `pid` (it exited).
    pub fn forget(&mut self, pid: u32) {
        self.last.remove(&pid);
    }
}
