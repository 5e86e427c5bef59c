//! One agent's running model of the other agents' rationality, cycle after cycle.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::beta_estimate::{BetaPosterior, plan_log_likelihood};
use crate::others_beta::{Assumed, OthersBeta, prediction_key};
use crate::{BestResponseInput, Game, Profile, StreamKey};

/// IBR iteration slot of the streams an observer scores the others' plans with (distinct
/// from every iteration a best response or a prediction uses).
pub const OBSERVATION_ITERATION: u32 = 0xFE;

/// What agent `observer` takes the others' rationality to be: their true β (or budget)
/// when it knows them, a [`BetaPosterior`] per other agent, updated from the plans it
/// sees, when it estimates them ([`OthersBeta`]).
///
/// # Example
/// ```
/// use brswarm_game::others_tracker::OthersTracker;
/// use brswarm_game::{Game, GameParams, OthersBeta, Profile, Scenario};
/// let mut scenario = Scenario::swap(3, 4.0, 0.3, 0.05, 2000);
/// scenario.agents[0].others_beta = OthersBeta::Estimated;
/// let game = Game::new(scenario, GameParams::default()).unwrap();
/// let mut t = OthersTracker::new(&game, 0).expect("agent 0 predicts the others");
/// // before any observation: the middle of the grid (1e-3 to 1, uniform in ln β)
/// assert!((t.estimates(&game)[1] - 10f64.powf(-1.5)).abs() < 1e-9);
/// let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
/// let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
/// let plans = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
/// t.observe(&game, 7, 0, &starts, &plans);
/// assert_eq!(t.observations(), 1);
/// assert!(OthersTracker::new(&Game::new(Scenario::swap(2, 4.0, 0.3, 0.05, 10), GameParams::default()).unwrap(), 0).is_none());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OthersTracker {
    observer: usize,
    mode: OthersBeta,
    /// Per agent id (the observer's own entry unused), for [`OthersBeta::Estimated`].
    posteriors: Vec<BetaPosterior>,
    observations: usize,
}

impl OthersTracker {
    /// The tracker of agent `observer`, or `None` when it takes the others' plans as
    /// announced (nothing to track) or is not an agent of `game`.
    pub fn new(game: &Game, observer: usize) -> Option<Self> {
        let mode = game.scenario.agents.get(observer)?.others_beta;
        if mode == OthersBeta::Announced {
            return None;
        }
        let grid = &game.params.others.grid;
        let posteriors = if mode == OthersBeta::Estimated {
            vec![BetaPosterior::new(grid); game.scenario.len()]
        } else {
            Vec::new()
        };
        Some(Self { observer, mode, posteriors, observations: 0 })
    }

    /// The observer.
    pub fn observer(&self) -> usize {
        self.observer
    }

    /// How it models the others.
    pub fn mode(&self) -> OthersBeta {
        self.mode
    }

    /// Cycles observed.
    pub fn observations(&self) -> usize {
        self.observations
    }

    /// The rationality the observer predicts each agent at (its own entry is its own).
    pub fn assumed(&self, game: &Game) -> Vec<Assumed> {
        let est = self.estimates(game);
        game.scenario
            .agents
            .iter()
            .enumerate()
            .map(|(j, a)| match (self.mode, a.kl_bits) {
                (OthersBeta::Estimated, _) if j != self.observer => Assumed::Beta(est[j]),
                (_, Some(k)) => Assumed::Bits(k),
                (_, None) => Assumed::Beta(a.beta),
            })
            .collect()
    }

    /// Per agent id, the β the observer takes it to play (1/utility units): the posterior
    /// estimate when estimating, the true β otherwise (an agent on a budget: its β of
    /// `scenario`, unused), and the observer's own β in its own entry.
    pub fn estimates(&self, game: &Game) -> Vec<f64> {
        let grid = &game.params.others.grid;
        game.scenario
            .agents
            .iter()
            .enumerate()
            .map(|(j, a)| match self.posteriors.get(j) {
                Some(p) if j != self.observer => p.estimate(grid),
                _ => a.beta,
            })
            .collect()
    }

    /// The posterior over agent `j`'s β, when estimating.
    pub fn posterior(&self, j: usize) -> Option<&BetaPosterior> {
        if j == self.observer { None } else { self.posteriors.get(j) }
    }

    /// One cycle's observation: every other agent `j` committed `plans.actions[j]` from
    /// `positions[j]` against the others of `plans` (its announced plan; m/s, m). The
    /// observer scores it under every β of the grid from samples of its own (cycle
    /// `cycle`, run seed `seed`) and updates its posterior. An agent within the goal
    /// tolerance of its goal is not observed (it holds still at any β). Does nothing
    /// unless estimating.
    pub fn observe(&mut self, game: &Game, seed: u64, cycle: u64, positions: &[Vector3<f64>], plans: &Profile) {
        if self.mode != OthersBeta::Estimated {
            return;
        }
        let p = &game.params.others;
        let n = game.scenario.len().min(plans.len()).min(positions.len());
        let observer = self.observer;
        let lls: Vec<Option<Vec<f64>>> = (0..n)
            .into_par_iter()
            .map(|j| {
                if j == observer || plans.actions[j].is_empty() {
                    return None;
                }
                // an agent that has arrived holds still whatever its β: its plan would only
                // add each side's Monte-Carlo noise (docs/science.md, "Estimating the others' β")
                if (positions[j] - game.scenario.agents[j].goal).norm() <= game.params.goal_tolerance_m {
                    return None;
                }
                let others = plans.others(j);
                let key = prediction_key(
                    StreamKey { seed, agent: j as u32, cycle, iteration: OBSERVATION_ITERATION },
                    observer,
                    j,
                );
                let input = BestResponseInput {
                    start: positions[j],
                    goal: game.scenario.agents[j].goal,
                    beta: 0.0,
                    kl_bits: None,
                    samples: p.samples.max(1),
                    others: &others,
                    key,
                    previous: &plans.actions[j],
                };
                let drawn = Some(game.scenario.agents[j].samples);
                Some(plan_log_likelihood(game.sampler(), &input, &plans.actions[j], drawn, p.sigma_mps, &p.grid))
            })
            .collect();
        for (j, ll) in lls.into_iter().enumerate() {
            if let Some(ll) = ll {
                self.posteriors[j].update(&ll);
            }
        }
        self.observations += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GameParams, Scenario};

    #[test]
    fn known_assumes_the_true_rationality_and_never_learns() {
        let mut s = Scenario::swap(3, 4.0, 0.3, 0.05, 1000);
        s.agents[0].others_beta = OthersBeta::Known;
        s.agents[1].beta = 0.13;
        s.agents[2].kl_bits = Some(3.0);
        let g = Game::new(s, GameParams::default()).expect("valid");
        let mut t = OthersTracker::new(&g, 0).expect("tracks");
        assert_eq!(t.assumed(&g), vec![Assumed::Beta(0.05), Assumed::Beta(0.13), Assumed::Bits(3.0)]);
        let starts: Vec<_> = g.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = g.scenario.agents.iter().map(|a| a.goal).collect();
        t.observe(&g, 1, 0, &starts, &Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0));
        assert_eq!(t.observations(), 0);
        assert!(t.posterior(1).is_none());
    }

    #[test]
    fn an_estimating_agent_learns_who_is_decisive() {
        // agent 1 plays β 0.2 and agent 2 β 0.005: after a few cycles of their plans the
        // observer ranks them right and assumes its estimates
        let mut s = Scenario::swap(3, 4.0, 0.3, 0.05, 4096);
        s.agents[0].others_beta = OthersBeta::Estimated;
        s.agents[1].beta = 0.2;
        s.agents[2].beta = 0.005;
        let g = Game::new(s, GameParams::default()).expect("valid");
        let mut t = OthersTracker::new(&g, 0).expect("tracks");
        let starts: Vec<_> = g.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = g.scenario.agents.iter().map(|a| a.goal).collect();
        let mut plans = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
        for cycle in 0..5 {
            for (j, &start) in starts.iter().enumerate().skip(1) {
                let key = StreamKey { seed: 5, agent: j as u32, cycle, iteration: 0 };
                let br = g.best_response(j, start, &plans, key);
                plans.set(j, start, br.actions, 0.2);
            }
            t.observe(&g, 5, cycle, &starts, &plans);
        }
        let e = t.estimates(&g);
        assert!(e[1] > 0.03, "{e:?}");
        assert!(e[2] < 0.01, "{e:?}");
        assert_eq!(t.assumed(&g)[1], Assumed::Beta(e[1]));
        assert_eq!(t.assumed(&g)[0], Assumed::Beta(0.05));
    }
}
