//! One cycle of IBR under the coordinator's clock: the game's [`IbrMachine`] plus the
//! cycle budget and the rounds' deadlines.

use brswarm_game::{Game, IbrMachine, IbrStop, Profile, ReplyOutcome};
use brswarm_msgs::StopReason;
use nalgebra::Vector3;

use crate::CycleBudget;

/// A round to publish on `ibr/round`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RoundRequest {
    /// IBR iteration of the round (several rounds may share one).
    pub iteration: u32,
    /// Agents asked (`respond_mask`).
    pub mask: u32,
    /// Replies stamped after this `CLOCK_MONOTONIC` time (ns) are late.
    pub deadline_ns: u64,
}

/// The result of a cycle's IBR.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleOutcome {
    /// The committed profile.
    pub profile: Profile,
    /// Why IBR stopped.
    pub stop: StopReason,
    /// Iterations played (an iteration cut short by the budget counts).
    pub iterations: u32,
    /// Rounds published.
    pub rounds: u32,
    /// Largest trajectory change in the last iteration played (m).
    pub max_move_m: f64,
    /// Per agent: rounds whose deadline it missed.
    pub late_rounds: Vec<u32>,
    /// Per agent: compute time of its accepted best responses, summed (µs).
    pub compute_us: Vec<u32>,
    /// Completed rounds: (`respond_mask`, publication to last reply in ns).
    pub round_durations: Vec<(u32, u64)>,
}

impl CycleOutcome {
    /// True when the cycle budget cut IBR short (stop reason `budget-exhausted`).
    pub fn cut_by_budget(&self) -> bool {
        self.stop == StopReason::BudgetExhausted
    }
}

/// The stop reason of the messages for a stop of the game's IBR.
///
/// # Example
/// ```
/// use brswarm_game::IbrStop;
/// use brswarm_msgs::StopReason;
/// assert_eq!(brswarm_coordinator::ibr_cycle::stop_reason(IbrStop::Budget), StopReason::BudgetExhausted);
/// ```
pub fn stop_reason(stop: IbrStop) -> StopReason {
    match stop {
        IbrStop::Converged => StopReason::Converged,
        IbrStop::Iterations => StopReason::IterationLimit,
        IbrStop::Budget => StopReason::BudgetExhausted,
        IbrStop::Aborted => StopReason::Aborted,
    }
}

#[derive(Debug, Clone, Copy)]
struct Timing {
    published_ns: u64,
    deadline_ns: u64,
    last_reply_ns: u64,
}

/// One cycle of IBR over the planners, driven by the caller's clock (ns) and messages.
///
/// The rounds, orders, streams, damping and convergence are the game's [`IbrMachine`]
/// (the one `Game::ibr` drives offline); this adds time. The caller asks
/// [`next_round`](Self::next_round) for a round to publish (with
/// [`profile`](Self::profile) as its profile), feeds every strategy message to
/// [`on_reply`](Self::on_reply), calls [`expire`](Self::expire) when the round's deadline
/// passes, and repeats until [`is_done`](Self::is_done); then [`finish`](Self::finish).
///
/// - A reply stamped after its round's deadline is late and discarded; an agent that
///   misses a deadline keeps its previous plan and is counted late for that round.
/// - Stops as the machine does, when the budget is spent, or when the next round is
///   expected (`predict`) not to fit in what is left of it.
///
/// With no deadline missed this is exactly `Game::ibr`, so a cycle of the stack can be
/// re-simulated offline.
///
/// # Example
/// ```
/// use brswarm_coordinator::{CycleBudget, IbrCycle};
/// use brswarm_game::{Game, GameParams, IbrOrder, Profile, ReplyOutcome, Scenario};
/// let mut params = GameParams::default();
/// params.ibr.order = IbrOrder::Jacobi;
/// let game = Game::new(Scenario::swap(2, 4.0, 0.3, 0.1, 500), params).unwrap();
/// let positions: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
/// let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
/// let start = Profile::straight_to_goals(&positions, &goals, 10, 0.2, 1.0);
/// let budget = CycleBudget::new(0, 90_000_000, 30_000_000);
/// let mut cycle = IbrCycle::new(&game, 0, 1, budget, positions.clone(), start, vec![true; 2]);
/// let round = cycle.next_round(0, |_| None).unwrap();
/// assert_eq!(round.mask, 0b11);
/// for i in 0..2 {
///     let br = game.best_response(i, positions[i], cycle.profile(), cycle.stream_key(i, round.iteration));
///     assert_eq!(cycle.on_reply(i, 0, round.iteration, &br.actions, 4_000, 5_000_000), ReplyOutcome::Accepted);
/// }
/// assert!(cycle.next_round(5_000_000, |_| None).is_some() || cycle.is_done());
/// let outcome = cycle.finish(10_000_000);
/// assert!(outcome.iterations >= 1);
/// ```
#[derive(Debug, Clone)]
pub struct IbrCycle {
    machine: IbrMachine,
    budget: CycleBudget,
    timing: Option<Timing>,
    compute_us: Vec<u32>,
    round_durations: Vec<(u32, u64)>,
}

impl IbrCycle {
    /// Cycle `cycle` of `game` under run seed `seed` and `budget`, from `initial` (failed
    /// agents already holding) with agents at `positions` (m); `active[i]` false: agent i
    /// is failed and never asked.
    pub fn new(
        game: &Game,
        cycle: u64,
        seed: u64,
        budget: CycleBudget,
        positions: Vec<Vector3<f64>>,
        initial: Profile,
        active: Vec<bool>,
    ) -> Self {
        let n = positions.len();
        Self {
            machine: IbrMachine::new(game, cycle, seed, positions, initial, active),
            budget,
            timing: None,
            compute_us: vec![0; n],
            round_durations: Vec::new(),
        }
    }

    /// The cycle index.
    pub fn cycle(&self) -> u64 {
        self.machine.cycle()
    }

    /// The current profile (what the next round carries).
    pub fn profile(&self) -> &Profile {
        self.machine.profile()
    }

    /// The positions the cycle plans from (m).
    pub fn positions(&self) -> &[Vector3<f64>] {
        self.machine.positions()
    }

    /// The random stream of agent `agent` in iteration `iteration` (what its planner uses).
    pub fn stream_key(&self, agent: usize, iteration: u32) -> brswarm_game::StreamKey {
        self.machine.stream_key(agent, iteration)
    }

    /// The budget.
    pub fn budget(&self) -> &CycleBudget {
        &self.budget
    }

    /// True once IBR has stopped.
    pub fn is_done(&self) -> bool {
        self.machine.is_done()
    }

    /// The deadline of the open round (ns), if a round is open.
    pub fn open_deadline_ns(&self) -> Option<u64> {
        self.machine.open_round().and(self.timing).map(|t| t.deadline_ns)
    }

    /// Agents the open round still waits for (mask; 0 without an open round).
    pub fn pending_mask(&self) -> u32 {
        self.machine.pending_mask()
    }

    /// The next round to publish at `now_ns`, or `None` when a round is still open or IBR
    /// stopped. `predict(mask)` is the expected duration (ns) of a round asking `mask`,
    /// if known: a round expected not to fit in the remaining budget is not started (IBR
    /// stops with `BudgetExhausted`), nor is any once the budget is spent.
    pub fn next_round(&mut self, now_ns: u64, predict: impl Fn(u32) -> Option<u64>) -> Option<RoundRequest> {
        if self.machine.open_round().is_none() && !self.machine.is_done() && self.budget.spent(now_ns) {
            self.machine.stop(IbrStop::Budget);
        }
        let remaining = self.budget.remaining_ns(now_ns);
        let spec = self.machine.next_round(|mask| predict(mask).is_none_or(|ns| ns <= remaining))?;
        let deadline_ns = self.budget.round_deadline_ns(now_ns);
        self.timing = Some(Timing { published_ns: now_ns, deadline_ns, last_reply_ns: now_ns });
        Some(RoundRequest { iteration: spec.iteration, mask: spec.mask, deadline_ns })
    }

    /// Feeds agent `agent`'s strategy for (`cycle`, `iteration`) with expected `actions`
    /// (m/s), computed in `compute_us` µs and published at `stamp_ns`.
    pub fn on_reply(
        &mut self,
        agent: usize,
        cycle: u64,
        iteration: u32,
        actions: &[Vector3<f64>],
        compute_us: u32,
        stamp_ns: u64,
    ) -> ReplyOutcome {
        let (Some(spec), Some(t)) = (self.machine.open_round(), self.timing.as_mut()) else {
            return ReplyOutcome::Stale;
        };
        let asked = agent < 32 && self.machine.pending_mask() & (1 << agent) != 0;
        if cycle == self.machine.cycle() && iteration == spec.iteration && asked && stamp_ns > t.deadline_ns {
            return ReplyOutcome::Late;
        }
        let outcome = self.machine.on_reply(agent, cycle, iteration, actions);
        if outcome == ReplyOutcome::Accepted {
            t.last_reply_ns = t.last_reply_ns.max(stamp_ns);
            self.compute_us[agent] = self.compute_us[agent].saturating_add(compute_us);
            if self.machine.open_round().is_none() {
                self.round_durations.push((spec.mask, t.last_reply_ns.saturating_sub(t.published_ns)));
            }
        }
        outcome
    }

    /// Closes the open round if its deadline has passed at `now_ns`: the agents it still
    /// waits for keep their plans and are counted late. Returns the late agents' mask.
    pub fn expire(&mut self, now_ns: u64) -> u32 {
        match (self.machine.open_round(), self.timing) {
            (Some(_), Some(t)) if now_ns >= t.deadline_ns => self.close_late(t),
            _ => 0,
        }
    }

    fn close_late(&mut self, t: Timing) -> u32 {
        if t.deadline_ns >= self.budget.end_ns() && self.machine.pending_mask() != 0 {
            self.machine.stop(IbrStop::Budget);
        }
        self.machine.close_round()
    }

    /// Marks agent `i` failed from now on: it holds at its position in the profile, is no
    /// longer asked, and the open round stops waiting for it (not counted late).
    pub fn fail_agent(&mut self, i: usize) {
        self.machine.fail_agent(i);
    }

    /// Ends the cycle at `now_ns` and returns the committed profile. A round still open
    /// is closed (its pending agents late). Without a stop yet, the reason is
    /// `BudgetExhausted` if the budget is spent, else `Aborted` (e.g. shutdown).
    pub fn finish(mut self, now_ns: u64) -> CycleOutcome {
        if let (Some(_), Some(t)) = (self.machine.open_round(), self.timing) {
            self.close_late(t);
        }
        let otherwise = if self.budget.spent(now_ns) { IbrStop::Budget } else { IbrStop::Aborted };
        let out = self.machine.finish(otherwise);
        CycleOutcome {
            profile: out.profile,
            stop: stop_reason(out.stop),
            iterations: out.iterations,
            rounds: out.rounds,
            max_move_m: out.max_move_m,
            late_rounds: out.late_rounds,
            compute_us: self.compute_us,
            round_durations: self.round_durations,
        }
    }
}

#[cfg(test)]
mod tests;
