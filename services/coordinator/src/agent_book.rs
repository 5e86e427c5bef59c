//! Which planners are alive: silence across cycles, deaths, late rounds, rejoins.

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

/// One planner process as its `health` heartbeats show it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Incarnation {
    /// OS process id (`Health::pid`).
    pub pid: u32,
    /// Its latest heartbeat counter (`Health::heartbeat`, +1 per beat since it started).
    pub heartbeat: u64,
}

/// One planner's record.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AgentRecord {
    /// Set while the planner is failed; it is not asked until it [rejoins](AgentBook::rejoin).
    pub failed: Option<FailReason>,
    /// Consecutive cycles in which it was asked and sent nothing.
    pub silent_cycles: u32,
    /// Rounds it missed over the run.
    pub late_rounds_total: u64,
    /// Times it rejoined after a failure (a new planner process for the agent).
    pub rejoins: u32,
    /// The planner process of its latest heartbeat, if one was seen.
    pub planner: Option<Incarnation>,
    /// The planner process that failed (its latest heartbeat before the failure).
    failed_planner: Option<Incarnation>,
    /// The pid of a new planner process heard since the failure.
    replacement: Option<u32>,
    asked: bool,
    heard: bool,
}

impl AgentRecord {
    fn mark_failed(&mut self, reason: FailReason) {
        self.failed = Some(reason);
        self.failed_planner = self.planner;
        self.replacement = None;
    }
}

/// Every planner's record across cycles.
///
/// A cycle in which a planner was asked at least once and sent no strategy at all (on
/// time, late or stale) counts as silent; `dead_after` consecutive silent cycles mark it
/// failed ([`FailReason::Silent`]). A late answer proves the planner alive: it is late,
/// not dead.
///
/// A failed planner can rejoin: once a heartbeat ([`on_heartbeat`](Self::on_heartbeat))
/// comes from a *new* planner process for its agent — another pid than the one that
/// failed, or the same pid with a heartbeat counter that started again (a new planner in
/// the same process, as in-process tests do) — [`replacement`](Self::replacement) names
/// it, and [`rejoin`](Self::rejoin) makes the agent active again (the caller first checks
/// that the process's node is alive). The process that failed is never taken back: a
/// planner that went silent and keeps beating stays failed.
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
/// // a new planner process for agent 0 (another pid): it may rejoin
/// book.on_heartbeat(0, 4242, 1);
/// assert_eq!(book.replacement(0), Some(4242));
/// assert!(book.rejoin(0));
/// assert_eq!(book.active(), vec![true, true]);
/// assert_eq!((book.record(0).rejoins, book.rejoins(), book.failed_count()), (1, 1, 0));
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
                a.mark_failed(reason);
                true
            }
            _ => false,
        }
    }

    /// A `health` heartbeat of a planner for agent `i` from process `pid` with counter
    /// `heartbeat`. While `i` is failed, a heartbeat of a new process (another pid than
    /// the failed one's, or the same pid with a counter below the failed one's last, or
    /// any heartbeat if the failed one never beat) makes that pid the agent's
    /// [`replacement`](Self::replacement). Out of range: ignored.
    pub fn on_heartbeat(&mut self, i: usize, pid: u32, heartbeat: u64) {
        let Some(a) = self.agents.get_mut(i) else { return };
        if a.failed.is_some() {
            let new = a.failed_planner.is_none_or(|old| old.pid != pid || heartbeat < old.heartbeat);
            if new {
                a.replacement = Some(pid);
            }
        }
        a.planner = Some(Incarnation { pid, heartbeat });
    }

    /// The pid of a new planner process heard for failed agent `i` (see
    /// [`on_heartbeat`](Self::on_heartbeat)); `None` if `i` is not failed or none was heard.
    pub fn replacement(&self, i: usize) -> Option<u32> {
        self.agents.get(i).and_then(|a| a.failed.and(a.replacement))
    }

    /// Agent `i` rejoins with its [`replacement`](Self::replacement): active again, its
    /// silence forgotten, its rejoin counted. True if it was failed with a replacement.
    pub fn rejoin(&mut self, i: usize) -> bool {
        match self.agents.get_mut(i) {
            Some(a) if a.failed.is_some() && a.replacement.is_some() => {
                a.failed = None;
                a.failed_planner = None;
                a.replacement = None;
                a.silent_cycles = 0;
                a.rejoins += 1;
                true
            }
            _ => false,
        }
    }

    /// Rejoins over the run, all agents together.
    pub fn rejoins(&self) -> u64 {
        self.agents.iter().map(|a| u64::from(a.rejoins)).sum()
    }

    /// Planners failed now.
    pub fn failed_count(&self) -> usize {
        self.agents.iter().filter(|a| a.failed.is_some()).count()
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
                a.mark_failed(FailReason::Silent { cycles: a.silent_cycles });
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

    #[test]
    fn only_a_new_planner_process_rejoins() {
        let mut book = AgentBook::new(3, 1);
        for (i, pid) in [(0, 100), (1, 101), (2, 102)] {
            book.on_heartbeat(i, pid, 7);
        }
        assert_eq!(book.replacement(0), None, "not failed: nothing to replace");
        assert!(!book.rejoin(0));
        // 0 silent (its process keeps beating), 1 died, 2 left
        book.begin_cycle();
        book.asked(0b001);
        assert_eq!(book.end_cycle(), vec![0]);
        assert!(book.fail(1, FailReason::NodeDied));
        assert!(book.fail(2, FailReason::NodeGone));
        book.on_heartbeat(0, 100, 8);
        book.on_heartbeat(1, 101, 8); // a late beat of the dead process
        assert_eq!((book.replacement(0), book.replacement(1)), (None, None));
        assert!(!book.rejoin(0) && !book.rejoin(1));
        // new processes: another pid; the same pid with its counter started again
        book.on_heartbeat(1, 201, 1);
        book.on_heartbeat(2, 102, 1);
        assert_eq!((book.replacement(1), book.replacement(2)), (Some(201), Some(102)));
        assert_eq!(book.failed_count(), 3);
        assert!(book.rejoin(1) && book.rejoin(2));
        assert!(!book.rejoin(1), "rejoined already");
        assert_eq!(book.active(), vec![false, true, true]);
        assert_eq!(book.status(1, 0), AgentStatus::Ok);
        assert_eq!((book.record(1).silent_cycles, book.record(1).rejoins), (0, 1));
        // the silent one stays failed while its old process beats; a new one replaces it
        book.on_heartbeat(0, 100, 30);
        assert!(!book.rejoin(0));
        book.on_heartbeat(0, 300, 1);
        assert!(book.rejoin(0));
        assert_eq!((book.rejoins(), book.failed_count()), (3, 0));
        // a rejoined planner can fail again, and rejoin again with yet another process
        assert!(book.fail(1, FailReason::NodeDied));
        book.on_heartbeat(1, 201, 9);
        assert!(!book.rejoin(1), "the process that failed is not taken back");
        book.on_heartbeat(1, 401, 1);
        assert!(book.rejoin(1));
        assert_eq!(book.record(1).rejoins, 2);
        book.on_heartbeat(9, 1, 1); // out of range: ignored
    }
}
