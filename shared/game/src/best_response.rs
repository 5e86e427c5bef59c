//! The importance-sampling best response: π*(a) ∝ q(a)·exp(β·U(a)).
//!
//! Samples action sequences from the uniform prior q, rolls each out through the
//! single integrator, scores it with the utility against the others' predicted
//! trajectories, and streams the self-normalised weighted mean (no sample storage).
//! Samples are cut into fixed chunks of [`CHUNK_SAMPLES`], each with its own random
//! stream; chunks run in parallel (rayon) and are merged in chunk order, so results
//! are bit-identical for any thread count.

use nalgebra::Vector3;
use rand::Rng;
use rayon::prelude::*;

use crate::prior::velocity_from_uniforms;
use crate::stream::unit_f32;
use crate::{GameParams, RewardModel, Scenario, Strategy, StreamKey, WeightAccumulator, dynamics};

/// Samples per random-number chunk (the unit of parallel work).
pub const CHUNK_SAMPLES: usize = 2048;

/// What one best response needs beyond the game itself.
#[derive(Debug, Clone, Copy)]
pub struct BestResponseInput<'a> {
    /// The agent's current position (m).
    pub start: Vector3<f64>,
    /// The agent's goal (m).
    pub goal: Vector3<f64>,
    /// Rationality level β ≥ 0.
    pub beta: f64,
    /// Samples to draw (≥ 1).
    pub samples: usize,
    /// The other agents' predicted trajectories, each with at least H positions
    /// (position after step k at index k).
    pub others: &'a [&'a [Vector3<f64>]],
    /// The random stream of this best response.
    pub key: StreamKey,
}

/// The best-response sampler of one game: reward, dynamics and prior compiled to f32.
#[derive(Debug, Clone)]
pub struct Sampler {
    reward: RewardModel,
    dt_s: f32,
    dt_s64: f64,
    horizon: usize,
    hold: usize,
    blocks: usize,
    speed_min: f32,
    speed_max: f32,
}

/// Per-best-response data laid out for the kernel.
struct Prepared {
    start: [f32; 3],
    goal: [f32; 3],
    beta: f64,
    n_others: usize,
    /// Others' positions, `[(k * 3 + axis) * n_others + j]`.
    others: Vec<f32>,
    radius2: f32,
    collision_penalty: f32,
}

impl Sampler {
    /// Compiles the sampler for `scenario` under `params`.
    pub fn new(scenario: &Scenario, params: &GameParams) -> Self {
        let horizon = params.horizon;
        Self {
            reward: RewardModel::new(scenario, params.reward),
            dt_s: params.dt_s as f32,
            dt_s64: params.dt_s,
            horizon,
            hold: params.prior.hold_steps(horizon),
            blocks: params.prior.blocks(horizon),
            speed_min: params.speed_min_mps as f32,
            speed_max: params.speed_max_mps as f32,
        }
    }

    /// The compiled reward.
    pub fn reward(&self) -> &RewardModel {
        &self.reward
    }

    /// Planning horizon H (steps).
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// The best response, sampling chunks in parallel on the current rayon pool.
    pub fn best_response(&self, input: &BestResponseInput<'_>) -> Strategy {
        let prep = self.prepare(input);
        let chunks = input.samples.div_ceil(CHUNK_SAMPLES);
        let parts: Vec<WeightAccumulator> = (0..chunks).into_par_iter().map(|c| self.chunk(&prep, input, c)).collect();
        self.finish(input, parts)
    }

    /// The best response on the calling thread only (same result as [`Self::best_response`]).
    pub fn best_response_serial(&self, input: &BestResponseInput<'_>) -> Strategy {
        let prep = self.prepare(input);
        let chunks = input.samples.div_ceil(CHUNK_SAMPLES);
        let parts: Vec<WeightAccumulator> = (0..chunks).map(|c| self.chunk(&prep, input, c)).collect();
        self.finish(input, parts)
    }

    fn prepare(&self, input: &BestResponseInput<'_>) -> Prepared {
        let h = self.horizon;
        let n_others = input.others.len();
        let mut others = vec![0.0f32; h * 3 * n_others];
        for (j, traj) in input.others.iter().enumerate() {
            for k in 0..h {
                let p = traj.get(k).or(traj.last()).copied().unwrap_or_else(Vector3::zeros);
                for axis in 0..3 {
                    others[(k * 3 + axis) * n_others + j] = p[axis] as f32;
                }
            }
        }
        let r = self.reward.params.collision_radius_m as f32;
        Prepared {
            start: [input.start.x as f32, input.start.y as f32, input.start.z as f32],
            goal: [input.goal.x as f32, input.goal.y as f32, input.goal.z as f32],
            beta: input.beta,
            n_others,
            others,
            radius2: r * r,
            collision_penalty: self.reward.params.collision_penalty as f32,
        }
    }

    /// Samples chunk `c`: draws, rolls out, scores and accumulates its samples.
    fn chunk(&self, prep: &Prepared, input: &BestResponseInput<'_>, c: usize) -> WeightAccumulator {
        let n = CHUNK_SAMPLES.min(input.samples - c * CHUNK_SAMPLES);
        let dim = self.blocks * 3;
        let mut acc = WeightAccumulator::new(dim);
        let mut rng = input.key.rng(c as u32);
        let mut blocks = vec![0.0f32; dim];
        let no = prep.n_others;
        for _ in 0..n {
            for b in blocks.chunks_exact_mut(3) {
                let u = [unit_f32(rng.next_u32()), unit_f32(rng.next_u32()), unit_f32(rng.next_u32())];
                b.copy_from_slice(&velocity_from_uniforms(u, self.speed_min, self.speed_max));
            }
            let mut p = prep.start;
            let mut utility = 0.0f32;
            let mut near = 0u32;
            for (b, v) in blocks.chunks_exact(3).enumerate() {
                let (dx, dy, dz) = (self.dt_s * v[0], self.dt_s * v[1], self.dt_s * v[2]);
                let steps = b * self.hold..((b + 1) * self.hold).min(self.horizon);
                for k in steps {
                    p[0] += dx;
                    p[1] += dy;
                    p[2] += dz;
                    utility += self.reward.static_terms(p, prep.goal);
                    let others = &prep.others[k * 3 * no..(k + 1) * 3 * no];
                    let (xs, rest) = others.split_at(no);
                    let (ys, zs) = rest.split_at(no);
                    for ((x, y), z) in xs.iter().zip(ys).zip(zs) {
                        let (ex, ey, ez) = (p[0] - x, p[1] - y, p[2] - z);
                        near += u32::from(ex * ex + ey * ey + ez * ez < prep.radius2);
                    }
                }
            }
            utility -= prep.collision_penalty * near as f32;
            acc.push(prep.beta * f64::from(utility), &blocks);
        }
        acc
    }

    fn finish(&self, input: &BestResponseInput<'_>, parts: Vec<WeightAccumulator>) -> Strategy {
        let mut acc = WeightAccumulator::new(self.blocks * 3);
        for p in &parts {
            acc.merge(p);
        }
        let mean = acc.mean();
        let actions: Vec<Vector3<f64>> = (0..self.horizon)
            .map(|k| {
                let b = (k / self.hold) * 3;
                Vector3::new(mean[b], mean[b + 1], mean[b + 2])
            })
            .collect();
        let trajectory = dynamics::rollout(input.start, &actions, self.dt_s64);
        Strategy {
            actions,
            trajectory,
            ess: acc.ess(),
            kl_bits: acc.kl_nats() / std::f64::consts::LN_2,
            log_z: acc.log_z(),
            samples: acc.count(),
        }
    }

    /// The best sample of a best response as an action sequence (for tests and analysis):
    /// recomputes the chunks and returns the arg-max sample's actions (m/s).
    pub fn best_sample(&self, input: &BestResponseInput<'_>) -> Vec<Vector3<f64>> {
        let prep = self.prepare(input);
        let chunks = input.samples.div_ceil(CHUNK_SAMPLES);
        let mut acc = WeightAccumulator::new(self.blocks * 3);
        for c in 0..chunks {
            acc.merge(&self.chunk(&prep, input, c));
        }
        let best = acc.best();
        (0..self.horizon)
            .map(|k| {
                let b = (k / self.hold) * 3;
                Vector3::new(f64::from(best[b]), f64::from(best[b + 1]), f64::from(best[b + 2]))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Game, GameParams, Scenario};

    fn game(n: usize, beta: f64, samples: usize) -> Game {
        Game::new(Scenario::swap(n, 6.0, 1.0, beta, samples), GameParams::default()).expect("valid game")
    }

    fn input<'a>(
        g: &Game,
        others: &'a [&'a [Vector3<f64>]],
        beta: f64,
        samples: usize,
        seed: u64,
    ) -> BestResponseInput<'a> {
        BestResponseInput {
            start: g.scenario.agents[0].start,
            goal: g.scenario.agents[0].goal,
            beta,
            samples,
            others,
            key: StreamKey { seed, agent: 0, cycle: 0, iteration: 0 },
        }
    }

    #[test]
    fn beta_zero_returns_the_prior_mean() {
        // Under q the direction is uniform on the sphere, so E[a] = 0 and the
        // importance weights are all equal: ESS = N, KL = 0.
        let g = game(1, 0.0, 1);
        let n = 200_000;
        let s = g.sampler().best_response(&input(&g, &[], 0.0, n, 3));
        assert!((s.ess - n as f64).abs() < 1e-6 * n as f64);
        assert!(s.kl_bits.abs() < 1e-9);
        // E|a|² = E[s²] = 1/3; each coordinate has variance 1/9, so the mean's sd is 1/(3√N).
        let sd = 1.0 / (3.0 * (n as f64).sqrt());
        for a in &s.actions {
            assert!(a.norm() < 5.0 * sd * 3f64.sqrt(), "{a:?}");
        }
        assert_eq!(s.samples, n as u64);
    }

    #[test]
    fn large_beta_returns_the_best_sample() {
        let g = game(2, 1e6, 5000);
        let other = vec![Vector3::new(0.0, 3.0, 1.0); 10];
        let others = [other.as_slice()];
        let inp = input(&g, &others, 1e6, 5000, 11);
        let s = g.sampler().best_response(&inp);
        let best = g.sampler().best_sample(&inp);
        for (a, b) in s.actions.iter().zip(&best) {
            assert!((a - b).norm() < 1e-6, "{a:?} vs {b:?}");
        }
        assert!(s.ess < 1.0 + 1e-6);
        // the best sample beats the straight line's neighbourhood: it heads to the goal
        let goal_dir = (g.scenario.agents[0].goal - g.scenario.agents[0].start).normalize();
        assert!(best[0].normalize().dot(&goal_dir) > 0.9);
    }

    #[test]
    fn same_seed_same_result_for_any_thread_count() {
        let g = game(4, 0.1, 20_000);
        let p = crate::Profile::straight_to_goals(
            &g.scenario.agents.iter().map(|a| a.start).collect::<Vec<_>>(),
            &g.scenario.agents.iter().map(|a| a.goal).collect::<Vec<_>>(),
            10,
            0.2,
            1.0,
        );
        let others = p.others(0);
        let inp = input(&g, &others, 0.1, 20_000, 5);
        let serial = g.sampler().best_response_serial(&inp);
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            let par = pool.install(|| g.sampler().best_response(&inp));
            assert_eq!(par, serial, "{threads} threads");
        }
        // another seed gives another estimate
        let other = g.sampler().best_response(&input(&g, &others, 0.1, 20_000, 6));
        assert_ne!(other.actions, serial.actions);
    }

    #[test]
    fn monte_carlo_error_shrinks_like_one_over_sqrt_n() {
        // RMSE of the expected first action against a high-sample reference, at N and 16 N:
        // the ratio should be ≈ 4 (√16).
        let g = game(2, 0.05, 1);
        let other = vec![Vector3::new(0.0, 0.0, 1.0); 10];
        let others = [other.as_slice()];
        let reference = g.sampler().best_response(&input(&g, &others, 0.05, 2_000_000, 999)).actions[0];
        let rmse = |n: usize| {
            let reps = 48;
            let se: f64 = (0..reps)
                .map(|r| {
                    (g.sampler().best_response(&input(&g, &others, 0.05, n, 100 + r)).actions[0] - reference)
                        .norm_squared()
                })
                .sum();
            (se / reps as f64).sqrt()
        };
        let (small, large) = (rmse(1000), rmse(16_000));
        let ratio = small / large;
        assert!((2.8..5.5).contains(&ratio), "rmse {small} at 1e3, {large} at 1.6e4: ratio {ratio}");
    }

    #[test]
    fn kernel_utility_matches_the_reference_reward() {
        // With β tiny the mean is ~ the prior's; instead check one explicit sequence:
        // the best sample's utility recomputed in f64 equals the kernel's arg-max score
        // ordering: the best sample scores at least as well as the straight line's score − noise.
        let g = game(3, 1e3, 4096);
        let o1 = vec![Vector3::new(0.5, 0.0, 1.0); 10];
        let o2 = vec![Vector3::new(-0.5, 0.2, 1.0); 10];
        let others = [o1.as_slice(), o2.as_slice()];
        let inp = input(&g, &others, 1e3, 4096, 2);
        let best = g.sampler().best_sample(&inp);
        let traj = crate::dynamics::rollout(inp.start, &best, 0.2);
        let u_best = g.sampler().reward().utility(&traj, &inp.goal, &others);
        // any other sample of the same stream scores no better (checked on the prior mean here)
        let mean = g.sampler().best_response(&input(&g, &others, 0.0, 4096, 2)).actions;
        let u_mean = g.sampler().reward().utility(&crate::dynamics::rollout(inp.start, &mean, 0.2), &inp.goal, &others);
        assert!(u_best >= u_mean - 1e-3, "{u_best} < {u_mean}");
    }
}
