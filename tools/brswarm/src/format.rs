//! Numbers and durations as text, for tables, CSV, reports and plot axes.
//!
//! # Example
//! ```
//! use brswarm::format::{fixed, percent, plain, sci};
//! assert_eq!(fixed(2.345, 2), "2.35");
//! assert_eq!(percent(0.875), "87.5 %");
//! assert_eq!(plain(2.50), "2.5");
//! assert_eq!(sci(20_000.0), "2e4");
//! ```

/// A number for CSV: `decimals` decimals, empty for NaN, `inf`/`-inf` for infinities.
pub fn num(v: f64, decimals: usize) -> String {
    if v.is_nan() {
        String::new()
    } else if v.is_infinite() {
        v.to_string()
    } else {
        format!("{v:.decimals$}")
    }
}

/// A number with `decimals` decimals for tables, `–` for NaN (`fixed(2.345, 2)` = `2.35`).
pub fn fixed(v: f64, decimals: usize) -> String {
    if v.is_nan() { "–".into() } else { format!("{v:.decimals$}") }
}

/// A fraction as a percentage with one decimal for tables (`percent(0.875)` = `87.5 %`),
/// `–` for NaN.
pub fn percent(f: f64) -> String {
    if f.is_nan() { "–".into() } else { format!("{:.1} %", 100.0 * f) }
}

/// A plain number: up to 3 decimals, trailing zeros dropped (`10`, `2.5`, `0.125`).
pub fn plain(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() { "0".into() } else { s.to_string() }
}

/// A compact number: `1e2`, `3e3`, `2.5e4`, `5e5` from 100 up (one decimal of mantissa
/// at most); plain with up to 3 decimals below (`10`, `0.05`, `0.013`).
///
/// # Example
/// ```
/// use brswarm::format::sci;
/// assert_eq!(sci(100.0), "1e2");
/// assert_eq!(sci(500_000.0), "5e5");
/// assert_eq!(sci(2500.0), "2.5e3");
/// assert_eq!(sci(0.05), "0.05");
/// ```
pub fn sci(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v.abs() < 100.0 {
        return plain(v);
    }
    let mut e = v.abs().log10().floor() as i32;
    let mut m = (v / 10f64.powi(e) * 10.0).round() / 10.0;
    if m.abs() >= 10.0 {
        m /= 10.0;
        e += 1;
    }
    if (m - m.round()).abs() < 1e-9 { format!("{}e{e}", m.round() as i64) } else { format!("{m:.1}e{e}") }
}

/// A duration for people: `42 s`, `3 min 05 s`, `2 h 07 min`, `3 d 4 h`.
pub fn format_duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "?".into();
    }
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{:.0} s", seconds.max(0.0)),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        3600..86400 => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
        _ => format!("{} d {} h", s / 86400, (s % 86400) / 3600),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations() {
        assert_eq!(format_duration(4.4), "4 s");
        assert_eq!(format_duration(185.0), "3 min 05 s");
        assert_eq!(format_duration(2.0 * 3600.0 + 7.0 * 60.0), "2 h 07 min");
        assert_eq!(format_duration(3.0 * 86400.0 + 4.0 * 3600.0), "3 d 4 h");
        assert_eq!(format_duration(f64::NAN), "?");
    }

    #[test]
    fn compact_numbers() {
        assert_eq!(sci(1000.0), "1e3");
        assert_eq!(sci(999.99), "1e3");
        assert_eq!(sci(300.0), "3e2");
        assert_eq!(sci(12_345.0), "1.2e4");
        assert_eq!(sci(10.0), "10");
        assert_eq!(sci(0.0), "0");
        assert_eq!(sci(0.1), "0.1");
        assert_eq!(sci(-2000.0), "-2e3");
    }

    #[test]
    fn fixed_and_percent() {
        assert_eq!(fixed(2.345_1, 2), "2.35");
        assert_eq!(fixed(f64::NAN, 2), "–");
        assert_eq!(percent(0.875), "87.5 %");
        assert_eq!(percent(1.0), "100.0 %");
        assert_eq!(percent(f64::NAN), "–");
    }

    #[test]
    fn numbers() {
        assert_eq!(num(1.23456, 3), "1.235");
        assert_eq!(num(f64::NAN, 3), "");
        assert_eq!(num(f64::INFINITY, 3), "inf");
    }
}
