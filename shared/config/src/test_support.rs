//! Test helpers: a config loaded from TOML text and `--set`s must be rejected, naming
//! the expected key.

use crate::{ConfigError, RunConfig};

/// The error of loading `text` with `sets`; panics when the config is accepted.
pub(crate) fn err(text: &str, sets: &[&str]) -> ConfigError {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match RunConfig::from_toml_str_with_sets(text, "v.toml", &sets) {
        Ok(c) => panic!("accepted {text:?} {sets:?}: {c:?}"),
        Err(e) => e,
    }
}

/// Asserts the error names `key` both as its key and in its message.
pub(crate) fn names(e: &ConfigError, key: &str) {
    assert_eq!(e.key(), Some(key), "{e}");
    assert!(e.to_string().contains(key), "{e}");
}

/// The error of the default config with `sets`, which must name `key`.
pub(crate) fn rejects(sets: &[&str], key: &str) -> ConfigError {
    let e = err("", sets);
    names(&e, key);
    e
}

/// Asserts that `text` with `sets` is rejected, naming `key`.
pub(crate) fn rejects_in(text: &str, sets: &[&str], key: &str) {
    names(&err(text, sets), key);
}
