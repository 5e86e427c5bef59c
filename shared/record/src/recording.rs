//! Reading a finished recording: channels, metadata, stats and every message decoded
//! through its embedded schema.

use std::collections::BTreeMap;
use std::path::Path;

use postcard_schema::schema::owned::OwnedNamedType;
use serde_json::Value;

use crate::{
    CONFIG_METADATA, MESSAGE_ENCODING, RUN_METADATA, RecordError, RecorderStats, RunMetadata, SCHEMA_ENCODING,
    STATS_METADATA, decode_dynamic, decode_schema,
};

/// One channel of a recording, as its channel and schema records describe it.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedChannel {
    /// The channel id in the file.
    pub id: u16,
    /// The topic, e.g. `"ibr/round"`.
    pub topic: String,
    /// The message encoding (`"postcard"` for our raw channels).
    pub message_encoding: String,
    /// The schema's name (empty without a schema).
    pub schema_name: String,
    /// The schema's encoding (`"postcard-schema"` for our raw channels; empty without one).
    pub schema_encoding: String,
    /// The channel record's metadata.
    pub metadata: BTreeMap<String, String>,
    /// The parsed schema, for postcard + postcard-schema channels (None for others, e.g.
    /// Foxglove's protobuf channels).
    pub schema: Option<OwnedNamedType>,
    /// Messages on the channel, from the summary statistics.
    pub message_count: u64,
}

/// A message decoded without its Rust type.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodedMessage {
    /// The channel's topic.
    pub topic: String,
    /// The channel id in the file.
    pub channel_id: u16,
    /// The per-channel sequence number the recorder gave it.
    pub sequence: u32,
    /// When the recorder received it, ns since the Unix epoch.
    pub log_time_ns: u64,
    /// When it was published (the sender's header wall time), ns since the Unix epoch.
    pub publish_time_ns: u64,
    /// The message as `serde_json::to_value` of the original type would give it.
    pub value: Value,
}

/// A finished MCAP file in memory: its summary, channels with parsed schemas, metadata and
/// messages.
///
/// `B` is anything that holds the file's bytes (`Vec<u8>` from [`open`](Recording::open), or a
/// memory map). An unfinished file (no summary: the recorder was killed) is refused with
/// [`RecordError::Unfinished`]; [`recover`](crate::recover) it first.
///
/// See [`McapRecorder`](crate::McapRecorder) for an example.
pub struct Recording<B> {
    bytes: B,
    summary: mcap::Summary,
    channels: BTreeMap<u16, RecordedChannel>,
}

impl Recording<Vec<u8>> {
    /// Reads the file at `path` into memory and opens it.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
            action: "reading",
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes_named(bytes, &path.display().to_string())
    }
}

impl Recording<memmap2::Mmap> {
    /// Memory-maps the file at `path` and opens it: for big recordings (nothing is read
    /// until used). The file must not be truncated or rewritten while mapped (our recorder
    /// only ever appends to a file it is still writing, and `open` refuses unfinished files).
    pub fn map(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let io = |action: &'static str| move |source| RecordError::Io { action, path: path.to_path_buf(), source };
        let file = std::fs::File::open(path).map_err(io("opening"))?;
        // SAFETY: the map is read-only; a finished recording is never written again (the
        // recorder creates files with `create_new` and closes them when finished).
        let map = unsafe { memmap2::Mmap::map(&file) }.map_err(io("memory-mapping"))?;
        Self::from_bytes_named(map, &path.display().to_string())
    }
}

impl<B: AsRef<[u8]>> Recording<B> {
    /// Opens the MCAP file held in `bytes`.
    pub fn from_bytes(bytes: B) -> Result<Self, RecordError> {
        Self::from_bytes_named(bytes, "the recording")
    }

    fn from_bytes_named(bytes: B, what: &str) -> Result<Self, RecordError> {
        let data = bytes.as_ref();
        if !data.starts_with(mcap::MAGIC) {
            return Err(RecordError::NotMcap { what: what.to_owned() });
        }
        let summary = match mcap::Summary::read(data) {
            Ok(Some(summary)) => summary,
            Ok(None) => return Err(RecordError::Unfinished { what: what.to_owned() }),
            Err(mcap::McapError::BadMagic | mcap::McapError::UnexpectedEof) => {
                return Err(RecordError::Unfinished { what: what.to_owned() });
            }
            Err(e) => return Err(RecordError::mcap(format!("reading the summary of {what}"), e)),
        };
        let counts = summary.stats.as_ref().map(|s| s.channel_message_counts.clone()).unwrap_or_default();
        let mut channels = BTreeMap::new();
        for (id, channel) in &summary.channels {
            let (schema_name, schema_encoding, schema) = match &channel.schema {
                Some(s) => {
                    let parsed = if channel.message_encoding == MESSAGE_ENCODING && s.encoding == SCHEMA_ENCODING {
                        Some(decode_schema(&s.data, &s.name)?)
                    } else {
                        None
                    };
                    (s.name.clone(), s.encoding.clone(), parsed)
                }
                None => (String::new(), String::new(), None),
            };
            channels.insert(
                *id,
                RecordedChannel {
                    id: *id,
                    topic: channel.topic.clone(),
                    message_encoding: channel.message_encoding.clone(),
                    schema_name,
                    schema_encoding,
                    metadata: channel.metadata.clone(),
                    schema,
                    message_count: counts.get(id).copied().unwrap_or(0),
                },
            );
        }
        Ok(Self { bytes, summary, channels })
    }

    /// The file's bytes.
    pub fn bytes(&self) -> &[u8] {
        self.bytes.as_ref()
    }

    /// The mcap crate's summary (statistics, chunk and metadata indexes) for indexed reads.
    pub fn summary(&self) -> &mcap::Summary {
        &self.summary
    }

    /// Every channel, by id.
    pub fn channels(&self) -> impl Iterator<Item = &RecordedChannel> {
        self.channels.values()
    }

    /// The channel of `topic` (the first, if several share it).
    pub fn channel(&self, topic: &str) -> Option<&RecordedChannel> {
        self.channels.values().find(|c| c.topic == topic)
    }

    /// Messages recorded on `topic` (all its channels), from the summary statistics.
    pub fn message_count(&self, topic: &str) -> u64 {
        self.channels.values().filter(|c| c.topic == topic).map(|c| c.message_count).sum()
    }

    /// Every metadata record, in file order.
    pub fn metadata(&self) -> Result<Vec<mcap::records::Metadata>, RecordError> {
        self.summary
            .metadata_indexes
            .iter()
            .map(|index| {
                mcap::read::metadata(self.bytes(), index)
                    .map_err(|e| RecordError::mcap(format!("reading metadata {:?}", index.name), e))
            })
            .collect()
    }

    /// The last metadata record called `name`, if any.
    pub fn metadata_named(&self, name: &str) -> Result<Option<BTreeMap<String, String>>, RecordError> {
        match self.summary.metadata_indexes.iter().rev().find(|i| i.name == name) {
            Some(index) => mcap::read::metadata(self.bytes(), index)
                .map(|m| Some(m.metadata))
                .map_err(|e| RecordError::mcap(format!("reading metadata {name:?}"), e)),
            None => Ok(None),
        }
    }

    /// The run description and config ([`RUN_METADATA`], [`CONFIG_METADATA`]), if recorded.
    pub fn run_metadata(&self) -> Result<Option<RunMetadata>, RecordError> {
        match (self.metadata_named(RUN_METADATA)?, self.metadata_named(CONFIG_METADATA)?) {
            (Some(run), Some(config)) => RunMetadata::from_records(&run, &config).map(Some),
            _ => Ok(None),
        }
    }

    /// The recorder's closing stats ([`STATS_METADATA`]), if recorded (absent in a recovered
    /// file whose recorder was killed).
    pub fn recorder_stats(&self) -> Result<Option<RecorderStats>, RecordError> {
        self.metadata_named(STATS_METADATA)?.map(|m| RecorderStats::from_metadata(&m)).transpose()
    }

    /// Every message in file order (our recorder writes them in log-time order).
    pub fn messages(&self) -> impl Iterator<Item = Result<mcap::Message<'static>, RecordError>> + '_ {
        let stream = mcap::MessageStream::new(self.bytes()).map_err(|e| RecordError::mcap("reading messages", e));
        let (first_error, stream) = match stream {
            Ok(stream) => (None, Some(stream)),
            Err(e) => (Some(Err(e)), None),
        };
        first_error
            .into_iter()
            .chain(stream.into_iter().flatten().map(|m| m.map_err(|e| RecordError::mcap("reading messages", e))))
    }

    /// Decodes `message` (of this recording) with its channel's embedded schema.
    pub fn decode(&self, message: &mcap::Message<'_>) -> Result<Value, RecordError> {
        let channel = self.channels.get(&message.channel.id);
        let Some(schema) = channel.and_then(|c| c.schema.as_ref()) else {
            return Err(RecordError::NotPostcard {
                topic: message.channel.topic.clone(),
                message_encoding: message.channel.message_encoding.clone(),
                schema_encoding: message.channel.schema.as_ref().map(|s| s.encoding.clone()).unwrap_or_default(),
            });
        };
        decode_dynamic(schema, &message.data).map_err(|source| RecordError::Decode {
            topic: message.channel.topic.clone(),
            sequence: message.sequence,
            log_time_ns: message.log_time,
            source,
        })
    }

    /// Every message on a postcard channel, decoded, in file order (messages of other
    /// channels are skipped).
    pub fn decoded_messages(&self) -> impl Iterator<Item = Result<DecodedMessage, RecordError>> + '_ {
        self.messages().filter_map(move |m| {
            let m = match m {
                Ok(m) => m,
                Err(e) => return Some(Err(e)),
            };
            self.channels.get(&m.channel.id).and_then(|c| c.schema.as_ref())?;
            Some(self.decode(&m).map(|value| DecodedMessage {
                topic: m.channel.topic.clone(),
                channel_id: m.channel.id,
                sequence: m.sequence,
                log_time_ns: m.log_time,
                publish_time_ns: m.publish_time,
                value,
            }))
        })
    }
}

impl<B> core::fmt::Debug for Recording<B> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Recording").field("channels", &self.channels.len()).finish_non_exhaustive()
    }
}
