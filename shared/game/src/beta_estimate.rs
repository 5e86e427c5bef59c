//! Estimating another agent's rationality β online, from what it does.
//!
//! An agent that plays π* ∝ q·exp(β·U) commits to π*'s expected action sequence, and how
//! that plan looks depends on β: at β → 0 it is the prior's mean (slow and undirected),
//! at large β the best sample's (straight to the goal around the others). An observer who
//! knows the other's goal and what it faced (its position and the others' plans) draws its
//! own samples of the other's problem once, re-tilts them for every β of a grid
//! ([`Sampler::tilted_moments`]) and scores the plan it saw against each: the
//! log-likelihood of an observed plan o under β is −Σ_k ‖m_k(β) − o_k‖² / (2σ²), σ
//! covering both agents' Monte-Carlo noise and the observation's. The posterior over the
//! grid (uniform prior in ln β) takes one such update per cycle ([`BetaPosterior`]).
//!
//! What is observed: the plan the other announces (its committed expected actions, all H
//! of them), or, for a body that announces nothing, its motion (the velocity it was seen
//! to fly over the last step, compared with the first action). The estimate is the
//! posterior mean of ln β ([`BetaPosterior::estimate`]).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::{BestResponseInput, Sampler};

/// The grid of β values a posterior lives on: `points` values log-spaced from `min` to
/// `max` (1/utility units). Default 1e-3 to 1 with 31 points (10 a decade).
///
/// # Example
/// ```
/// let g = brswarm_game::beta_estimate::BetaGrid::default();
/// assert_eq!(g.betas().len(), 31);
/// assert!((g.betas()[0] - 1e-3).abs() < 1e-12 && (g.betas()[30] - 1.0).abs() < 1e-12);
/// assert!((g.betas()[10] - 1e-2).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BetaGrid {
    betas: Vec<f64>,
}

impl Default for BetaGrid {
    fn default() -> Self {
        Self::log_spaced(1e-3, 1.0, 31)
    }
}

impl BetaGrid {
    /// `points` (≥ 2) values log-spaced from `min` > 0 to `max` > `min`.
    pub fn log_spaced(min: f64, max: f64, points: usize) -> Self {
        let points = points.max(2);
        let (a, b) = (min.ln(), max.ln());
        let betas = (0..points).map(|k| (a + (b - a) * k as f64 / (points - 1) as f64).exp()).collect();
        Self { betas }
    }

    /// The β values, ascending.
    pub fn betas(&self) -> &[f64] {
        &self.betas
    }
}

/// What an estimate of another agent's β is made from and how sure it is allowed to be.
///
/// # Example
/// ```
/// let p = brswarm_game::beta_estimate::EstimateParams::default();
/// assert_eq!(p.samples, 4096);
/// assert_eq!(p.sigma_mps, 0.05);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimateParams {
    /// Samples the observer draws of the other's problem per update and per prediction
    /// (≥ 1). Default 4096.
    pub samples: usize,
    /// σ of the observation model (m/s, per axis and step) beyond both sides' Monte-Carlo
    /// error ([`plan_log_likelihood`]): how far an observed plan may stray from the expected
    /// plan at the true β for other reasons (tracking noise, model error). Default 0.05.
    pub sigma_mps: f64,
    /// The β grid. Default [`BetaGrid::default`].
    pub grid: BetaGrid,
}

impl Default for EstimateParams {
    fn default() -> Self {
        Self { samples: 4096, sigma_mps: 0.05, grid: BetaGrid::default() }
    }
}

/// The log-likelihood of the observed actions `observed` (m/s, step k at index k, the first
/// `observed.len()` ≤ H steps) under every β of `grid`, for the best response `input`
/// describes (the other's position, goal, samples, stream and the others it faced).
///
/// The model: the observed action of step k, per axis, is Gaussian around m_k(β), the
/// expected action of π*_β from the observer's N samples, with variance
/// σ² + v_k(β)·(1 + N/N'): the observation's own σ (`sigma_mps`) plus the Monte-Carlo
/// error of both estimates of the mean, v_k(β) being the batch-means variance of the
/// observer's ([`crate::TiltedMoments::mc_var`]) and N' the samples the observed agent
/// draws per best response (`observed_samples`; `None` for a body whose motion is not an
/// estimate: then only the observer's error counts).
///
/// # Example
/// ```
/// use brswarm_game::beta_estimate::{BetaGrid, plan_log_likelihood};
/// use brswarm_game::{BestResponseInput, Game, GameParams, Scenario, StreamKey};
/// let game = Game::new(Scenario::swap(1, 6.0, 0.3, 0.1, 4096), GameParams::default()).unwrap();
/// let a = &game.scenario.agents[0];
/// let mut input = BestResponseInput {
///     start: a.start, goal: a.goal, beta: 0.3, kl_bits: None, samples: 4096, others: &[],
///     key: StreamKey { seed: 1, agent: 0, cycle: 0, iteration: 0 }, previous: &[],
/// };
/// // the plan a β = 0.3 agent commits to, seen by an observer with its own samples
/// let seen = game.sampler().best_response(&input).actions;
/// input.key.seed = 2;
/// let grid = BetaGrid::log_spaced(0.003, 3.0, 7);
/// let ll = plan_log_likelihood(game.sampler(), &input, &seen, Some(4096), 0.05, &grid);
/// let best = (0..7).max_by(|&i, &j| ll[i].total_cmp(&ll[j])).unwrap();
/// assert!(grid.betas()[best] >= 0.03, "{ll:?}");
/// ```
pub fn plan_log_likelihood(
    sampler: &Sampler,
    input: &BestResponseInput<'_>,
    observed: &[Vector3<f64>],
    observed_samples: Option<usize>,
    sigma_mps: f64,
    grid: &BetaGrid,
) -> Vec<f64> {
    let moments = sampler.tilted_moments(input, grid.betas());
    let hold = sampler.hold().max(1);
    let steps = observed.len().min(sampler.horizon());
    let ratio = observed_samples.map_or(0.0, |n| input.samples.max(1) as f64 / n.max(1) as f64);
    moments
        .iter()
        .map(|m| {
            if m.mean.is_empty() {
                return f64::NEG_INFINITY;
            }
            (0..steps)
                .map(|k| {
                    let b = (k / hold).min(m.mean.len() - 1);
                    let o = [observed[k].x, observed[k].y, observed[k].z];
                    (0..3)
                        .map(|d| {
                            let var = sigma_mps * sigma_mps + m.mc_var[b][d] * (1.0 + ratio);
                            let e = m.mean[b][d] - o[d];
                            -0.5 * (e * e / var + var.ln())
                        })
                        .sum::<f64>()
                })
                .sum::<f64>()
        })
        .collect()
}

/// A posterior over a [`BetaGrid`], uniform in ln β before any observation; updated by
/// adding log-likelihoods, one per observation.
///
/// # Example
/// ```
/// use brswarm_game::beta_estimate::{BetaGrid, BetaPosterior};
/// let grid = BetaGrid::log_spaced(0.01, 1.0, 3);
/// let mut p = BetaPosterior::new(&grid);
/// assert!((p.estimate(&grid) - 0.1).abs() < 1e-12); // uniform in ln β: the geometric middle
/// p.update(&[-10.0, 0.0, -10.0]);
/// assert!((p.estimate(&grid) - 0.1).abs() < 1e-3);
/// p.update(&[-50.0, -50.0, 0.0]);
/// assert!(p.estimate(&grid) > 0.9);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BetaPosterior {
    /// Unnormalised log-posterior per grid point.
    log_post: Vec<f64>,
    /// Observations taken.
    observations: usize,
}

impl BetaPosterior {
    /// The uniform posterior (no observation) over `grid`.
    pub fn new(grid: &BetaGrid) -> Self {
        Self { log_post: vec![0.0; grid.betas().len()], observations: 0 }
    }

    /// Adds one observation's log-likelihood per grid point; non-finite entries count as
    /// impossible (−∞) unless every entry is, in which case the update is skipped.
    pub fn update(&mut self, log_likelihood: &[f64]) {
        if !log_likelihood.iter().any(|l| l.is_finite()) || log_likelihood.len() != self.log_post.len() {
            return;
        }
        for (p, l) in self.log_post.iter_mut().zip(log_likelihood) {
            *p += if l.is_finite() { *l } else { f64::NEG_INFINITY };
        }
        // keep the top at 0 so long runs do not drift to −∞
        let top = self.log_post.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if top.is_finite() {
            self.log_post.iter_mut().for_each(|p| *p -= top);
        }
        self.observations += 1;
    }

    /// Observations taken.
    pub fn observations(&self) -> usize {
        self.observations
    }

    /// The normalised posterior probabilities, one per grid point.
    pub fn probabilities(&self) -> Vec<f64> {
        let top = self.log_post.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = self.log_post.iter().map(|p| (p - top).exp()).collect();
        let total: f64 = w.iter().sum();
        w.iter().map(|x| x / total).collect()
    }

    /// The estimate: exp of the posterior mean of ln β (1/utility units).
    pub fn estimate(&self, grid: &BetaGrid) -> f64 {
        let p = self.probabilities();
        p.iter().zip(grid.betas()).map(|(w, b)| w * b.ln()).sum::<f64>().exp()
    }

    /// The posterior's `q`-quantile of β (0 ≤ q ≤ 1), a grid value.
    pub fn quantile(&self, grid: &BetaGrid, q: f64) -> f64 {
        let mut acc = 0.0;
        for (w, b) in self.probabilities().iter().zip(grid.betas()) {
            acc += w;
            if acc >= q {
                return *b;
            }
        }
        *grid.betas().last().unwrap_or(&0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Game, GameParams, Profile, Scenario, StreamKey};
    use proptest::prelude::*;

    fn game() -> Game {
        Game::new(Scenario::swap(4, 6.0, 0.3, 0.05, 4096), GameParams::default()).expect("valid game")
    }

    #[test]
    fn tilted_moments_at_the_agents_beta_are_its_best_response() {
        // the re-tilted mean at β equals the streamed best response at β (f32 kernel vs
        // f64 re-weighting: equal to float noise)
        let g = game();
        let a = &g.scenario.agents[0];
        let starts: Vec<_> = g.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = g.scenario.agents.iter().map(|a| a.goal).collect();
        let p = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
        let others = p.others(0);
        for beta in [0.0, 0.01, 0.05, 0.2] {
            let input = BestResponseInput {
                start: a.start,
                goal: a.goal,
                beta,
                kl_bits: None,
                samples: 4096,
                others: &others,
                key: StreamKey { seed: 9, agent: 0, cycle: 0, iteration: 0 },
                previous: &[],
            };
            let br = g.sampler().best_response_serial(&input);
            let m = &g.sampler().tilted_moments(&input, &[beta])[0];
            assert!((m.ess - br.ess).abs() < 1e-3 * br.ess, "{beta}: {} vs {}", m.ess, br.ess);
            for (k, act) in br.actions.iter().enumerate() {
                let b = m.mean[k / g.sampler().hold()];
                assert!((act.x - b[0]).abs() < 1e-4 && (act.y - b[1]).abs() < 1e-4, "{beta} {k}: {act:?} {b:?}");
            }
        }
    }

    #[test]
    fn the_posterior_finds_the_beta_that_made_the_plans() {
        // an agent of β 0.01 or 0.13 commits plans over several cycles; an observer with its
        // own samples brackets the truth
        let g = game();
        let grid = BetaGrid::default();
        let starts: Vec<_> = g.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = g.scenario.agents.iter().map(|a| a.goal).collect();
        let p = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
        let others = p.others(1);
        for truth in [0.01, 0.13] {
            let mut post = BetaPosterior::new(&grid);
            for cycle in 0..8 {
                let mut input = BestResponseInput {
                    start: starts[1],
                    goal: goals[1],
                    beta: truth,
                    kl_bits: None,
                    samples: 4096,
                    others: &others,
                    key: StreamKey { seed: 3, agent: 1, cycle, iteration: 0 },
                    previous: &[],
                };
                let seen = g.sampler().best_response(&input).actions;
                input.key.seed = 1000 + cycle;
                post.update(&plan_log_likelihood(g.sampler(), &input, &seen, Some(4096), 0.05, &grid));
            }
            let est = post.estimate(&grid);
            let (lo, hi) = (post.quantile(&grid, 0.05), post.quantile(&grid, 0.95));
            if truth < 0.02 {
                // a hesitant agent's plans pin β down
                assert!(est / truth < 2.0 && truth / est < 2.0, "truth {truth}, estimate {est}");
                assert!(lo <= truth * 1.3 && hi >= truth / 1.3, "truth {truth}: 90 % interval [{lo}, {hi}]");
            } else {
                // a decisive one's only bound it below: its plan is close to the best
                // sample's at any β beyond ≈ 0.03 (docs/science.md)
                assert!(est > 0.03 && hi >= truth, "truth {truth}, estimate {est}, 90 % interval [{lo}, {hi}]");
            }
        }
    }

    proptest! {
        #[test]
        fn posterior_probabilities_are_a_distribution(lls in proptest::collection::vec(proptest::collection::vec(-1e6f64..0.0, 7), 0..6)) {
            let grid = BetaGrid::log_spaced(0.01, 1.0, 7);
            let mut p = BetaPosterior::new(&grid);
            for l in &lls {
                p.update(l);
            }
            let probs = p.probabilities();
            prop_assert!((probs.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            prop_assert!(probs.iter().all(|x| *x >= 0.0));
            let e = p.estimate(&grid);
            prop_assert!((0.01 - 1e-12..=1.0 + 1e-12).contains(&e));
            prop_assert_eq!(p.observations(), lls.len());
        }

        #[test]
        fn a_non_finite_update_is_skipped(x in proptest::num::f64::ANY) {
            let grid = BetaGrid::log_spaced(0.01, 1.0, 3);
            let mut p = BetaPosterior::new(&grid);
            p.update(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
            prop_assert_eq!(p.observations(), 0);
            p.update(&[x, 0.0, 0.0]);
            prop_assert!((p.probabilities().iter().sum::<f64>() - 1.0).abs() < 1e-9);
        }
    }
}
