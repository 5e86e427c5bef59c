//! Iterated best response (IBR) towards a bounded-rational Nash equilibrium.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ibr_schedule::mask_agents;
use crate::{BestResponseInput, Game, IbrMachine, Profile, Strategy, StreamKey};

/// The order in which agents best-respond within one IBR iteration
/// ([`crate::ibr_schedule::iteration_rounds`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IbrOrder {
    /// All agents at once against the profile at the start of the iteration (parallel).
    Jacobi,
    /// One agent at a time in a random order drawn anew each iteration, each seeing
    /// the strategies already updated in this iteration. The default
    /// (`docs/ibr.md`).
    GaussSeidel,
    /// Gauss-Seidel in the same random order, with agents that cannot interact within the
    /// horizon (reachable sets at maximum speed plus the penalty radius apart) answering in
    /// the same round: the same result as Gauss-Seidel in fewer rounds
    /// ([`crate::ibr_schedule::wavefront_rounds`]).
    Wavefront,
}

impl IbrOrder {
    /// Every order.
    pub const ALL: [IbrOrder; 3] = [IbrOrder::GaussSeidel, IbrOrder::Jacobi, IbrOrder::Wavefront];

    /// The config spelling: `jacobi`, `gauss-seidel` or `wavefront`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Jacobi => "jacobi",
            Self::GaussSeidel => "gauss-seidel",
            Self::Wavefront => "wavefront",
        }
    }

    /// True when one round may ask several agents (Jacobi, wavefront).
    pub fn parallel_rounds(&self) -> bool {
        !matches!(self, Self::GaussSeidel)
    }
}

/// Which random numbers the best responses of one cycle draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IbrStreams {
    /// Common random numbers: each agent reuses one sample stream in every IBR iteration
    /// of a cycle (key iteration 0), so its best-response map is a deterministic function
    /// of the others' plans within the cycle and IBR can settle on its fixed point. The
    /// default (see `docs/ibr.md` for the measurements).
    Common,
    /// A fresh stream per iteration (key iteration = the IBR iteration): every best
    /// response is a new Monte-Carlo estimate.
    PerIteration,
}

impl IbrStreams {
    /// The config spelling: `common` or `per-iteration`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Common => "common",
            Self::PerIteration => "per-iteration",
        }
    }
}

/// IBR parameters.
///
/// # Example
/// ```
/// use brswarm_game::{IbrOrder, IbrParams, IbrStreams};
/// let p = IbrParams::default();
/// assert_eq!(p.iterations, 10);
/// assert_eq!(p.order, IbrOrder::GaussSeidel);
/// assert_eq!(p.damping, 0.0);
/// assert_eq!(p.convergence_tol_m, 0.02);
/// assert_eq!(p.streams, IbrStreams::Common);
/// // common random numbers: every iteration of a cycle draws the same stream
/// assert_eq!(p.stream_key(1, 2, 3, 4), p.stream_key(1, 2, 3, 0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IbrParams {
    /// Maximum IBR iterations per cycle (paper: 10). Default 10.
    pub iterations: usize,
    /// Update order. Default Gauss-Seidel with a random order each iteration.
    pub order: IbrOrder,
    /// Weight of the old plan in the update, in [0, 1): new = (1−d)·BR + d·old. Default 0.
    pub damping: f64,
    /// IBR stops early when no trajectory point moved more than this in an iteration (m).
    /// Default 0.02.
    pub convergence_tol_m: f64,
    /// The best responses' random streams. Default [`IbrStreams::Common`].
    #[serde(default = "default_streams")]
    pub streams: IbrStreams,
}

fn default_streams() -> IbrStreams {
    IbrStreams::Common
}

impl Default for IbrParams {
    fn default() -> Self {
        Self {
            iterations: 10,
            order: IbrOrder::GaussSeidel,
            damping: 0.0,
            convergence_tol_m: 0.02,
            streams: IbrStreams::Common,
        }
    }
}

impl IbrParams {
    /// The random stream of agent `agent`'s best response in IBR iteration `iteration` of
    /// cycle `cycle` under run seed `seed`: iteration 0's stream for every iteration with
    /// [`IbrStreams::Common`], the iteration's own otherwise.
    pub fn stream_key(&self, seed: u64, agent: usize, cycle: u64, iteration: u32) -> StreamKey {
        let iteration = match self.streams {
            IbrStreams::Common => 0,
            IbrStreams::PerIteration => iteration,
        };
        StreamKey { seed, agent: agent as u32, cycle, iteration }
    }
}

/// Why an IBR run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IbrStop {
    /// No trajectory moved more than the tolerance.
    Converged,
    /// The iteration limit was reached.
    Iterations,
    /// The caller's time budget cut it (the stack's cycle budget).
    Budget,
    /// Stopped without a result of its own (every planner failed, shutdown).
    Aborted,
}

/// One IBR iteration as it happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration index from 0.
    pub iteration: usize,
    /// The order agents were updated in (round by round, ascending within a round; all
    /// agents in id order for Jacobi).
    pub order: Vec<usize>,
    /// The rounds of the iteration, each a `respond_mask`.
    #[serde(default)]
    pub rounds: Vec<u32>,
    /// Each agent's best response in this iteration, in agent id order.
    pub strategies: Vec<Strategy>,
    /// The profile after this iteration (damped plans).
    pub trajectories: Vec<Vec<Vector3<f64>>>,
    /// Largest trajectory point movement in this iteration (m).
    pub max_change_m: f64,
}

/// One best response as IBR played it (see [`Game::ibr_observed`]).
#[derive(Debug, Clone, Copy)]
pub struct ResponseEvent<'a> {
    /// Iteration index from 0.
    pub iteration: usize,
    /// The responding agent.
    pub agent: usize,
    /// Index of its round within the iteration (its Gauss-Seidel turn; 0 for Jacobi,
    /// where all answer at once).
    pub turn: usize,
    /// The agents of its round (`respond_mask`).
    pub round_mask: u32,
    /// True for the first reply of its round (the round's agents answer in id order).
    pub first_in_round: bool,
    /// The profile it answered.
    pub input: &'a Profile,
    /// Its best response.
    pub strategy: &'a Strategy,
    /// The uncontrolled bodies' predicted trajectories it kept clear of (m).
    pub uncontrolled: &'a [&'a [Vector3<f64>]],
}

/// The result of IBR for one cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IbrOutcome {
    /// The committed profile.
    pub profile: Profile,
    /// Iterations run (≥ 1).
    pub iterations: usize,
    /// Why IBR stopped.
    pub stop: IbrStop,
    /// Rounds played.
    #[serde(default)]
    pub rounds: usize,
    /// Every iteration, in order.
    pub history: Vec<IterationRecord>,
}

impl IbrOutcome {
    /// True when IBR stopped by convergence.
    pub fn converged(&self) -> bool {
        self.stop == IbrStop::Converged
    }

    /// The last best response of every agent.
    pub fn last_strategies(&self) -> &[Strategy] {
        self.history.last().map(|h| h.strategies.as_slice()).unwrap_or(&[])
    }

    /// Per agent, the β its last best response played and the KL (bits) it reached
    /// (`[0, 0]` without one), as a `plan` carries them.
    pub fn rationality(&self, agents: usize) -> Vec<[f64; 2]> {
        let last = self.last_strategies();
        (0..agents).map(|i| last.get(i).map_or([0.0; 2], |s| [s.beta, s.kl_bits])).collect()
    }
}

/// What an agent believes beyond the profile it answers: the other agents' rationality
/// when it predicts them itself, and the predicted trajectories of bodies nobody plans for.
/// The default believes nothing beyond the profile (the paper's IBR).
#[derive(Debug, Clone, Copy, Default)]
pub struct Beliefs<'a> {
    /// The others' positions and assumed rationality when this agent predicts them as best
    /// responses of its own, replacing their plans in the profile
    /// ([`crate::others_beta`]); `None`: the others' plans as the profile has them.
    pub others: Option<crate::others_beta::OthersPrediction<'a>>,
    /// Predicted trajectories of uncontrolled bodies (position after step k at index k,
    /// m), added to the others of the collision term.
    pub uncontrolled: &'a [&'a [Vector3<f64>]],
}

impl Game {
    /// Agent `i`'s best response against the others in `profile`, from `position`.
    pub fn best_response(&self, i: usize, position: Vector3<f64>, profile: &Profile, key: StreamKey) -> Strategy {
        self.best_response_believing(i, position, profile, key, &Beliefs::default())
    }

    /// Agent `i`'s best response against the others in `profile` as `beliefs` revise them,
    /// from `position`.
    pub fn best_response_believing(
        &self,
        i: usize,
        position: Vector3<f64>,
        profile: &Profile,
        key: StreamKey,
        beliefs: &Beliefs<'_>,
    ) -> Strategy {
        let agent = &self.scenario.agents[i];
        let predicted = beliefs.others.map(|o| self.predict_others(i, profile, key, &o));
        let mut others = match &predicted {
            Some(p) => p.others(i),
            None => profile.others(i),
        };
        others.extend_from_slice(beliefs.uncontrolled);
        self.sampler().best_response(&BestResponseInput {
            start: position,
            goal: agent.goal,
            beta: agent.beta,
            samples: agent.samples,
            others: &others,
            key,
            previous: &profile.actions[i],
            kl_bits: agent.kl_bits,
        })
    }

    /// Runs IBR for cycle `cycle` from `initial` with agents at `positions`.
    pub fn ibr(&self, positions: &[Vector3<f64>], initial: Profile, cycle: u64, seed: u64) -> IbrOutcome {
        self.ibr_observed(positions, initial, cycle, seed, &mut |_| {})
    }

    /// As [`ibr`](Self::ibr), calling `on_response` for every best response with the profile
    /// it answered (for recording rounds, e.g. `brswarm sim --mcap`), round by round and in
    /// id order within a round.
    ///
    /// Drives the [`IbrMachine`] the coordinator drives, with every reply in time: a
    /// round's agents answer in parallel on the current rayon pool (one agent: its chunks
    /// in parallel), so the result is the same for any thread count.
    pub fn ibr_observed(
        &self,
        positions: &[Vector3<f64>],
        initial: Profile,
        cycle: u64,
        seed: u64,
        on_response: &mut dyn FnMut(&ResponseEvent<'_>),
    ) -> IbrOutcome {
        self.ibr_believing(positions, initial, cycle, seed, &[], on_response)
    }

    /// As [`ibr_observed`](Self::ibr_observed), every best response also keeping clear of
    /// the predicted trajectories of uncontrolled bodies `uncontrolled` (m, position after
    /// step k at index k; [`Beliefs::uncontrolled`]), the same for every agent and
    /// iteration of the cycle.
    pub fn ibr_observed_believing(
        &self,
        positions: &[Vector3<f64>],
        initial: Profile,
        cycle: u64,
        seed: u64,
        uncontrolled: &[&[Vector3<f64>]],
        on_response: &mut dyn FnMut(&ResponseEvent<'_>),
    ) -> IbrOutcome {
        let beliefs = vec![Beliefs { others: None, uncontrolled }; self.scenario.len()];
        self.ibr_believing(positions, initial, cycle, seed, &beliefs, on_response)
    }

    /// As [`ibr_observed`](Self::ibr_observed), agent `i` answering with `beliefs[i]`
    /// ([`Game::best_response_believing`]; an agent without an entry believes nothing
    /// beyond the profile).
    pub fn ibr_believing(
        &self,
        positions: &[Vector3<f64>],
        initial: Profile,
        cycle: u64,
        seed: u64,
        beliefs: &[Beliefs<'_>],
        on_response: &mut dyn FnMut(&ResponseEvent<'_>),
    ) -> IbrOutcome {
        let none = Beliefs::default();
        let n = self.scenario.len();
        let mut machine = IbrMachine::new(self, cycle, seed, positions.to_vec(), initial, vec![true; n]);
        let mut history: Vec<IterationRecord> = Vec::with_capacity(self.params.ibr.iterations);
        let mut order = Vec::with_capacity(n);
        let mut rounds = Vec::new();
        let mut strategies: Vec<Option<Strategy>> = vec![None; n];
        while let Some(round) = machine.next_round(|_| true) {
            let agents = mask_agents(round.mask);
            let input = machine.profile().clone();
            let answer = |&i: &usize| {
                let key = machine.stream_key(i, round.iteration);
                self.best_response_believing(i, positions[i], &input, key, beliefs.get(i).unwrap_or(&none))
            };
            let replies: Vec<Strategy> = if agents.len() == 1 {
                agents.iter().map(answer).collect()
            } else {
                agents.par_iter().map(answer).collect()
            };
            for (k, (&i, st)) in agents.iter().zip(replies).enumerate() {
                on_response(&ResponseEvent {
                    iteration: round.iteration as usize,
                    agent: i,
                    turn: round.index as usize,
                    round_mask: round.mask,
                    first_in_round: k == 0,
                    input: &input,
                    strategy: &st,
                    uncontrolled: beliefs.get(i).map_or(&[], |b| b.uncontrolled),
                });
                machine.on_reply(i, cycle, round.iteration, &st.actions);
                order.push(i);
                strategies[i] = Some(st);
            }
            rounds.push(round.mask);
            if let Some(&max_change_m) = machine.iteration_changes_m().get(history.len()) {
                history.push(IterationRecord {
                    iteration: history.len(),
                    order: std::mem::take(&mut order),
                    rounds: std::mem::take(&mut rounds),
                    strategies: strategies
                        .iter_mut()
                        .map(|s| s.take().expect("every agent best-responds once per iteration"))
                        .collect(),
                    trajectories: machine.profile().trajectories.clone(),
                    max_change_m,
                });
            }
        }
        let out = machine.finish(IbrStop::Aborted);
        IbrOutcome {
            iterations: out.iterations as usize,
            rounds: out.rounds as usize,
            profile: out.profile,
            stop: out.stop,
            history,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GameParams, Scenario};

    fn head_on(order: IbrOrder) -> crate::EpisodeResult {
        let params =
            GameParams { steps: 50, ibr: IbrParams { order, ..IbrParams::default() }, ..GameParams::default() };
        let game = Game::new(Scenario::swap(2, 4.0, 0.3, 0.1, 4000), params).expect("valid");
        game.run_episode(3, |_| {})
    }

    #[test]
    fn two_agent_head_on_swap_avoids_collision() {
        for order in [IbrOrder::GaussSeidel, IbrOrder::Jacobi] {
            let r = head_on(order);
            assert_eq!(r.metrics.collisions, 0, "{order:?}");
            assert!(r.metrics.min_separation_m > 0.25, "{order:?}: {}", r.metrics.min_separation_m);
            for a in &r.metrics.agents {
                assert!(a.reached_goal, "{order:?}: {a:?}");
            }
        }
    }

    #[test]
    fn episodes_are_deterministic_across_thread_counts() {
        let params = GameParams { steps: 5, ..GameParams::default() };
        let game = Game::new(Scenario::swap(4, 6.0, 0.3, 0.1, 5000), params).expect("valid");
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
        let a = one.install(|| game.run_episode(9, |_| {}));
        let b = two.install(|| game.run_episode(9, |_| {}));
        assert_eq!(a, b);
    }

    #[test]
    fn wavefront_equals_gauss_seidel_in_fewer_rounds() {
        // 6 agents on a circle of 8 m: neighbours 4 m apart interact (reach 2 + 2 m plus the
        // 1 m radius), the others do not; the result is Gauss-Seidel's to the bit.
        let play = |order: IbrOrder| {
            let mut params = GameParams { steps: 6, ..GameParams::default() };
            params.ibr = IbrParams { order, iterations: 4, convergence_tol_m: 0.0, ..IbrParams::default() };
            let game = Game::new(Scenario::swap(6, 8.0, 0.3, 0.1, 3000), params).expect("valid");
            let (mut rounds, mut iterations) = (0, 0);
            let result = game.run_episode(5, |s| {
                rounds += s.ibr.rounds;
                iterations += s.ibr.iterations;
            });
            (result, rounds, iterations)
        };
        let (gs, gs_rounds, gs_iterations) = play(IbrOrder::GaussSeidel);
        let (wf, wf_rounds, wf_iterations) = play(IbrOrder::Wavefront);
        assert_eq!(wf_iterations, gs_iterations);
        assert_eq!(wf.metrics, gs.metrics);
        assert_eq!(wf.states, gs.states);
        assert_eq!(gs_rounds, 6 * gs_iterations);
        assert!(wf_rounds < gs_rounds * 3 / 4, "{wf_rounds} rounds vs {gs_rounds}");
    }

    #[test]
    fn common_random_numbers_repeat_a_best_response_for_the_same_input() {
        let game = Game::new(Scenario::swap(2, 4.0, 0.3, 0.1, 2000), GameParams::default()).expect("valid");
        let p = IbrParams::default();
        assert_eq!(p.streams, IbrStreams::Common);
        let per = IbrParams { streams: IbrStreams::PerIteration, ..p };
        assert_eq!(p.stream_key(3, 1, 9, 0), per.stream_key(3, 1, 9, 0));
        assert_ne!(per.stream_key(3, 1, 9, 0), per.stream_key(3, 1, 9, 1));
        let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
        let profile = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
        let br = |k| game.best_response(0, starts[0], &profile, k);
        assert_eq!(br(p.stream_key(3, 0, 9, 0)), br(p.stream_key(3, 0, 9, 5)));
        assert_ne!(br(per.stream_key(3, 0, 9, 0)), br(per.stream_key(3, 0, 9, 5)));
    }

    #[test]
    fn damping_mixes_old_and_new_plans() {
        let old = vec![Vector3::new(1.0, 0.0, 0.0); 3];
        let new = vec![Vector3::new(0.0, 1.0, 0.0); 3];
        let d = crate::profile::damp(&old, &new, 0.5);
        assert!((d[0] - Vector3::new(0.5, 0.5, 0.0)).norm() < 1e-12);
    }
}
