//! One cycle of iterated best responses, as a state machine without IPC.

use std::collections::VecDeque;

use brswarm_game::{Game, IbrOrder, Profile, profile::damp};
use brswarm_msgs::StopReason;
use nalgebra::Vector3;

use crate::round_schedule::iteration_rounds;
use crate::{CycleBudget, initial_profile::hold};

/// The IBR parameters a cycle plays by (`[game]` keys and the run seed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IbrSettings {
    /// `game.ibr_order`.
    pub order: IbrOrder,
    /// `game.ibr_iterations`: most iterations per cycle (≥ 1).
    pub iterations: u32,
    /// `game.ibr_damping`: weight of the old plan, new = (1 − d)·BR + d·old, in [0, 1).
    pub damping: f64,
    /// `game.convergence_tol_m`: an iteration in which no trajectory point moved more than
    /// this (m) and every planner answered in time ends IBR.
    pub convergence_tol_m: f64,
    /// `game.seed`: run seed (draws the Gauss-Seidel orders).
    pub seed: u64,
    /// `game.dt_s`: step of the plans (s).
    pub dt_s: f64,
    /// `game.horizon`: steps H of every plan.
    pub horizon: usize,
}

impl IbrSettings {
    /// The settings of `game` with run seed `seed`.
    pub fn from_game(game: &Game, seed: u64) -> Self {
        let p = &game.params;
        Self {
            order: p.ibr.order,
            iterations: u32::try_from(p.ibr.iterations.max(1)).unwrap_or(u32::MAX),
            damping: p.ibr.damping,
            convergence_tol_m: p.ibr.convergence_tol_m,
            seed,
            dt_s: p.dt_s,
            horizon: p.horizon,
        }
    }
}

/// A round to publish on `ibr/round`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RoundRequest {
    /// IBR iteration of the round (several Gauss-Seidel rounds share one).
    pub iteration: u32,
    /// Agents asked (`respond_mask`).
    pub mask: u32,
    /// Replies stamped after this `CLOCK_MONOTONIC` time (ns) are late.
    pub deadline_ns: u64,
}

/// What became of a strategy message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplyOutcome {
    /// On time for the open round: the agent's plan was updated.
    Accepted,
    /// For the open round but stamped after its deadline: discarded, the agent is late.
    Late,
    /// For a round already closed (another cycle or an earlier round): discarded.
    Stale,
    /// Malformed (wrong horizon, not finite): discarded, the agent stays pending.
    Invalid,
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

#[derive(Debug, Clone, Copy)]
struct OpenRound {
    iteration: u32,
    mask: u32,
    pending: u32,
    published_ns: u64,
    deadline_ns: u64,
    last_reply_ns: u64,
}

/// One cycle of IBR over the planners, driven by the caller's clock (ns) and messages.
///
/// The caller asks [`next_round`](Self::next_round) for a round to publish (with
/// [`profile`](Self::profile) as its profile), feeds every strategy message to
/// [`on_reply`](Self::on_reply), calls [`expire`](Self::expire) when the round's deadline
/// passes, and repeats until [`is_done`](Self::is_done); then [`finish`](Self::finish).
///
/// - Jacobi: one round per iteration asking every active agent against the profile at
///   the start of the iteration. Gauss-Seidel: one round per agent in a random order
///   drawn per iteration, each carrying the strategies already updated.
/// - An accepted reply updates the agent's plan: (1 − d)·BR + d·old, rolled out from the
///   agent's position. An agent that misses a deadline keeps its previous plan and is
///   counted late for that round.
/// - Stops on convergence (a full iteration, every agent in time, no trajectory point
///   moved more than the tolerance), after `iterations`, when the budget is spent, or
///   when the next round is expected (`predict`) not to fit in what is left of it.
///
/// With no deadline missed this is exactly `Game::ibr` (same orders, streams, damping and
/// convergence test), so a cycle of the stack can be re-simulated offline.
///
/// # Example
/// ```
/// use brswarm_coordinator::{CycleBudget, IbrCycle, IbrSettings, ReplyOutcome};
/// use brswarm_game::{Game, GameParams, IbrOrder, Profile, Scenario, StreamKey};
/// use brswarm_msgs::StopReason;
/// let mut params = GameParams::default();
/// params.ibr.order = IbrOrder::Jacobi;
/// let game = Game::new(Scenario::swap(2, 4.0, 0.3, 0.1, 500), params).unwrap();
/// let positions: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
/// let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
/// let start = Profile::straight_to_goals(&positions, &goals, 10, 0.2, 1.0);
/// let budget = CycleBudget::new(0, 90_000_000, 30_000_000);
/// let mut cycle = IbrCycle::new(0, IbrSettings::from_game(&game, 1), budget, positions.clone(), start, vec![true; 2]);
/// let round = cycle.next_round(0, |_| None).unwrap();
/// assert_eq!(round.mask, 0b11);
/// for i in 0..2 {
///     let br = game.best_response(i, positions[i], cycle.profile(), StreamKey { seed: 1, agent: i as u32, cycle: 0, iteration: 0 });
///     assert_eq!(cycle.on_reply(i, 0, round.iteration, &br.actions, 4_000, 5_000_000), ReplyOutcome::Accepted);
/// }
/// assert!(cycle.next_round(5_000_000, |_| None).is_some() || cycle.is_done());
/// let outcome = cycle.finish(10_000_000);
/// assert!(outcome.iterations >= 1);
/// ```
#[derive(Debug, Clone)]
pub struct IbrCycle {
    cycle: u64,
    settings: IbrSettings,
    budget: CycleBudget,
    positions: Vec<Vector3<f64>>,
    profile: Profile,
    active: Vec<bool>,
    iterations_started: u32,
    queue: VecDeque<u32>,
    iteration_start: Option<Profile>,
    iteration_on_time: bool,
    open: Option<OpenRound>,
    rounds: u32,
    stop: Option<StopReason>,
    max_move_m: f64,
    late_rounds: Vec<u32>,
    compute_us: Vec<u32>,
    round_durations: Vec<(u32, u64)>,
}

impl IbrCycle {
    /// Cycle `cycle` from `initial` (failed agents already holding) with agents at
    /// `positions` (m); `active[i]` false: agent i is failed and never asked.
    pub fn new(
        cycle: u64,
        settings: IbrSettings,
        budget: CycleBudget,
        positions: Vec<Vector3<f64>>,
        initial: Profile,
        active: Vec<bool>,
    ) -> Self {
        let n = positions.len();
        Self {
            cycle,
            settings,
            budget,
            positions,
            profile: initial,
            active,
            iterations_started: 0,
            queue: VecDeque::new(),
            iteration_start: None,
            iteration_on_time: true,
            open: None,
            rounds: 0,
            stop: None,
            max_move_m: 0.0,
            late_rounds: vec![0; n],
            compute_us: vec![0; n],
            round_durations: Vec::new(),
        }
    }

    /// The cycle index.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// The current profile (what the next round carries).
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// The positions the cycle plans from (m).
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.positions
    }

    /// The budget.
    pub fn budget(&self) -> &CycleBudget {
        &self.budget
    }

    /// True once IBR has stopped.
    pub fn is_done(&self) -> bool {
        self.stop.is_some()
    }

    /// The deadline of the open round (ns), if a round is open.
    pub fn open_deadline_ns(&self) -> Option<u64> {
        self.open.map(|o| o.deadline_ns)
    }

    /// Agents the open round still waits for (mask; 0 without an open round).
    pub fn pending_mask(&self) -> u32 {
        self.open.map_or(0, |o| o.pending)
    }

    fn active_mask(&self) -> u32 {
        self.active.iter().enumerate().take(32).filter(|(_, a)| **a).fold(0, |m, (i, _)| m | 1 << i)
    }

    /// The next round to publish at `now_ns`, or `None` when a round is still open or IBR
    /// stopped. `predict(mask)` is the expected duration (ns) of a round asking `mask`,
    /// if known: a round expected not to fit in the remaining budget is not started (IBR
    /// stops with `BudgetExhausted`).
    pub fn next_round(&mut self, now_ns: u64, predict: impl Fn(u32) -> Option<u64>) -> Option<RoundRequest> {
        if self.stop.is_some() || self.open.is_some() {
            return None;
        }
        let active = self.active_mask();
        if active == 0 {
            self.stop = Some(StopReason::Aborted);
            return None;
        }
        if self.budget.spent(now_ns) {
            self.stop = Some(StopReason::BudgetExhausted);
            return None;
        }
        let new_iteration = self.queue.is_empty();
        let mut queue = if new_iteration {
            if self.iterations_started >= self.settings.iterations {
                self.stop = Some(StopReason::IterationLimit);
                return None;
            }
            let rounds = iteration_rounds(
                self.settings.order,
                self.settings.seed,
                self.cycle,
                self.iterations_started,
                &self.active,
            );
            rounds.into_iter().collect()
        } else {
            std::mem::take(&mut self.queue)
        };
        let Some(mask) = queue.front().copied() else {
            self.stop = Some(StopReason::Aborted);
            return None;
        };
        if predict(mask).is_some_and(|ns| self.budget.remaining_ns(now_ns) < ns) {
            self.queue = if new_iteration { VecDeque::new() } else { queue };
            self.stop = Some(StopReason::BudgetExhausted);
            return None;
        }
        queue.pop_front();
        self.queue = queue;
        if new_iteration {
            self.iterations_started += 1;
            self.iteration_start = Some(self.profile.clone());
            self.iteration_on_time = true;
        }
        let deadline_ns = self.budget.round_deadline_ns(now_ns);
        let iteration = self.iterations_started - 1;
        self.open = Some(OpenRound {
            iteration,
            mask,
            pending: mask,
            published_ns: now_ns,
            deadline_ns,
            last_reply_ns: now_ns,
        });
        self.rounds += 1;
        Some(RoundRequest { iteration, mask, deadline_ns })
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
        let bit = if agent < 32 { 1u32 << agent } else { 0 };
        let Some(open) = self.open.as_mut() else { return ReplyOutcome::Stale };
        if cycle != self.cycle || iteration != open.iteration || open.pending & bit == 0 {
            return ReplyOutcome::Stale;
        }
        if stamp_ns > open.deadline_ns {
            return ReplyOutcome::Late;
        }
        if actions.len() != self.settings.horizon || !actions.iter().all(|a| a.iter().all(|x| x.is_finite())) {
            return ReplyOutcome::Invalid;
        }
        open.pending &= !bit;
        open.last_reply_ns = open.last_reply_ns.max(stamp_ns);
        let done = open.pending == 0;
        let plan = damp(&self.profile.actions[agent], actions, self.settings.damping);
        self.profile.set(agent, self.positions[agent], plan, self.settings.dt_s);
        self.compute_us[agent] = self.compute_us[agent].saturating_add(compute_us);
        if done {
            let o = self.open.take().expect("the open round was just updated");
            self.round_durations.push((o.mask, o.last_reply_ns.saturating_sub(o.published_ns)));
            self.after_round();
        }
        ReplyOutcome::Accepted
    }

    /// Closes the open round if its deadline has passed at `now_ns`: the agents it still
    /// waits for keep their plans and are counted late. Returns the late agents' mask.
    pub fn expire(&mut self, now_ns: u64) -> u32 {
        match self.open {
            Some(o) if now_ns >= o.deadline_ns => self.close_late(),
            _ => 0,
        }
    }

    fn close_late(&mut self) -> u32 {
        let Some(o) = self.open.take() else { return 0 };
        for (i, late) in self.late_rounds.iter_mut().enumerate().take(32) {
            if o.pending & (1 << i) != 0 {
                *late += 1;
            }
        }
        if o.pending != 0 {
            self.iteration_on_time = false;
        }
        if o.deadline_ns >= self.budget.end_ns() && o.pending != 0 {
            self.stop = Some(StopReason::BudgetExhausted);
        }
        self.after_round();
        o.pending
    }

    /// Marks agent `i` failed from now on: it holds at its position in the profile, is no
    /// longer asked, and the open round stops waiting for it (not counted late).
    pub fn fail_agent(&mut self, i: usize) {
        if i >= self.active.len() || !self.active[i] {
            return;
        }
        self.active[i] = false;
        hold(&mut self.profile, i, self.positions[i], self.settings.dt_s);
        let bit = if i < 32 { 1u32 << i } else { 0 };
        self.queue = self.queue.iter().map(|m| m & !bit).filter(|&m| m != 0).collect();
        match self.open.as_mut() {
            Some(o) => {
                o.pending &= !bit;
                o.mask &= !bit;
                if o.pending == 0 {
                    self.open = None;
                    self.after_round();
                }
            }
            None => self.after_round(),
        }
    }

    /// After a round closed: an iteration whose rounds are all played is complete.
    fn after_round(&mut self) {
        if !self.queue.is_empty() || self.stop.is_some() {
            return;
        }
        let Some(before) = self.iteration_start.take() else { return };
        self.max_move_m = self.profile.max_displacement(&before);
        if self.iteration_on_time && self.max_move_m <= self.settings.convergence_tol_m {
            self.stop = Some(StopReason::Converged);
        } else if self.iterations_started >= self.settings.iterations {
            self.stop = Some(StopReason::IterationLimit);
        }
    }

    /// Ends the cycle at `now_ns` and returns the committed profile. A round still open
    /// is closed (its pending agents late). Without a stop yet, the reason is
    /// `BudgetExhausted` if the budget is spent, else `Aborted` (e.g. shutdown).
    pub fn finish(mut self, now_ns: u64) -> CycleOutcome {
        if self.open.is_some() {
            self.close_late();
        }
        if let Some(before) = self.iteration_start.take() {
            self.max_move_m = self.profile.max_displacement(&before);
        }
        let stop = self.stop.unwrap_or(if self.budget.spent(now_ns) {
            StopReason::BudgetExhausted
        } else {
            StopReason::Aborted
        });
        CycleOutcome {
            profile: self.profile,
            stop,
            iterations: self.iterations_started,
            rounds: self.rounds,
            max_move_m: self.max_move_m,
            late_rounds: self.late_rounds,
            compute_us: self.compute_us,
            round_durations: self.round_durations,
        }
    }
}

#[cfg(test)]
mod tests;
