//! A table of strings rendered as markdown (aligned, for the terminal and `.md`) or CSV.
//!
//! # Example
//! ```
//! use brswarm::experiment::table::Table;
//! let mut t = Table::new(["agents", "travelled (m)"]);
//! t.push([6.to_string(), "6.31 ± 0.05".into()]);
//! assert_eq!(
//!     t.to_markdown(),
//!     "| agents | travelled (m) |\n|--------|---------------|\n| 6      | 6.31 ± 0.05   |\n"
//! );
//! assert_eq!(t.to_csv(), "agents,travelled (m)\n6,6.31 ± 0.05\n");
//! ```

use std::path::Path;

use anyhow::Context;

/// Rows of cells under a header. Every row has as many cells as the header.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column names.
    pub headers: Vec<String>,
    /// Rows, each with `headers.len()` cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these column names.
    pub fn new<S: Into<String>>(headers: impl IntoIterator<Item = S>) -> Self {
        Self { headers: headers.into_iter().map(Into::into).collect(), rows: Vec::new() }
    }

    /// Appends a row.
    ///
    /// # Panics
    /// When the row has a different number of cells than the header (a programming error).
    pub fn push<S: Into<String>>(&mut self, row: impl IntoIterator<Item = S>) {
        let row: Vec<String> = row.into_iter().map(Into::into).collect();
        assert_eq!(row.len(), self.headers.len(), "row {row:?} does not match header {:?}", self.headers);
        self.rows.push(row);
    }

    /// The table in GitHub markdown, columns padded to equal width (in characters).
    pub fn to_markdown(&self) -> String {
        let cell = |s: &str| s.replace('|', "\\|").replace('\n', " ");
        let header: Vec<String> = self.headers.iter().map(|h| cell(h)).collect();
        let rows: Vec<Vec<String>> = self.rows.iter().map(|r| r.iter().map(|c| cell(c)).collect()).collect();
        let widths: Vec<usize> = (0..header.len())
            .map(|j| rows.iter().map(|r| r[j].chars().count()).chain([header[j].chars().count(), 3]).max().unwrap_or(3))
            .collect();
        let line = |cells: &[String]| {
            let padded: Vec<String> =
                cells.iter().zip(&widths).map(|(c, w)| format!("{c}{}", " ".repeat(w - c.chars().count()))).collect();
            format!("| {} |\n", padded.join(" | "))
        };
        let mut out = line(&header);
        let rule: Vec<String> = widths.iter().map(|w| "-".repeat(w + 2)).collect();
        out.push_str(&format!("|{}|\n", rule.join("|")));
        for r in &rows {
            out.push_str(&line(r));
        }
        out
    }

    /// The table as CSV (RFC 4180 quoting where a cell needs it).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        for r in std::iter::once(&self.headers).chain(&self.rows) {
            let cells: Vec<String> = r.iter().map(|c| csv_field(c)).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }

    /// Writes [`Self::to_csv`] to `path`.
    pub fn write_csv(&self, path: &Path) -> anyhow::Result<()> {
        std::fs::write(path, self.to_csv()).with_context(|| format!("writing {}", path.display()))
    }
}

/// One CSV field: quoted (with doubled quotes) when it holds a comma, quote or line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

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
/// use brswarm::experiment::table::sci;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_only_when_needed() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_field("two\nlines"), "\"two\nlines\"");
    }

    #[test]
    fn markdown_escapes_pipes_and_pads() {
        let mut t = Table::new(["a", "bb"]);
        t.push(["x|y", "1"]);
        t.push(["", "12345"]);
        let md = t.to_markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines[0], "| a    | bb    |");
        assert_eq!(lines[1], "|------|-------|");
        assert_eq!(lines[2], "| x\\|y | 1     |");
        assert_eq!(lines[3], "|      | 12345 |");
        // every line equally long (in characters)
        assert!(lines.iter().all(|l| l.chars().count() == lines[0].chars().count()));
    }

    #[test]
    fn csv_round_trip_shape() {
        let mut t = Table::new(["k", "v"]);
        t.push(["1", "a,b"]);
        assert_eq!(t.to_csv(), "k,v\n1,\"a,b\"\n");
    }

    #[test]
    #[should_panic(expected = "does not match header")]
    fn wrong_row_length_panics() {
        Table::new(["a", "b"]).push(["1"]);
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
