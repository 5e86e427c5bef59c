//! Mean and spread over seeds.
//!
//! # Example
//! ```
//! use brswarm::experiment::stats::MeanStd;
//! let m = MeanStd::of(&[6.0, 6.2, 6.4]);
//! assert!((m.mean - 6.2).abs() < 1e-12);
//! assert!((m.std - 0.2).abs() < 1e-12);
//! assert_eq!(m.to_string(), "6.20 ± 0.20");
//! ```

use std::fmt;

use serde::Serialize;

/// Mean and sample standard deviation of a set of values (one per seed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanStd {
    /// Arithmetic mean; NaN when there are no values.
    pub mean: f64,
    /// Sample standard deviation (divisor n − 1); 0 for a single value, NaN for none.
    pub std: f64,
    /// Number of values.
    pub n: usize,
}

impl MeanStd {
    /// Mean and sample standard deviation of `values`.
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        if n == 0 {
            return Self { mean: f64::NAN, std: f64::NAN, n };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let std =
            if n == 1 { 0.0 } else { (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt() };
        Self { mean, std, n }
    }

    /// `mean ± std` with `decimals` decimals (a mean that rounds to zero shows no sign).
    pub fn format(&self, decimals: usize) -> String {
        let scale = 10f64.powi(decimals as i32);
        let mean = if (self.mean * scale).round() == 0.0 { 0.0 } else { self.mean };
        format!("{:.*} ± {:.*}", decimals, mean, decimals, self.std)
    }
}

impl fmt::Display for MeanStd {
    /// `mean ± std` with 2 decimals (or the precision given, `{:.3}`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.format(f.precision().unwrap_or(2)))
    }
}

/// Smallest value (∞ for none, NaN-free input assumed).
pub fn min(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(f64::INFINITY, f64::min)
}

/// Largest value (−∞ for none).
pub fn max(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(f64::NEG_INFINITY, f64::max)
}

/// Arithmetic mean (NaN for none).
pub fn mean(values: impl IntoIterator<Item = f64>) -> f64 {
    let (sum, n) = values.into_iter().fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// `num / den`, NaN when `den` is 0.
pub fn ratio(num: f64, den: f64) -> f64 {
    if den == 0.0 { f64::NAN } else { num / den }
}

/// The distinct values of `values` in order of first appearance (the row order of the
/// experiments' tables).
pub fn distinct<T: PartialEq>(values: impl IntoIterator<Item = T>) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for v in values {
        if !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

/// Two-sided 95 % critical value of Student's t with `df` degrees of freedom
/// (table values; between table rows the next smaller df is used, which is conservative).
pub fn t95(df: usize) -> f64 {
    const TABLE: [(usize, f64); 16] = [
        (1, 12.706),
        (2, 4.303),
        (3, 3.182),
        (4, 2.776),
        (5, 2.571),
        (6, 2.447),
        (7, 2.365),
        (8, 2.306),
        (9, 2.262),
        (10, 2.228),
        (15, 2.131),
        (20, 2.086),
        (30, 2.042),
        (50, 2.009),
        (100, 1.984),
        (1000, 1.962),
    ];
    TABLE.iter().rev().find(|(d, _)| *d <= df).map_or(f64::INFINITY, |(_, t)| *t)
}

/// Whether a mean over `n` values with sample std `std` differs from zero at the 95 %
/// level (two-sided one-sample t-test: |mean| > t95(n − 1) · std / √n). Never with
/// fewer than two values.
pub fn clearly_nonzero(mean: f64, std: f64, n: usize) -> bool {
    n > 1 && mean.abs() > t95(n - 1) * std / (n as f64).sqrt()
}

/// Whether two independent means differ at the 95 % level (two-sided Welch t-test with
/// the conservative df = min(n_a, n_b) − 1): |mean_a − mean_b| > t95(df) · SE with
/// SE = √(std_a²/n_a + std_b²/n_b). Returns (mean_a − mean_b, SE, clear); never clear
/// with fewer than two values on either side.
pub fn clearly_different(a: &MeanStd, b: &MeanStd) -> (f64, f64, bool) {
    let diff = a.mean - b.mean;
    if a.n < 2 || b.n < 2 {
        return (diff, f64::NAN, false);
    }
    let se = (a.std.powi(2) / a.n as f64 + b.std.powi(2) / b.n as f64).sqrt();
    (diff, se, diff.abs() > t95(a.n.min(b.n) - 1) * se)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_std_uses_n_minus_one() {
        let m = MeanStd::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m.n, 4);
        assert!((m.mean - 2.5).abs() < 1e-12);
        // Σ(x − 2.5)² = 5, / 3
        assert!((m.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn single_and_empty() {
        let one = MeanStd::of(&[7.5]);
        assert_eq!((one.mean, one.std, one.n), (7.5, 0.0, 1));
        let none = MeanStd::of(&[]);
        assert!(none.mean.is_nan() && none.std.is_nan());
        assert_eq!(none.n, 0);
    }

    #[test]
    fn display_precision() {
        let m = MeanStd::of(&[1.0, 2.0]);
        assert_eq!(format!("{m}"), "1.50 ± 0.71");
        assert_eq!(format!("{m:.3}"), "1.500 ± 0.707");
        assert_eq!(m.format(1), "1.5 ± 0.7");
        assert_eq!(MeanStd { mean: -0.001, std: 0.13, n: 2 }.format(2), "0.00 ± 0.13");
        assert_eq!(MeanStd { mean: -0.01, std: 0.1, n: 2 }.format(2), "-0.01 ± 0.10");
    }

    #[test]
    fn min_max_mean() {
        assert_eq!(min([3.0, 1.0, 2.0]), 1.0);
        assert_eq!(max([3.0, 1.0, 2.0]), 3.0);
        assert_eq!(mean([3.0, 1.0, 2.0]), 2.0);
        assert!(mean(std::iter::empty()).is_nan());
        assert_eq!(min(std::iter::empty()), f64::INFINITY);
    }

    #[test]
    fn ratio_and_distinct() {
        assert_eq!(ratio(3.0, 4.0), 0.75);
        assert!(ratio(1.0, 0.0).is_nan());
        assert_eq!(distinct([2, 1, 2, 3, 1]), [2, 1, 3]);
    }

    #[test]
    fn t_test_at_95_percent() {
        assert!(clearly_nonzero(0.5, 0.2, 4)); // SE 0.1, t = 5 > 3.182
        assert!(!clearly_nonzero(0.3, 0.2, 4)); // t = 3 < 3.182
        assert!(!clearly_nonzero(0.09, 0.04, 3)); // t = 3.9 < 4.303
        assert!(!clearly_nonzero(1.0, 0.0, 1)); // one seed: no spread, no claim
        assert!(clearly_nonzero(0.1, 0.0, 2)); // no spread at all
        assert_eq!(t95(12), t95(10)); // between rows: the smaller df, conservative
        assert_eq!(t95(5000), 1.962);
        assert_eq!(t95(0), f64::INFINITY);
    }

    #[test]
    fn welch_with_conservative_df() {
        let a = MeanStd { mean: 6.9, std: 0.3, n: 5 };
        let b = MeanStd { mean: 6.6, std: 0.4, n: 5 };
        // SE = √(0.09/5 + 0.16/5) = √0.05; t = 0.3/0.2236 = 1.34 < 2.776
        let (d, se, clear) = clearly_different(&a, &b);
        assert!((d - 0.3).abs() < 1e-12 && (se - 0.05f64.sqrt()).abs() < 1e-12 && !clear);
        let c = MeanStd { mean: 7.6, std: 0.3, n: 5 };
        assert!(clearly_different(&c, &b).2); // t = 1.0/0.2236 = 4.47 > 2.776
        assert!(!clearly_different(&MeanStd { n: 1, ..c }, &b).2);
    }
}
