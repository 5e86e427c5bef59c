//! What the recorder wrote and lost, per channel: the last metadata record of a file.

use std::collections::BTreeMap;

use crate::RecordError;

/// Metadata record name of the recorder stats, written by
/// [`McapRecorder::finish`](crate::McapRecorder::finish) just before the summary.
pub const STATS_METADATA: &str = "brswarm.recorder_stats";

/// Messages, bytes and losses of one channel.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChannelStats {
    /// The channel's topic.
    pub topic: String,
    /// Messages written.
    pub messages: u64,
    /// Payload bytes written (postcard, before compression).
    pub bytes: u64,
    /// Messages known to be lost before they reached the recorder (reported by the caller,
    /// e.g. from sequence gaps), a lower bound.
    pub dropped: u64,
}

/// Totals of a recording, written as the [`STATS_METADATA`] record.
///
/// Keys: `messages_total`, `bytes_total`, `dropped_total`, `out_of_order`, `chunks`, and per
/// channel `messages.<topic>`, `bytes.<topic>`, `dropped.<topic>`, plus the caller's `extra`
/// keys (the recorder service adds e.g. `buffer_full.<topic>` and `stop_reason`).
///
/// # Example
/// ```
/// use brswarm_record::{ChannelStats, RecorderStats};
/// let mut stats = RecorderStats::default();
/// stats.channels.push(ChannelStats { topic: "plan".into(), messages: 10, bytes: 4940, dropped: 1 });
/// stats.extra.insert("stop_reason".into(), "control-stop".into());
/// let map = stats.to_metadata();
/// assert_eq!(map["messages.plan"], "10");
/// assert_eq!(map["dropped_total"], "1");
/// assert_eq!(RecorderStats::from_metadata(&map).unwrap(), stats);
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecorderStats {
    /// Per channel, in the order they were added.
    pub channels: Vec<ChannelStats>,
    /// Messages written with a log time older than one already written (0 when log time is
    /// the receive time of one thread, as in the recorder service).
    pub out_of_order: u64,
    /// Chunks completed and flushed (the finishing chunk included).
    pub chunks: u64,
    /// Anything else the caller wants on record (free keys, must not clash with the above).
    pub extra: BTreeMap<String, String>,
}

impl RecorderStats {
    /// Messages written on all channels.
    pub fn messages_total(&self) -> u64 {
        self.channels.iter().map(|c| c.messages).sum()
    }

    /// Payload bytes written on all channels.
    pub fn bytes_total(&self) -> u64 {
        self.channels.iter().map(|c| c.bytes).sum()
    }

    /// Messages known lost on all channels.
    pub fn dropped_total(&self) -> u64 {
        self.channels.iter().map(|c| c.dropped).sum()
    }

    /// The stats of `topic`, if it is a channel.
    pub fn channel(&self, topic: &str) -> Option<&ChannelStats> {
        self.channels.iter().find(|c| c.topic == topic)
    }

    /// The [`STATS_METADATA`] record's key/value map.
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut map = self.extra.clone();
        map.insert("messages_total".into(), self.messages_total().to_string());
        map.insert("bytes_total".into(), self.bytes_total().to_string());
        map.insert("dropped_total".into(), self.dropped_total().to_string());
        map.insert("out_of_order".into(), self.out_of_order.to_string());
        map.insert("chunks".into(), self.chunks.to_string());
        let topics: Vec<&str> = self.channels.iter().map(|c| c.topic.as_str()).collect();
        map.insert("topics".into(), topics.join(","));
        for c in &self.channels {
            map.insert(format!("messages.{}", c.topic), c.messages.to_string());
            map.insert(format!("bytes.{}", c.topic), c.bytes.to_string());
            map.insert(format!("dropped.{}", c.topic), c.dropped.to_string());
        }
        map
    }

    /// Parses a map written by [`to_metadata`](Self::to_metadata).
    pub fn from_metadata(map: &BTreeMap<String, String>) -> Result<Self, RecordError> {
        let number = |key: &str| -> Result<u64, RecordError> {
            let value = map.get(key).ok_or_else(|| RecordError::Metadata {
                name: STATS_METADATA.into(),
                key: key.into(),
                reason: "missing".into(),
            })?;
            value.parse().map_err(|e| RecordError::Metadata {
                name: STATS_METADATA.into(),
                key: key.into(),
                reason: format!("{value:?} is not an unsigned integer: {e}"),
            })
        };
        let topics: Vec<String> = match map.get("topics").map(String::as_str) {
            None | Some("") => Vec::new(),
            Some(list) => list.split(',').map(str::to_owned).collect(),
        };
        let mut channels = Vec::with_capacity(topics.len());
        for topic in topics {
            channels.push(ChannelStats {
                messages: number(&format!("messages.{topic}"))?,
                bytes: number(&format!("bytes.{topic}"))?,
                dropped: number(&format!("dropped.{topic}"))?,
                topic,
            });
        }
        let reserved = |k: &str| {
            ["messages_total", "bytes_total", "dropped_total", "out_of_order", "chunks", "topics"].contains(&k)
                || channels.iter().any(|c| {
                    k == format!("messages.{}", c.topic)
                        || k == format!("bytes.{}", c.topic)
                        || k == format!("dropped.{}", c.topic)
                })
        };
        let extra = map.iter().filter(|(k, _)| !reserved(k)).map(|(k, v)| (k.clone(), v.clone())).collect();
        Ok(Self { out_of_order: number("out_of_order")?, chunks: number("chunks")?, channels, extra })
    }
}
