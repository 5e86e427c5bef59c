//! Run ids: `<UTC date>-<time>-<config stem>-<4 hex>`, unique and sortable.

use std::time::SystemTime;

/// A fresh run id for a config named `stem`, e.g. `20261214-162301-swap6-a1b2`.
pub fn new_run_id(stem: &str) -> String {
    let now = SystemTime::now();
    // "2026-12-14T16:23:01Z" → "20261214-162301"
    let stamp: String = humantime::format_rfc3339_seconds(now)
        .to_string()
        .chars()
        .filter_map(|c| match c {
            'T' => Some('-'),
            c if c.is_ascii_digit() => Some(c),
            _ => None,
        })
        .collect();
    let clean: String = stem.chars().filter(|c| c.is_ascii_alphanumeric() || *c == '-').take(20).collect();
    let nanos = now.duration_since(SystemTime::UNIX_EPOCH).unwrap_or_default().subsec_nanos();
    let salt = (nanos ^ std::process::id().rotate_left(16)) & 0xFFFF;
    format!("{stamp}-{clean}-{salt:04x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_distinct_dated_and_named() {
        let a = new_run_id("swap6");
        assert!(a.contains("-swap6-"), "{a}");
        assert!(a.starts_with("20") && a.as_bytes()[8] == b'-', "{a}");
        std::thread::sleep(std::time::Duration::from_millis(2));
        assert_ne!(a, new_run_id("swap6"));
    }
}
