//! The time IBR may take in a cycle and the deadline of each round.

/// A cycle's time budget in `CLOCK_MONOTONIC` ns: IBR must be done by
/// `start + budget`; each round has `iteration_deadline` from its publication, capped by
/// the end of the budget.
///
/// # Example
/// ```
/// use brswarm_coordinator::CycleBudget;
/// let b = CycleBudget::new(1_000, 90_000_000, 30_000_000);
/// assert_eq!(b.end_ns(), 90_001_000);
/// assert_eq!(b.round_deadline_ns(10_000_000), 40_000_000);
/// assert_eq!(b.round_deadline_ns(80_000_000), 90_001_000); // capped by the budget
/// assert_eq!(b.remaining_ns(85_001_000), 5_000_000);
/// assert!(b.spent(90_001_000));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycleBudget {
    start_ns: u64,
    budget_ns: u64,
    iteration_deadline_ns: u64,
}

impl CycleBudget {
    /// A budget of `budget_ns` from `start_ns`, with per-round deadlines of
    /// `iteration_deadline_ns` (all ns).
    pub fn new(start_ns: u64, budget_ns: u64, iteration_deadline_ns: u64) -> Self {
        Self { start_ns, budget_ns, iteration_deadline_ns }
    }

    /// From the `[coordinator]` config: the budget and round deadline in effect
    /// ([`budget_ms`](brswarm_config::CoordinatorConfig::budget_ms), derived from
    /// `cycle_hz` unless set).
    pub fn from_config(start_ns: u64, c: &brswarm_config::CoordinatorConfig) -> Self {
        Self::new(start_ns, ms_to_ns(c.budget_ms()), ms_to_ns(c.deadline_ms()))
    }

    /// When the cycle started, ns.
    pub fn start_ns(&self) -> u64 {
        self.start_ns
    }

    /// The budget, ns.
    pub fn budget_ns(&self) -> u64 {
        self.budget_ns
    }

    /// When the budget ends, ns.
    pub fn end_ns(&self) -> u64 {
        self.start_ns.saturating_add(self.budget_ns)
    }

    /// Budget left at `now_ns`, ns (0 once spent).
    pub fn remaining_ns(&self, now_ns: u64) -> u64 {
        self.end_ns().saturating_sub(now_ns)
    }

    /// True once the budget is spent.
    pub fn spent(&self, now_ns: u64) -> bool {
        now_ns >= self.end_ns()
    }

    /// The deadline of a round published at `now_ns`: `now + iteration_deadline`, capped by
    /// the end of the budget (ns).
    pub fn round_deadline_ns(&self, now_ns: u64) -> u64 {
        now_ns.saturating_add(self.iteration_deadline_ns).min(self.end_ns())
    }
}

/// Milliseconds (finite, ≥ 0; anything else counts as 0) to whole nanoseconds.
///
/// # Example
/// ```
/// assert_eq!(brswarm_coordinator::cycle_budget::ms_to_ns(2.5), 2_500_000);
/// assert_eq!(brswarm_coordinator::cycle_budget::ms_to_ns(-1.0), 0);
/// ```
pub fn ms_to_ns(ms: f64) -> u64 {
    if ms.is_finite() && ms > 0.0 { (ms * 1e6).round().min(u64::MAX as f64) as u64 } else { 0 }
}
