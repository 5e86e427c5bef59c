//! Log time = receive time: `CLOCK_MONOTONIC` mapped onto the wall clock once, at start.

use brswarm_msgs::{monotonic_ns, wall_ns};

/// Stamps received samples with a wall-clock time that never goes backwards.
///
/// The recorder reads every topic on one thread and stamps each sample as it copies it out,
/// so log times are non-decreasing across all channels: the file is written in log-time
/// order without any reordering buffer. The stamp is the start wall time plus the monotonic
/// time elapsed since (a wall-clock step during the run does not disturb the order).
///
/// ```
/// let clock = brswarm_recorder::ReceiveClock::start();
/// let (a, b) = (clock.log_time_ns(), clock.log_time_ns());
/// assert!(b >= a && a >= clock.start_wall_ns());
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ReceiveClock {
    mono0: u64,
    wall0: u64,
}

impl ReceiveClock {
    /// A clock anchored now.
    pub fn start() -> Self {
        Self { mono0: monotonic_ns(), wall0: wall_ns() }
    }

    /// Wall time of the anchor, ns since the Unix epoch.
    pub fn start_wall_ns(&self) -> u64 {
        self.wall0
    }

    /// The log time of a sample received now, ns since the Unix epoch.
    pub fn log_time_ns(&self) -> u64 {
        self.wall0 + monotonic_ns().saturating_sub(self.mono0)
    }
}
