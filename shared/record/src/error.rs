//! Errors of recording, reading and recovering MCAP files.

use std::path::PathBuf;

use crate::DecodeError;

/// What went wrong while writing, reading or recovering a recording, and where.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file could not be created, opened, read or written.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done (`"creating"`, `"reading"`, ...).
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An I/O error on a stream that is not a named file.
    #[error("{action}: {source}")]
    Stream {
        /// What was being done.
        action: &'static str,
        /// The OS error.
        source: std::io::Error,
    },
    /// The mcap crate refused an operation (or found a malformed file).
    #[error("mcap: {action}: {source}")]
    Mcap {
        /// What was being done (`"writing a message on ibr/round"`, ...).
        action: String,
        /// The mcap error.
        source: mcap::McapError,
    },
    /// A message was written on a channel this recorder did not register.
    #[error("channel {channel} was not added to this recorder")]
    UnknownChannel {
        /// The channel id given.
        channel: u16,
    },
    /// A value could not be postcard-encoded.
    #[error("postcard-encoding a message for {topic}: {source}")]
    Encode {
        /// The channel's topic.
        topic: String,
        /// The postcard error.
        source: postcard::Error,
    },
    /// A schema record's data is not a postcard-schema schema.
    #[error("schema {schema:?}: {reason}")]
    SchemaData {
        /// The schema's name.
        schema: String,
        /// Why it could not be parsed.
        reason: String,
    },
    /// The file has no summary section: it was not finalised (the recorder crashed or was
    /// killed). [`recover`](crate::recover) writes a finalised copy.
    #[error("{what} has no summary (not finalised: recover it with brswarm_record::recover)")]
    Unfinished {
        /// The file (or `"the recording"`).
        what: String,
    },
    /// The input does not start with the MCAP magic.
    #[error("{what} is not an MCAP file (no magic at byte 0)")]
    NotMcap {
        /// The file (or `"the input"`).
        what: String,
    },
    /// A channel's encodings are not the raw postcard ones, so it cannot be decoded dynamically.
    #[error(
        "channel {topic}: message encoding {message_encoding:?} with schema encoding {schema_encoding:?} is not postcard + postcard-schema"
    )]
    NotPostcard {
        /// The channel's topic.
        topic: String,
        /// Its message encoding.
        message_encoding: String,
        /// Its schema encoding (empty: no schema).
        schema_encoding: String,
    },
    /// A message does not decode with its channel's schema.
    #[error("message {sequence} on {topic} (log time {log_time_ns} ns): {source}")]
    Decode {
        /// The channel's topic.
        topic: String,
        /// The message's sequence number.
        sequence: u32,
        /// The message's log time, ns.
        log_time_ns: u64,
        /// What did not match.
        source: DecodeError,
    },
    /// A metadata record exists but one of its values is malformed.
    #[error("metadata {name:?}, key {key:?}: {reason}")]
    Metadata {
        /// The metadata record's name.
        name: String,
        /// The key.
        key: String,
        /// What is wrong with the value.
        reason: String,
    },
}

impl RecordError {
    pub(crate) fn mcap(action: impl Into<String>, source: mcap::McapError) -> Self {
        Self::Mcap { action: action.into(), source }
    }
}
