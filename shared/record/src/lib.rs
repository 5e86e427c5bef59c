//! # brswarm-record
//!
//! The MCAP side of brswarm recordings (`docs/recording.md`), with no IPC in it:
//!
//! - [`McapRecorder`]: raw channels ([`ChannelSpec`]: topic, schema name, postcard-schema
//!   schema) of postcard payloads into a chunked, zstd-compressed MCAP file; run metadata
//!   ([`RunMetadata`]: config TOML, run id, seed, git revision, host, cores, versions) at the
//!   start, [`RecorderStats`] (messages, bytes and losses per channel) at the end. Every
//!   closed chunk is flushed to the OS at once, so a killed recorder leaves a file that
//!   [`recover`] finalises up to its last complete chunk.
//! - [`Recording`]: reads a finished file and decodes every raw channel **without the
//!   original types**, through the schema embedded in the file ([`decode_dynamic`] →
//!   `serde_json::Value`, equal to `serde_json::to_value` of the original struct).
//!
//! Encodings ([`MESSAGE_ENCODING`], [`SCHEMA_ENCODING`]): messages are postcard 1.x bytes;
//! each channel's schema record holds postcard-schema 0.2's `OwnedNamedType` of the payload as
//! JSON ([`encode_schema`]). The channels the recorder service writes (topics, schema names,
//! rates) are listed in `docs/recording.md`.
//!
//! # Example
//! ```
//! use brswarm_record::{ChannelSpec, McapRecorder, RecorderOptions, Recording};
//!
//! #[derive(serde::Serialize, postcard_schema::Schema)]
//! struct Strategy { agent: u32, ess: f64, actions: [[f64; 3]; 2] }
//!
//! # fn main() -> Result<(), brswarm_record::RecordError> {
//! # let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("run.mcap");
//! let mut recorder = McapRecorder::create(&path, RecorderOptions::default())?;
//! let strategies = recorder.add_channel(&ChannelSpec::of::<Strategy>("ibr/strategy"))?;
//! let s = Strategy { agent: 3, ess: 812.5, actions: [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0]] };
//! recorder.write(strategies, 2_000, 1_000, &postcard::to_allocvec(&s).unwrap())?;
//! recorder.finish_file()?;
//!
//! // Later, anywhere, without the `Strategy` type:
//! let recording = Recording::open(&path)?;
//! assert_eq!(recording.message_count("ibr/strategy"), 1);
//! let channel = recording.channel("ibr/strategy").expect("recorded");
//! assert_eq!((channel.message_encoding.as_str(), channel.schema_encoding.as_str()), ("postcard", "postcard-schema"));
//! let message = recording.decoded_messages().next().expect("one message")?;
//! assert_eq!(message.value["ess"], 812.5);
//! assert_eq!(message.value["actions"][1], serde_json::json!([0.5, 0.5, 0.0]));
//! # Ok(())
//! # }
//! ```

#![warn(missing_docs)]

mod channel_id;
mod channel_spec;
mod decode_error;
mod dynamic;
mod error;
mod mcap_recorder;
mod recorder_options;
mod recorder_stats;
mod recording;
mod recover;
mod run_metadata;
mod schema_data;

pub use channel_id::ChannelId;
pub use channel_spec::ChannelSpec;
pub use decode_error::DecodeError;
pub use dynamic::{MAX_DEPTH, decode_dynamic};
pub use error::RecordError;
pub use mcap_recorder::McapRecorder;
pub use recorder_options::{Compression, RecorderOptions};
pub use recorder_stats::{ChannelStats, RecorderStats, STATS_METADATA};
pub use recording::{DecodedMessage, RecordedChannel, Recording};
pub use recover::{RECOVERY_METADATA, RecoveryEnd, RecoveryReport, recover, recover_stream};
pub use run_metadata::{CONFIG_METADATA, RUN_METADATA, RunMetadata, git_revision, host_name};
pub use schema_data::{decode_schema, encode_schema};

/// Message encoding of every raw channel: postcard 1.x.
pub const MESSAGE_ENCODING: &str = "postcard";

/// Schema encoding of every raw channel: postcard-schema 0.2's `OwnedNamedType`, as JSON.
pub const SCHEMA_ENCODING: &str = "postcard-schema";

/// The `library` field of the MCAP header of our files.
pub const LIBRARY: &str = concat!("brswarm-record ", env!("CARGO_PKG_VERSION"));

/// Version of the mcap crate this crate writes with (recorded in [`RunMetadata::versions`]).
pub const MCAP_CRATE_VERSION: &str = "0.26";

#[cfg(test)]
mod tests;
