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
}
