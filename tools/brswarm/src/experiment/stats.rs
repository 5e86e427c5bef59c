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
}
