//! Detecting samples lost before they reached the recorder, from the payloads' own counters.

use std::collections::HashMap;

/// What a sample says about its place in its publisher's stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Probe {
    /// No counter that steps by one per sample (`mocap/state` frames may skip, strategies
    /// and plans are not sent for every round): losses are not detectable from the payload.
    None,
    /// A counter that steps by one per sample of publisher `source` (a lower value means the
    /// publisher restarted).
    Counter {
        /// Which publisher (e.g. the pid of a heartbeat); 0 when the topic has one publisher.
        source: u64,
        /// The counter (`seq`, `step`, `heartbeat`).
        value: u64,
    },
    /// An IBR round: iterations count 0, 1, 2, ... within each cycle.
    Round {
        /// The cycle.
        cycle: u64,
        /// The round within the cycle.
        iteration: u64,
    },
}

/// Counts gaps in the counters of one topic ([`Probe`]); a lower bound of the samples lost
/// (a loss at the very end of a stream, or of a whole cycle of rounds, is not seen).
///
/// ```
/// use brswarm_recorder::{LossTracker, Probe};
/// let mut t = LossTracker::default();
/// assert_eq!(t.observe(Probe::Counter { source: 7, value: 1 }), 0);
/// assert_eq!(t.observe(Probe::Counter { source: 7, value: 4 }), 2); // 2 and 3 missing
/// assert_eq!(t.observe(Probe::Counter { source: 9, value: 50 }), 0); // another publisher
/// assert_eq!(t.observe(Probe::Counter { source: 7, value: 1 }), 0); // restarted
/// assert_eq!(t.observe(Probe::Round { cycle: 3, iteration: 0 }), 0);
/// assert_eq!(t.observe(Probe::Round { cycle: 3, iteration: 3 }), 2);
/// assert_eq!(t.observe(Probe::Round { cycle: 4, iteration: 1 }), 1); // round 0 of cycle 4
/// assert_eq!(t.lost(), 5);
/// ```
#[derive(Debug, Default, Clone)]
pub struct LossTracker {
    counters: HashMap<u64, u64>,
    last_round: Option<(u64, u64)>,
    lost: u64,
}

impl LossTracker {
    /// Notes one received sample; returns how many samples are now known lost before it.
    pub fn observe(&mut self, probe: Probe) -> u64 {
        let lost = match probe {
            Probe::None => 0,
            Probe::Counter { source, value } => match self.counters.insert(source, value) {
                Some(previous) if value > previous => value - previous - 1,
                _ => 0,
            },
            Probe::Round { cycle, iteration } => {
                let lost = match self.last_round {
                    Some((c, i)) if cycle == c && iteration > i => iteration - i - 1,
                    Some((c, _)) if cycle > c => iteration,
                    _ => 0,
                };
                self.last_round = Some((cycle, iteration));
                lost
            }
        };
        self.lost += lost;
        lost
    }

    /// Samples known lost so far.
    pub fn lost(&self) -> u64 {
        self.lost
    }
}
