//! How long rounds take: a running estimate per `respond_mask`, to decide whether a round
//! still fits in the budget.

use std::collections::HashMap;

/// Exponentially weighted mean duration (ns) of completed rounds, per `respond_mask`
/// (Jacobi: the whole swarm; Gauss-Seidel: one entry per agent, whose sample budgets may
/// differ).
///
/// # Example
/// ```
/// use brswarm_coordinator::RoundTiming;
/// let mut t = RoundTiming::default();
/// assert_eq!(t.predict_ns(0b1), None);
/// t.record(0b1, 4_000_000);
/// t.record(0b1, 6_000_000);
/// assert_eq!(t.predict_ns(0b1), Some(4_500_000)); // weight 1/4 on the newest
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoundTiming {
    mean_ns: HashMap<u32, f64>,
}

impl RoundTiming {
    /// Weight of the newest duration in the mean.
    pub const WEIGHT: f64 = 0.25;

    /// Records that a round asking `mask` took `ns` from publication to its last reply.
    pub fn record(&mut self, mask: u32, ns: u64) {
        let x = ns as f64;
        self.mean_ns.entry(mask).and_modify(|m| *m += Self::WEIGHT * (x - *m)).or_insert(x);
    }

    /// The expected duration of a round asking `mask`, ns, once one completed.
    pub fn predict_ns(&self, mask: u32) -> Option<u64> {
        self.mean_ns.get(&mask).map(|m| m.round() as u64)
    }
}
