//! Rationality as an information budget: the β at which KL(π̂ ‖ q) is K bits.
//!
//! The paper's eq. 3 reads β as the price of information: the bounded-rational best
//! response π* ∝ q·exp(βU) is the strategy of highest expected utility among those at
//! most KL(π*‖q) away from the prior. A lab knows its budget in bits better than in
//! units of 1/utility, so an agent may be given K bits instead of β
//! (`agent.<i>.kl_bits`). One best response then draws its samples once, keeps each
//! sample's utility U_k and log-proposal correction c_k = −log p_k, and re-tilts those
//! same weights w_k ∝ exp(β·U_k + c_k) for any β without new samples:
//!
//! KL̂(β) = β·E_ŵ[U] − log Ẑ(β),  log Ẑ(β) = log((1/N)·Σ e^{β·U_k + c_k}),
//!
//! the accumulator's own estimate ([`crate::WeightAccumulator::kl_nats`]). Its derivative
//! is dKL̂/dβ = β·Var_ŵ(U) ≥ 0, so KL̂ grows with β from KL̂(0) ≈ 0 towards log N (all
//! weight on the best sample): a budget of log₂ N bits or more cannot be met by N samples,
//! and the solve then stops at [`MAX_BETA`]. [`solve_beta`] finds β by Newton's method
//! on ln β, kept inside a bracket (bisection where Newton leaves it), from the Gaussian
//! guess KL ≈ β²·Var_q(U)/2 — on a large sample first on a fixed subsample of
//! [`SUBSAMPLE`] samples, then from that β on all of them. Every sum runs in f64 over fixed blocks summed in order, so
//! the result depends on the samples only, never on the thread count.

use rayon::prelude::*;

/// Largest β a budget may imply (1/utility units): a budget still unmet there is out of
/// reach of the samples drawn, and the best response reports the KL it reached.
pub const MAX_BETA: f64 = 1e6;

/// Relative tolerance of the solve: |KL̂(β) − K| ≤ `KL_TOLERANCE`·K.
pub const KL_TOLERANCE: f64 = 1e-4;

/// Newton / bisection steps at most (each is one pass over the samples).
pub const MAX_SOLVE_STEPS: u32 = 60;

/// Samples per block of the f64 sums (the unit of parallel work of a pass).
const BLOCK: usize = 8192;

/// Size of the fixed subsample a large solve starts on (every `N / SUBSAMPLE`-th sample),
/// used from `4·SUBSAMPLE` samples on.
pub const SUBSAMPLE: usize = 8192;

/// The β a budget implied and what it reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BetaSolve {
    /// The β found (1/utility units), rounded to f32 precision: the kernel's β.
    pub beta: f64,
    /// KL̂(β) in nats, as the f64 solve computed it.
    pub kl_nats: f64,
    /// Passes over all the samples the solve took (the passes over a subsample it
    /// started on not counted).
    pub steps: u32,
}

/// One pass: the self-normalised moments of the utilities under the tilt β.
#[derive(Debug, Clone, Copy)]
struct Tilted {
    /// KL̂(β) (nats).
    kl: f64,
    /// Var_ŵ(U).
    var: f64,
}

/// Σ w, Σ w·v, Σ w·v² of one block, w = exp(β·v + c − c_max), v = U − U_max ≤ 0.
fn block_sums(u: &[f32], c: &[f32], beta: f64, u_max: f64, c_max: f64) -> [f64; 3] {
    let mut s = [0.0f64; 3];
    for (k, &uk) in u.iter().enumerate() {
        let ck = c.get(k).map_or(0.0, |&x| f64::from(x));
        let v = f64::from(uk) - u_max;
        if !(v.is_finite() && ck.is_finite()) {
            continue;
        }
        let w = (beta * v + ck - c_max).exp();
        s[0] += w;
        s[1] += w * v;
        s[2] += w * v * v;
    }
    s
}

struct Samples<'a> {
    parallel: bool,
    u: &'a [f32],
    c: &'a [f32],
    u_max: f64,
    c_max: f64,
    n: f64,
}

impl Samples<'_> {
    fn tilt(&self, beta: f64) -> Tilted {
        let sums = |(u, c): (&[f32], &[f32])| block_sums(u, c, beta, self.u_max, self.c_max);
        let blocks: Vec<[f64; 3]> = if !self.parallel {
            let c = |j: usize| self.c.get(j * BLOCK..((j + 1) * BLOCK).min(self.c.len())).unwrap_or(&[]);
            self.u.chunks(BLOCK).enumerate().map(|(j, u)| sums((u, c(j)))).collect()
        } else if self.c.is_empty() {
            self.u.par_chunks(BLOCK).map(|u| sums((u, &[]))).collect()
        } else {
            self.u.par_chunks(BLOCK).zip(self.c.par_chunks(BLOCK)).map(sums).collect()
        };
        // summed in block order: the same for any thread count
        let s = blocks.iter().fold([0.0f64; 3], |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2]]);
        if s[0] <= 0.0 || !s[0].is_finite() {
            return Tilted { kl: 0.0, var: 0.0 };
        }
        let mean = s[1] / s[0];
        let var = (s[2] / s[0] - mean * mean).max(0.0);
        // KL̂ = β·E[U] − log Ẑ with log Ẑ = β·U_max + c_max + ln(Σw / N)
        let kl = beta * mean - self.c_max - (s[0] / self.n).ln();
        Tilted { kl: kl.max(0.0), var }
    }
}

/// The β ≥ 0 at which the weighted sample (utilities `u`, log-proposal corrections `c`,
/// both in sample order; `c` empty under the prior) has KL̂(π̂ ‖ q) = `target_bits` bits,
/// within [`KL_TOLERANCE`]. A target of 0 (or no finite sample, or utilities all equal)
/// gives β = 0; a target beyond what the samples can reach (≥ log₂ N bits) gives
/// [`MAX_BETA`] and the KL reached there.
///
/// # Example
/// ```
/// use brswarm_game::kl_budget::solve_beta;
/// // utilities of 10 000 evenly spread samples on [0, 1]
/// let u: Vec<f32> = (0..10_000).map(|k| (k as f32 + 0.5) / 10_000.0).collect();
/// let s = solve_beta(&u, &[], 1.0);
/// assert!((s.kl_nats / std::f64::consts::LN_2 - 1.0).abs() < 1e-3);
/// // for U uniform on [0, 1], KL(β) = β·E[U] − log((e^β − 1)/β): 1 bit at β ≈ 5.26
/// assert!((s.beta - 5.26).abs() < 0.02, "{}", s.beta);
/// assert_eq!(solve_beta(&u, &[], 0.0).beta, 0.0);
/// ```
pub fn solve_beta(u: &[f32], c: &[f32], target_bits: f64) -> BetaSolve {
    solve_beta_on(u, c, target_bits, true)
}

/// [`solve_beta`], its passes in parallel on the current rayon pool or on the calling
/// thread only (the same result either way).
pub fn solve_beta_on(u: &[f32], c: &[f32], target_bits: f64, parallel: bool) -> BetaSolve {
    debug_assert!(c.is_empty() || c.len() == u.len());
    let target = target_bits.max(0.0) * std::f64::consts::LN_2;
    let finite = |k: usize| u[k].is_finite() && c.get(k).is_none_or(|x| x.is_finite());
    let (mut u_max, mut c_max) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for k in (0..u.len()).filter(|&k| finite(k)) {
        u_max = u_max.max(f64::from(u[k]));
        c_max = c_max.max(c.get(k).map_or(0.0, |&x| f64::from(x)));
    }
    let zero = BetaSolve { beta: 0.0, kl_nats: 0.0, steps: 0 };
    if target == 0.0 || !u_max.is_finite() {
        return zero;
    }
    let samples = Samples { parallel, u, c, u_max, c_max, n: u.len() as f64 };
    let cap = MAX_BETA.ln();
    // A large sample starts from the β of a fixed subsample (every s-th sample; it holds
    // the same distribution, so its root is near), which a pass or two on all the samples
    // polish: Newton converges fast near the root. A subsample that finds nothing (all its
    // utilities equal, or the budget out of its reach) leaves the full solve to start cold.
    let warm = (u.len() >= 4 * SUBSAMPLE)
        .then(|| {
            let s = u.len() / SUBSAMPLE;
            let us: Vec<f32> = u.iter().step_by(s).copied().collect();
            let cs: Vec<f32> = c.iter().step_by(s).copied().collect();
            solve_beta_on(&us, &cs, target_bits, parallel).beta
        })
        .filter(|&b| b > 0.0 && b.ln() < cap);
    let (mut x, mut steps, kl0) = match warm {
        Some(b) => (b.ln(), 0, 0.0),
        None => {
            let at_zero = samples.tilt(0.0);
            if at_zero.var <= 0.0 {
                // every utility the same: no β moves the strategy off the prior
                return BetaSolve { kl_nats: at_zero.kl, steps: 1, ..zero };
            }
            // the Gaussian guess KL ≈ β²·Var_q(U)/2
            ((2.0 * target / at_zero.var).sqrt().min(MAX_BETA).ln(), 1, at_zero.kl)
        }
    };
    // Newton on x = ln β: g(x) = KL̂(e^x) − K, g'(x) = β²·Var_ŵ(U), inside [lo, hi]; until
    // some β overshoots the budget, hi is the cap and the bracket grows towards it
    let (mut lo, mut hi, mut overshot) = (f64::NEG_INFINITY, cap, false);
    let mut best = BetaSolve { beta: 0.0, kl_nats: kl0, steps };
    while steps < MAX_SOLVE_STEPS {
        let beta = f64::from(x.exp() as f32);
        let t = samples.tilt(beta);
        steps += 1;
        if (t.kl - target).abs() < (best.kl_nats - target).abs() {
            best = BetaSolve { beta, kl_nats: t.kl, steps };
        }
        if (t.kl - target).abs() <= KL_TOLERANCE * target {
            break;
        }
        if t.kl < target {
            if x >= cap {
                // out of reach: MAX_BETA and the KL reached there
                best = BetaSolve { beta, kl_nats: t.kl, steps };
                break;
            }
            lo = x;
        } else {
            hi = x;
            overshot = true;
        }
        let slope = beta * beta * t.var;
        let newton = x - (t.kl - target) / slope;
        x = if !(slope > 0.0 && newton.is_finite() && newton > lo) {
            if overshot {
                if lo.is_finite() { 0.5 * (lo + hi) } else { x - 4.0_f64.ln() }
            } else {
                (x + 4.0_f64.ln()).min(cap)
            }
        } else if newton < hi {
            newton
        } else if overshot {
            0.5 * (lo + hi)
        } else {
            cap
        };
        if overshot && hi - lo < 1e-12 {
            break;
        }
    }
    BetaSolve { steps, ..best }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// KL of the tilted uniform on [0, 1] with density ∝ e^{βx} against U[0, 1] (nats).
    fn kl_uniform(beta: f64) -> f64 {
        let z = (beta.exp() - 1.0) / beta;
        let mean = beta.exp() / (beta.exp() - 1.0) - 1.0 / beta;
        beta * mean - z.ln()
    }

    fn evenly(n: usize) -> Vec<f32> {
        (0..n).map(|k| (k as f32 + 0.5) / n as f32).collect()
    }

    #[test]
    fn the_budget_is_met_and_matches_the_analytic_beta() {
        let u = evenly(50_000);
        for bits in [0.05, 0.5, 1.0, 2.0, 4.0] {
            let s = solve_beta(&u, &[], bits);
            let want = bits * std::f64::consts::LN_2;
            assert!((s.kl_nats - want).abs() <= KL_TOLERANCE * want, "{bits} bits: {}", s.kl_nats);
            // the analytic KL at the β found is the budget too (the sample is fine enough)
            assert!((kl_uniform(s.beta) - want).abs() < 2e-3 * want + 1e-4, "{bits} bits: β {}", s.beta);
            assert!(s.steps <= 12, "{bits} bits: {} steps", s.steps);
        }
    }

    #[test]
    fn a_large_sample_is_solved_from_its_subsample_in_few_passes() {
        // 2e5 utilities of a skewed, discrete-looking distribution (a hash of k), with
        // corrections: the budget is met on all samples, in at most 4 passes over them
        let n = 200_000u64;
        let u: Vec<f32> =
            (0..n).map(|k| ((k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) % 1000) as f32 * -0.05).collect();
        let c: Vec<f32> = (0..n).map(|k| if k % 3 == 0 { 0.3 } else { -0.1 }).collect();
        for bits in [0.5, 4.0, 8.0] {
            for corr in [&[][..], &c[..]] {
                let s = solve_beta(&u, corr, bits);
                let want = bits * std::f64::consts::LN_2;
                assert!((s.kl_nats - want).abs() <= KL_TOLERANCE * want, "{bits} bits: {s:?}");
                assert!(s.steps <= 4, "{bits} bits: {s:?}");
                assert_eq!(solve_beta_on(&u, corr, bits, false), s, "serial = parallel");
            }
        }
    }

    #[test]
    fn an_unreachable_budget_stops_at_max_beta() {
        // 100 samples can hold at most log2(100) = 6.6 bits
        let u = evenly(100);
        let s = solve_beta(&u, &[], 10.0);
        assert_eq!(s.beta, f64::from(MAX_BETA as f32));
        assert!(s.kl_nats <= (100f64).ln() + 1e-9 && s.kl_nats > 0.9 * (100f64).ln());
    }

    #[test]
    fn degenerate_samples_give_the_prior() {
        assert_eq!(solve_beta(&[1.0; 50], &[], 2.0).beta, 0.0);
        assert_eq!(solve_beta(&[f32::NAN; 50], &[], 2.0).beta, 0.0);
        assert_eq!(solve_beta(&[], &[], 2.0).beta, 0.0);
        assert_eq!(solve_beta(&[0.0, 1.0], &[], 0.0).beta, 0.0);
    }

    #[test]
    fn corrections_make_a_proposal_sample_meet_the_priors_budget() {
        // U(x) = x, x drawn from the proposal p(x) = 2x on [0, 1] (x = √v), with the
        // correction c = −log p: the same KL, hence the same β, as the uniform prior
        let n = 50_000;
        let x: Vec<f32> = (0..n).map(|k| (((k as f64 + 0.5) / n as f64).sqrt()) as f32).collect();
        let c: Vec<f32> = x.iter().map(|&x| -(2.0 * f64::from(x)).ln() as f32).collect();
        for bits in [0.5, 1.0, 2.0] {
            let s = solve_beta(&x, &c, bits);
            let want = bits * std::f64::consts::LN_2;
            assert!((s.kl_nats - want).abs() <= KL_TOLERANCE * want);
            assert!((kl_uniform(s.beta) - want).abs() < 1e-2 * want, "{bits} bits: β {}", s.beta);
        }
    }

    proptest! {
        #[test]
        fn kl_is_met_or_out_of_reach(us in prop::collection::vec(-50.0f32..50.0, 2..400), bits in 0.01f64..12.0) {
            let s = solve_beta(&us, &[], bits);
            let want = bits * std::f64::consts::LN_2;
            let distinct = us.iter().any(|&x| x != us[0]);
            prop_assert!(s.beta >= 0.0 && s.beta <= MAX_BETA);
            prop_assert!(s.kl_nats >= 0.0 && s.kl_nats <= (us.len() as f64).ln() + 1e-9);
            if distinct && s.beta < f64::from(MAX_BETA as f32) {
                prop_assert!((s.kl_nats - want).abs() <= KL_TOLERANCE * want, "{} vs {}", s.kl_nats, want);
            }
        }
    }
}
