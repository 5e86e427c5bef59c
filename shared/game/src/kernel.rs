//! The best-response kernel: draws, rolls out, scores and weights [`LANES`] samples at
//! a time in a structure-of-arrays f32 layout, streaming (nothing per sample is kept:
//! per lane a running maximum and the weighted sums), allocation-free per sample.
//!
//! Written once against [`Lanes`] and instantiated for the scalar, AVX2 and AVX-512
//! paths; [`Kernel::detect`] picks the widest one the CPU supports at run time. All
//! paths give bit-identical results (same operations in the same order, fused
//! multiply-adds included: one rounding on every path).

use crate::counter_rng::{CounterRng, mix_lanes, unit_lanes};
use crate::simd::scalar::Scalar;
use crate::simd::{LANES, Lanes, math};
use crate::{MAX_HORIZON, RewardModel, Sampling, WeightAccumulator};

/// The instruction set the kernel runs on.
///
/// # Example
/// ```
/// use brswarm_game::Kernel;
/// let k = Kernel::detect();
/// assert!(k.is_available());
/// assert!(Kernel::Scalar.is_available()); // the fallback runs everywhere
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kernel {
    /// Plain Rust on arrays of 16 lanes (any CPU; the reference path of the tests).
    Scalar,
    /// Two 256-bit AVX2 registers per 16 lanes (x86-64 with AVX2 and FMA).
    Avx2,
    /// One 512-bit register per 16 lanes (x86-64 with AVX-512F).
    Avx512,
}

impl Kernel {
    /// Every kernel, widest first.
    pub const ALL: [Kernel; 3] = [Kernel::Avx512, Kernel::Avx2, Kernel::Scalar];

    /// The widest kernel this CPU supports.
    pub fn detect() -> Self {
        Self::ALL.into_iter().find(|k| k.is_available()).unwrap_or(Self::Scalar)
    }

    /// True when this CPU can run the kernel.
    pub fn is_available(self) -> bool {
        match self {
            Self::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Why this CPU cannot run the kernel (for errors and "not run" notes).
    pub fn missing_feature(self) -> &'static str {
        match self {
            Self::Scalar => "runs on every CPU",
            Self::Avx2 => "this CPU lacks AVX2 or FMA",
            Self::Avx512 => "this CPU lacks AVX-512F",
        }
    }

    /// The kernel of a name (`scalar`, `avx2`, `avx512`), if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == name)
    }

    /// Name: `scalar`, `avx2` or `avx512`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Scalar => "scalar",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
        }
    }

    /// f32 lanes per register of this kernel (its arithmetic width; the scalar path's
    /// plain arrays are compiled to the x86-64 baseline SSE2, 4 lanes, 1 elsewhere).
    pub fn register_lanes(self) -> usize {
        match self {
            Self::Scalar if cfg!(target_arch = "x86_64") => 4,
            Self::Scalar => 1,
            Self::Avx2 => 8,
            Self::Avx512 => 16,
        }
    }
}

/// One best response laid out for the kernel (all f32, others as structure of arrays).
#[derive(Debug)]
pub(crate) struct KernelInput<'a> {
    /// Start position relative to the goal, start − goal (m): the kernel rolls out the
    /// offset e = p − g from the goal, so the goal distance is |e|.
    pub offset: [f32; 3],
    /// β, clamped to the f32 range.
    pub beta: f32,
    /// Time step (s).
    pub dt_s: f32,
    /// Horizon H (steps).
    pub horizon: usize,
    /// Steps per velocity block.
    pub hold: usize,
    /// Velocity blocks per sample.
    pub blocks: usize,
    /// Prior speed range (m/s).
    pub speed_min: f32,
    /// Prior speed range (m/s).
    pub speed_max: f32,
    /// The pairs of step k are `pairs[pair_index[k] .. pair_index[k + 1]]` (len H + 1).
    /// A step leaves out every other agent no sample can reach by then.
    pub pair_index: &'a [u32],
    /// Per pair (step k, other agent at o, goal g, penalty radius r): 2(g − o)
    /// (m) and r² − |g − o|² (m²), so that |p − o|² < r² ⟺ |e|² + 2e·(g − o) <
    /// r² − |g − o|² for the offset e = p − g.
    pub pairs: &'a [[f32; 4]],
    /// Obstacles relative to the goal, `[min − g, max − g]` (m).
    pub obstacles: &'a [[f32; 6]],
    /// Bounds relative to the goal (m), if any.
    pub bounds: Option<[f32; 6]>,
    /// Floor height relative to the goal, f − g_z (m), if any.
    pub floor_z: Option<f32>,
    /// Penalty per step per near agent.
    pub collision_penalty: f32,
    /// Static reward terms.
    pub reward: &'a RewardModel,
    /// Random numbers.
    pub rng: &'a CounterRng,
    /// Sampling scheme.
    pub sampling: Sampling,
    /// Per draw (random shift, Kronecker step) of [`Sampling::Rqmc`] (empty otherwise).
    pub qmc: &'a [[u32; 2]],
    /// The adaptive proposal, or `None` for the prior (the paper's estimator).
    pub proposal: Option<&'a ProposalBox>,
}

/// The adaptive proposal of one best response in the prior's unit coordinates: with
/// probability 1 − α a sample's uniforms are drawn from a box around the previous
/// strategy (each coordinate uniform on `[lo, lo + width)`, the azimuth wrapped around
/// the turn), else from the prior; every sample's log-weight carries −log p of the
/// mixture density p (relative to the prior's q = 1 on the unit cube).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ProposalBox {
    /// Probability of the box component, 1 − α.
    pub box_probability: f32,
    /// Per draw (3 per block: speed, z, azimuth), the box's lower edge in [0, 1).
    pub lo: Vec<f32>,
    /// Per draw, the box's centre (used for the wrapped azimuth test).
    pub centre: Vec<f32>,
    /// The box's width 2w in every coordinate (0 < 2w ≤ 1).
    pub width: f32,
    /// −log p of a sample inside the box: −log(α + (1 − α)/(2w)^D).
    pub corr_in: f32,
    /// −log p of a sample outside it: −log α.
    pub corr_out: f32,
}

/// What a chunk does with each sample's utility (a const parameter of the kernel, so
/// each mode compiles to its own loop).
pub(crate) mod mode {
    /// Compute the utility and weight the sample (the best response).
    pub const WEIGHT: u8 = 0;
    /// As [`WEIGHT`], and also store each sample's utility U and correction −log p
    /// (the information budget's first pass, `crate::kl_budget`).
    pub const RECORD: u8 = 1;
    /// Take each sample's utility from the stored ones instead of computing it (the
    /// budget's re-tilt: the same weights as [`WEIGHT`] bit for bit, without rollouts).
    pub const GIVEN: u8 = 2;
}

/// Per-sample utilities of a chunk (index k is sample `first + k`): read from `given` in
/// [`mode::GIVEN`], written to `u` and `corr` in [`mode::RECORD`].
#[derive(Debug, Default)]
pub(crate) struct ChunkUtilities<'a> {
    /// The stored utilities ([`mode::GIVEN`]).
    pub given: &'a [f32],
    /// Utility U of each sample (f32, as the kernel computed it; [`mode::RECORD`]).
    pub u: &'a mut [f32],
    /// Log-weight correction −log p of each sample (0 under the prior; [`mode::RECORD`]).
    pub corr: &'a mut [f32],
}

/// Samples `first .. first + n` (n ≤ a few thousand) of a best response on `kernel`.
pub(crate) fn chunk(kernel: Kernel, inp: &KernelInput<'_>, first: u32, n: u32) -> WeightAccumulator {
    chunk_with::<{ mode::WEIGHT }>(kernel, inp, first, n, ChunkUtilities::default())
}

/// [`chunk`] in mode `MODE`, with the chunk's utilities `io` (`n` long, or empty in
/// [`mode::WEIGHT`]).
pub(crate) fn chunk_with<const MODE: u8>(
    kernel: Kernel,
    inp: &KernelInput<'_>,
    first: u32,
    n: u32,
    io: ChunkUtilities<'_>,
) -> WeightAccumulator {
    debug_assert!(kernel.is_available());
    debug_assert!(MODE != mode::GIVEN || io.given.len() == n as usize);
    debug_assert!(MODE != mode::RECORD || (io.u.len() == n as usize && io.corr.len() == n as usize));
    match kernel {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: a `Kernel` reaches the sampler only after `is_available` (Sampler::new / with_kernel).
        Kernel::Avx512 => unsafe { chunk_avx512::<MODE>(inp, first, n, io) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Kernel::Avx2 => unsafe { chunk_avx2::<MODE>(inp, first, n, io) },
        _ => chunk_lanes::<Scalar, MODE>(inp, first, n, io),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn chunk_avx2<const MODE: u8>(inp: &KernelInput<'_>, first: u32, n: u32, io: ChunkUtilities<'_>) -> WeightAccumulator {
    chunk_lanes::<crate::simd::avx2::Avx2, MODE>(inp, first, n, io)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn chunk_avx512<const MODE: u8>(
    inp: &KernelInput<'_>,
    first: u32,
    n: u32,
    io: ChunkUtilities<'_>,
) -> WeightAccumulator {
    chunk_lanes::<crate::simd::avx512::Avx512, MODE>(inp, first, n, io)
}

/// Samples `first .. first + n` on the counting path (scalar results, every lane
/// operation tallied in [`crate::simd::counting`]).
pub(crate) fn chunk_counting(inp: &KernelInput<'_>, first: u32, n: u32) -> WeightAccumulator {
    chunk_lanes::<crate::simd::counting::Counting, { mode::WEIGHT }>(inp, first, n, ChunkUtilities::default())
}

/// The velocities (m/s, `[block][axis]`) of sample `index`, exactly as the kernel drew them.
pub(crate) fn sample_velocities(inp: &KernelInput<'_>, index: u32) -> Vec<f32> {
    samples_velocities(inp, index, 1)
}

/// The velocities (m/s, `[sample][block][axis]`, flattened) of samples `first..first + n`,
/// exactly as the kernel drew them, [`LANES`] samples at a time.
pub(crate) fn samples_velocities(inp: &KernelInput<'_>, first: u32, n: u32) -> Vec<f32> {
    let per = inp.blocks * 3;
    let mut out = Vec::with_capacity(n as usize * per);
    let mut vel = [[0.0f32; LANES]; 3 * MAX_HORIZON];
    let mut at = first;
    while at < first + n {
        let idx: [u32; LANES] = std::array::from_fn(|l| at.saturating_add(l as u32));
        draw::<Scalar>(inp, idx, &mut vel[..per]);
        let lanes = ((first + n - at) as usize).min(LANES);
        for l in 0..lanes {
            out.extend(vel[..per].iter().map(|v| v[l]));
        }
        at = at.saturating_add(LANES as u32);
    }
    out
}

/// The utility (f32, as the kernel computes it) of the velocities `vel` (m/s, `[block][axis]`).
pub(crate) fn sample_utility(inp: &KernelInput<'_>, vel: &[f32]) -> f32 {
    let lanes: Vec<[f32; LANES]> = vel.iter().map(|&v| [v; LANES]).collect();
    utility::<Scalar>(inp, &lanes)[0]
}

#[inline(always)]
fn chunk_lanes<S: Lanes, const MODE: u8>(
    inp: &KernelInput<'_>,
    first: u32,
    n: u32,
    io: ChunkUtilities<'_>,
) -> WeightAccumulator {
    let dim = inp.blocks * 3;
    let zero = S::splat(0.0);
    let floor = S::splat(-200.0);
    let beta = S::splat(inp.beta);
    // per-chunk scratch (the per-sample loop below allocates nothing)
    let mut batch_vel = vec![zero; BATCH * dim];
    let mut batch_corr = [zero; BATCH];
    let mut batch_u = [zero; BATCH];
    let mut sum = vec![zero; dim];
    let (mut s0, mut s1, mut s2) = (zero, zero, zero);
    let mut umax = S::splat(-f32::MAX);
    let mut best = S::splat_u(u32::MAX);
    let lane = S::lane_index();
    let mut base = 0u32;
    while base < n {
        // A batch of up to BATCH groups of LANES samples: first every group's draw and
        // rollout (independent of each other, so the core overlaps them), then their
        // weights in sample order (one running maximum per lane, as sample by sample).
        let groups = ((n - base) as usize).div_ceil(LANES).min(BATCH);
        for g in 0..groups {
            let idx = S::add_u(S::splat_u(first.wrapping_add(base + (g * LANES) as u32)), lane);
            let vel = &mut batch_vel[g * dim..(g + 1) * dim];
            batch_corr[g] = draw::<S>(inp, idx, vel);
            if MODE != mode::GIVEN {
                batch_u[g] = utility::<S>(inp, vel);
            }
        }
        for g in 0..groups {
            let idx = S::add_u(S::splat_u(first.wrapping_add(base)), lane);
            let in_range = S::lt_i(lane, S::splat_u(n - base));
            let vel = &batch_vel[g * dim..(g + 1) * dim];
            let corr = batch_corr[g];
            let live = (n - base).min(LANES as u32) as usize;
            let at = base as usize;
            let u = if MODE == mode::GIVEN {
                let mut given = [0.0f32; LANES];
                given[..live].copy_from_slice(&io.given[at..at + live]);
                S::load(&given)
            } else {
                batch_u[g]
            };
            if MODE == mode::RECORD {
                io.u[at..at + live].copy_from_slice(&S::store(u)[..live]);
                io.corr[at..at + live].copy_from_slice(&S::store(corr)[..live]);
            }
            // log-weight βU − log p (p = 1, corr = 0, under the prior)
            let score = S::fma(beta, u, corr);
            let finite = S::and(S::lt(score, S::splat(f32::INFINITY)), S::gt(score, S::splat(f32::NEG_INFINITY)));
            let valid = S::and(in_range, finite);
            let better = S::and(valid, S::gt(score, umax));
            best = S::select_u(better, idx, best);
            let newmax = S::select(better, score, umax);
            if S::any(better) {
                // Rescale the lane's sums to the new maximum: nd = M_old − M_new ≤ 0.
                // (Skipped when no lane's maximum moved: then nd = 0 and the scale is exactly 1.)
                let nd = S::max(S::sub(umax, newmax), floor);
                let scale = math::exp::<S>(nd);
                // s1 = Σ w·(βU − m): shifting m by −nd adds nd·s0 before rescaling.
                s1 = S::mul(scale, S::fma(nd, s0, s1));
                s0 = S::mul(s0, scale);
                s2 = S::mul(s2, S::mul(scale, scale));
                for s in &mut sum[..dim] {
                    *s = S::mul(*s, scale);
                }
            }
            let d = S::select(valid, S::max(S::sub(score, newmax), floor), zero);
            let w = S::select(valid, math::exp::<S>(d), zero);
            // βU − m = d − corr
            s1 = S::fma(w, S::sub(d, corr), s1);
            s0 = S::add(s0, w);
            s2 = S::fma(w, w, s2);
            for (s, &v) in sum[..dim].iter_mut().zip(vel) {
                *s = S::fma(w, v, *s);
            }
            umax = newmax;
            base += LANES as u32;
        }
    }
    let sums: Vec<[f32; LANES]> = sum[..dim].iter().map(|&s| S::store(s)).collect();
    let (mut acc, best_index) =
        fold_lanes(n, S::store(umax), S::store(s0), S::store(s1), S::store(s2), &sums, S::store_u(best));
    if let Some(i) = best_index {
        // the best sample's velocities, drawn again on this path (every path draws alike)
        let mut vel = vec![zero; dim];
        draw::<S>(inp, S::splat_u(i), &mut vel);
        acc.best = vel.iter().map(|&v| S::store(v)[0]).collect();
    }
    acc
}

/// Groups of [`LANES`] samples a chunk draws and rolls out before it weights them: the
/// groups' draws and rollouts are independent, so the core overlaps one group's
/// dependency chains (draw → rollout → utility) with the next group's work.
const BATCH: usize = 8;

/// Merges the 16 lanes' f32 sums (relative to each lane's own maximum log-weight) into
/// one f64 accumulator, lane by lane in order. `s1` carries Σ w·(βU − m), so the
/// accumulator's S1 is Σ w·βU under every proposal (what KL(π̂ ‖ q) needs). Returns
/// the accumulator without the best sample's velocities (zeros), and that sample's index
/// (`None` when no sample had a finite weight).
#[allow(clippy::too_many_arguments)]
fn fold_lanes(
    n: u32,
    umax: [f32; LANES],
    s0: [f32; LANES],
    s1: [f32; LANES],
    s2: [f32; LANES],
    sums: &[[f32; LANES]],
    best: [u32; LANES],
) -> (WeightAccumulator, Option<u32>) {
    // each lane's maximum log-weight (βU − log p, as the lane computed it in f32)
    let m_of = |l: usize| f64::from(umax[l]);
    let live: Vec<usize> = (0..LANES).filter(|&l| s0[l] > 0.0).collect();
    let m = live.iter().map(|&l| m_of(l)).fold(f64::NEG_INFINITY, f64::max);
    let (mut t0, mut t1, mut t2) = (0.0f64, 0.0f64, 0.0f64);
    let mut sum = vec![0.0f64; sums.len()];
    let mut best_lane: Option<usize> = None;
    for &l in &live {
        let ml = m_of(l);
        let e = (ml - m).exp();
        t0 += f64::from(s0[l]) * e;
        t1 += (f64::from(s1[l]) + ml * f64::from(s0[l])) * e;
        t2 += f64::from(s2[l]) * e * e;
        for (t, s) in sum.iter_mut().zip(sums) {
            *t += f64::from(s[l]) * e;
        }
        if best_lane.is_none_or(|b| umax[l] > umax[b]) {
            best_lane = Some(l);
        }
    }
    let best_lw = best_lane.map_or(f64::NEG_INFINITY, m_of);
    let best_x = vec![0.0; sums.len()];
    let acc = WeightAccumulator { m, s0: t0, s1: t1, s2: t2, sum, best_lw, best: best_x, n: u64::from(n) };
    (acc, best_lane.map(|l| best[l]))
}

/// Draws every velocity block of the lanes' samples `idx` into `vel` (m/s); returns the
/// log-weight correction −log p(u) of the proposal (0 under the prior).
#[inline(always)]
fn draw<S: Lanes>(inp: &KernelInput<'_>, idx: S::I, vel: &mut [S::F]) -> S::F {
    let lo = S::splat(inp.speed_min);
    let span = S::splat(inp.speed_max - inp.speed_min);
    let one = S::splat(1.0);
    let odd = S::nonzero_u(S::and_u(idx, S::splat_u(1)));
    let pair = S::shr_u::<1>(idx);
    // the proposal's component of each lane: the box with probability 1 − α
    let from_box = inp.proposal.map(|p| {
        let [k0, k1] = inp.rng.key(3 * inp.blocks);
        S::lt(unit_lanes::<S>(mix_lanes::<S>(idx, k0, k1)), S::splat(p.box_probability))
    });
    // lanes whose uniforms all lie in the box so far (every lane before the first block)
    let mut inside = from_box.map(|_| S::lt(S::splat(0.0), one));
    for (b, v) in vel.chunks_exact_mut(3).enumerate() {
        let mut u0 = unit_lanes::<S>(uniform_bits::<S>(inp, idx, pair, odd, 3 * b, 0));
        let mut u1 = unit_lanes::<S>(uniform_bits::<S>(inp, idx, pair, odd, 3 * b + 1, 1));
        let mut u2 = unit_lanes::<S>(uniform_bits::<S>(inp, idx, pair, odd, 3 * b + 2, 2));
        if let (Some(p), Some(from_box), Some(inside)) = (inp.proposal, from_box, inside.as_mut()) {
            (u0, u1, u2) = proposal_block::<S>(p, 3 * b, from_box, inside, [u0, u1, u2]);
        }
        let speed = S::fma(span, u0, lo);
        let z = S::fma(S::splat(2.0), u1, S::splat(-1.0));
        let r = S::sqrt(S::max(S::fnma(z, z, one), S::splat(0.0)));
        let (s, c) = math::sincos_turns::<S>(u2);
        let sr = S::mul(speed, r);
        v[0] = S::mul(sr, c);
        v[1] = S::mul(sr, s);
        v[2] = S::mul(speed, z);
    }
    match (inp.proposal, inside) {
        (Some(p), Some(inside)) => S::select(inside, S::splat(p.corr_in), S::splat(p.corr_out)),
        _ => S::splat(0.0),
    }
}

/// One block's uniforms `u` under the proposal: moved into the box (draws `d ..= d + 2`)
/// in the lanes `from_box`; `inside` keeps only the lanes whose uniforms lie in the box.
#[inline(always)]
fn proposal_block<S: Lanes>(
    p: &ProposalBox,
    d: usize,
    from_box: S::M,
    inside: &mut S::M,
    u: [S::F; 3],
) -> (S::F, S::F, S::F) {
    let width = S::splat(p.width);
    let one = S::splat(1.0);
    let half = S::splat(0.5);
    let mut out = u;
    let mut lane_in: Option<S::M> = None;
    for (c, (o, &x)) in out.iter_mut().zip(&u).enumerate() {
        let lo = S::splat(p.lo[d + c]);
        let mut boxed = S::fma(width, x, lo);
        let within = if c == 2 {
            // the azimuth wraps around the turn: the box may straddle 0
            boxed = S::select(S::lt(boxed, one), boxed, S::sub(boxed, one));
            let mut delta = S::sub(x, S::splat(p.centre[d + c]));
            delta = S::select(S::gt(delta, half), S::sub(delta, one), delta);
            delta = S::select(S::lt(delta, S::neg(half)), S::add(delta, one), delta);
            let w = S::mul(half, width);
            S::and(S::lt(delta, w), S::gt(delta, S::neg(w)))
        } else {
            S::and(S::gt(x, lo), S::lt(x, S::add(lo, width)))
        };
        lane_in = Some(lane_in.map_or(within, |m| S::and(m, within)));
        *o = S::select(from_box, boxed, x);
    }
    if let Some(m) = lane_in {
        // a lane drawn from the box is in it by construction (also at a rounded edge)
        *inside = S::and(*inside, S::or(from_box, m));
    }
    (out[0], out[1], out[2])
}

/// The random bits of draw `d` (component `c` of its block) of the lanes' samples `idx`
/// (`pair` = idx / 2, `odd` = idx is odd) under the sampling scheme.
#[inline(always)]
fn uniform_bits<S: Lanes>(inp: &KernelInput<'_>, idx: S::I, pair: S::I, odd: S::M, d: usize, c: usize) -> S::I {
    match inp.sampling {
        Sampling::Iid => {
            let [k0, k1] = inp.rng.key(d);
            mix_lanes::<S>(idx, k0, k1)
        }
        Sampling::Antithetic => {
            let [k0, k1] = inp.rng.key(d);
            let h = mix_lanes::<S>(pair, k0, k1);
            match c {
                // the odd sample of a pair: same speed, z ↦ −z, azimuth + π
                1 => S::select_u(odd, S::xor_u(h, S::splat_u(u32::MAX)), h),
                2 => S::select_u(odd, S::add_u(h, S::splat_u(1 << 31)), h),
                _ => h,
            }
        }
        Sampling::Rqmc => {
            let [shift, alpha] = inp.qmc[d];
            S::add_u(S::splat_u(shift), S::mul_u(idx, S::splat_u(alpha)))
        }
    }
}

/// U = Σ_k r(p_k) of the lanes' samples with velocities `vel` (m/s, `[block][axis]`).
///
/// The rollout keeps the offset e = p − g from the goal: the goal distance is |e| and
/// the pair test against an other at o is |e|² + 2e·(g − o) < r² − |g − o|², three fused
/// multiply-adds from the |e|² the distance needed anyway. Per step the terms are
/// counted (goal distance summed in metres, violations and near agents counted as
/// integers) and weighted once at the end.
#[inline(always)]
fn utility<S: Lanes>(inp: &KernelInput<'_>, vel: &[S::F]) -> S::F {
    let m = inp.reward;
    let dt = S::splat(inp.dt_s);
    let start = [S::splat(inp.offset[0]), S::splat(inp.offset[1]), S::splat(inp.offset[2])];
    // The goal distance, the floor and the pairs in one pass over the steps; the static
    // obstacles and the bounds, when there are any, in a second pass over the same
    // offsets (the same additions in the same order), so that the common case keeps
    // fewer values live.
    let mut e = start;
    let mut dist = S::splat(0.0);
    let mut near = S::splat_u(0);
    let mut floor = S::splat_u(0);
    let floor_z = inp.floor_z.map(S::splat);
    for (b, v) in vel.chunks_exact(3).enumerate() {
        let d = [S::mul(dt, v[0]), S::mul(dt, v[1]), S::mul(dt, v[2])];
        for k in b * inp.hold..((b + 1) * inp.hold).min(inp.horizon) {
            e = [S::add(e[0], d[0]), S::add(e[1], d[1]), S::add(e[2], d[2])];
            let ee = S::fma(e[2], e[2], S::fma(e[1], e[1], S::mul(e[0], e[0])));
            dist = S::add(dist, S::sqrt(ee));
            if let Some(f) = floor_z {
                floor = S::inc_u(floor, S::lt(e[2], f));
            }
            for c in &inp.pairs[inp.pair_index[k] as usize..inp.pair_index[k + 1] as usize] {
                let t = S::fma(e[2], S::splat(c[2]), S::fma(e[1], S::splat(c[1]), S::fma(e[0], S::splat(c[0]), ee)));
                near = S::inc_u(near, S::lt(t, S::splat(c[3])));
            }
        }
    }
    let mut obstacle = S::splat_u(0);
    let mut bounds = S::splat_u(0);
    if !inp.obstacles.is_empty() || inp.bounds.is_some() {
        let mut e = start;
        for (b, v) in vel.chunks_exact(3).enumerate() {
            let d = [S::mul(dt, v[0]), S::mul(dt, v[1]), S::mul(dt, v[2])];
            for _ in b * inp.hold..((b + 1) * inp.hold).min(inp.horizon) {
                e = [S::add(e[0], d[0]), S::add(e[1], d[1]), S::add(e[2], d[2])];
                for o in inp.obstacles {
                    let inside = S::and(
                        S::and(
                            S::and(S::gt(e[0], S::splat(o[0])), S::lt(e[0], S::splat(o[3]))),
                            S::and(S::gt(e[1], S::splat(o[1])), S::lt(e[1], S::splat(o[4]))),
                        ),
                        S::and(S::gt(e[2], S::splat(o[2])), S::lt(e[2], S::splat(o[5]))),
                    );
                    obstacle = S::inc_u(obstacle, inside);
                }
                if let Some(b) = &inp.bounds {
                    let out = S::or(
                        S::or(
                            S::or(S::lt(e[0], S::splat(b[0])), S::gt(e[0], S::splat(b[3]))),
                            S::or(S::lt(e[1], S::splat(b[1])), S::gt(e[1], S::splat(b[4]))),
                        ),
                        S::or(S::lt(e[2], S::splat(b[2])), S::gt(e[2], S::splat(b[5]))),
                    );
                    bounds = S::inc_u(bounds, out);
                }
            }
        }
    }
    let w = |x: f64| S::splat(x as f32);
    let mut u = S::mul(w(-m.params.goal_weight), dist);
    u = S::fnma(w(m.params.obstacle_penalty), S::to_f(obstacle), u);
    u = S::fnma(w(m.params.bounds_penalty), S::to_f(bounds), u);
    u = S::fnma(w(m.params.floor_penalty), S::to_f(floor), u);
    S::fnma(S::splat(inp.collision_penalty), S::to_f(near), u)
}
