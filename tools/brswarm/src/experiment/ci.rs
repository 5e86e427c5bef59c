//! 95 % confidence intervals (Student's t, [`t95`]) of a mean over seeds and of a
//! least-squares slope, and on which side of zero they lie.
//!
//! # Example
//! ```
//! use brswarm::experiment::ci::{Ci95, Side};
//! use brswarm::experiment::stats::MeanStd;
//! // mean 0.5, std 0.2 over 4 seeds: half-width t95(3) · 0.2 / √4 = 3.182 · 0.1
//! let c = Ci95::of_mean(&MeanStd { mean: 0.5, std: 0.2, n: 4 });
//! assert!((c.half_width() - 0.3182).abs() < 1e-12);
//! assert_eq!(c.side(), Side::Above);
//! assert_eq!(c.to_string(), "0.50 [0.18, 0.82]");
//! // y = 2 − x exactly: slope −1 with a zero-width interval
//! let s = Ci95::of_slope(&[(0.0, 2.0), (1.0, 1.0), (2.0, 0.0)]);
//! assert!((s.estimate + 1.0).abs() < 1e-12 && s.half_width().abs() < 1e-12);
//! assert_eq!(s.side(), Side::Below);
//! ```

use std::fmt;

use super::stats::{MeanStd, t95};

/// Where an interval lies relative to zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Entirely below zero: clearly negative at the 95 % level.
    Below,
    /// Entirely above zero: clearly positive.
    Above,
    /// Contains zero (or is undefined): the sign is not resolved.
    Straddles,
}

/// An estimate with its two-sided 95 % confidence interval `[lo, hi]` (same unit as the
/// estimate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ci95 {
    /// The point estimate (a mean, a slope).
    pub estimate: f64,
    /// Lower bound; −∞ when there is too little data for an interval.
    pub lo: f64,
    /// Upper bound; +∞ when there is too little data.
    pub hi: f64,
    /// Values (seeds, points) behind the estimate.
    pub n: usize,
}

impl Ci95 {
    /// The interval of a mean over `m.n` independent values: mean ± t95(n − 1) · std / √n.
    /// Unbounded for fewer than two values.
    pub fn of_mean(m: &MeanStd) -> Self {
        let half = if m.n < 2 { f64::INFINITY } else { t95(m.n - 1) * m.std / (m.n as f64).sqrt() };
        Self::around(m.mean, half, m.n)
    }

    /// The interval of the least-squares slope of y over x through `points` (x, y):
    /// slope ± t95(n − 2) · √(SSR / (n − 2) / Sxx). Unbounded for fewer than three points
    /// or a single x; the estimate is NaN when every x is equal.
    pub fn of_slope(points: &[(f64, f64)]) -> Self {
        let n = points.len();
        let mx = points.iter().map(|p| p.0).sum::<f64>() / n as f64;
        let my = points.iter().map(|p| p.1).sum::<f64>() / n as f64;
        let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        if n == 0 || sxx == 0.0 {
            return Self::around(f64::NAN, f64::INFINITY, n);
        }
        let slope = sxy / sxx;
        if n < 3 {
            return Self::around(slope, f64::INFINITY, n);
        }
        let ssr: f64 = points.iter().map(|p| (p.1 - my - slope * (p.0 - mx)).powi(2)).sum();
        let half = t95(n - 2) * (ssr / (n - 2) as f64 / sxx).sqrt();
        Self::around(slope, half, n)
    }

    fn around(estimate: f64, half: f64, n: usize) -> Self {
        Self { estimate, lo: estimate - half, hi: estimate + half, n }
    }

    /// Half the interval's width (∞ when unbounded).
    pub fn half_width(&self) -> f64 {
        (self.hi - self.lo) / 2.0
    }

    /// Whether the interval lies below, above or across zero.
    pub fn side(&self) -> Side {
        if self.hi < 0.0 {
            Side::Below
        } else if self.lo > 0.0 {
            Side::Above
        } else {
            Side::Straddles
        }
    }

    /// `estimate [lo, hi]` with `decimals` decimals.
    pub fn format(&self, decimals: usize) -> String {
        let r = |v: f64| {
            let scale = 10f64.powi(decimals as i32);
            if (v * scale).round() == 0.0 { 0.0 } else { v }
        };
        format!("{:.*} [{:.*}, {:.*}]", decimals, r(self.estimate), decimals, r(self.lo), decimals, r(self.hi))
    }
}

impl fmt::Display for Ci95 {
    /// `estimate [lo, hi]` with 2 decimals (or the precision given, `{:.3}`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.format(f.precision().unwrap_or(2)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_interval_uses_t_of_n_minus_one() {
        // 20 seeds: t95(19) = t95(15) = 2.131 (conservative), SE = 0.4 / √20
        let c = Ci95::of_mean(&MeanStd { mean: -0.1, std: 0.4, n: 20 });
        let half = 2.131 * 0.4 / 20f64.sqrt();
        assert!((c.lo - (-0.1 - half)).abs() < 1e-12 && (c.hi - (-0.1 + half)).abs() < 1e-12);
        assert_eq!(c.side(), Side::Straddles);
        let one = Ci95::of_mean(&MeanStd { mean: 1.0, std: 0.0, n: 1 });
        assert_eq!((one.side(), one.half_width()), (Side::Straddles, f64::INFINITY));
        assert_eq!(Ci95::of_mean(&MeanStd { mean: -1.0, std: 0.1, n: 5 }).side(), Side::Below);
    }

    #[test]
    fn slope_interval_from_the_residuals() {
        // x = 0, 1, 2, 3; y = 1, 3, 2, 4: Sxy = 4, Sxx = 5, slope 0.8, intercept 1.3;
        // residuals −0.3, 0.9, −0.9, 0.3, SSR = 1.8; t95(2) = 4.303
        let s = Ci95::of_slope(&[(0.0, 1.0), (1.0, 3.0), (2.0, 2.0), (3.0, 4.0)]);
        assert!((s.estimate - 0.8).abs() < 1e-12);
        let half = 4.303 * (1.8f64 / 2.0 / 5.0).sqrt();
        assert!((s.half_width() - half).abs() < 1e-12, "{s:?}");
        assert_eq!(s.side(), Side::Straddles);
        assert!(Ci95::of_slope(&[(1.0, 1.0), (1.0, 2.0), (1.0, 3.0)]).estimate.is_nan());
        assert_eq!(Ci95::of_slope(&[(0.0, 0.0), (1.0, 1.0)]).half_width(), f64::INFINITY);
    }

    #[test]
    fn display() {
        let c = Ci95 { estimate: -0.004, lo: -0.2, hi: 0.19, n: 3 };
        assert_eq!(c.to_string(), "0.00 [-0.20, 0.19]");
        assert_eq!(format!("{c:.1}"), "0.0 [-0.2, 0.2]");
    }
}
