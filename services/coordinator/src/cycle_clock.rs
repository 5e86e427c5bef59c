//! The control-cycle clock: cycle starts on a fixed grid of `1 / cycle_hz`.

/// Cycle starts on the grid t₀ + k·period (`CLOCK_MONOTONIC` ns). A cycle that begins a
/// whole period or more behind its slot is an overrun: the slots missed are skipped and
/// the grid is re-anchored at the late start.
///
/// # Example
/// ```
/// use brswarm_coordinator::CycleClock;
/// let mut clock = CycleClock::new(100_000_000); // 10 Hz
/// assert_eq!(clock.begin(5_000), 5_000); // the first cycle starts when asked
/// assert_eq!(clock.next_start_ns(), Some(100_005_000));
/// assert_eq!(clock.begin(100_005_200), 100_005_000); // a late wake-up stays on the grid
/// assert_eq!(clock.begin(400_000_000), 400_000_000); // more than a period behind: overrun
/// assert_eq!(clock.overruns(), 1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycleClock {
    period_ns: u64,
    next_ns: Option<u64>,
    overruns: u64,
}

impl CycleClock {
    /// A clock of period `period_ns` (ns, ≥ 1) that has not started.
    pub fn new(period_ns: u64) -> Self {
        Self { period_ns: period_ns.max(1), next_ns: None, overruns: 0 }
    }

    /// The cycle period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Begins a cycle at `now_ns` and returns its start on the grid (ns).
    pub fn begin(&mut self, now_ns: u64) -> u64 {
        let start = match self.next_ns {
            Some(slot) if now_ns < slot.saturating_add(self.period_ns) => slot,
            Some(_) => {
                self.overruns += 1;
                now_ns
            }
            None => now_ns,
        };
        self.next_ns = Some(start.saturating_add(self.period_ns));
        start
    }

    /// When the next cycle is due (ns), once a cycle has begun.
    pub fn next_start_ns(&self) -> Option<u64> {
        self.next_ns
    }

    /// Cycles that began a period or more behind their slot.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }
}
