//! The receding-horizon episode: IBR every cycle, execute the first action, replan.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::others_beta::OthersPrediction;
use crate::{Beliefs, EpisodeMetrics, Game, IbrOutcome, OthersTracker, Profile, UncontrolledBodies, dynamics};

/// What happened in one executed step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Step (cycle) index from 0.
    pub step: usize,
    /// Positions before the step (m).
    pub positions: Vec<Vector3<f64>>,
    /// The IBR outcome of this cycle.
    pub ibr: IbrOutcome,
    /// The executed actions after limits (m/s).
    pub executed: Vec<Vector3<f64>>,
    /// Positions after the step (m).
    pub next_positions: Vec<Vector3<f64>>,
    /// The uncontrolled bodies' positions before the step (m), in scenario order.
    #[serde(default)]
    pub uncontrolled: Vec<Vector3<f64>>,
    /// Their predicted trajectories the agents kept clear of in this cycle (m; `None`
    /// for an ignored body).
    #[serde(default)]
    pub uncontrolled_predicted: Vec<Option<Vec<Vector3<f64>>>>,
}

/// Summary of a whole episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// `states[t][i]`, t = 0..=T (m).
    pub states: Vec<Vec<Vector3<f64>>>,
    /// IBR iterations per cycle.
    pub ibr_iterations: Vec<usize>,
    /// Whether IBR converged, per cycle.
    pub ibr_converged: Vec<bool>,
    /// The metrics of the executed states.
    pub metrics: EpisodeMetrics,
    /// Executed steps the obstacle shield cut short (see [`crate::shield`]).
    pub shield_interventions: usize,
    /// Per cycle, per agent: the β its last best response played and the KL (bits) it
    /// reached ([`IbrOutcome::rationality`](crate::IbrOutcome::rationality)).
    #[serde(default)]
    pub rationality: Vec<Vec<[f64; 2]>>,
    /// Per cycle, per agent: the β it took every agent to play when it planned that cycle
    /// (its [`OthersTracker`]'s estimates before the cycle's observation; its own entry its
    /// own β), empty for an agent taking the others' plans as announced.
    #[serde(default)]
    pub others_beta: Vec<Vec<Vec<f64>>>,
    /// `uncontrolled_states[t][b]`: uncontrolled body b's scripted position at step t,
    /// t = 0..=T (m); rows are empty without bodies.
    #[serde(default)]
    pub uncontrolled_states: Vec<Vec<Vector3<f64>>>,
}

impl Game {
    /// Plays an episode of `params.steps` cycles with run seed `seed`, calling
    /// `on_step` after every step (for progress bars and recording).
    ///
    /// # Example
    /// ```
    /// use brswarm_game::{Game, GameParams, Scenario};
    /// let mut params = GameParams::default();
    /// params.steps = 3;
    /// let game = Game::new(Scenario::swap(2, 2.0, 0.3, 0.1, 500), params).unwrap();
    /// let r = game.run_episode(1, |_| {});
    /// assert_eq!(r.states.len(), 4);
    /// ```
    pub fn run_episode(&self, seed: u64, on_step: impl FnMut(&StepRecord)) -> EpisodeResult {
        self.run_episode_observed(seed, &mut |_, _| {}, on_step)
    }

    /// As [`run_episode`](Self::run_episode), also calling `on_response(step, event)` for
    /// every best response ([`Game::ibr_observed`]).
    pub fn run_episode_observed(
        &self,
        seed: u64,
        on_response: &mut dyn FnMut(usize, &crate::ResponseEvent<'_>),
        mut on_step: impl FnMut(&StepRecord),
    ) -> EpisodeResult {
        let p = &self.params;
        let starts: Vec<Vector3<f64>> = self.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<Vector3<f64>> = self.scenario.agents.iter().map(|a| a.goal).collect();
        let mut positions = starts.clone();
        let mut states = vec![positions.clone()];
        let mut profile = Profile::straight_to_goals(&starts, &goals, p.horizon, p.dt_s, p.speed_max_mps);
        let mut ibr_iterations = Vec::with_capacity(p.steps);
        let mut ibr_converged = Vec::with_capacity(p.steps);
        let mut shield_interventions = 0;
        let mut rationality = Vec::with_capacity(p.steps);
        let n = self.scenario.len();
        let mut trackers: Vec<Option<OthersTracker>> = (0..n).map(|i| OthersTracker::new(self, i)).collect();
        let mut others_beta = Vec::with_capacity(p.steps);
        let mut bodies = UncontrolledBodies::new(self);
        let body_seen = |step: usize| -> Vec<_> {
            self.scenario.uncontrolled.iter().map(|b| b.observation_at(step as f64 * p.dt_s, p.dt_s)).collect()
        };
        let mut uncontrolled_states = vec![body_seen(0).iter().map(|o| o.position).collect::<Vec<_>>()];
        for step in 0..p.steps {
            let seen = body_seen(step);
            let seen_some: Vec<_> = seen.iter().copied().map(Some).collect();
            let predicted = bodies.cycle(self, step as u64, seed, &seen_some, &profile);
            let believed: Vec<&[Vector3<f64>]> = predicted.iter().flatten().map(Vec::as_slice).collect();
            let assumed: Vec<Option<Vec<crate::Assumed>>> =
                trackers.iter().map(|t| t.as_ref().map(|t| t.assumed(self))).collect();
            others_beta
                .push(trackers.iter().map(|t| t.as_ref().map_or_else(Vec::new, |t| t.estimates(self))).collect());
            let beliefs: Vec<Beliefs<'_>> = assumed
                .iter()
                .map(|a| Beliefs {
                    others: a.as_ref().map(|assumed| OthersPrediction { positions: &positions, assumed }),
                    uncontrolled: &believed,
                })
                .collect();
            let ibr = self
                .ibr_believing(&positions, profile.clone(), step as u64, seed, &beliefs, &mut |e| on_response(step, e));
            drop(beliefs);
            for t in trackers.iter_mut().flatten() {
                t.observe(self, seed, step as u64, &positions, &ibr.profile);
            }
            let executed: Vec<Vector3<f64>> = ibr
                .profile
                .actions
                .iter()
                .map(|a| dynamics::clamp_speed(a[0], p.speed_min_mps, p.speed_max_mps))
                .collect();
            let next: Vec<Vector3<f64>> = positions
                .iter()
                .zip(&executed)
                .map(|(x, a)| {
                    let q = dynamics::step(*x, *a, p.dt_s, p.speed_min_mps, p.speed_max_mps, self.scenario.floor_z_m);
                    let (q, cut) = self.scenario.shield_step(x, q);
                    shield_interventions += usize::from(cut);
                    q
                })
                .collect();
            ibr_iterations.push(ibr.iterations);
            ibr_converged.push(ibr.converged());
            rationality.push(ibr.rationality(self.scenario.len()));
            profile = ibr.profile.shifted(&next, p.dt_s);
            let record = StepRecord {
                step,
                positions: positions.clone(),
                ibr,
                executed,
                next_positions: next.clone(),
                uncontrolled: seen.iter().map(|o| o.position).collect(),
                uncontrolled_predicted: predicted,
            };
            on_step(&record);
            positions = next;
            states.push(positions.clone());
            uncontrolled_states.push(body_seen(step + 1).iter().map(|o| o.position).collect());
        }
        let metrics = EpisodeMetrics::compute(&self.scenario, &states, p.dt_s, p.safety_distance_m, p.goal_tolerance_m)
            .with_uncontrolled(&states, &uncontrolled_states, p.safety_distance_m);
        EpisodeResult {
            states,
            ibr_iterations,
            ibr_converged,
            metrics,
            shield_interventions,
            rationality,
            others_beta,
            uncontrolled_states,
        }
    }
}
