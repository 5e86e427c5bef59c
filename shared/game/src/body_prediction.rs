//! Predicting one uncontrolled body over the horizon, and inferring what drives it.
//!
//! A [`BodyPredictor`] follows one body cycle by cycle. Each cycle it is shown the body's
//! position and the velocity it was seen to move at over the last step
//! ([`BodyObservation`]), and the agents' current plans. Under
//! [`UncontrolledModel::ConstantVelocity`] the prediction is position + v·dt·(k + 1). Under
//! [`UncontrolledModel::BoundedRational`] the body is taken for a bounded-rational agent
//! with an unknown goal among its candidates and an unknown β: the motion is a one-step
//! observation of its first action, scored for every candidate goal g against every β of
//! the grid by [`plan_log_likelihood`] (one sample set per goal, re-tilted over the grid,
//! the start the body's position and the others the agents' plans), and the products
//! accumulate in a joint posterior over (goal × β), uniform before any observation. The
//! prediction is the body's best response toward the **most probable goal** (the marginal
//! over β) at the posterior-mean β of that goal — one plan, not a mixture: a mixture of
//! plans towards goals on opposite sides would predict the body in between, where it will
//! not be. Before its first observation (no velocity yet) a bounded-rational body is
//! predicted at constant velocity.
//!
//! Every draw comes from a stream keyed by (run seed, body, cycle), apart from the agents'
//! own streams, so predictions are deterministic by seed for any thread count.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::beta_estimate::{BetaGrid, plan_log_likelihood};
use crate::{BestResponseInput, Game, StreamKey, UncontrolledModel, UncontrolledSpec};

/// Mixed into the run seed of the streams that predict uncontrolled bodies.
pub const BODY_SALT: u64 = 0xB0D1_E5A1_7ED0_0002;

/// The stream agent id of body `body`'s draws (above every agent id and
/// [`crate::stream::ORDER_STREAM_AGENT`]).
pub const BODY_STREAM_AGENT: u32 = 0x100;

/// What is seen of a body at the start of a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BodyObservation {
    /// Its position (m).
    pub position: Vector3<f64>,
    /// The velocity it moved at over the last step (m/s), `None` before a second pose.
    pub velocity: Option<Vector3<f64>>,
}

/// The stream of body `body`'s draws in cycle `cycle` under run seed `seed`: `iteration`
/// 0 for the likelihoods, 1 for the prediction.
pub fn body_key(seed: u64, body: usize, cycle: u64, iteration: u32) -> StreamKey {
    StreamKey { seed: seed ^ BODY_SALT, agent: BODY_STREAM_AGENT + body as u32, cycle, iteration }
}

/// The constant-velocity prediction: `position + velocity·dt·(k + 1)` for k in 0..H (m).
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// let p = brswarm_game::body_prediction::constant_velocity(Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0), 0.2, 3);
/// assert!((p[2].x - 0.6).abs() < 1e-12);
/// ```
pub fn constant_velocity(
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    dt_s: f64,
    horizon: usize,
) -> Vec<Vector3<f64>> {
    (0..horizon).map(|k| position + velocity * (dt_s * (k + 1) as f64)).collect()
}

/// One body's predictor: its model and, for a bounded-rational body, the joint posterior
/// over (candidate goal × β).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyPredictor {
    /// The body's index among the scenario's uncontrolled bodies.
    pub body: usize,
    /// How it is predicted.
    pub model: UncontrolledModel,
    /// Its candidate goals (m).
    pub goals: Vec<Vector3<f64>>,
    /// The β grid of the posterior.
    pub grid: BetaGrid,
    /// `log_post[g][b]`: unnormalised log-posterior of goal g and β `grid[b]`.
    log_post: Vec<Vec<f64>>,
    /// Observations taken.
    observations: usize,
}

impl BodyPredictor {
    /// The predictor of body `body` described by `spec`, with a uniform posterior on `grid`.
    pub fn new(body: usize, spec: &UncontrolledSpec, grid: &BetaGrid) -> Self {
        let goals = spec.candidate_goals_m.clone();
        let log_post = vec![vec![0.0; grid.betas().len()]; goals.len()];
        Self { body, model: spec.model, goals, grid: grid.clone(), log_post, observations: 0 }
    }

    /// Observations taken into the posterior.
    pub fn observations(&self) -> usize {
        self.observations
    }

    /// The posterior probability of each candidate goal (marginal over β; uniform before
    /// any observation, empty without candidates).
    pub fn goal_probabilities(&self) -> Vec<f64> {
        let top = self.log_post.iter().flatten().copied().fold(f64::NEG_INFINITY, f64::max);
        if !top.is_finite() {
            return vec![1.0 / self.goals.len().max(1) as f64; self.goals.len()];
        }
        let mass: Vec<f64> = self.log_post.iter().map(|row| row.iter().map(|l| (l - top).exp()).sum()).collect();
        let total: f64 = mass.iter().sum();
        mass.iter().map(|m| m / total).collect()
    }

    /// The most probable goal's index (the first of equals), `None` without candidates.
    pub fn most_probable_goal(&self) -> Option<usize> {
        let p = self.goal_probabilities();
        (0..p.len()).reduce(|best, g| if p[g] > p[best] { g } else { best })
    }

    /// The posterior-mean β given goal `goal` (exp of the mean of ln β; 1/utility units).
    pub fn beta_estimate(&self, goal: usize) -> f64 {
        let Some(row) = self.log_post.get(goal) else { return self.grid.betas().first().copied().unwrap_or(0.0) };
        let top = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = row.iter().map(|l| (l - top).exp()).collect();
        let total: f64 = w.iter().sum();
        if !(total.is_finite() && total > 0.0) {
            return self.grid.betas().iter().map(|b| b.ln()).sum::<f64>().exp();
        }
        (w.iter().zip(self.grid.betas()).map(|(w, b)| w * b.ln()).sum::<f64>() / total).exp()
    }

    /// Takes one observation into the posterior (bounded-rational bodies with a velocity
    /// only): for every candidate goal, the log-likelihood of the seen velocity as the
    /// first action of a best response from the body's position against `others` (the
    /// agents' plans, m, position after step k at index k), for every β of the grid.
    pub fn observe(&mut self, game: &Game, seen: &BodyObservation, others: &[&[Vector3<f64>]], key: StreamKey) {
        let (UncontrolledModel::BoundedRational, Some(v)) = (self.model, seen.velocity) else { return };
        if self.goals.is_empty() {
            return;
        }
        let est = &game.params.others;
        for (g, goal) in self.goals.iter().enumerate() {
            let input = BestResponseInput {
                start: seen.position,
                goal: *goal,
                beta: 0.0,
                kl_bits: None,
                samples: est.samples.max(1),
                others,
                key,
                previous: &[],
            };
            let ll = plan_log_likelihood(game.sampler(), &input, &[v], None, est.sigma_mps, &self.grid);
            for (p, l) in self.log_post[g].iter_mut().zip(ll) {
                *p += if l.is_finite() { l } else { f64::NEG_INFINITY };
            }
        }
        let top = self.log_post.iter().flatten().copied().fold(f64::NEG_INFINITY, f64::max);
        if top.is_finite() {
            self.log_post.iter_mut().flatten().for_each(|p| *p -= top);
        } else {
            // every hypothesis ruled out (a non-finite likelihood): start again, uniform
            self.log_post.iter_mut().flatten().for_each(|p| *p = 0.0);
        }
        self.observations += 1;
    }

    /// The predicted trajectory over the horizon (m, position after step k at index k), or
    /// `None` for an ignored body. A bounded-rational body with an observation and a
    /// candidate goal is its best response toward the most probable goal at that goal's
    /// β estimate against `others`; otherwise constant velocity (standing still without a
    /// velocity).
    pub fn predict(
        &self,
        game: &Game,
        seen: &BodyObservation,
        others: &[&[Vector3<f64>]],
        key: StreamKey,
    ) -> Option<Vec<Vector3<f64>>> {
        let p = &game.params;
        let cv = || constant_velocity(seen.position, seen.velocity.unwrap_or_else(Vector3::zeros), p.dt_s, p.horizon);
        match self.model {
            UncontrolledModel::Ignored => None,
            UncontrolledModel::ConstantVelocity => Some(cv()),
            UncontrolledModel::BoundedRational => {
                let Some(g) = self.most_probable_goal().filter(|_| self.observations > 0) else { return Some(cv()) };
                let s = game.sampler().best_response(&BestResponseInput {
                    start: seen.position,
                    goal: self.goals[g],
                    beta: self.beta_estimate(g),
                    kl_bits: None,
                    samples: p.others.samples.max(1),
                    others,
                    key,
                    previous: &[],
                });
                Some(s.trajectory)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{GameParams, Profile, Scenario, ScriptedPath};

    fn walker(model: UncontrolledModel) -> UncontrolledSpec {
        UncontrolledSpec {
            name: "person".into(),
            model,
            candidate_goals_m: vec![
                Vector3::new(0.0, 3.0, 0.3),
                Vector3::new(0.0, -3.0, 0.3),
                Vector3::new(3.0, 0.0, 0.3),
            ],
            path: Some(ScriptedPath {
                waypoints_m: vec![Vector3::new(0.0, 3.0, 0.3), Vector3::new(0.0, -3.0, 0.3)],
                speed_mps: 0.6,
                start_s: 0.0,
            }),
        }
    }

    #[test]
    fn the_posterior_finds_the_goal_a_walker_heads_for() {
        // a body walking from (0, 3) to (0, −3), far from two agents: after a few cycles the
        // goal it walks to is the most probable, and the prediction heads there
        let game = Game::new(Scenario::swap(2, 8.0, 0.3, 0.1, 2000), GameParams::default()).expect("valid");
        let spec = walker(UncontrolledModel::BoundedRational);
        let mut pred = BodyPredictor::new(0, &spec, &game.params.others.grid);
        let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
        let profile = Profile::straight_to_goals(&starts, &starts, 10, 0.2, 1.0);
        let others = profile.others(usize::MAX);
        let path = spec.path.as_ref().expect("scripted");
        for cycle in 1..6u64 {
            let t = cycle as f64 * 0.2;
            let seen = BodyObservation {
                position: path.position_at(t),
                velocity: Some((path.position_at(t) - path.position_at(t - 0.2)) / 0.2),
            };
            pred.observe(&game, &seen, &others, body_key(4, 0, cycle, 0));
        }
        assert_eq!(pred.observations(), 5);
        let probs = pred.goal_probabilities();
        assert_eq!(pred.most_probable_goal(), Some(1), "{probs:?}");
        assert!(probs[1] > 0.9, "{probs:?}");
        let seen = BodyObservation { position: path.position_at(1.0), velocity: Some(Vector3::new(0.0, -0.6, 0.0)) };
        let traj = pred.predict(&game, &seen, &others, body_key(4, 0, 6, 1)).expect("predicted");
        assert_eq!(traj.len(), 10);
        assert!(traj[9].y < seen.position.y - 0.5, "{traj:?}");
        // deterministic by seed
        assert_eq!(pred.predict(&game, &seen, &others, body_key(4, 0, 6, 1)), Some(traj));
    }

    #[test]
    fn constant_velocity_and_ignored_bodies() {
        let game = Game::new(Scenario::swap(2, 8.0, 0.3, 0.1, 500), GameParams::default()).expect("valid");
        let seen =
            BodyObservation { position: Vector3::new(1.0, 0.0, 0.3), velocity: Some(Vector3::new(0.0, 0.5, 0.0)) };
        let cv = BodyPredictor::new(0, &walker(UncontrolledModel::ConstantVelocity), &game.params.others.grid);
        let t = cv.predict(&game, &seen, &[], body_key(1, 0, 0, 1)).expect("predicted");
        assert!((t[9] - Vector3::new(1.0, 1.0, 0.3)).norm() < 1e-12);
        let ignored = BodyPredictor::new(0, &walker(UncontrolledModel::Ignored), &game.params.others.grid);
        assert_eq!(ignored.predict(&game, &seen, &[], body_key(1, 0, 0, 1)), None);
        // a bounded-rational body before any observation: constant velocity
        let br = BodyPredictor::new(0, &walker(UncontrolledModel::BoundedRational), &game.params.others.grid);
        assert_eq!(br.predict(&game, &seen, &[], body_key(1, 0, 0, 1)), Some(t));
        assert_eq!(br.goal_probabilities(), vec![1.0 / 3.0; 3]);
    }
}
