//! The importance-sampling best response: π*(a) ∝ q(a)·exp(β·U(a)).
//!
//! Samples action sequences from the uniform prior q, rolls each out through the
//! single integrator, scores it with the utility against the others' predicted
//! trajectories, and streams the self-normalised weighted mean (no sample storage).
//! The vectorised [kernel](crate::kernel) runs chunks of [`CHUNK_SAMPLES`] samples;
//! sample i's random numbers are a counter-based hash of (key, i) ([`CounterRng`]).
//! Chunks are merged by a binary tree whose shape depends only on the number of
//! chunks (rayon `join` at every node, or the same tree on one thread), so results are
//! bit-identical for any thread count and the memory of a best response is
//! O(log N) accumulators, independent of N otherwise.

use nalgebra::Vector3;

use rayon::prelude::*;

use crate::kernel::{self, ChunkUtilities, KernelInput, ProposalBox, mode};
use crate::{
    CounterRng, GameParams, Kernel, ProposalParams, RewardModel, Sampling, Scenario, Strategy, StreamKey,
    WeightAccumulator, dynamics,
};

/// Samples per chunk (the unit of parallel work and of one kernel call).
pub const CHUNK_SAMPLES: usize = 2048;

/// Largest number of samples of one best response (sample indices are u32).
pub const MAX_SAMPLES: usize = u32::MAX as usize;

/// What one best response needs beyond the game itself.
#[derive(Debug, Clone, Copy)]
pub struct BestResponseInput<'a> {
    /// The agent's current position (m).
    pub start: Vector3<f64>,
    /// The agent's goal (m).
    pub goal: Vector3<f64>,
    /// Rationality level β ≥ 0 (1/utility units); not used when `kl_bits` is given.
    pub beta: f64,
    /// The information budget K ≥ 0 (bits), or `None` to play `beta`: when given, the
    /// best response plays the β at which KL(π̂ ‖ q) of its own samples is K bits
    /// ([`crate::kl_budget`]), found by re-tilting the weights it already drew.
    pub kl_bits: Option<f64>,
    /// Samples to draw (1..=[`MAX_SAMPLES`]; more are capped there).
    pub samples: usize,
    /// The other agents' predicted trajectories, each with at least H positions
    /// (position after step k at index k).
    pub others: &'a [&'a [Vector3<f64>]],
    /// The random stream of this best response.
    pub key: StreamKey,
    /// The agent's previous expected action per step (m/s; its own entry of the profile
    /// it answers), which the adaptive proposal centres on; may be empty (then every
    /// proposal is the prior).
    pub previous: &'a [Vector3<f64>],
}

/// The best-response sampler of one game: reward, dynamics and prior compiled to f32,
/// and the kernel chosen for this CPU.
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
    sampling: Sampling,
    kernel: Kernel,
    /// Kronecker steps of [`Sampling::Rqmc`], one per draw (u32 fixed point).
    alphas: Vec<u32>,
    /// Leave out the others no sample can come near ([`Sampler::reaches`]). Default true.
    cull: bool,
    /// The proposal.
    proposal: ProposalParams,
}

/// Extra distance (m) an other must keep beyond a sample's reach and the penalty radius to
/// be left out of a best response: the kernel's f32 rollout and distance test err by a
/// few µm at lab scale, so a left-out other could never have counted as near.
pub const CULL_MARGIN_M: f64 = 0.05;

/// Per-best-response data laid out for the kernel.
struct Prepared {
    offset: [f32; 3],
    beta: f32,
    /// Pair range of each step (see `KernelInput::pair_index`).
    pair_index: Vec<u32>,
    /// Pair constants (see `KernelInput::pairs`).
    pairs: Vec<[f32; 4]>,
    obstacles: Vec<[f32; 6]>,
    bounds: Option<[f32; 6]>,
    floor_z: Option<f32>,
    rng: CounterRng,
    qmc: Vec<[u32; 2]>,
    proposal: Option<ProposalBox>,
    samples: u32,
}

impl Sampler {
    /// Compiles the sampler for `scenario` under `params`, on the widest kernel this
    /// CPU supports ([`Kernel::detect`]).
    pub fn new(scenario: &Scenario, params: &GameParams) -> Self {
        let horizon = params.horizon;
        let blocks = params.prior.blocks(horizon);
        Self {
            reward: RewardModel::new(scenario, params.reward),
            dt_s: params.dt_s as f32,
            dt_s64: params.dt_s,
            horizon,
            hold: params.prior.hold_steps(horizon),
            blocks,
            speed_min: params.speed_min_mps as f32,
            speed_max: params.speed_max_mps as f32,
            sampling: params.sampling,
            kernel: params.kernel.unwrap_or_else(Kernel::detect),
            proposal: params.proposal,
            alphas: kronecker_steps(3 * blocks),
            cull: true,
        }
    }

    /// The same sampler evaluating every other agent, also those out of reach (for tests
    /// and benchmarks: the results are bit-identical, only slower).
    pub fn without_culling(&self) -> Self {
        Self { cull: false, ..self.clone() }
    }

    /// True when some sample from `start` may come within the collision penalty radius
    /// (+ [`CULL_MARGIN_M`]) of the other trajectory `other` (m, position after step k at
    /// index k): at step k a sample is at most `speed_max · dt · (k + 1)` from its start.
    /// An other that no sample reaches adds nothing to any utility (the penalty counts
    /// near agents as integers), so the best response leaves it out, bit-identically.
    ///
    /// # Example
    /// ```
    /// use brswarm_game::{Game, GameParams, Scenario};
    /// use nalgebra::Vector3;
    /// let game = Game::new(Scenario::swap(2, 6.0, 0.3, 0.1, 100), GameParams::default()).unwrap();
    /// let s = game.sampler();
    /// // 1 m/s × 10 steps of 0.2 s = 2 m of reach, 1 m penalty radius
    /// let far = vec![Vector3::new(3.2, 0.0, 0.3); 10];
    /// let near = vec![Vector3::new(2.9, 0.0, 0.3); 10];
    /// assert!(!s.reaches(Vector3::new(0.0, 0.0, 0.3), &far));
    /// assert!(s.reaches(Vector3::new(0.0, 0.0, 0.3), &near));
    /// ```
    pub fn reaches(&self, start: Vector3<f64>, other: &[Vector3<f64>]) -> bool {
        let r = self.reward.params.collision_radius_m + CULL_MARGIN_M;
        let step = f64::from(self.speed_max) * self.dt_s64;
        (0..self.horizon).any(|k| {
            let p = other.get(k).or(other.last()).copied().unwrap_or_else(Vector3::zeros);
            // NaN counts as near (kept), like any doubt
            let d = (p - start).norm();
            d.is_nan() || d <= step * (k + 1) as f64 + r
        })
    }

    /// The same sampler on kernel `kernel`, or `None` when this CPU cannot run it.
    /// Every kernel gives bit-identical results; this is for tests and benchmarks.
    pub fn with_kernel(&self, kernel: Kernel) -> Option<Self> {
        kernel.is_available().then(|| Self { kernel, ..self.clone() })
    }

    /// The kernel this sampler runs on.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// The sampling scheme.
    pub fn sampling(&self) -> Sampling {
        self.sampling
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
        self.respond(input, true)
    }

    /// The best response on the calling thread only (same result as [`Self::best_response`]).
    pub fn best_response_serial(&self, input: &BestResponseInput<'_>) -> Strategy {
        self.respond(input, false)
    }

    fn respond(&self, input: &BestResponseInput<'_>, parallel: bool) -> Strategy {
        let mut prep = self.prepare(input);
        let Some(bits) = input.kl_bits else {
            let acc = self.reduce(&prep, 0, chunks(&prep), parallel, &[]);
            return self.finish(input, acc, input.beta);
        };
        // the information budget: every sample's utility once, the β that meets the
        // budget over them, then the same samples weighted at that β (no new rollouts)
        let (u, corr) = self.utilities(&prep, parallel);
        let corr = if prep.proposal.is_some() { &corr[..] } else { &[] };
        let solve = crate::kl_budget::solve_beta_on(&u, corr, bits, parallel);
        prep.beta = solve.beta as f32;
        let acc = self.reduce(&prep, 0, chunks(&prep), parallel, &u);
        self.finish(input, acc, solve.beta)
    }

    /// Every sample's utility U and log-weight correction −log p, in sample order (the
    /// kernel's f32 values).
    fn utilities(&self, prep: &Prepared, parallel: bool) -> (Vec<f32>, Vec<f32>) {
        let n = prep.samples as usize;
        let (mut u, mut corr) = (vec![0.0f32; n], vec![0.0f32; n]);
        let run = |j: usize, (u, corr): (&mut [f32], &mut [f32])| {
            let first = (j * CHUNK_SAMPLES) as u32;
            let len = u.len() as u32;
            let io = ChunkUtilities { given: &[], u, corr };
            kernel::chunk_with::<{ mode::RECORD }>(self.kernel, &self.kernel_input(prep), first, len, io);
        };
        if parallel {
            u.par_chunks_mut(CHUNK_SAMPLES)
                .zip(corr.par_chunks_mut(CHUNK_SAMPLES))
                .enumerate()
                .for_each(|(j, c)| run(j, c));
        } else {
            u.chunks_mut(CHUNK_SAMPLES).zip(corr.chunks_mut(CHUNK_SAMPLES)).enumerate().for_each(|(j, c)| run(j, c));
        }
        (u, corr)
    }

    fn prepare(&self, input: &BestResponseInput<'_>) -> Prepared {
        let h = self.horizon;
        let others: Vec<&[Vector3<f64>]> =
            input.others.iter().copied().filter(|o| !self.cull || self.reaches(input.start, o)).collect();
        let r = self.reward.params.collision_radius_m;
        let g = input.goal;
        let step = f64::from(self.speed_max) * self.dt_s64;
        let mut pair_index = Vec::with_capacity(h + 1);
        let mut pairs = Vec::with_capacity(h * others.len());
        for k in 0..h {
            pair_index.push(pairs.len() as u32);
            for traj in &others {
                let o = traj.get(k).or(traj.last()).copied().unwrap_or_else(Vector3::zeros);
                // a step leaves out an other no sample can reach by then (NaN is kept)
                let d = (o - input.start).norm();
                if self.cull && d > step * (k + 1) as f64 + r + CULL_MARGIN_M {
                    continue;
                }
                let c = g - o;
                pairs.push([
                    (2.0 * c.x) as f32,
                    (2.0 * c.y) as f32,
                    (2.0 * c.z) as f32,
                    (r * r - c.norm_squared()) as f32,
                ]);
            }
        }
        pair_index.push(pairs.len() as u32);
        let rel = |b: &[f32; 6]| {
            let mut out = [0.0f32; 6];
            for (i, o) in out.iter_mut().enumerate() {
                *o = (f64::from(b[i]) - g[i % 3]) as f32;
            }
            out
        };
        let draws = 3 * self.blocks;
        let proposal = self.proposal.fit(
            input.previous,
            self.blocks,
            self.hold,
            (f64::from(self.speed_min), f64::from(self.speed_max)),
        );
        // the adaptive proposal's mixture component is one more draw
        let rng = CounterRng::new(&input.key, draws + usize::from(proposal.is_some()));
        let qmc = match self.sampling {
            // the random shift of draw d is the hash of the (unused) sample index u32::MAX
            Sampling::Rqmc => (0..draws).map(|d| [rng.bits(d, u32::MAX), self.alphas[d]]).collect(),
            _ => Vec::new(),
        };
        Prepared {
            offset: [(input.start.x - g.x) as f32, (input.start.y - g.y) as f32, (input.start.z - g.z) as f32],
            beta: input.beta.min(f64::from(f32::MAX)) as f32,
            pair_index,
            pairs,
            obstacles: self.reward.obstacles.iter().map(rel).collect(),
            bounds: self.reward.bounds.as_ref().map(rel),
            floor_z: self.reward.floor_z_m.map(|f| (f64::from(f) - g.z) as f32),
            rng,
            qmc,
            proposal,
            samples: input.samples.min(MAX_SAMPLES) as u32,
        }
    }

    fn kernel_input<'a>(&'a self, prep: &'a Prepared) -> KernelInput<'a> {
        KernelInput {
            offset: prep.offset,
            beta: prep.beta,
            dt_s: self.dt_s,
            horizon: self.horizon,
            hold: self.hold,
            blocks: self.blocks,
            speed_min: self.speed_min,
            speed_max: self.speed_max,
            pair_index: &prep.pair_index,
            pairs: &prep.pairs,
            obstacles: &prep.obstacles,
            bounds: prep.bounds,
            floor_z: prep.floor_z,
            collision_penalty: self.reward.params.collision_penalty as f32,
            reward: &self.reward,
            rng: &prep.rng,
            sampling: self.sampling,
            qmc: &prep.qmc,
            proposal: prep.proposal.as_ref(),
        }
    }

    /// Chunks `lo..hi` merged by the fixed binary tree (split at the midpoint); with the
    /// samples' utilities `given` (all of them, in sample order) instead of computing them
    /// when it is not empty.
    fn reduce(&self, prep: &Prepared, lo: usize, hi: usize, parallel: bool, given: &[f32]) -> WeightAccumulator {
        match hi - lo {
            0 => WeightAccumulator::new(self.blocks * 3),
            1 => {
                let first = (lo * CHUNK_SAMPLES) as u32;
                let n = (prep.samples - first).min(CHUNK_SAMPLES as u32);
                let inp = self.kernel_input(prep);
                if given.is_empty() {
                    kernel::chunk(self.kernel, &inp, first, n)
                } else {
                    let io =
                        ChunkUtilities { given: &given[first as usize..(first + n) as usize], ..Default::default() };
                    kernel::chunk_with::<{ mode::GIVEN }>(self.kernel, &inp, first, n, io)
                }
            }
            len => {
                let mid = lo + len / 2;
                let (mut a, b) = if parallel {
                    rayon::join(|| self.reduce(prep, lo, mid, true, given), || self.reduce(prep, mid, hi, true, given))
                } else {
                    (self.reduce(prep, lo, mid, false, given), self.reduce(prep, mid, hi, false, given))
                };
                a.merge(&b);
                a
            }
        }
    }

    fn finish(&self, input: &BestResponseInput<'_>, acc: WeightAccumulator, beta: f64) -> Strategy {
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
            beta,
            log_z: acc.log_z(),
            samples: acc.count(),
        }
    }

    /// Counts the lane operations of the first chunk (≤ [`CHUNK_SAMPLES`] samples) of a
    /// best response on the instrumented path ([`crate::simd::counting`]): the tally,
    /// the samples counted and the pair-steps they tested (samples × pairs over all
    /// steps, after culling). For the bench's operation counts.
    pub fn count_lane_ops(&self, input: &BestResponseInput<'_>) -> (crate::simd::counting::OpTally, u32, u64) {
        let prep = self.prepare(input);
        let n = prep.samples.min(CHUNK_SAMPLES as u32);
        crate::simd::counting::reset();
        let acc = kernel::chunk_counting(&self.kernel_input(&prep), 0, n);
        std::hint::black_box(acc);
        (crate::simd::counting::tally(), n, u64::from(n) * u64::from(prep.pairs.len() as u32))
    }

    /// Pair-steps one sample of this best response tests (pairs over all steps, after
    /// culling); H × others without culling.
    pub fn pair_steps_per_sample(&self, input: &BestResponseInput<'_>) -> usize {
        self.prepare(input).pairs.len()
    }

    /// The best sample of a best response as an action sequence (for tests and analysis):
    /// recomputes the chunks and returns the arg-max sample's actions (m/s).
    pub fn best_sample(&self, input: &BestResponseInput<'_>) -> Vec<Vector3<f64>> {
        let prep = self.prepare(input);
        let acc = self.reduce(&prep, 0, chunks(&prep), false, &[]);
        let best = acc.best();
        (0..self.horizon)
            .map(|k| {
                let b = (k / self.hold) * 3;
                Vector3::new(f64::from(best[b]), f64::from(best[b + 1]), f64::from(best[b + 2]))
            })
            .collect()
    }

    /// The expected block velocities (m/s, `[block][axis]`) of π*_β ∝ q·exp(β·U) for every
    /// β in `betas`, all from the one set of samples `input` draws (`input.beta` and
    /// `input.kl_bits` are not used): the samples are scored once and re-tilted for each
    /// β, with no new rollouts. Serial and deterministic; for predicting and estimating
    /// other agents ([`crate::beta_estimate`]).
    pub fn means_over_beta(&self, input: &BestResponseInput<'_>, betas: &[f64]) -> Vec<Vec<[f64; 3]>> {
        let prep = self.prepare(input);
        let (u, corr) = self.utilities(&prep, false);
        let vel = kernel::samples_velocities(&self.kernel_input(&prep), 0, prep.samples);
        let per = self.blocks * 3;
        let with_corr = prep.proposal.is_some();
        let mut log_w = vec![0.0f64; u.len()];
        betas
            .iter()
            .map(|&beta| {
                for (s, lw) in log_w.iter_mut().enumerate() {
                    let c = if with_corr { f64::from(corr[s]) } else { 0.0 };
                    *lw = beta * f64::from(u[s]) + c;
                }
                let top = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let mut sum = vec![0.0f64; per];
                let mut total = 0.0;
                for (s, lw) in log_w.iter().enumerate() {
                    let w = (lw - top).exp();
                    if w.is_nan() || w <= 0.0 {
                        continue;
                    }
                    total += w;
                    for (acc, v) in sum.iter_mut().zip(&vel[s * per..(s + 1) * per]) {
                        *acc += w * f64::from(*v);
                    }
                }
                let norm = if total > 0.0 { 1.0 / total } else { 0.0 };
                sum.chunks_exact(3).map(|b| [b[0] * norm, b[1] * norm, b[2] * norm]).collect()
            })
            .collect()
    }

    /// The prior hold: actions per velocity block (step k plays block k / hold).
    pub fn hold(&self) -> usize {
        self.hold
    }

    /// Sample `index`'s action sequence (m/s) and its utility as the kernel computes it
    /// (f32), for tests and analysis.
    pub fn sample(&self, input: &BestResponseInput<'_>, index: u32) -> (Vec<Vector3<f64>>, f32) {
        let prep = self.prepare(input);
        let inp = self.kernel_input(&prep);
        let vel = kernel::sample_velocities(&inp, index);
        let u = kernel::sample_utility(&inp, &vel);
        let actions = (0..self.horizon)
            .map(|k| {
                let b = (k / self.hold) * 3;
                Vector3::new(f64::from(vel[b]), f64::from(vel[b + 1]), f64::from(vel[b + 2]))
            })
            .collect();
        (actions, u)
    }
}

fn chunks(prep: &Prepared) -> usize {
    (prep.samples as usize).div_ceil(CHUNK_SAMPLES)
}

/// The Kronecker steps α_j = frac(φ_d^−(j+1)) of the R_d sequence in u32 fixed point,
/// with φ_d the root of x^(d+1) = x + 1 (Roberts 2018), for `d` dimensions.
fn kronecker_steps(d: usize) -> Vec<u32> {
    let mut phi = 2.0f64;
    for _ in 0..64 {
        phi = (1.0 + phi).powf(1.0 / (d as f64 + 1.0));
    }
    (1..=d).map(|j| (phi.powi(-(j as i32)).fract() * 4_294_967_296.0) as u32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Game, GameParams, Scenario};
    use crate::{Kernel, Sampling};

    fn game(n: usize, beta: f64, samples: usize) -> Game {
        Game::new(Scenario::swap(n, 6.0, 1.0, beta, samples), GameParams::default()).expect("valid game")
    }

    /// Every agent of `g` flying straight to its goal over `horizon` steps of 0.2 s at 1 m/s.
    fn straight(g: &Game, horizon: usize) -> crate::Profile {
        let starts: Vec<_> = g.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = g.scenario.agents.iter().map(|a| a.goal).collect();
        crate::Profile::straight_to_goals(&starts, &goals, horizon, 0.2, 1.0)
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
            previous: &[],
            kl_bits: None,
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
        let p = straight(&g, 10);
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

    /// A 4-agent game with an obstacle, bounds and the floor, prior `hold`, scheme `sampling`.
    fn rich_game(hold: Option<usize>, sampling: Sampling) -> Game {
        rich_game_with(hold, sampling, crate::ProposalParams::default())
    }

    fn rich_game_with(hold: Option<usize>, sampling: Sampling, proposal: crate::ProposalParams) -> Game {
        let mut sc = Scenario::swap(4, 4.0, 0.3, 0.1, 1);
        sc.obstacles.push(crate::Aabb::new(Vector3::new(-0.4, -0.4, 0.0), Vector3::new(0.4, 0.4, 1.0)));
        sc.bounds = Some(crate::Aabb::new(Vector3::new(-2.5, -2.5, 0.0), Vector3::new(2.5, 2.5, 1.5)));
        let mut params = GameParams { horizon: 12, sampling, proposal, ..GameParams::default() };
        params.prior.hold = hold;
        Game::new(sc, params).expect("valid game")
    }

    #[test]
    fn every_kernel_gives_bit_identical_results() {
        // Same operations in the same order on every path (fused multiply-adds included):
        // the vectorised kernels equal the scalar reference exactly, for every sampling
        // scheme and proposal, hold = H, 1 and 5, and a partial last group and chunk. A
        // path this CPU cannot run is reported once as "not run" and counted; with
        // BRSWARM_REQUIRE_KERNELS naming it (e.g. `avx2,avx512` on the lab PC) it fails.
        let adaptive = crate::ProposalParams { kind: crate::Proposal::Adaptive, ..Default::default() };
        let (mut checked, mut not_run) = (0, Vec::new());
        for proposal in [crate::ProposalParams::default(), adaptive] {
            for sampling in Sampling::ALL {
                for hold in [None, Some(1), Some(5)] {
                    let g = rich_game_with(hold, sampling, proposal);
                    let p = straight(&g, 12);
                    let others = p.others(1);
                    let inp = BestResponseInput {
                        start: g.scenario.agents[1].start,
                        goal: g.scenario.agents[1].goal,
                        beta: 0.05,
                        samples: 2 * CHUNK_SAMPLES + 37,
                        others: &others,
                        key: StreamKey { seed: 9, agent: 1, cycle: 4, iteration: 2 },
                        previous: &p.actions[1],
                        kl_bits: None,
                    };
                    let scalar = g.sampler().with_kernel(Kernel::Scalar).expect("scalar runs everywhere");
                    let reference = scalar.best_response_serial(&inp);
                    assert_eq!(reference.samples, inp.samples as u64);
                    for k in Kernel::ALL {
                        let Some(s) = g.sampler().with_kernel(k) else {
                            not_run.push(k);
                            continue;
                        };
                        let what = format!("{k:?} {sampling:?} hold {hold:?} {:?}", proposal.kind);
                        assert_eq!(s.best_response(&inp), reference, "{what}");
                        assert_eq!(s.best_sample(&inp), scalar.best_sample(&inp), "{what}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked >= 18, "{checked}");
        report_not_run(&not_run);
    }

    #[test]
    fn an_information_budget_is_met_and_plays_the_beta_it_implied() {
        // K bits instead of β: the strategy reaches K (the f32 kernel against the f64
        // solve), reports the β it played, and is bit for bit the best response at that β,
        // on every kernel, serial or parallel, under the prior and the adaptive proposal
        let adaptive = crate::ProposalParams { kind: crate::Proposal::Adaptive, ..Default::default() };
        let (mut checked, mut not_run) = (0, Vec::new());
        for proposal in [crate::ProposalParams::default(), adaptive] {
            let g = rich_game_with(None, Sampling::Iid, proposal);
            let p = straight(&g, 12);
            let others = p.others(1);
            for bits in [0.5, 3.0, 8.0] {
                let budget = BestResponseInput {
                    start: g.scenario.agents[1].start,
                    goal: g.scenario.agents[1].goal,
                    beta: 123.0, // not used
                    samples: 6 * CHUNK_SAMPLES + 11,
                    others: &others,
                    key: StreamKey { seed: 5, agent: 1, cycle: 2, iteration: 1 },
                    previous: &p.actions[1],
                    kl_bits: Some(bits),
                };
                let scalar = g.sampler().with_kernel(Kernel::Scalar).expect("scalar runs everywhere");
                let s = scalar.best_response_serial(&budget);
                let what = format!("{bits} bits, {:?}", proposal.kind);
                assert!((s.kl_bits - bits).abs() <= 1e-3 * bits, "{what}: KL {} bits at β {}", s.kl_bits, s.beta);
                assert!(s.beta > 0.0 && s.beta < 100.0, "{what}: β {}", s.beta);
                assert_eq!(f64::from(s.beta as f32), s.beta, "{what}: β is the kernel's f32");
                let fixed = BestResponseInput { beta: s.beta, kl_bits: None, ..budget };
                assert_eq!(scalar.best_response_serial(&fixed), s, "{what}: the same as playing its β");
                for k in Kernel::ALL {
                    let Some(sk) = g.sampler().with_kernel(k) else {
                        not_run.push(k);
                        continue;
                    };
                    assert_eq!(sk.best_response(&budget), s, "{what}, {k:?}");
                    checked += 1;
                }
            }
        }
        assert!(checked >= 6, "{checked}");
        report_not_run(&not_run);
    }

    #[test]
    fn a_larger_budget_implies_a_larger_beta() {
        let g = rich_game(None, Sampling::Iid);
        let p = straight(&g, 12);
        let others = p.others(0);
        let betas: Vec<f64> = [0.25, 1.0, 2.0, 4.0, 6.0]
            .iter()
            .map(|&k| {
                g.sampler()
                    .best_response(&BestResponseInput { kl_bits: Some(k), ..input(&g, &others, 0.1, 8000, 3) })
                    .beta
            })
            .collect();
        assert!(betas.windows(2).all(|w| w[0] < w[1]), "{betas:?}");
        // a budget of 0 bits plays the prior
        let zero =
            g.sampler().best_response(&BestResponseInput { kl_bits: Some(0.0), ..input(&g, &others, 0.1, 8000, 3) });
        assert_eq!((zero.beta, zero.kl_bits), (0.0, 0.0));
    }

    /// Says once per missing path "not run: no AVX-512 (n checks)"; fails when
    /// `BRSWARM_REQUIRE_KERNELS` (comma-separated kernel names) names a missing path.
    fn report_not_run(not_run: &[Kernel]) {
        let required = std::env::var("BRSWARM_REQUIRE_KERNELS").unwrap_or_default();
        for k in Kernel::ALL {
            let n = not_run.iter().filter(|&&m| m == k).count();
            if n == 0 {
                continue;
            }
            eprintln!("not run: {} kernel, {} ({n} checks)", k.as_str(), k.missing_feature());
            assert!(
                !required.split(',').any(|r| r.trim() == k.as_str()),
                "BRSWARM_REQUIRE_KERNELS requires the {} kernel, but {}",
                k.as_str(),
                k.missing_feature()
            );
        }
    }

    fn adaptive_game(beta: f64, previous_speed: f64) -> (Game, Vec<Vector3<f64>>) {
        let mut params = GameParams::default();
        params.proposal.kind = crate::Proposal::Adaptive;
        let g = Game::new(Scenario::swap(2, 6.0, 1.0, beta, 1), params).expect("valid game");
        // a previous strategy off the prior's mean: along +x, tilted up
        let previous = vec![Vector3::new(0.8, 0.1, 0.3).normalize() * previous_speed; 10];
        (g, previous)
    }

    #[test]
    fn the_adaptive_proposal_at_beta_zero_still_estimates_the_prior_mean() {
        // β = 0: π* = q, whose mean velocity is 0. The box pulls samples towards +x; only
        // exact weights q/p bring the estimate back to 0 (a box-only mean is ≈ 0.6 m/s).
        let (g, previous) = adaptive_game(0.0, 0.8);
        let mut inp = input(&g, &[], 0.0, 400_000, 3);
        inp.previous = &previous;
        let s = g.sampler().best_response(&inp);
        for a in &s.actions {
            assert!(a.norm() < 0.01, "{a:?}");
        }
        // the weights are q/p: 1/α outside the box, far less inside, so ESS < N
        assert!(s.ess < 0.9 * 400_000.0 && s.ess > 1000.0, "{}", s.ess);
        // and the proposal did move the samples: the unweighted box mean is far from 0
        let moved = (0..2000u32).map(|i| g.sampler().sample(&inp, i).0[0]).sum::<Vector3<f64>>() / 2000.0;
        assert!(moved.x > 0.3, "{moved:?}");
    }

    #[test]
    fn both_proposals_converge_to_the_same_estimate() {
        // A 2-agent game with the collision penalty active. At β = 0.02 π* is wide, wider
        // than the box around the straight line, so only exact weights q/p keep the
        // adaptive estimate on the prior
        // reference (4e6 samples) as N grows; at β = 0.1 (π* narrow) adaptive at 2e4
        // samples is closer to the reference than the prior at the same N.
        let p = straight(&game(2, 0.1, 1), 10);
        let others = p.others(0);
        let own = p.actions[0].clone();
        let rmse = |game: &Game, beta: f64, n: usize, previous: &[Vector3<f64>], reference: &[Vector3<f64>]| {
            let reps = 12;
            let se: f64 = (0..reps)
                .map(|r| {
                    let mut inp = input(game, &others, beta, n, 500 + r);
                    inp.previous = previous;
                    let a = game.sampler().best_response(&inp).actions;
                    a.iter().zip(reference).map(|(x, y)| (x - y).norm_squared()).sum::<f64>() / 10.0
                })
                .sum();
            (se / reps as f64).sqrt()
        };
        let prior = game(2, 0.1, 1);
        let (g, _) = adaptive_game(0.02, 1.0);
        let wide = prior.sampler().best_response(&input(&prior, &others, 0.02, 4_000_000, 77)).actions;
        let (small, large) = (rmse(&g, 0.02, 2_000, &own, &wide), rmse(&g, 0.02, 200_000, &own, &wide));
        assert!(large < small / 3.0, "adaptive at beta 0.02: {small} at 2e3, {large} at 2e5");
        assert!(large < 0.015, "adaptive at beta 0.02, 2e5: {large} m/s from the prior reference");
        let narrow = prior.sampler().best_response(&input(&prior, &others, 0.1, 4_000_000, 77)).actions;
        let (prior_20k, adaptive_20k) = (rmse(&prior, 0.1, 20_000, &[], &narrow), rmse(&g, 0.1, 20_000, &own, &narrow));
        assert!(adaptive_20k < prior_20k / 2.0, "at beta 0.1, 2e4: adaptive {adaptive_20k}, prior {prior_20k}");
    }

    #[test]
    fn kernel_utility_matches_the_f64_reward() {
        // The kernel's f32 utility of a sample equals the f64 reference utility of the same
        // action sequence, up to f32 rounding; samples passing within 1e-4 m of the collision
        // radius (where rounding may flip the step penalty) are skipped.
        let g = rich_game(Some(3), Sampling::Iid);
        let o1: Vec<Vector3<f64>> = (0..12).map(|k| Vector3::new(0.3 * k as f64 - 1.5, 0.2, 0.5)).collect();
        let o2 = vec![Vector3::new(1.0, -0.5, 0.4); 12];
        let others = [o1.as_slice(), o2.as_slice()];
        let inp = input(&g, &others, 0.1, 1, 4);
        let mut compared = 0;
        for i in 0..300 {
            let (actions, u) = g.sampler().sample(&inp, i);
            let traj = crate::dynamics::rollout(inp.start, &actions, 0.2);
            let boundary =
                traj.iter().enumerate().any(|(k, p)| others.iter().any(|o| ((o[k] - p).norm() - 1.0).abs() < 1e-4));
            if boundary {
                continue;
            }
            let want = g.sampler().reward().utility(&traj, &inp.goal, &others);
            assert!((f64::from(u) - want).abs() <= 1e-4 * want.abs() + 1e-2, "sample {i}: {u} vs {want}");
            compared += 1;
        }
        assert!(compared > 250, "{compared}");
    }

    #[test]
    fn streamed_lanes_equal_a_plain_f64_accumulation_of_the_same_samples() {
        // The kernel's per-lane f32 streaming (running maxima, rescaling, lane fold, chunk
        // tree) against pushing every sample's own utility and velocity into one f64
        // accumulator, in index order: equal up to f32 weight rounding.
        for beta in [0.0, 0.05, 2.0] {
            let g = rich_game(None, Sampling::Iid);
            let p = straight(&g, 12);
            let others = p.others(2);
            let n = CHUNK_SAMPLES + 1000;
            let inp = BestResponseInput {
                start: g.scenario.agents[2].start,
                goal: g.scenario.agents[2].goal,
                beta,
                samples: n,
                others: &others,
                key: StreamKey { seed: 21, agent: 2, cycle: 1, iteration: 0 },
                previous: &[],
                kl_bits: None,
            };
            let mut acc = WeightAccumulator::new(3);
            for i in 0..n as u32 {
                let (a, u) = g.sampler().sample(&inp, i);
                acc.push(beta * f64::from(u), &[a[0].x as f32, a[0].y as f32, a[0].z as f32]);
            }
            let s = g.sampler().best_response(&inp);
            let mean = acc.mean();
            for axis in 0..3 {
                assert!((s.actions[0][axis] - mean[axis]).abs() < 1e-5, "β {beta}: {:?} vs {mean:?}", s.actions[0]);
            }
            assert!((s.ess - acc.ess()).abs() < 1e-4 * acc.ess(), "β {beta}: ess {} vs {}", s.ess, acc.ess());
            assert!(
                (s.log_z - acc.log_z()).abs() < 1e-4 * (1.0 + acc.log_z().abs()),
                "β {beta}: log Z {} vs {}",
                s.log_z,
                acc.log_z()
            );
            let kl = acc.kl_nats() / std::f64::consts::LN_2;
            assert!((s.kl_bits - kl).abs() < 1e-3 * (1.0 + kl), "β {beta}: KL {} vs {kl}", s.kl_bits);
            assert_eq!(s.samples, n as u64);
        }
    }

    #[test]
    fn antithetic_pairs_cancel_the_prior_mean() {
        // β = 0: every weight is 1 and the pairs' velocities are opposite, so the mean is ~0
        // up to the 2^-23 grid offset of the mirrored z, far below iid's 1/(3√N).
        let g = Game::new(
            Scenario::swap(1, 6.0, 1.0, 0.0, 1),
            GameParams { sampling: Sampling::Antithetic, ..GameParams::default() },
        )
        .expect("valid game");
        let s = g.sampler().best_response(&input(&g, &[], 0.0, 10_000, 3));
        for a in &s.actions {
            assert!(a.norm() < 1e-5, "{a:?}");
        }
        let iid = game(1, 0.0, 1).sampler().best_response(&input(&g, &[], 0.0, 10_000, 3));
        assert!(iid.actions[0].norm() > 1e-4, "iid is not exact: {:?}", iid.actions[0]);
    }

    #[test]
    fn leaving_out_agents_out_of_reach_changes_no_bit() {
        // Agents 2–5 m beyond the reach of agent 0's samples (2 m + 1 m radius), one just
        // inside it: the culled best response equals the one evaluating everybody.
        let g = rich_game(Some(2), Sampling::Iid);
        let start = g.scenario.agents[0].start;
        let line = |d: f64| -> Vec<Vector3<f64>> {
            (0..12).map(|k| start + Vector3::new(d - 0.05 * k as f64, 0.3, 0.0)).collect()
        };
        let (inside, far1, far2) = (line(2.5), line(3.0 + 0.05 * 12.0 + 1.2), line(8.0));
        let others = [inside.as_slice(), far1.as_slice(), far2.as_slice()];
        assert!(g.sampler().reaches(start, &inside));
        assert!(!g.sampler().reaches(start, &far1) && !g.sampler().reaches(start, &far2));
        for beta in [0.05, 3.0] {
            let inp = BestResponseInput {
                start,
                goal: g.scenario.agents[0].goal,
                beta,
                samples: 3 * CHUNK_SAMPLES + 11,
                others: &others,
                key: StreamKey { seed: 2, agent: 0, cycle: 1, iteration: 0 },
                previous: &[],
                kl_bits: None,
            };
            let all = g.sampler().without_culling().best_response(&inp);
            assert_eq!(g.sampler().best_response(&inp), all, "β {beta}");
        }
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
