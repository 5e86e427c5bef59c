//! One cycle of iterated best response as a state machine: the only IBR there is.
//!
//! [`Game::ibr`](crate::Game::ibr) drives it with best responses computed in process, the
//! coordinator with the planners' replies over the bus and its clock; both therefore
//! play the same rounds, orders, random streams, damping and convergence test, and a
//! recorded cycle of the stack can be re-simulated offline bit for bit.

use std::collections::VecDeque;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::ibr_schedule::{ScheduleInput, interaction_distance_m, iteration_rounds};
use crate::profile::damp;
use crate::{Game, IbrParams, IbrStop, Profile, StreamKey};

/// A round to play: the agents of `mask` answer against [`IbrMachine::profile`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RoundSpec {
    /// IBR iteration of the round, from 0 (several rounds share one).
    pub iteration: u32,
    /// Index of the round within its iteration, from 0.
    pub index: u32,
    /// Agents asked (bit i: agent i).
    pub mask: u32,
}

/// What became of a reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReplyOutcome {
    /// On time for the open round: the agent's plan was updated.
    Accepted,
    /// For the open round but after its deadline: discarded, the agent is late (decided by
    /// the caller's clock; the machine itself never returns it).
    Late,
    /// For a round already closed (another cycle or an earlier round) or from an agent not
    /// asked: discarded.
    Stale,
    /// Malformed (wrong horizon, not finite): discarded, the agent stays pending.
    Invalid,
}

/// How a cycle's IBR went.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineOutcome {
    /// The committed profile.
    pub profile: Profile,
    /// Why IBR stopped.
    pub stop: IbrStop,
    /// Iterations started (an iteration cut short counts).
    pub iterations: u32,
    /// Rounds played.
    pub rounds: u32,
    /// Largest trajectory change in the last iteration played (m).
    pub max_move_m: f64,
    /// Per agent: rounds it was asked in and did not answer (late or missing).
    pub late_rounds: Vec<u32>,
    /// Largest trajectory change of every completed iteration, in order (m).
    pub iteration_changes_m: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
struct OpenRound {
    spec: RoundSpec,
    pending: u32,
}

/// One cycle of IBR: asks rounds, takes replies and missing replies, decides when to stop.
///
/// Drive it with [`next_round`](Self::next_round) (the agents of the round answer against
/// [`profile`](Self::profile) with random stream [`stream_key`](Self::stream_key)),
/// [`on_reply`](Self::on_reply) for every answer, [`close_round`](Self::close_round) when
/// the round's time is up (its missing agents keep their plans and count late), until
/// [`is_done`](Self::is_done); then [`finish`](Self::finish).
///
/// - Rounds: [`iteration_rounds`] of the order (`ibr.order`), a new Gauss-Seidel order
///   every iteration.
/// - An accepted reply updates the agent's plan: (1 − d)·BR + d·old (`ibr.damping`),
///   rolled out from the agent's position.
/// - IBR stops converged after a complete iteration in which every asked agent answered
///   and no trajectory point moved more than `ibr.convergence_tol_m`; at
///   `ibr.iterations`; when every agent failed (aborted); or when the caller stops it
///   ([`stop`](Self::stop), e.g. the budget).
///
/// # Example
/// ```
/// use brswarm_game::{Game, GameParams, IbrMachine, IbrStop, Profile, Scenario};
/// use brswarm_game::ibr_schedule::mask_agents;
/// let game = Game::new(Scenario::swap(3, 4.0, 0.3, 0.1, 1000), GameParams::default()).unwrap();
/// let positions: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
/// let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
/// let start = Profile::straight_to_goals(&positions, &goals, 10, 0.2, 1.0);
/// let mut m = IbrMachine::new(&game, 0, 1, positions.clone(), start.clone(), vec![true; 3]);
/// while let Some(round) = m.next_round(|_| true) {
///     let input = m.profile().clone();
///     for i in mask_agents(round.mask) {
///         let br = game.best_response(i, positions[i], &input, m.stream_key(i, round.iteration));
///         m.on_reply(i, 0, round.iteration, &br.actions);
///     }
/// }
/// let out = m.finish(IbrStop::Aborted);
/// assert_eq!(out.profile, game.ibr(&positions, start, 0, 1).profile); // the same IBR
/// ```
#[derive(Debug, Clone)]
pub struct IbrMachine {
    cycle: u64,
    seed: u64,
    params: IbrParams,
    dt_s: f64,
    horizon: usize,
    interaction_m: f64,
    positions: Vec<Vector3<f64>>,
    profile: Profile,
    active: Vec<bool>,
    iterations_started: u32,
    queue: VecDeque<u32>,
    round_index: u32,
    iteration_start: Option<Profile>,
    iteration_on_time: bool,
    open: Option<OpenRound>,
    rounds: u32,
    stop: Option<IbrStop>,
    max_move_m: f64,
    late_rounds: Vec<u32>,
    changes: Vec<f64>,
}

impl IbrMachine {
    /// Cycle `cycle` of `game` with run seed `seed`, from `initial` (failed agents already
    /// holding) with agents at `positions` (m); `active[i]` false: agent i is failed and
    /// never asked.
    pub fn new(
        game: &Game,
        cycle: u64,
        seed: u64,
        positions: Vec<Vector3<f64>>,
        initial: Profile,
        active: Vec<bool>,
    ) -> Self {
        let p = &game.params;
        let n = positions.len();
        Self {
            cycle,
            seed,
            params: p.ibr,
            dt_s: p.dt_s,
            horizon: p.horizon,
            interaction_m: interaction_distance_m(p.speed_max_mps, p.horizon, p.dt_s, p.reward.collision_radius_m),
            positions,
            profile: initial,
            active,
            iterations_started: 0,
            queue: VecDeque::new(),
            round_index: 0,
            iteration_start: None,
            iteration_on_time: true,
            open: None,
            rounds: 0,
            stop: None,
            max_move_m: 0.0,
            late_rounds: vec![0; n],
            changes: Vec::new(),
        }
    }

    /// The cycle index.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// The current profile (what the next round answers against).
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// The positions the cycle plans from (m).
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.positions
    }

    /// The random stream of agent `agent`'s best response in iteration `iteration`
    /// ([`IbrParams::stream_key`]).
    pub fn stream_key(&self, agent: usize, iteration: u32) -> StreamKey {
        self.params.stream_key(self.seed, agent, self.cycle, iteration)
    }

    /// True once IBR has stopped.
    pub fn is_done(&self) -> bool {
        self.stop.is_some()
    }

    /// The open round, if any.
    pub fn open_round(&self) -> Option<RoundSpec> {
        self.open.map(|o| o.spec)
    }

    /// Agents the open round still waits for (mask; 0 without an open round).
    pub fn pending_mask(&self) -> u32 {
        self.open.map_or(0, |o| o.pending)
    }

    /// Largest trajectory change of every completed iteration so far (m).
    pub fn iteration_changes_m(&self) -> &[f64] {
        &self.changes
    }

    fn active_mask(&self) -> u32 {
        self.active.iter().enumerate().take(32).filter(|(_, a)| **a).fold(0, |m, (i, _)| m | 1 << i)
    }

    /// Opens the next round, or returns `None` when a round is open or IBR stopped.
    /// `fits(mask)` false (e.g. the round is expected not to fit in the time left) stops IBR
    /// with [`IbrStop::Budget`] instead.
    pub fn next_round(&mut self, fits: impl FnOnce(u32) -> bool) -> Option<RoundSpec> {
        if self.stop.is_some() || self.open.is_some() {
            return None;
        }
        if self.active_mask() == 0 {
            self.stop = Some(IbrStop::Aborted);
            return None;
        }
        let new_iteration = self.queue.is_empty();
        if new_iteration {
            if self.iterations_started as usize >= self.params.iterations.max(1) {
                self.stop = Some(IbrStop::Iterations);
                return None;
            }
            let s = ScheduleInput {
                seed: self.seed,
                cycle: self.cycle,
                iteration: self.iterations_started,
                active: &self.active,
                positions: &self.positions,
                interaction_m: self.interaction_m,
            };
            self.queue = iteration_rounds(self.params.order, &s).into();
        }
        let Some(&mask) = self.queue.front() else {
            self.stop = Some(IbrStop::Aborted);
            return None;
        };
        if !fits(mask) {
            if new_iteration {
                self.queue.clear();
            }
            self.stop = Some(IbrStop::Budget);
            return None;
        }
        self.queue.pop_front();
        if new_iteration {
            self.iterations_started += 1;
            self.round_index = 0;
            self.iteration_start = Some(self.profile.clone());
            self.iteration_on_time = true;
        } else {
            self.round_index += 1;
        }
        let spec = RoundSpec { iteration: self.iterations_started - 1, index: self.round_index, mask };
        self.open = Some(OpenRound { spec, pending: mask });
        self.rounds += 1;
        Some(spec)
    }

    /// Agent `agent`'s best response for (`cycle`, `iteration`) with expected `actions`
    /// (m/s).
    pub fn on_reply(&mut self, agent: usize, cycle: u64, iteration: u32, actions: &[Vector3<f64>]) -> ReplyOutcome {
        let bit = if agent < 32 { 1u32 << agent } else { 0 };
        let Some(open) = self.open.as_mut() else { return ReplyOutcome::Stale };
        if cycle != self.cycle || iteration != open.spec.iteration || open.pending & bit == 0 {
            return ReplyOutcome::Stale;
        }
        if actions.len() != self.horizon || !actions.iter().all(|a| a.iter().all(|x| x.is_finite())) {
            return ReplyOutcome::Invalid;
        }
        open.pending &= !bit;
        let done = open.pending == 0;
        let plan = damp(&self.profile.actions[agent], actions, self.params.damping);
        self.profile.set(agent, self.positions[agent], plan, self.dt_s);
        if done {
            self.open = None;
            self.after_round();
        }
        ReplyOutcome::Accepted
    }

    /// Closes the open round: the agents it still waits for keep their plans and count
    /// late (the iteration can then not converge). Returns their mask (0 without a round).
    pub fn close_round(&mut self) -> u32 {
        let Some(o) = self.open.take() else { return 0 };
        for (i, late) in self.late_rounds.iter_mut().enumerate().take(32) {
            if o.pending & (1 << i) != 0 {
                *late += 1;
            }
        }
        if o.pending != 0 {
            self.iteration_on_time = false;
        }
        self.after_round();
        o.pending
    }

    /// Stops IBR now for `reason` (no effect once stopped). The open round stays open until
    /// [`close_round`](Self::close_round) or [`finish`](Self::finish).
    pub fn stop(&mut self, reason: IbrStop) {
        self.stop.get_or_insert(reason);
    }

    /// Marks agent `i` failed from now on: it holds at its position, is no longer asked,
    /// and the open round stops waiting for it (not counted late).
    pub fn fail_agent(&mut self, i: usize) {
        if i >= self.active.len() || !self.active[i] {
            return;
        }
        self.active[i] = false;
        let h = self.profile.actions.get(i).map_or(0, Vec::len);
        self.profile.set(i, self.positions[i], vec![Vector3::zeros(); h], self.dt_s);
        let bit = if i < 32 { 1u32 << i } else { 0 };
        self.queue = self.queue.iter().map(|m| m & !bit).filter(|&m| m != 0).collect();
        match self.open.as_mut() {
            Some(o) => {
                o.pending &= !bit;
                o.spec.mask &= !bit;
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
        if !self.queue.is_empty() {
            return;
        }
        let Some(before) = self.iteration_start.take() else { return };
        self.max_move_m = self.profile.max_displacement(&before);
        self.changes.push(self.max_move_m);
        if self.stop.is_some() {
            return;
        }
        if self.iteration_on_time && self.max_move_m <= self.params.convergence_tol_m {
            self.stop = Some(IbrStop::Converged);
        } else if self.iterations_started as usize >= self.params.iterations.max(1) {
            self.stop = Some(IbrStop::Iterations);
        }
    }

    /// Ends the cycle: a round still open is closed (its pending agents late); without a
    /// stop yet, the reason is `otherwise` (e.g. [`IbrStop::Budget`] when the caller's time
    /// is up, [`IbrStop::Aborted`] at shutdown).
    pub fn finish(mut self, otherwise: IbrStop) -> MachineOutcome {
        if self.open.is_some() {
            self.close_round();
        }
        if let Some(before) = self.iteration_start.take() {
            self.max_move_m = self.profile.max_displacement(&before);
        }
        MachineOutcome {
            profile: self.profile,
            stop: self.stop.unwrap_or(otherwise),
            iterations: self.iterations_started,
            rounds: self.rounds,
            max_move_m: self.max_move_m,
            late_rounds: self.late_rounds,
            iteration_changes_m: self.changes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ibr_schedule::mask_agents;
    use crate::{GameParams, IbrOrder, Scenario};

    fn game(n: usize, order: IbrOrder) -> Game {
        let mut params = GameParams::default();
        params.ibr.order = order;
        Game::new(Scenario::swap(n, 6.0, 0.3, 0.1, 500), params).expect("valid")
    }

    fn machine(g: &Game) -> IbrMachine {
        let positions: Vec<_> = g.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = g.scenario.agents.iter().map(|a| a.goal).collect();
        let start = Profile::straight_to_goals(&positions, &goals, 10, 0.2, 1.0);
        let n = positions.len();
        IbrMachine::new(g, 2, 7, positions, start, vec![true; n])
    }

    #[test]
    fn a_missing_reply_keeps_the_plan_counts_late_and_blocks_convergence() {
        let g = game(3, IbrOrder::GaussSeidel);
        let mut m = machine(&g);
        let initial = m.profile().clone();
        while let Some(r) = m.next_round(|_| true) {
            let input = m.profile().clone();
            for i in mask_agents(r.mask).into_iter().filter(|&i| i != 1) {
                let br = g.best_response(i, m.positions()[i], &input, m.stream_key(i, r.iteration));
                assert_eq!(m.on_reply(i, 2, r.iteration, &br.actions), ReplyOutcome::Accepted);
            }
            if m.open_round().is_some() {
                assert_eq!(m.close_round(), 0b010);
            }
        }
        let out = m.finish(IbrStop::Aborted);
        assert_eq!(out.profile.actions[1], initial.actions[1]);
        assert_eq!(out.late_rounds, vec![0, out.iterations, 0]);
        assert_eq!(out.stop, IbrStop::Iterations, "never converged with agent 1 missing");
        assert_eq!(out.iteration_changes_m.len(), 10);
    }

    #[test]
    fn replies_for_other_rounds_or_malformed_are_refused() {
        let g = game(2, IbrOrder::Jacobi);
        let mut m = machine(&g);
        let r = m.next_round(|_| true).expect("a round");
        assert_eq!(r, RoundSpec { iteration: 0, index: 0, mask: 0b11 });
        let a = vec![Vector3::new(0.0, 0.5, 0.0); 10];
        assert_eq!(m.on_reply(0, 1, 0, &a), ReplyOutcome::Stale, "another cycle");
        assert_eq!(m.on_reply(0, 2, 1, &a), ReplyOutcome::Stale, "another iteration");
        assert_eq!(m.on_reply(5, 2, 0, &a), ReplyOutcome::Stale, "not asked");
        assert_eq!(m.on_reply(0, 2, 0, &a[..9]), ReplyOutcome::Invalid);
        let mut nan = a.clone();
        nan[2].y = f64::NAN;
        assert_eq!(m.on_reply(0, 2, 0, &nan), ReplyOutcome::Invalid);
        assert_eq!(m.on_reply(0, 2, 0, &a), ReplyOutcome::Accepted);
        assert_eq!(m.on_reply(0, 2, 0, &a), ReplyOutcome::Stale, "answered already");
        assert_eq!(m.pending_mask(), 0b10);
        assert!(m.next_round(|_| true).is_none(), "a round is open");
    }

    #[test]
    fn a_round_that_does_not_fit_stops_with_budget() {
        let g = game(3, IbrOrder::GaussSeidel);
        let mut m = machine(&g);
        let r = m.next_round(|_| true).expect("a round");
        let i = mask_agents(r.mask)[0];
        let br = g.best_response(i, m.positions()[i], m.profile(), m.stream_key(i, 0));
        m.on_reply(i, 2, 0, &br.actions);
        assert!(m.next_round(|_| false).is_none());
        assert!(m.is_done());
        let out = m.finish(IbrStop::Aborted);
        assert_eq!((out.stop, out.iterations, out.rounds), (IbrStop::Budget, 1, 1));
        assert!(out.iteration_changes_m.is_empty(), "the cut iteration did not complete");
    }

    #[test]
    fn failing_every_agent_aborts() {
        let g = game(2, IbrOrder::Jacobi);
        let mut m = machine(&g);
        m.next_round(|_| true).expect("a round");
        m.fail_agent(0);
        assert_eq!(m.pending_mask(), 0b10);
        m.fail_agent(1);
        assert_eq!(m.open_round(), None);
        assert!(m.next_round(|_| true).is_none());
        let out = m.finish(IbrStop::Budget);
        assert_eq!(out.stop, IbrStop::Aborted);
        let p = out.profile;
        assert!(p.trajectories[0].iter().all(|q| *q == g.scenario.agents[0].start), "failed agents hold");
    }
}
