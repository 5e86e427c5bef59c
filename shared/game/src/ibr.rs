//! Iterated best response (IBR) towards a bounded-rational Nash equilibrium.

use nalgebra::Vector3;
use rand::seq::SliceRandom;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{BestResponseInput, Game, Profile, Strategy, StreamKey, profile::damp};

/// The order in which agents best-respond within one IBR iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IbrOrder {
    /// All agents at once against the profile at the start of the iteration (parallel).
    Jacobi,
    /// One agent at a time in a random order drawn anew each iteration, each seeing
    /// the strategies already updated in this iteration. The default (DESIGN §10).
    GaussSeidel,
}

impl IbrOrder {
    /// The config spelling: `jacobi` or `gauss-seidel`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Jacobi => "jacobi",
            Self::GaussSeidel => "gauss-seidel",
        }
    }
}

/// IBR parameters.
///
/// # Example
/// ```
/// use brswarm_game::{IbrOrder, IbrParams};
/// let p = IbrParams::default();
/// assert_eq!(p.iterations, 10);
/// assert_eq!(p.order, IbrOrder::GaussSeidel);
/// assert_eq!(p.damping, 0.0);
/// assert_eq!(p.convergence_tol_m, 0.02);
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
}

impl Default for IbrParams {
    fn default() -> Self {
        Self { iterations: 10, order: IbrOrder::GaussSeidel, damping: 0.0, convergence_tol_m: 0.02 }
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
}

/// One IBR iteration as it happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration index from 0.
    pub iteration: usize,
    /// The order agents were updated in (all agents, in id order, for Jacobi).
    pub order: Vec<usize>,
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
    /// Its turn within the iteration (Gauss-Seidel; 0 for Jacobi, where all answer at once).
    pub turn: usize,
    /// The profile it answered.
    pub input: &'a Profile,
    /// Its best response.
    pub strategy: &'a Strategy,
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
}

/// The Gauss-Seidel order of iteration `iteration` of cycle `cycle`: a permutation of
/// `0..n` drawn from its own random stream.
pub fn gauss_seidel_order(seed: u64, cycle: u64, iteration: u32, n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut StreamKey::order(seed, cycle, iteration).rng(0));
    order
}

impl Game {
    /// Agent `i`'s best response against the others in `profile`, from `position`.
    pub fn best_response(&self, i: usize, position: Vector3<f64>, profile: &Profile, key: StreamKey) -> Strategy {
        let agent = &self.scenario.agents[i];
        let others = profile.others(i);
        self.sampler().best_response(&BestResponseInput {
            start: position,
            goal: agent.goal,
            beta: agent.beta,
            samples: agent.samples,
            others: &others,
            key,
        })
    }

    /// Runs IBR for cycle `cycle` from `initial` with agents at `positions`.
    pub fn ibr(&self, positions: &[Vector3<f64>], initial: Profile, cycle: u64, seed: u64) -> IbrOutcome {
        self.ibr_observed(positions, initial, cycle, seed, &mut |_| {})
    }

    /// As [`ibr`](Self::ibr), calling `on_response` for every best response with the profile
    /// it answered (for recording rounds, e.g. `brswarm sim --mcap`): in id order after each
    /// Jacobi iteration, in turn order under Gauss-Seidel.
    pub fn ibr_observed(
        &self,
        positions: &[Vector3<f64>],
        initial: Profile,
        cycle: u64,
        seed: u64,
        on_response: &mut dyn FnMut(&ResponseEvent<'_>),
    ) -> IbrOutcome {
        let p = &self.params.ibr;
        let n = self.scenario.len();
        let dt = self.params.dt_s;
        let mut profile = initial;
        let mut history = Vec::with_capacity(p.iterations);
        let mut stop = IbrStop::Iterations;
        let key = |i: usize, it: usize| StreamKey { seed, agent: i as u32, cycle, iteration: it as u32 };
        for it in 0..p.iterations.max(1) {
            let before = profile.clone();
            let (order, mut strategies) = match p.order {
                IbrOrder::Jacobi => {
                    let s: Vec<Strategy> = (0..n)
                        .into_par_iter()
                        .map(|i| self.best_response(i, positions[i], &before, key(i, it)))
                        .collect();
                    for (i, st) in s.iter().enumerate() {
                        on_response(&ResponseEvent { iteration: it, agent: i, turn: 0, input: &before, strategy: st });
                        profile.set(i, positions[i], damp(&before.actions[i], &st.actions, p.damping), dt);
                    }
                    ((0..n).collect(), s.into_iter().map(Some).collect::<Vec<_>>())
                }
                IbrOrder::GaussSeidel => {
                    let order = gauss_seidel_order(seed, cycle, it as u32, n);
                    let mut s: Vec<Option<Strategy>> = vec![None; n];
                    for (turn, &i) in order.iter().enumerate() {
                        let st = self.best_response(i, positions[i], &profile, key(i, it));
                        on_response(&ResponseEvent { iteration: it, agent: i, turn, input: &profile, strategy: &st });
                        let plan = damp(&profile.actions[i], &st.actions, p.damping);
                        profile.set(i, positions[i], plan, dt);
                        s[i] = Some(st);
                    }
                    (order, s)
                }
            };
            let strategies: Vec<Strategy> = strategies
                .iter_mut()
                .map(|s| s.take().expect("every agent best-responds once per iteration"))
                .collect();
            let max_change_m = profile.max_displacement(&before);
            history.push(IterationRecord {
                iteration: it,
                order,
                strategies,
                trajectories: profile.trajectories.clone(),
                max_change_m,
            });
            if max_change_m <= p.convergence_tol_m {
                stop = IbrStop::Converged;
                break;
            }
        }
        IbrOutcome { iterations: history.len(), profile, stop, history }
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
    fn gauss_seidel_orders_are_permutations_and_vary() {
        let a = gauss_seidel_order(1, 0, 0, 6);
        let mut s = a.clone();
        s.sort_unstable();
        assert_eq!(s, (0..6).collect::<Vec<_>>());
        let distinct: std::collections::HashSet<Vec<usize>> =
            (0..10).map(|it| gauss_seidel_order(1, 0, it, 6)).collect();
        assert!(distinct.len() > 5);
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
    fn damping_mixes_old_and_new_plans() {
        let old = vec![Vector3::new(1.0, 0.0, 0.0); 3];
        let new = vec![Vector3::new(0.0, 1.0, 0.0); 3];
        let d = crate::profile::damp(&old, &new, 0.5);
        assert!((d[0] - Vector3::new(0.5, 0.5, 0.0)).norm() < 1e-12);
    }
}
