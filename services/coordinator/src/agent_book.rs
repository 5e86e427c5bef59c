//! Which planners are alive: silence across cycles, deaths, late rounds.

use brswarm_msgs::AgentStatus;

/// Why a planner was marked failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailReason {
    /// Asked in `cycles` consecutive cycles without sending any strategy (`dead_after`).
    Silent {
        /// Consecutive silent cycles.
        cycles: u32,
    },
    /// Its node (process) died: found dead by iceoryx2.
    NodeDied,
    /// Its node left the bus (the process exited).
    NodeGone,
}

impl core::fmt::Display for FailReason {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Silent { cycles } => write!(f, "silent for {cycles} cycles"),
            Self::NodeDied => f.write_str("its process died"),
            Self::NodeGone => f.write_str("its process left the bus"),
        }
    }
}

/// One planner's record.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AgentRecord {
    /// Set once the planner failed; it is never asked again.
    pub failed: Option<FailReason>,
    /// Consecutive cycles in which it was asked and sent nothing.
    pub silent_cycles: u32,
    /// Rounds it missed over the run.
    pub late_rounds_total: u64,
    asked: bool,
    heard: bool,
}

/// Every planner's record across cycles.
///
/// A cycle in which a planner was asked at least once and sent no strategy at all (on
/// time, late or stale) counts as silent; `dead_after` consecutive silent cycles mark it
/// failed ([`FailReason::Silent`]). A late answer proves the planner alive: it is late,
/// not dead.
///
/// # Example
/// ```
/// use brswarm_coordinator::{AgentBook, FailReason};
/// let mut book = AgentBook::new(2, 2);
/// for _ in 0..2 {
///     book.begin_cycle();
///     book.asked(0b11);
///     book.heard(1);
///     assert_eq!(book.active_mask(), 0b11);
///     let failed = book.end_cycle();
///     if failed.is_empty() { continue; }
///     assert_eq!(failed, vec![0]);
/// }
/// assert_eq!(book.record(0).failed, Some(FailReason::Silent { cycles: 2 }));
/// assert_eq!(book.active(), vec![false, true]);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AgentBook {
    agents: Vec<AgentRecord>,
    dead_after: u32,
}

impl AgentBook {
    /// `n` planners, failed after `dead_after` (≥ 1) silent cycles.
    pub fn new(n: usize, dead_after: u32) -> Self {
        Self { agents: vec![AgentRecord::default(); n], dead_after: dead_after.max(1) }
    }

    /// Number of planners.
    pub fn len(&self) -> usize {
        self.agents.len()
    }

    /// True when there are no planners.
    pub fn is_empty(&self) -> bool {
        self.agents.is_empty()
    }

    /// Planner `i`'s record.
    ///
    /// # Panics
    /// If `i` is out of range.
    pub fn record(&self, i: usize) -> &AgentRecord {
        &self.agents[i]
    }

    /// Starts a cycle: nobody asked or heard yet.
    pub fn begin_cycle(&mut self) {
        for a in &mut self.agents {
            a.asked = false;
            a.heard = false;
        }
    }

    /// The agents of `mask` were asked for a strategy.
    pub fn asked(&mut self, mask: u32) {
        for (i, a) in self.agents.iter_mut().enumerate().take(32) {
            if mask & (1 << i) != 0 {
                a.asked = true;
            }
        }
    }

    /// A strategy message of planner `i` arrived (any round, any cycle). Out of range: ignored.
    pub fn heard(&mut self, i: usize) {
        if let Some(a) = self.agents.get_mut(i) {
            a.heard = true;
            a.silent_cycles = 0;
        }
    }

    /// Adds `late` missed rounds to planner `i`'s total.
    pub fn add_late(&mut self, i: usize, late: u32) {
        if let Some(a) = self.agents.get_mut(i) {
            a.late_rounds_total += u64::from(late);
        }
    }

    /// Marks planner `i` failed; true if it was not failed already.
    pub fn fail(&mut self, i: usize, reason: FailReason) -> bool {
        match self.agents.get_mut(i) {
            Some(a) if a.failed.is_none() => {
                a.failed = Some(reason);
                true
            }
            _ => false,
        }
    }

    /// Ends a cycle: counts silence and returns the planners that failed now.
    pub fn end_cycle(&mut self) -> Vec<usize> {
        let mut failed = Vec::new();
        for (i, a) in self.agents.iter_mut().enumerate() {
            if a.failed.is_some() || !a.asked || a.heard {
                continue;
            }
            a.silent_cycles += 1;
            if a.silent_cycles >= self.dead_after {
                a.failed = Some(FailReason::Silent { cycles: a.silent_cycles });
                failed.push(i);
            }
        }
        failed
    }

    /// Per planner: not failed.
    pub fn active(&self) -> Vec<bool> {
        self.agents.iter().map(|a| a.failed.is_none()).collect()
    }

    /// The active planners as a mask.
    pub fn active_mask(&self) -> u32 {
        self.agents.iter().enumerate().take(32).filter(|(_, a)| a.failed.is_none()).fold(0, |m, (i, _)| m | 1 << i)
    }

    /// Planner `i`'s status for a cycle in which it missed `late_rounds`: Failed, Late or Ok.
    pub fn status(&self, i: usize, late_rounds: u32) -> AgentStatus {
        match self.agents.get(i) {
            None => AgentStatus::Failed,
            Some(a) if a.failed.is_some() => AgentStatus::Failed,
            Some(_) if late_rounds > 0 => AgentStatus::Late,
            Some(_) => AgentStatus::Ok,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn late_is_alive_and_silence_must_be_consecutive() {
        let mut book = AgentBook::new(3, 3);
        let cycle = |book: &mut AgentBook, heard: &[usize]| {
            book.begin_cycle();
            book.asked(0b111);
            for &i in heard {
                book.heard(i);
            }
            book.end_cycle()
        };
        assert!(cycle(&mut book, &[1, 2]).is_empty());
        assert!(cycle(&mut book, &[1, 2]).is_empty());
        assert!(cycle(&mut book, &[0, 1, 2]).is_empty(), "an answer resets the silence");
        assert!(cycle(&mut book, &[1, 2]).is_empty());
        assert!(cycle(&mut book, &[1, 2]).is_empty());
        assert_eq!(cycle(&mut book, &[1, 2]), vec![0]);
        assert_eq!(book.status(0, 0), AgentStatus::Failed);
        assert_eq!(book.status(1, 2), AgentStatus::Late);
        assert_eq!(book.status(2, 0), AgentStatus::Ok);
        assert_eq!(book.active_mask(), 0b110);
        // a failed planner stays failed and is not reported again
        assert!(cycle(&mut book, &[0, 1, 2]).is_empty());
        assert!(!book.fail(0, FailReason::NodeDied));
    }

    #[test]
    fn a_cycle_without_a_question_is_not_silence() {
        let mut book = AgentBook::new(2, 1);
        book.begin_cycle();
        book.asked(0b10); // the budget ran out before agent 0's turn
        book.heard(1);
        assert!(book.end_cycle().is_empty());
        assert!(book.fail(1, FailReason::NodeGone));
        assert_eq!(book.record(1).failed, Some(FailReason::NodeGone));
        assert_eq!(FailReason::Silent { cycles: 3 }.to_string(), "silent for 3 cycles");
    }
}
