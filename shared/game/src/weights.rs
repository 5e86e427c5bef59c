//! Streaming self-normalised importance weights with log-sum-exp.
//!
//! Keeps, for samples x_k with log-weights l_k = β·U_k, the running maximum m and
//! S0 = Σ e^{l_k − m}, S1 = Σ e^{l_k − m} l_k, S2 = Σ e^{2(l_k − m)} and
//! Σ e^{l_k − m} x_k, so nothing overflows and no sample is stored.

/// Accumulates weighted samples of a fixed dimension.
///
/// # Example
/// ```
/// use brswarm_game::WeightAccumulator;
/// let mut acc = WeightAccumulator::new(1);
/// acc.push(0.0, &[1.0]);
/// acc.push(0.0, &[3.0]);
/// assert_eq!(acc.mean(), vec![2.0]);    // equal weights: plain mean
/// assert_eq!(acc.ess(), 2.0);
/// acc.push(1000.0, &[7.0]);             // dominates without overflowing
/// assert!((acc.mean()[0] - 7.0).abs() < 1e-9);
/// assert_eq!(acc.best(), &[7.0]);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct WeightAccumulator {
    /// The largest finite log-weight m so far (−∞ when none).
    pub(crate) m: f64,
    /// S0 = Σ e^{l−m}.
    pub(crate) s0: f64,
    /// S1 = Σ e^{l−m}·l.
    pub(crate) s1: f64,
    /// S2 = Σ e^{2(l−m)}.
    pub(crate) s2: f64,
    /// Σ e^{l−m}·x, one entry per dimension.
    pub(crate) sum: Vec<f64>,
    /// Log-weight of the best sample.
    pub(crate) best_lw: f64,
    /// The best sample (as long as `sum`).
    pub(crate) best: Vec<f32>,
    /// Samples pushed.
    pub(crate) n: u64,
}

impl WeightAccumulator {
    /// An empty accumulator for samples of dimension `dim`.
    pub fn new(dim: usize) -> Self {
        Self {
            m: f64::NEG_INFINITY,
            s0: 0.0,
            s1: 0.0,
            s2: 0.0,
            sum: vec![0.0; dim],
            best_lw: f64::NEG_INFINITY,
            best: vec![0.0; dim],
            n: 0,
        }
    }

    /// Adds sample `x` with log-weight `lw`. A non-finite `lw` is counted but has weight 0.
    #[inline]
    pub fn push(&mut self, lw: f64, x: &[f32]) {
        debug_assert_eq!(x.len(), self.sum.len());
        self.n += 1;
        if !lw.is_finite() {
            return;
        }
        if lw > self.m {
            let scale = (self.m - lw).exp();
            self.s0 *= scale;
            self.s1 *= scale;
            self.s2 *= scale * scale;
            for s in &mut self.sum {
                *s *= scale;
            }
            self.m = lw;
        }
        let w = (lw - self.m).exp();
        self.s0 += w;
        self.s1 += w * lw;
        self.s2 += w * w;
        for (s, &v) in self.sum.iter_mut().zip(x) {
            *s += w * f64::from(v);
        }
        if lw > self.best_lw {
            self.best_lw = lw;
            self.best.copy_from_slice(x);
        }
    }

    /// Merges `other` into `self` (the result is the same as pushing its samples).
    /// Merging in a fixed order keeps results independent of thread count.
    pub fn merge(&mut self, other: &Self) {
        self.n += other.n;
        if other.s0 == 0.0 {
            return;
        }
        let m = self.m.max(other.m);
        let a = (self.m - m).exp();
        let b = (other.m - m).exp();
        self.s0 = self.s0 * a + other.s0 * b;
        self.s1 = self.s1 * a + other.s1 * b;
        self.s2 = self.s2 * a * a + other.s2 * b * b;
        for (s, o) in self.sum.iter_mut().zip(&other.sum) {
            *s = *s * a + o * b;
        }
        self.m = m;
        if other.best_lw > self.best_lw {
            self.best_lw = other.best_lw;
            self.best.copy_from_slice(&other.best);
        }
    }

    /// Samples pushed, including those with non-finite log-weight.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The self-normalised weighted mean Σ w x / Σ w (zeros when empty).
    pub fn mean(&self) -> Vec<f64> {
        if self.s0 == 0.0 {
            return vec![0.0; self.sum.len()];
        }
        self.sum.iter().map(|s| s / self.s0).collect()
    }

    /// Effective sample size (Σw)² / Σw², in [1, N].
    pub fn ess(&self) -> f64 {
        if self.s2 == 0.0 { 0.0 } else { self.s0 * self.s0 / self.s2 }
    }

    /// log Ẑ = log((1/N) Σ e^{l_k}) (nats).
    pub fn log_z(&self) -> f64 {
        if self.n == 0 || self.s0 == 0.0 {
            return f64::NEG_INFINITY;
        }
        self.m + self.s0.ln() - (self.n as f64).ln()
    }

    /// KL(π̂ ‖ q) of the weighted sample against the uniform one, in nats:
    /// E_π̂[l] − log Ẑ, in [0, log N].
    pub fn kl_nats(&self) -> f64 {
        if self.s0 == 0.0 {
            return 0.0;
        }
        (self.s1 / self.s0 - self.log_z()).max(0.0)
    }

    /// The sample with the largest log-weight.
    pub fn best(&self) -> &[f32] {
        &self.best
    }

    /// The largest log-weight seen.
    pub fn best_log_weight(&self) -> f64 {
        self.best_lw
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Exponentially tilted mean of U[0, 1] with density ∝ e^{λx}.
    fn tilted_mean(lambda: f64) -> f64 {
        if lambda.abs() < 1e-9 { 0.5 } else { lambda.exp() / (lambda.exp() - 1.0) - 1.0 / lambda }
    }

    #[test]
    fn linear_utility_gives_the_analytic_tilted_mean() {
        // Uniform prior on [0, 1], U(x) = c x, β = 1: π*(x) ∝ e^{c x}.
        for &c in &[-5.0, -1.0, 0.5, 3.0, 8.0] {
            let mut acc = WeightAccumulator::new(1);
            let n = 200_000;
            for k in 0..n {
                // stratified uniform points: deterministic, error O(1/n)
                let x = (k as f64 + 0.5) / n as f64;
                acc.push(c * x, &[x as f32]);
            }
            let want = tilted_mean(c);
            assert!((acc.mean()[0] - want).abs() < 1e-4, "c = {c}: {} vs {want}", acc.mean()[0]);
            // log Z = log ∫ e^{cx} dx = log((e^c − 1)/c)
            let log_z = ((c.exp() - 1.0) / c).ln();
            assert!((acc.log_z() - log_z).abs() < 1e-4);
        }
    }

    proptest! {
        #[test]
        fn merge_equals_sequential(lws in prop::collection::vec(-50.0..50.0f64, 1..200), split in 0usize..200) {
            let split = split.min(lws.len());
            let mut all = WeightAccumulator::new(1);
            let mut a = WeightAccumulator::new(1);
            let mut b = WeightAccumulator::new(1);
            for (k, &l) in lws.iter().enumerate() {
                let x = [k as f32];
                all.push(l, &x);
                if k < split { a.push(l, &x) } else { b.push(l, &x) }
            }
            a.merge(&b);
            prop_assert!((a.mean()[0] - all.mean()[0]).abs() < 1e-6 * (1.0 + all.mean()[0].abs()));
            prop_assert!((a.ess() - all.ess()).abs() < 1e-6 * all.ess());
            prop_assert!((a.log_z() - all.log_z()).abs() < 1e-9 * (1.0 + all.log_z().abs()));
            prop_assert_eq!(a.best(), all.best());
            prop_assert!(a.ess() >= 1.0 - 1e-9 && a.ess() <= lws.len() as f64 + 1e-9);
            prop_assert!(a.kl_nats() >= 0.0 && a.kl_nats() <= (lws.len() as f64).ln() + 1e-9);
        }
    }

    #[test]
    fn equal_weights_have_zero_kl_and_full_ess() {
        let mut acc = WeightAccumulator::new(2);
        for k in 0..100 {
            acc.push(3.0, &[k as f32, 1.0]);
        }
        assert!(acc.kl_nats().abs() < 1e-12);
        assert!((acc.ess() - 100.0).abs() < 1e-9);
        assert!((acc.log_z() - 3.0).abs() < 1e-12);
    }
}
