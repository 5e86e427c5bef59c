//! The JSON-lines logs the peers write (one JSON object a line).

use std::path::Path;
use std::time::Duration;

use crate::poll_until;

/// The log's JSON lines (a line still being written is left out; no file: none).
pub fn log_lines(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect()
}

/// The first log line whose `key` is `value`, within `timeout`; panics with the log after it.
pub fn wait_line(path: &Path, key: &str, value: &str, timeout: Duration) -> serde_json::Value {
    poll_until(timeout, || log_lines(path).into_iter().find(|l| l[key] == value))
        .unwrap_or_else(|| panic!("no `{key}: {value}` line in {}: {:?}", path.display(), log_lines(path)))
}
