//! Crazyswarm's trajectory CSV: one piece per row,
//! `duration,x^0..x^7,y^0..y^7,z^0..z^7,yaw^0..yaw^7` after a header row.

use std::path::Path;

use crate::{COEFFS, PiecewisePoly, PolyPiece};

/// Columns of a row: the duration and 4 × 8 coefficients.
pub const CSV_COLUMNS: usize = 1 + 4 * COEFFS;

/// Why a trajectory CSV could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A row is malformed.
    #[error("{path}, line {line}: {why}")]
    Row {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        why: String,
    },
}

/// The CSV text of `traj` (Crazyswarm's `uav_trajectory` format; numbers with 9
/// significant digits, more than the firmware's f32).
///
/// # Example
/// ```
/// use brswarm_bridge::{min_snap, parse_trajectory_csv, trajectory_csv};
/// use nalgebra::Vector3;
/// let t = min_snap(&[Vector3::new(0.0, 0.0, 0.5), Vector3::new(1.0, 0.0, 0.5)], &[2.0]).unwrap();
/// let text = trajectory_csv(&t);
/// assert!(text.starts_with("duration,x^0,x^1"));
/// let back = parse_trajectory_csv(&text, "t.csv").unwrap();
/// assert!((back.position(1.0) - t.position(1.0)).norm() < 1e-6);
/// ```
pub fn trajectory_csv(traj: &PiecewisePoly) -> String {
    let mut header = vec!["duration".to_string()];
    for axis in ["x", "y", "z", "yaw"] {
        header.extend((0..COEFFS).map(|k| format!("{axis}^{k}")));
    }
    let mut out = header.join(",");
    out.push('\n');
    for p in &traj.pieces {
        let mut row = vec![format!("{:.9e}", p.duration_s)];
        for c in &p.coeffs {
            row.extend(c.iter().map(|v| format!("{v:.9e}")));
        }
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// Writes `traj` to `path`.
pub fn write_trajectory_csv(traj: &PiecewisePoly, path: &Path) -> Result<(), CsvError> {
    std::fs::write(path, trajectory_csv(traj))
        .map_err(|source| CsvError::Io { path: path.display().to_string(), source })
}

/// Parses a trajectory CSV (`path` names it in errors). A first row that is not numeric
/// is the header; blank lines are skipped.
pub fn parse_trajectory_csv(text: &str, path: &str) -> Result<PiecewisePoly, CsvError> {
    let mut pieces = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || (i == 0 && line.split(',').next().is_some_and(|f| f.trim().parse::<f64>().is_err())) {
            continue;
        }
        let bad = |why: String| CsvError::Row { path: path.to_owned(), line: i + 1, why };
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != CSV_COLUMNS {
            return Err(bad(format!(
                "{} columns, expected {CSV_COLUMNS} (duration + 4 × 8 coefficients)",
                fields.len()
            )));
        }
        let mut values = [0.0; CSV_COLUMNS];
        for (k, f) in fields.iter().enumerate() {
            values[k] = f
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("column {}: {f:?} is not a finite number", k + 1)))?;
        }
        if values[0] <= 0.0 {
            return Err(bad(format!("duration {} s is not > 0", values[0])));
        }
        let mut coeffs = [[0.0; COEFFS]; 4];
        for (axis, c) in coeffs.iter_mut().enumerate() {
            c.copy_from_slice(&values[1 + axis * COEFFS..1 + (axis + 1) * COEFFS]);
        }
        pieces.push(PolyPiece { duration_s: values[0], coeffs });
    }
    if pieces.is_empty() {
        return Err(CsvError::Row { path: path.to_owned(), line: 1, why: "no pieces".into() });
    }
    Ok(PiecewisePoly { pieces })
}

/// Reads a trajectory CSV file.
pub fn read_trajectory_csv(path: &Path) -> Result<PiecewisePoly, CsvError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io { path: shown.clone(), source })?;
    parse_trajectory_csv(&text, &shown)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_rows_name_line_and_column() {
        let e = parse_trajectory_csv("duration,x\n1,2,3\n", "a.csv").unwrap_err().to_string();
        assert!(e.contains("a.csv, line 2") && e.contains("3 columns"), "{e}");
        let row = format!("1{}", ",0".repeat(31)) + ",zz";
        let e = parse_trajectory_csv(&row, "a.csv").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("column 33"), "{e}");
        let row = format!("0{}", ",0".repeat(32));
        assert!(parse_trajectory_csv(&row, "a.csv").unwrap_err().to_string().contains("not > 0"));
        assert!(parse_trajectory_csv("duration\n", "a.csv").unwrap_err().to_string().contains("no pieces"));
    }

    proptest::proptest! {
        #[test]
        fn never_panics_on_garbage(text in "[0-9eE.,+\\- \\n]{0,400}") {
            let _ = parse_trajectory_csv(&text, "fuzz.csv");
        }
    }
}
