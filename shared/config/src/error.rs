//! Errors of loading and validating a run config: each names the key, the value and why.

use std::path::PathBuf;

use brswarm_game::GameError;

/// Why a run config was rejected.
///
/// Every variant about a key names it by its full dotted path (the same path `--set`
/// takes, e.g. `agent.3.beta` or `obstacles.1.max_m`); [`ConfigError::key`] returns it.
///
/// # Example
/// ```
/// use brswarm_config::{ConfigError, RunConfig};
/// let err = RunConfig::from_toml_str("[game]\nbeta = -1.0\n", "inline").unwrap_err();
/// assert_eq!(err.key(), Some("game.beta"));
/// assert!(err.to_string().contains("game.beta = -1"));
/// assert!(matches!(err, ConfigError::Invalid { .. }));
/// ```
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The config file could not be read.
    #[error("cannot read config file {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML.
    #[error("{origin}:{line}:{column}: TOML syntax error: {message}")]
    Syntax {
        /// Where the text came from (a file path, or a name the caller chose).
        origin: String,
        /// Line of the error, from 1.
        line: usize,
        /// Column of the error in characters, from 1.
        column: usize,
        /// What the parser expected.
        message: String,
    },
    /// A `--set` argument is malformed or cannot be applied.
    #[error("bad --set argument `{arg}`: {why}")]
    BadSet {
        /// The argument as given (`KEY=VALUE`).
        arg: String,
        /// What is wrong.
        why: String,
    },
    /// A key the schema does not have.
    #[error("unknown key `{key}` (in {origin}){}", match suggestion {
        Some(s) => format!("; did you mean `{s}`?"),
        None => String::new(),
    })]
    UnknownKey {
        /// The full dotted key.
        key: String,
        /// The file or `--set` argument it came from.
        origin: String,
        /// The closest known key, if one is close.
        suggestion: Option<String>,
    },
    /// A value of the wrong type (a string where a number belongs, an array of the wrong
    /// length, a negative count).
    #[error("{key} = {value} (in {origin}) has the wrong type: expected {expected}")]
    WrongType {
        /// The full dotted key.
        key: String,
        /// The value as given.
        value: String,
        /// What the key takes.
        expected: String,
        /// The file or `--set` argument it came from.
        origin: String,
    },
    /// A string that is not one of the key's allowed values.
    #[error("{key} = {value:?} (in {origin}) is not allowed: expected one of {}", list(allowed))]
    UnknownVariant {
        /// The full dotted key.
        key: String,
        /// The string as given.
        value: String,
        /// The allowed strings.
        allowed: Vec<&'static str>,
        /// The file or `--set` argument it came from.
        origin: String,
    },
    /// A key that must be given is missing.
    #[error("missing key `{key}`: {why}")]
    Missing {
        /// The full dotted key.
        key: String,
        /// Why it is needed.
        why: String,
    },
    /// A value out of its range, or inconsistent with other keys.
    #[error("{key} = {value} is invalid: {why}")]
    Invalid {
        /// The full dotted key.
        key: String,
        /// The value, as text.
        value: String,
        /// What is wrong.
        why: String,
    },
    /// The table passed the schema check but not serde (a bug in the schema table).
    #[error("config {origin} does not match the schema: {message}")]
    Schema {
        /// The file the table came from.
        origin: String,
        /// The deserializer's message.
        message: String,
    },
    /// The config cannot be written as TOML (a value TOML cannot hold, e.g. an integer
    /// above `i64::MAX`).
    #[error("cannot write the config as TOML: {message}")]
    Serialize {
        /// The serializer's message.
        message: String,
    },
    /// The game core rejected the config (validation should have caught it first).
    #[error("the game rejected the config: {0}")]
    Game(#[from] GameError),
}

impl ConfigError {
    /// The full dotted key the error is about, if it is about one key.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::UnknownKey { key, .. }
            | Self::WrongType { key, .. }
            | Self::UnknownVariant { key, .. }
            | Self::Missing { key, .. }
            | Self::Invalid { key, .. } => Some(key),
            Self::Io { .. }
            | Self::Syntax { .. }
            | Self::BadSet { .. }
            | Self::Schema { .. }
            | Self::Serialize { .. }
            | Self::Game(_) => None,
        }
    }

    /// Shorthand for [`ConfigError::Invalid`].
    pub(crate) fn invalid(key: impl Into<String>, value: impl ToString, why: impl Into<String>) -> Self {
        Self::Invalid { key: key.into(), value: value.to_string(), why: why.into() }
    }
}

/// `"a"`, `"b"` and `"c"` as text.
fn list(allowed: &[&str]) -> String {
    allowed.iter().map(|a| format!("{a:?}")).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_key_value_and_why() {
        let e = ConfigError::invalid("agent.3.beta", "-1.0", "must be finite and >= 0");
        assert_eq!(e.to_string(), "agent.3.beta = -1.0 is invalid: must be finite and >= 0");
        let e = ConfigError::UnknownVariant {
            key: "game.ibr_order".into(),
            value: "foo".into(),
            allowed: vec!["gauss-seidel", "jacobi"],
            origin: "x.toml".into(),
        };
        assert_eq!(
            e.to_string(),
            "game.ibr_order = \"foo\" (in x.toml) is not allowed: expected one of \"gauss-seidel\", \"jacobi\""
        );
        let e = ConfigError::UnknownKey {
            key: "game.bta".into(),
            origin: "x.toml".into(),
            suggestion: Some("game.beta".into()),
        };
        assert_eq!(e.to_string(), "unknown key `game.bta` (in x.toml); did you mean `game.beta`?");
        assert_eq!(e.key(), Some("game.bta"));
    }
}
