//! The launcher's watchdog: which processes are alive but silent.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use brswarm_msgs::Health;

/// Heartbeats per process id: a process is *watched* from its second heartbeat on (the
/// first comes at start-up, before a backend connects, which has its own timeout) and
/// *hung* once its last heartbeat is older than the timeout (`launch.watchdog_s`).
///
/// # Example
/// ```
/// use std::time::{Duration, Instant};
/// use brswarm::launch::Watchdog;
/// let mut w = Watchdog::new(Duration::from_secs(2));
/// let t0 = Instant::now();
/// let beat = brswarm_msgs::Health { pid: 42, ..brswarm_msgs::Health::ZERO };
/// w.on_health_at(&beat, t0);
/// assert!(!w.is_hung(42, t0 + Duration::from_secs(10))); // one beat: not watched yet
/// w.on_health_at(&beat, t0 + Duration::from_millis(200));
/// assert!(!w.is_hung(42, t0 + Duration::from_secs(2)));
/// assert!(w.is_hung(42, t0 + Duration::from_millis(2300)));
/// assert!(!w.is_hung(7, t0 + Duration::from_secs(60))); // never heard of
/// ```
#[derive(Debug, Clone)]
pub struct Watchdog {
    timeout: Duration,
    beats: HashMap<u32, (u64, Instant)>,
}

impl Watchdog {
    /// A watchdog that calls a process hung after `timeout` without a heartbeat.
    pub fn new(timeout: Duration) -> Self {
        Self { timeout, beats: HashMap::new() }
    }

    /// The timeout.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Notes a heartbeat received now.
    pub fn on_health(&mut self, h: &Health) {
        self.on_health_at(h, Instant::now());
    }

    /// Notes a heartbeat received at `at`.
    pub fn on_health_at(&mut self, h: &Health, at: Instant) {
        let e = self.beats.entry(h.pid).or_insert((0, at));
        *e = (e.0 + 1, at);
    }

    /// Forgets `pid` (a process that exited or was restarted).
    pub fn forget(&mut self, pid: u32) {
        self.beats.remove(&pid);
    }

    /// How long `pid` has been silent, once watched.
    pub fn silent_for(&self, pid: u32, now: Instant) -> Option<Duration> {
        self.beats.get(&pid).filter(|(n, _)| *n >= 2).map(|(_, last)| now.saturating_duration_since(*last))
    }

    /// True when `pid` is watched and silent for longer than the timeout.
    pub fn is_hung(&self, pid: u32, now: Instant) -> bool {
        self.silent_for(pid, now).is_some_and(|d| d > self.timeout)
    }
}
