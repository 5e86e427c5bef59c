//! The writer: raw postcard channels into a chunked, compressed, crash-tolerant MCAP file.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::{
    ChannelId, ChannelSpec, ChannelStats, RecordError, RecorderOptions, RecorderStats, RunMetadata, STATS_METADATA,
};

/// Bytes of a message record besides its data: opcode, length, channel id, sequence, two times.
const MESSAGE_RECORD_OVERHEAD: u64 = 1 + 8 + 2 + 4 + 8 + 8;

/// Buffer between the MCAP writer and the file, bytes.
const FILE_BUFFER_BYTES: usize = 256 << 10;

/// Writes raw postcard channels into one MCAP file.
///
/// - **Chunked and compressed** (zstd by default, [`RecorderOptions`]): a chunk is closed when
///   its uncompressed records reach [`chunk_size_bytes`](RecorderOptions::chunk_size_bytes) or
///   it is older than [`flush_interval`](RecorderOptions::flush_interval), and every closed
///   chunk is flushed to the OS at once. A process killed mid-run (SIGKILL) leaves a file whose
///   complete chunks [`recover`](crate::recover) turns into a finalised copy.
/// - **Channels** ([`ChannelSpec`]): message encoding [`MESSAGE_ENCODING`], the postcard-schema
///   schema embedded with encoding [`SCHEMA_ENCODING`], so readers decode any channel without
///   the Rust types ([`Recording`](crate::Recording)).
/// - **Order**: messages are written in call order; with a
///   [`reorder_window_ns`](RecorderOptions::reorder_window_ns) they are held back and sorted by
///   log time within the window.
/// - **Metadata**: [`write_run_metadata`](Self::write_run_metadata) at the start,
///   [`RecorderStats`] ([`STATS_METADATA`]) written by [`finish`](Self::finish) at the end.
///
/// # Example
/// ```
/// use brswarm_record::{ChannelSpec, McapRecorder, RecorderOptions, Recording, RunMetadata};
///
/// #[derive(serde::Serialize, postcard_schema::Schema)]
/// struct Plan { cycle: u64, max_move_m: f64 }
///
/// # fn main() -> Result<(), brswarm_record::RecordError> {
/// let mut recorder = McapRecorder::new(std::io::Cursor::new(Vec::new()), RecorderOptions::default())?;
/// recorder.write_run_metadata(&RunMetadata::new("run-1", 7, "[game]\n"))?;
/// let plan = recorder.add_channel(&ChannelSpec::of::<Plan>("plan"))?;
/// for cycle in 0..3 {
///     let t_ns = 1_000_000_000 + cycle * 100_000_000;
///     recorder.write_value(plan, t_ns, t_ns, &Plan { cycle, max_move_m: 0.5 })?;
/// }
/// let (stats, file) = recorder.finish()?;
/// assert_eq!(stats.messages_total(), 3);
///
/// let recording = Recording::from_bytes(file.into_inner())?;
/// let decoded: Vec<_> = recording.decoded_messages().collect::<Result<_, _>>()?;
/// assert_eq!(decoded[2].value, serde_json::json!({"cycle": 2, "max_move_m": 0.5}));
/// assert_eq!(recording.run_metadata()?.expect("written").seed, 7);
/// # Ok(())
/// # }
/// ```
pub struct McapRecorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    options: RecorderOptions,
    channels: Vec<ChannelState>,
    stats: RecorderStats,
    /// Uncompressed bytes in the open chunk (0: no chunk open).
    open_chunk_bytes: u64,
    /// When the open chunk got its first record.
    chunk_opened: Option<Instant>,
    last_log_time: Option<u64>,
    pending: BinaryHeap<Reverse<Pending>>,
    newest_pending_log_time: u64,
    next_order: u64,
    encode_buf: Vec<u8>,
}

struct ChannelState {
    mcap_id: u16,
    sequence: u32,
}

/// A message held back by the reorder window, ordered by (log time, arrival).
#[derive(PartialEq, Eq, PartialOrd, Ord)]
struct Pending {
    log_time: u64,
    order: u64,
    channel: ChannelId,
    publish_time: u64,
    data: Vec<u8>,
}

impl McapRecorder<BufWriter<File>> {
    /// Creates the file at `path` (which must not exist: a recording is never overwritten)
    /// and starts recording into it.
    pub fn create(path: impl AsRef<Path>, options: RecorderOptions) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let file = File::create_new(path).map_err(|source| RecordError::Io {
            action: "creating",
            path: path.to_path_buf(),
            source,
        })?;
        Self::new(BufWriter::with_capacity(FILE_BUFFER_BYTES, file), options)
    }

    /// [`finish`](Self::finish), then flushes and `fsync`s the file.
    pub fn finish_file(self) -> Result<RecorderStats, RecordError> {
        let (stats, writer) = self.finish()?;
        let file = writer
            .into_inner()
            .map_err(|e| RecordError::Stream { action: "flushing the recording", source: e.into_error() })?;
        file.sync_all().map_err(|source| RecordError::Stream { action: "syncing the recording", source })?;
        Ok(stats)
    }
}

impl<W: Write + Seek> McapRecorder<W> {
    /// Starts an MCAP file on `writer` (magic and header are written at once).
    pub fn new(writer: W, options: RecorderOptions) -> Result<Self, RecordError> {
        let writer =
            options.mcap_write_options().create(writer).map_err(|e| RecordError::mcap("starting the MCAP file", e))?;
        Ok(Self {
            writer,
            options,
            channels: Vec::new(),
            stats: RecorderStats::default(),
            open_chunk_bytes: 0,
            chunk_opened: None,
            last_log_time: None,
            pending: BinaryHeap::new(),
            newest_pending_log_time: 0,
            next_order: 0,
            encode_buf: Vec::new(),
        })
    }

    /// Registers a raw channel (its schema record and channel record) and returns its handle.
    /// Adding the same spec twice returns the same channel.
    pub fn add_channel(&mut self, spec: &ChannelSpec) -> Result<ChannelId, RecordError> {
        let action = || format!("adding channel {}", spec.topic);
        let schema_id = self
            .writer
            .add_schema(&spec.schema_name, &spec.schema_encoding, &spec.schema_data)
            .map_err(|e| RecordError::mcap(action(), e))?;
        let mcap_id = self
            .writer
            .add_channel(schema_id, &spec.topic, &spec.message_encoding, &spec.metadata)
            .map_err(|e| RecordError::mcap(action(), e))?;
        if let Some(index) = self.channels.iter().position(|c| c.mcap_id == mcap_id) {
            return Ok(ChannelId { index, mcap_id });
        }
        let index = self.channels.len();
        self.channels.push(ChannelState { mcap_id, sequence: 0 });
        self.stats.channels.push(ChannelStats { topic: spec.topic.clone(), ..ChannelStats::default() });
        let record_bytes = 64 + spec.topic.len() + spec.schema_name.len() + spec.schema_data.len();
        self.grow_chunk(record_bytes as u64);
        Ok(ChannelId { index, mcap_id })
    }

    /// Attaches a file (e.g. `config.toml`, media type `application/toml`) at `log_time_ns`.
    /// MCAP puts attachments between chunks: the open chunk is closed first.
    pub fn attach(&mut self, name: &str, media_type: &str, log_time_ns: u64, data: &[u8]) -> Result<(), RecordError> {
        if self.open_chunk_bytes > 0 {
            self.stats.chunks += 1;
        }
        self.open_chunk_bytes = 0;
        self.chunk_opened = None;
        let attachment = mcap::Attachment {
            log_time: log_time_ns,
            create_time: log_time_ns,
            name: name.to_owned(),
            media_type: media_type.to_owned(),
            data: std::borrow::Cow::Borrowed(data),
        };
        self.writer.attach(&attachment).map_err(|e| RecordError::mcap(format!("attaching {name}"), e))?;
        self.close_chunk()
    }

    /// Writes one message: postcard bytes `data` on `channel`, with `log_time_ns` (when it
    /// was received, ns since the Unix epoch) and `publish_time_ns` (when it was sent).
    ///
    /// Closes and flushes the chunk when it is full or old enough.
    pub fn write(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        self.check_channel(channel)?;
        if self.options.reorder_window_ns == 0 {
            return self.write_now(channel, log_time_ns, publish_time_ns, data);
        }
        self.pending.push(Reverse(Pending {
            log_time: log_time_ns,
            order: self.next_order,
            channel,
            publish_time: publish_time_ns,
            data: data.to_vec(),
        }));
        self.next_order += 1;
        self.newest_pending_log_time = self.newest_pending_log_time.max(log_time_ns);
        let release_before = self.newest_pending_log_time.saturating_sub(self.options.reorder_window_ns);
        while self.pending.peek().is_some_and(|Reverse(p)| p.log_time <= release_before) {
            if let Some(Reverse(p)) = self.pending.pop() {
                self.write_now(p.channel, p.log_time, p.publish_time, &p.data)?;
            }
        }
        Ok(())
    }

    /// Postcard-encodes `value` (into a reused buffer) and [`write`](Self::write)s it.
    pub fn write_value<T: Serialize + ?Sized>(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        publish_time_ns: u64,
        value: &T,
    ) -> Result<(), RecordError> {
        self.check_channel(channel)?;
        let mut buf = std::mem::take(&mut self.encode_buf);
        buf.clear();
        let encoded = postcard::to_extend(value, buf);
        let buf = match encoded {
            Ok(buf) => buf,
            Err(source) => {
                return Err(RecordError::Encode { topic: self.stats.channels[channel.index].topic.clone(), source });
            }
        };
        let result = self.write(channel, log_time_ns, publish_time_ns, &buf);
        self.encode_buf = buf;
        result
    }

    /// Writes a metadata record (closing the open chunk first, as MCAP requires) and flushes.
    pub fn write_metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result<(), RecordError> {
        let record = mcap::records::Metadata { name: name.to_owned(), metadata };
        self.write_metadata_record(&record)
    }

    /// Writes the run's [`RUN_METADATA`](crate::RUN_METADATA) and
    /// [`CONFIG_METADATA`](crate::CONFIG_METADATA) records and flushes.
    pub fn write_run_metadata(&mut self, run: &RunMetadata) -> Result<(), RecordError> {
        for record in run.to_records() {
            self.write_metadata_record(&record)?;
        }
        Ok(())
    }

    /// Counts `n` messages of `channel` as lost upstream ([`ChannelStats::dropped`]).
    pub fn add_dropped(&mut self, channel: ChannelId, n: u64) -> Result<(), RecordError> {
        self.check_channel(channel)?;
        self.stats.channels[channel.index].dropped += n;
        Ok(())
    }

    /// The stats so far.
    pub fn stats(&self) -> &RecorderStats {
        &self.stats
    }

    /// Mutable stats, e.g. to add [`extra`](RecorderStats::extra) keys before finishing.
    pub fn stats_mut(&mut self) -> &mut RecorderStats {
        &mut self.stats
    }

    /// Writes every held-back message, closes the open chunk and flushes the underlying writer:
    /// everything written so far survives a crash from now on.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        while let Some(Reverse(p)) = self.pending.pop() {
            self.write_now(p.channel, p.log_time, p.publish_time, &p.data)?;
        }
        self.close_chunk()
    }

    /// Closes and flushes the open chunk if it is older than the
    /// [`flush_interval`](RecorderOptions::flush_interval); call it when idle. Returns whether
    /// a chunk was closed.
    pub fn flush_if_due(&mut self) -> Result<bool, RecordError> {
        if self.chunk_due() {
            self.close_chunk()?;
            return Ok(true);
        }
        Ok(false)
    }

    /// Writes what is held back, the [`STATS_METADATA`] record, the summary and the footer.
    /// Returns the final stats and the underlying writer (flushed).
    pub fn finish(mut self) -> Result<(RecorderStats, W), RecordError> {
        self.flush()?;
        let record = mcap::records::Metadata { name: STATS_METADATA.to_owned(), metadata: self.stats.to_metadata() };
        self.writer.write_metadata(&record).map_err(|e| RecordError::mcap("writing the recorder stats", e))?;
        self.writer.finish().map_err(|e| RecordError::mcap("writing the summary", e))?;
        let stats = std::mem::take(&mut self.stats);
        let mut writer = self.writer.into_inner();
        writer.flush().map_err(|source| RecordError::Stream { action: "flushing the recording", source })?;
        Ok((stats, writer))
    }

    fn check_channel(&self, channel: ChannelId) -> Result<(), RecordError> {
        match self.channels.get(channel.index) {
            Some(c) if c.mcap_id == channel.mcap_id => Ok(()),
            _ => Err(RecordError::UnknownChannel { channel: channel.mcap_id }),
        }
    }

    fn write_now(
        &mut self,
        channel: ChannelId,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        if self.last_log_time.is_some_and(|last| log_time < last) {
            self.stats.out_of_order += 1;
        }
        self.last_log_time = Some(self.last_log_time.map_or(log_time, |last| last.max(log_time)));
        let state = &mut self.channels[channel.index];
        let header = mcap::records::MessageHeader {
            channel_id: state.mcap_id,
            sequence: state.sequence,
            log_time,
            publish_time,
        };
        state.sequence = state.sequence.wrapping_add(1);
        self.writer.write_to_known_channel(&header, data).map_err(|e| {
            RecordError::mcap(format!("writing a message on {}", self.stats.channels[channel.index].topic), e)
        })?;
        let stats = &mut self.stats.channels[channel.index];
        stats.messages += 1;
        stats.bytes += data.len() as u64;
        self.grow_chunk(MESSAGE_RECORD_OVERHEAD + data.len() as u64);
        if self.open_chunk_bytes >= self.options.chunk_size_bytes || self.chunk_due() {
            self.close_chunk()?;
        }
        Ok(())
    }

    fn grow_chunk(&mut self, bytes: u64) {
        self.open_chunk_bytes += bytes;
        self.chunk_opened.get_or_insert_with(Instant::now);
    }

    fn chunk_due(&self) -> bool {
        match (self.chunk_opened, self.options.flush_interval) {
            (Some(opened), Some(interval)) => opened.elapsed() >= interval,
            _ => false,
        }
    }

    fn close_chunk(&mut self) -> Result<(), RecordError> {
        self.writer.flush().map_err(|e| RecordError::mcap("closing a chunk", e))?;
        if self.open_chunk_bytes > 0 {
            self.stats.chunks += 1;
        }
        self.open_chunk_bytes = 0;
        self.chunk_opened = None;
        Ok(())
    }

    fn write_metadata_record(&mut self, record: &mcap::records::Metadata) -> Result<(), RecordError> {
        // MCAP puts metadata between chunks: the mcap writer closes the open chunk first.
        if self.open_chunk_bytes > 0 {
            self.stats.chunks += 1;
        }
        self.open_chunk_bytes = 0;
        self.chunk_opened = None;
        self.writer
            .write_metadata(record)
            .map_err(|e| RecordError::mcap(format!("writing metadata {:?}", record.name), e))?;
        self.close_chunk()
    }
}
