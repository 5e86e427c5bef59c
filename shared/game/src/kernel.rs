//! The best-response kernel: draws, rolls out, scores and weights [`LANES`] samples at
//! a time in a structure-of-arrays f32 layout, streaming (nothing per sample is kept:
//! per lane a running maximum and the weighted sums), allocation-free per sample.
//!
//! Written once against [`Lanes`] and instantiated for the scalar, AVX2 and AVX-512
//! paths; [`Kernel::detect`] picks the widest one the CPU supports at run time. All
//! paths give bit-identical results (same operations in the same order, no FMA).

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
    /// Two 256-bit AVX2 registers per 16 lanes (x86-64 with AVX2).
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
            Self::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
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
    /// Start position (m).
    pub start: [f32; 3],
    /// Goal (m).
    pub goal: [f32; 3],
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
    /// Number of other agents.
    pub n_others: usize,
    /// Per step k and other agent j, `[(k * n_others + j) * 4 ..]`: −2·o_x, −2·o_y, −2·o_z
    /// (m) and |o|² − r² (m²) of the other's predicted position o and the collision
    /// penalty radius r, so that |p − o|² < r² ⟺ |p|² + (|o|² − r²) − 2 p·o < 0.
    pub pairs: &'a [f32],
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
}

/// Samples `first .. first + n` (n ≤ a few thousand) of a best response on `kernel`.
pub(crate) fn chunk(kernel: Kernel, inp: &KernelInput<'_>, first: u32, n: u32) -> WeightAccumulator {
    debug_assert!(kernel.is_available());
    match kernel {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: a `Kernel` reaches the sampler only after `is_available` (Sampler::new / with_kernel).
        Kernel::Avx512 => unsafe { chunk_avx512(inp, first, n) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Kernel::Avx2 => unsafe { chunk_avx2(inp, first, n) },
        _ => chunk_lanes::<Scalar>(inp, first, n),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn chunk_avx2(inp: &KernelInput<'_>, first: u32, n: u32) -> WeightAccumulator {
    chunk_lanes::<crate::simd::avx2::Avx2>(inp, first, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn chunk_avx512(inp: &KernelInput<'_>, first: u32, n: u32) -> WeightAccumulator {
    chunk_lanes::<crate::simd::avx512::Avx512>(inp, first, n)
}

/// The velocities (m/s, `[block][axis]`) of sample `index`, exactly as the kernel drew them.
pub(crate) fn sample_velocities(inp: &KernelInput<'_>, index: u32) -> Vec<f32> {
    let mut vel = [[0.0f32; LANES]; 3 * MAX_HORIZON];
    draw::<Scalar>(inp, [index; LANES], &mut vel[..inp.blocks * 3]);
    vel[..inp.blocks * 3].iter().map(|v| v[0]).collect()
}

/// The utility (f32, as the kernel computes it) of the velocities `vel` (m/s, `[block][axis]`).
pub(crate) fn sample_utility(inp: &KernelInput<'_>, vel: &[f32]) -> f32 {
    let lanes: Vec<[f32; LANES]> = vel.iter().map(|&v| [v; LANES]).collect();
    utility::<Scalar>(inp, &lanes)[0]
}

#[inline(always)]
fn chunk_lanes<S: Lanes>(inp: &KernelInput<'_>, first: u32, n: u32) -> WeightAccumulator {
    let dim = inp.blocks * 3;
    let zero = S::splat(0.0);
    let floor = S::splat(-200.0);
    let beta = S::splat(inp.beta);
    // per-chunk scratch (the per-sample loop below allocates nothing)
    let mut vel = vec![zero; dim];
    let mut sum = vec![zero; dim];
    let (mut s0, mut s1, mut s2) = (zero, zero, zero);
    let mut umax = S::splat(-f32::MAX);
    let mut best = S::splat_u(u32::MAX);
    let lane = S::lane_index();
    let mut base = 0u32;
    while base < n {
        let idx = S::add_u(S::splat_u(first.wrapping_add(base)), lane);
        let in_range = S::lt_i(lane, S::splat_u(n - base));
        draw::<S>(inp, idx, &mut vel[..dim]);
        let u = utility::<S>(inp, &vel[..dim]);
        let finite = S::and(S::lt(u, S::splat(f32::INFINITY)), S::gt(u, S::splat(f32::NEG_INFINITY)));
        let valid = S::and(in_range, finite);
        let better = S::and(valid, S::gt(u, umax));
        best = S::select_u(better, idx, best);
        let newmax = S::select(better, u, umax);
        if S::any(better) {
            // Rescale the lane's sums to the new maximum: nd = β(M_old − M_new) ≤ 0.
            // (Skipped when no lane's maximum moved: then nd = 0 and the scale is exactly 1.)
            let nd = S::max(S::mul(beta, S::sub(umax, newmax)), floor);
            let scale = math::exp::<S>(nd);
            // s1 = Σ w·(lw − m): shifting m by −nd adds nd·s0 before rescaling.
            s1 = S::mul(scale, S::add(s1, S::mul(nd, s0)));
            s0 = S::mul(s0, scale);
            s2 = S::mul(s2, S::mul(scale, scale));
            for s in &mut sum[..dim] {
                *s = S::mul(*s, scale);
            }
        }
        let d = S::select(valid, S::max(S::mul(beta, S::sub(u, newmax)), floor), zero);
        let w = S::select(valid, math::exp::<S>(d), zero);
        s1 = S::add(s1, S::mul(w, d));
        s0 = S::add(s0, w);
        s2 = S::add(s2, S::mul(w, w));
        for (s, &v) in sum[..dim].iter_mut().zip(&vel[..dim]) {
            *s = S::add(*s, S::mul(w, v));
        }
        umax = newmax;
        base += LANES as u32;
    }
    let sums: Vec<[f32; LANES]> = sum[..dim].iter().map(|&s| S::store(s)).collect();
    fold_lanes(inp, n, S::store(umax), S::store(s0), S::store(s1), S::store(s2), &sums, S::store_u(best))
}

/// Merges the 16 lanes' f32 sums (relative to each lane's own maximum utility) into
/// one f64 accumulator, lane by lane in order.
#[allow(clippy::too_many_arguments)]
fn fold_lanes(
    inp: &KernelInput<'_>,
    n: u32,
    umax: [f32; LANES],
    s0: [f32; LANES],
    s1: [f32; LANES],
    s2: [f32; LANES],
    sums: &[[f32; LANES]],
    best: [u32; LANES],
) -> WeightAccumulator {
    let beta = f64::from(inp.beta);
    let m_of = |l: usize| beta * f64::from(umax[l]);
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
    let (best_lw, best_x) = match best_lane {
        Some(l) => (m_of(l), sample_velocities(inp, best[l])),
        None => (f64::NEG_INFINITY, vec![0.0; sums.len()]),
    };
    debug_assert_eq!(sum.len(), best_x.len());
    WeightAccumulator { m, s0: t0, s1: t1, s2: t2, sum, best_lw, best: best_x, n: u64::from(n) }
}

/// Draws every velocity block of the lanes' samples `idx` into `vel` (m/s).
#[inline(always)]
fn draw<S: Lanes>(inp: &KernelInput<'_>, idx: S::I, vel: &mut [S::F]) {
    let lo = S::splat(inp.speed_min);
    let span = S::splat(inp.speed_max - inp.speed_min);
    let one = S::splat(1.0);
    let odd = S::nonzero_u(S::and_u(idx, S::splat_u(1)));
    let pair = S::shr_u::<1>(idx);
    for (b, v) in vel.chunks_exact_mut(3).enumerate() {
        let u0 = unit_lanes::<S>(uniform_bits::<S>(inp, idx, pair, odd, 3 * b, 0));
        let u1 = unit_lanes::<S>(uniform_bits::<S>(inp, idx, pair, odd, 3 * b + 1, 1));
        let u2 = unit_lanes::<S>(uniform_bits::<S>(inp, idx, pair, odd, 3 * b + 2, 2));
        let speed = S::add(lo, S::mul(span, u0));
        let z = S::sub(S::mul(S::splat(2.0), u1), one);
        let r = S::sqrt(S::max(S::sub(one, S::mul(z, z)), S::splat(0.0)));
        let (s, c) = math::sincos_turns::<S>(u2);
        let sr = S::mul(speed, r);
        v[0] = S::mul(sr, c);
        v[1] = S::mul(sr, s);
        v[2] = S::mul(speed, z);
    }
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
/// Per step the terms are counted (goal distance summed in metres, violations and near
/// agents counted as integers) and weighted once at the end.
#[inline(always)]
fn utility<S: Lanes>(inp: &KernelInput<'_>, vel: &[S::F]) -> S::F {
    let m = inp.reward;
    let dt = S::splat(inp.dt_s);
    let no = inp.n_others;
    let g = [S::splat(inp.goal[0]), S::splat(inp.goal[1]), S::splat(inp.goal[2])];
    let mut p = [S::splat(inp.start[0]), S::splat(inp.start[1]), S::splat(inp.start[2])];
    let mut dist = S::splat(0.0);
    let mut near = S::splat_u(0);
    let mut obstacle = S::splat_u(0);
    let mut bounds = S::splat_u(0);
    let mut floor = S::splat_u(0);
    for (b, v) in vel.chunks_exact(3).enumerate() {
        let d = [S::mul(dt, v[0]), S::mul(dt, v[1]), S::mul(dt, v[2])];
        for k in b * inp.hold..((b + 1) * inp.hold).min(inp.horizon) {
            p = [S::add(p[0], d[0]), S::add(p[1], d[1]), S::add(p[2], d[2])];
            let e = [S::sub(p[0], g[0]), S::sub(p[1], g[1]), S::sub(p[2], g[2])];
            dist = S::add(dist, S::sqrt(S::add(S::add(S::mul(e[0], e[0]), S::mul(e[1], e[1])), S::mul(e[2], e[2]))));
            for o in &m.obstacles {
                let inside = S::and(
                    S::and(
                        S::and(S::gt(p[0], S::splat(o[0])), S::lt(p[0], S::splat(o[3]))),
                        S::and(S::gt(p[1], S::splat(o[1])), S::lt(p[1], S::splat(o[4]))),
                    ),
                    S::and(S::gt(p[2], S::splat(o[2])), S::lt(p[2], S::splat(o[5]))),
                );
                obstacle = S::inc_u(obstacle, inside);
            }
            if let Some(b) = &m.bounds {
                let out = S::or(
                    S::or(
                        S::or(S::lt(p[0], S::splat(b[0])), S::gt(p[0], S::splat(b[3]))),
                        S::or(S::lt(p[1], S::splat(b[1])), S::gt(p[1], S::splat(b[4]))),
                    ),
                    S::or(S::lt(p[2], S::splat(b[2])), S::gt(p[2], S::splat(b[5]))),
                );
                bounds = S::inc_u(bounds, out);
            }
            if let Some(f) = m.floor_z_m {
                floor = S::inc_u(floor, S::lt(p[2], S::splat(f)));
            }
            let pp = S::add(S::add(S::mul(p[0], p[0]), S::mul(p[1], p[1])), S::mul(p[2], p[2]));
            for c in inp.pairs[k * no * 4..(k + 1) * no * 4].chunks_exact(4) {
                let t = S::add(
                    S::add(
                        S::add(S::add(pp, S::splat(c[3])), S::mul(p[0], S::splat(c[0]))),
                        S::mul(p[1], S::splat(c[1])),
                    ),
                    S::mul(p[2], S::splat(c[2])),
                );
                near = S::inc_u(near, S::lt(t, S::splat(0.0)));
            }
        }
    }
    let w = |x: f64| S::splat(x as f32);
    let mut u = S::mul(w(-m.params.goal_weight), dist);
    u = S::sub(u, S::mul(w(m.params.obstacle_penalty), S::to_f(obstacle)));
    u = S::sub(u, S::mul(w(m.params.bounds_penalty), S::to_f(bounds)));
    u = S::sub(u, S::mul(w(m.params.floor_penalty), S::to_f(floor)));
    S::sub(u, S::mul(S::splat(inp.collision_penalty), S::to_f(near)))
}
