//! One agent's best-response engine: the game, its random streams and its threads.

use std::time::{Duration, Instant};

use brswarm_config::RunConfig;
use std::sync::Mutex;

use brswarm_game::{Assumed, Beliefs, Game, OthersPrediction, OthersTracker, Profile};
use brswarm_msgs::{IbrRound, IbrStrategy};
use nalgebra::Vector3;
use rayon::{ThreadPool, ThreadPoolBuilder};

use brswarm_service::affinity::{self, AffinityError};
use brswarm_wire::{profile_wire, strategy_wire};

use crate::{PlannerError, RoundError};

/// How a planner runs: threads, cores, test hooks.
///
/// # Example
/// ```
/// let o = brswarm_planner::PlannerOptions::default();
/// assert_eq!(o.threads, 1);
/// assert!(o.cores.is_empty());
/// assert!(!o.join_pool);
/// assert_eq!(o.inject_delay, std::time::Duration::ZERO);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlannerOptions {
    /// Best-response threads (rayon pool), ≥ 1. Default 1. Results are bit-identical for
    /// any count.
    pub threads: usize,
    /// Cores to pin to: the calling thread to `cores[0]`, pool thread k to
    /// `cores[k % len]`. Default empty: no pinning.
    pub cores: Vec<usize>,
    /// The calling thread becomes pool thread 0 (rayon's `use_current_thread`), so a best
    /// response starts on it without a hand-over and only the other threads wake up. For
    /// the planner process's main thread; a thread can join one pool only. Default false.
    pub join_pool: bool,
    /// **Test hook**: sleep this long after computing a best response and before
    /// publishing it, to make the planner miss deadlines on purpose. Default zero.
    pub inject_delay: Duration,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        Self { threads: 1, cores: Vec::new(), join_pool: false, inject_delay: Duration::ZERO }
    }
}

/// Agent `agent`'s planner: answers IBR rounds with its bounded-rational best response.
///
/// Stateless between rounds: the answer to a round depends only on the round and on the
/// stream key (run seed, agent, cycle, iteration — iteration 0 for every iteration under
/// `game.ibr_streams = "common"`, see `IbrParams::stream_key`), so any recorded round can be
/// recomputed bit-identically (and equals `Game::best_response` offline).
///
/// # Example
/// ```
/// use brswarm_config::RunConfig;
/// use brswarm_game::Profile;
/// use brswarm_msgs::IbrRound;
/// use brswarm_planner::{Planner, PlannerOptions};
/// use brswarm_wire::profile_wire;
/// let config = RunConfig::from_toml_str_with_sets("", "inline", &["scenario.agents=2".into(), "game.samples=2000".into()]).unwrap();
/// let planner = Planner::new(&config, 1, PlannerOptions::default()).unwrap();
/// let game = config.game().unwrap();
/// let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
/// let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
/// let profile = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
/// let mut round = IbrRound { n_agents: 2, horizon: 10, iteration: 4, ..IbrRound::ZERO };
/// round.header.cycle = 3;
/// round.set_respond(1, true);
/// profile_wire::write_positions(&starts, &mut round.position_m);
/// profile_wire::write_profile(&profile, &mut round.trajectories, &mut round.actions);
/// let reply = planner.respond(&round).unwrap();
/// let key = game.params.ibr.stream_key(1, 1, 3, 4);
/// let offline = game.best_response(1, starts[1], &profile, key);
/// assert_eq!(brswarm_wire::strategy_wire::strategy_actions(&reply), offline.actions);
/// assert_eq!((reply.agent, reply.header.cycle, reply.iteration), (1, 3, 4));
/// ```
pub struct Planner {
    game: Game,
    agent: usize,
    seed: u64,
    pool: ThreadPool,
    options: PlannerOptions,
    /// This agent's model of the others' rationality and the last cycle it observed, when
    /// it predicts the others itself (`agent.<i>.others_beta`).
    others: Mutex<Option<(OthersTracker, Option<u64>)>>,
}

impl Planner {
    /// The planner of `agent` in the game of `config`: validates the config, pins the
    /// calling thread to `options.cores[0]` if cores are given, and starts the pool (its
    /// threads pinned round robin to `options.cores`).
    pub fn new(config: &RunConfig, agent: usize, options: PlannerOptions) -> Result<Self, PlannerError> {
        Self::from_game(config.game()?, config.seed(), agent, options)
    }

    /// As [`Planner::new`], from a game and run seed.
    pub fn from_game(game: Game, seed: u64, agent: usize, options: PlannerOptions) -> Result<Self, PlannerError> {
        let agents = game.scenario.len();
        if agent >= agents {
            return Err(PlannerError::AgentOutOfRange { agent, agents });
        }
        if options.threads == 0 {
            return Err(PlannerError::NoThreads);
        }
        if !options.cores.is_empty() {
            let allowed = affinity::allowed_cores()?;
            if let Some(&core) = options.cores.iter().find(|c| !allowed.contains(c)) {
                return Err(AffinityError::CoreUnavailable { core, allowed }.into());
            }
            affinity::pin_current_thread(options.cores[0])?;
        }
        let mut builder = ThreadPoolBuilder::new()
            .num_threads(options.threads)
            .thread_name(move |k| format!("planner-{agent}-br-{k}"));
        if options.join_pool {
            builder = builder.use_current_thread();
        }
        let pool = builder.build()?;
        if !options.cores.is_empty() {
            let cores = options.cores.clone();
            for result in pool.broadcast(|ctx| affinity::pin_current_thread(cores[ctx.index() % cores.len()])) {
                result?;
            }
        }
        let others = Mutex::new(OthersTracker::new(&game, agent).map(|t| (t, None)));
        Ok(Self { game, agent, seed, pool, options, others })
    }

    /// The agent this planner serves.
    pub fn agent(&self) -> usize {
        self.agent
    }

    /// The game (every agent's β and samples, the reward, the prior).
    pub fn game(&self) -> &Game {
        &self.game
    }

    /// The options it runs with.
    pub fn options(&self) -> &PlannerOptions {
        &self.options
    }

    /// This agent's rationality level β_i from the config (an agent with an information budget
    /// plays the β each best response finds: its replies carry it).
    pub fn beta(&self) -> f64 {
        self.game.scenario.agents[self.agent].beta
    }

    /// This agent's information budget K_i (bits), if it plays one instead of its β.
    pub fn kl_bits(&self) -> Option<f64> {
        self.game.scenario.agents[self.agent].kl_bits
    }

    /// This agent's samples per best response N_i.
    pub fn samples(&self) -> usize {
        self.game.scenario.agents[self.agent].samples
    }

    /// Checks that `round` asks this agent and fits the game.
    pub fn check(&self, round: &IbrRound) -> Result<(), RoundError> {
        let (cycle, iteration) = (round.header.cycle, round.iteration);
        if !round.should_respond(self.agent) {
            return Err(RoundError::NotAsked { cycle, iteration, agent: self.agent, mask: round.respond_mask });
        }
        let expected = self.game.scenario.len();
        if round.n_agents as usize != expected {
            return Err(RoundError::AgentCount { cycle, iteration, got: round.n_agents, expected });
        }
        let h = self.game.params.horizon;
        if round.horizon as usize != h {
            return Err(RoundError::Horizon { cycle, iteration, got: round.horizon, expected: h });
        }
        let finite = |p: &[f64; 3]| p.iter().all(|x| x.is_finite());
        if !finite(&round.position_m[self.agent]) {
            return Err(RoundError::NotFinite { cycle, iteration, of: self.agent, what: "position" });
        }
        for j in (0..expected).filter(|&j| j != self.agent) {
            if !round.trajectories[j].points[..h].iter().all(finite) {
                return Err(RoundError::NotFinite { cycle, iteration, of: j, what: "trajectory" });
            }
        }
        let bodies = (round.n_uncontrolled as usize).min(brswarm_msgs::MAX_UNCONTROLLED);
        for b in (0..bodies).filter(|&b| round.uncontrolled_predicted[b]) {
            if !round.uncontrolled[b].points[..h].iter().all(finite) {
                return Err(RoundError::NotFinite { cycle, iteration, of: b, what: "uncontrolled body's trajectory" });
            }
        }
        Ok(())
    }

    /// The best response to `round` against the others' trajectories in it, from this
    /// agent's snapshot position, with stream key (seed, agent, cycle, iteration). The
    /// reply's header carries the round's run and cycle; re-stamp it before publishing.
    /// `compute_us` is the wall time of the computation (without the injected delay).
    ///
    /// An agent that predicts the others itself (`agent.<i>.others_beta = "known"` or
    /// `"estimated"`) first observes, once per cycle, the others' plans in the first round
    /// it answers of that cycle (updating its β estimates), then predicts each other at the
    /// β it assumes; the reply's `others_beta` carries those β, so
    /// [`respond_assuming`](Self::respond_assuming) recomputes it.
    pub fn respond(&self, round: &IbrRound) -> Result<IbrStrategy, RoundError> {
        self.check(round)?;
        let start = Instant::now();
        let (positions, profile) = profile_wire::round_profile(round);
        let assumed = {
            let mut others = self.others.lock().unwrap_or_else(|e| e.into_inner());
            others.as_mut().map(|(tracker, last)| {
                let cycle = round.header.cycle;
                if last.is_none_or(|c| c < cycle) {
                    self.pool.install(|| tracker.observe(&self.game, self.seed, cycle, &positions, &profile));
                    *last = Some(cycle);
                }
                tracker.assumed(&self.game)
            })
        };
        self.answer(round, &positions, &profile, assumed.as_deref(), start)
    }

    /// The best response to `round` as [`respond`](Self::respond) gives it, with the others
    /// predicted at `assumed` (per agent id; `None`: their plans as announced) instead of
    /// what this planner's own estimates are now; for re-simulating a recorded reply.
    pub fn respond_assuming(&self, round: &IbrRound, assumed: Option<&[Assumed]>) -> Result<IbrStrategy, RoundError> {
        self.check(round)?;
        let start = Instant::now();
        let (positions, profile) = profile_wire::round_profile(round);
        self.answer(round, &positions, &profile, assumed, start)
    }

    /// The rationality a recorded reply `reply` of this agent predicted the others at: its
    /// `others_beta`, an information budget (NaN) taken from the config; `None` when this
    /// agent takes the others' plans as announced.
    pub fn assumed_in(&self, reply: &IbrStrategy) -> Option<Vec<Assumed>> {
        let tracker = self.others.lock().unwrap_or_else(|e| e.into_inner());
        let (tracker, _) = tracker.as_ref()?;
        let config = tracker.assumed(&self.game);
        Some(
            config
                .iter()
                .enumerate()
                .map(|(j, a)| match (a, reply.others_beta.get(j)) {
                    (_, Some(b)) if j != self.agent && b.is_finite() => Assumed::Beta(*b),
                    _ => *a,
                })
                .collect(),
        )
    }

    fn answer(
        &self,
        round: &IbrRound,
        positions: &[Vector3<f64>],
        profile: &Profile,
        assumed: Option<&[Assumed]>,
        start: Instant,
    ) -> Result<IbrStrategy, RoundError> {
        let key = self.game.params.ibr.stream_key(self.seed, self.agent, round.header.cycle, round.iteration);
        let bodies = profile_wire::round_uncontrolled(round);
        let uncontrolled: Vec<&[Vector3<f64>]> = bodies.iter().map(Vec::as_slice).collect();
        let beliefs = Beliefs {
            others: assumed.map(|assumed| OthersPrediction { positions, assumed }),
            uncontrolled: &uncontrolled,
        };
        let strategy = self
            .pool
            .install(|| self.game.best_response_believing(self.agent, positions[self.agent], profile, key, &beliefs));
        let compute_us = u32::try_from(start.elapsed().as_micros()).unwrap_or(u32::MAX);
        let mut msg =
            strategy_wire::strategy_message(&strategy, round.header, round.iteration, self.agent as u32, compute_us);
        if let Some(assumed) = assumed {
            for (j, (slot, a)) in msg.others_beta.iter_mut().zip(assumed).enumerate() {
                *slot = match a {
                    _ if j == self.agent => 0.0,
                    Assumed::Beta(b) => *b,
                    Assumed::Bits(_) => f64::NAN,
                };
            }
        }
        Ok(msg)
    }
}

impl core::fmt::Debug for Planner {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Planner")
            .field("agent", &self.agent)
            .field("seed", &self.seed)
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use brswarm_game::Profile;

    fn config(agents: usize) -> RunConfig {
        RunConfig::from_toml_str_with_sets(
            "",
            "test",
            &[format!("scenario.agents={agents}"), "game.samples=3000".into(), "agent.1.beta=0.02".into()],
        )
        .expect("valid config")
    }

    fn round(game: &Game, agent: usize) -> IbrRound {
        let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
        let profile = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
        let mut r = IbrRound { n_agents: starts.len() as u32, horizon: 10, iteration: 2, ..IbrRound::ZERO };
        r.header.cycle = 5;
        r.set_respond(agent, true);
        profile_wire::write_positions(&starts, &mut r.position_m);
        profile_wire::write_profile(&profile, &mut r.trajectories, &mut r.actions);
        r
    }

    #[test]
    fn per_agent_beta_and_samples_are_used() {
        let c = config(3);
        let p = Planner::new(&c, 1, PlannerOptions::default()).expect("planner");
        assert_eq!((p.beta(), p.samples()), (0.02, 3000));
        let reply = p.respond(&round(p.game(), 1)).expect("answer");
        assert_eq!(reply.beta, 0.02);
        assert_eq!(reply.samples, 3000);
        assert!(reply.ess >= 1.0 && reply.ess <= 3000.0);
        assert_eq!(reply.horizon, 10);
    }

    #[test]
    fn replies_do_not_depend_on_threads() {
        let c = config(3);
        let one = Planner::new(&c, 2, PlannerOptions::default()).expect("planner");
        let two = Planner::new(&c, 2, PlannerOptions { threads: 2, ..PlannerOptions::default() }).expect("planner");
        let r = round(one.game(), 2);
        let (a, b) = (one.respond(&r).expect("a"), two.respond(&r).expect("b"));
        assert_eq!(a.actions, b.actions);
        assert_eq!(a.trajectory, b.trajectory);
        assert_eq!((a.ess, a.kl_bits, a.log_z), (b.ess, b.kl_bits, b.log_z));
    }

    #[test]
    fn bad_rounds_are_refused_with_reasons() {
        let c = config(3);
        let p = Planner::new(&c, 0, PlannerOptions::default()).expect("planner");
        let good = round(p.game(), 0);
        assert!(matches!(p.respond(&round(p.game(), 1)), Err(RoundError::NotAsked { agent: 0, .. })));
        let mut r = good;
        r.n_agents = 4;
        assert!(matches!(p.respond(&r), Err(RoundError::AgentCount { got: 4, expected: 3, .. })));
        let mut r = good;
        r.horizon = 12;
        assert!(matches!(p.respond(&r), Err(RoundError::Horizon { got: 12, expected: 10, .. })));
        let mut r = good;
        r.position_m[0][1] = f64::NAN;
        assert!(matches!(p.respond(&r), Err(RoundError::NotFinite { of: 0, what: "position", .. })));
        let mut r = good;
        r.trajectories[2].points[9][2] = f64::INFINITY;
        let e = p.respond(&r).unwrap_err();
        assert_eq!(e.to_string(), "round (cycle 5, iteration 2): agent 2's trajectory is not finite");
        // the other agents' trajectories beyond the horizon, and its own, are not used
        let mut r = good;
        r.trajectories[2].points[10][2] = f64::NAN;
        r.trajectories[0].points[0][0] = f64::NAN;
        assert!(p.respond(&r).is_ok());
    }

    #[test]
    fn bad_options_are_refused() {
        let c = config(2);
        assert!(matches!(
            Planner::new(&c, 2, PlannerOptions::default()),
            Err(PlannerError::AgentOutOfRange { agent: 2, agents: 2 })
        ));
        let none = PlannerOptions { threads: 0, ..PlannerOptions::default() };
        assert!(matches!(Planner::new(&c, 0, none), Err(PlannerError::NoThreads)));
        let far = PlannerOptions { cores: vec![4096], ..PlannerOptions::default() };
        assert!(matches!(
            Planner::new(&c, 0, far),
            Err(PlannerError::Affinity(AffinityError::CoreUnavailable { core: 4096, .. }))
        ));
    }
}
