//! Turning an unfinished recording (the recorder was killed) into a finalised file.
//!
//! A recorder killed mid-run leaves its complete chunks on disk (every closed chunk is
//! flushed to the OS at once), then possibly a half-written chunk whose header still holds
//! the writer's placeholder length, and no summary or footer. [`recover`] reads the file
//! record by record with the mcap crate's primitives (`mcap::parse_record`,
//! `mcap::read::ChunkReader`), never trusting a length beyond the end of the input, keeps
//! every complete record (schemas, channels, metadata, attachments and every message of every
//! chunk whose CRC and compression check out), stops at the first truncated record, and
//! writes a finalised copy with summary and indexes plus a [`RECOVERY_METADATA`] record
//! describing what was kept.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::path::Path;

use mcap::records::Record;

use crate::{RecordError, RecorderOptions};

/// Metadata record name that [`recover`] appends, describing the recovery.
pub const RECOVERY_METADATA: &str = "brswarm.recovery";

/// A chunk claiming more uncompressed bytes than this is treated as corrupt, bytes (our
/// chunks are about 1 MiB).
const MAX_CHUNK_UNCOMPRESSED_BYTES: u64 = 1 << 30;

/// Where reading the input stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RecoveryEnd {
    /// The data section ended properly (the file was finished; the copy is equivalent).
    Complete,
    /// The input ended inside the record starting at `offset` (or exactly at a record
    /// boundary, without a data end): the normal state of a killed recorder.
    Truncated {
        /// Byte offset of the first incomplete record.
        offset: u64,
    },
    /// A complete record at `offset` could not be parsed, so later framing cannot be trusted.
    Corrupt {
        /// Byte offset of the record.
        offset: u64,
        /// What was wrong.
        reason: String,
    },
}

/// What [`recover`] kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecoveryReport {
    /// Bytes of input read.
    pub input_bytes: u64,
    /// The input up to this offset was made of complete records.
    pub intact_bytes: u64,
    /// Complete chunks recovered.
    pub chunks: u64,
    /// Complete chunks dropped because their CRC, compression or records were bad.
    pub skipped_chunks: u64,
    /// Messages recovered.
    pub messages: u64,
    /// Messages dropped because their channel was never defined (or was refused).
    pub orphan_messages: u64,
    /// Schema and channel records that were refused (conflicting ids).
    pub refused_definitions: u64,
    /// Metadata records recovered.
    pub metadata: u64,
    /// Attachments recovered.
    pub attachments: u64,
    /// Where reading stopped.
    pub end: RecoveryEnd,
}

impl RecoveryReport {
    /// The [`RECOVERY_METADATA`] record's key/value map.
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("input_bytes".into(), self.input_bytes.to_string());
        m.insert("intact_bytes".into(), self.intact_bytes.to_string());
        m.insert("chunks".into(), self.chunks.to_string());
        m.insert("skipped_chunks".into(), self.skipped_chunks.to_string());
        m.insert("messages".into(), self.messages.to_string());
        m.insert("orphan_messages".into(), self.orphan_messages.to_string());
        m.insert("refused_definitions".into(), self.refused_definitions.to_string());
        m.insert("metadata".into(), self.metadata.to_string());
        m.insert("attachments".into(), self.attachments.to_string());
        let end = match &self.end {
            RecoveryEnd::Complete => "complete".to_owned(),
            RecoveryEnd::Truncated { offset } => format!("truncated at byte {offset}"),
            RecoveryEnd::Corrupt { offset, reason } => format!("corrupt record at byte {offset}: {reason}"),
        };
        m.insert("end".into(), end);
        m
    }
}

/// Reads the (possibly unfinished) MCAP file `input` and writes a finalised copy to `output`
/// (which must not exist), keeping every complete chunk.
///
/// A recorder killed mid-run leaves its complete chunks on disk, then possibly a half-written
/// chunk whose header still holds the writer's placeholder length, and no summary or footer.
/// This reads the file record by record with the mcap crate's primitives
/// (`mcap::parse_record`, `mcap::read::ChunkReader`), never trusting a length beyond the end
/// of the input; keeps every complete record (schemas, channels, metadata, attachments, and
/// every message of every chunk whose CRC and compression check out; a corrupt chunk is
/// skipped); stops at the first truncated record; and writes a finalised copy with summary
/// and indexes plus a [`RECOVERY_METADATA`] record saying what was kept.
///
/// ```
/// # fn main() -> Result<(), brswarm_record::RecordError> {
/// # let dir = tempfile::tempdir().unwrap();
/// # let killed = dir.path().join("run.mcap");
/// # std::fs::write(&killed, b"\x89MCAP0\r\n").unwrap(); // the magic and nothing else
/// let report = brswarm_record::recover(&killed, dir.path().join("run.recovered.mcap"))?;
/// println!("kept {} messages from {} chunks ({:?})", report.messages, report.chunks, report.end);
/// # assert_eq!(report.messages, 0);
/// # Ok(())
/// # }
/// ```
pub fn recover(input: impl AsRef<Path>, output: impl AsRef<Path>) -> Result<RecoveryReport, RecordError> {
    let (input, output) = (input.as_ref(), output.as_ref());
    fn io<'a>(action: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> RecordError + 'a {
        move |source| RecordError::Io { action, path: path.to_path_buf(), source }
    }
    let file = File::open(input).map_err(io("opening", input))?;
    let len = file.metadata().map_err(io("reading the size of", input))?.len();
    let out = File::create_new(output).map_err(io("creating", output))?;
    let (report, writer) = recover_stream(BufReader::new(file), Some(len), BufWriter::new(out))?;
    let out = writer.into_inner().map_err(|e| RecordError::Io {
        action: "flushing",
        path: output.to_path_buf(),
        source: e.into_error(),
    })?;
    out.sync_all().map_err(io("syncing", output))?;
    Ok(report)
}

/// [`recover`] between streams: reads `input` (of `input_len` bytes, if known: lengths beyond
/// it are not even attempted) and writes the finalised MCAP to `output`, returned flushed.
pub fn recover_stream<R: Read, W: Write + Seek>(
    mut input: R,
    input_len: Option<u64>,
    output: W,
) -> Result<(RecoveryReport, W), RecordError> {
    let mut out = RecorderOptions::default()
        .mcap_write_options()
        .chunk_size(Some(1 << 20))
        .create(output)
        .map_err(|e| RecordError::mcap("starting the recovered file", e))?;
    let mut report = RecoveryReport {
        input_bytes: 0,
        intact_bytes: 0,
        chunks: 0,
        skipped_chunks: 0,
        messages: 0,
        orphan_messages: 0,
        refused_definitions: 0,
        metadata: 0,
        attachments: 0,
        end: RecoveryEnd::Truncated { offset: 0 },
    };

    let mut magic = Vec::with_capacity(mcap::MAGIC.len());
    read_up_to(&mut input, mcap::MAGIC.len() as u64, &mut magic)?;
    report.input_bytes = magic.len() as u64;
    if !mcap::MAGIC.starts_with(&magic) {
        return Err(RecordError::NotMcap { what: "the input".into() });
    }
    if magic.len() == mcap::MAGIC.len() {
        report.intact_bytes = magic.len() as u64;
        report.end = read_records(&mut input, input_len, &mut out, &mut report)?;
    }

    out.write_metadata(&mcap::records::Metadata { name: RECOVERY_METADATA.into(), metadata: report.to_metadata() })
        .map_err(|e| RecordError::mcap("writing the recovery metadata", e))?;
    out.finish().map_err(|e| RecordError::mcap("writing the recovered summary", e))?;
    let mut writer = out.into_inner();
    writer.flush().map_err(|source| RecordError::Stream { action: "flushing the recovered file", source })?;
    Ok((report, writer))
}

/// Reads top-level records until the data section ends or the input runs out.
fn read_records<R: Read, W: Write + Seek>(
    input: &mut R,
    input_len: Option<u64>,
    out: &mut mcap::Writer<W>,
    report: &mut RecoveryReport,
) -> Result<RecoveryEnd, RecordError> {
    let mut body = Vec::new();
    loop {
        let offset = report.intact_bytes;
        let mut head = Vec::with_capacity(9);
        read_up_to(input, 9, &mut head)?;
        report.input_bytes += head.len() as u64;
        if head.len() < 9 {
            return Ok(RecoveryEnd::Truncated { offset });
        }
        let opcode = head[0];
        let len = u64::from_le_bytes([head[1], head[2], head[3], head[4], head[5], head[6], head[7], head[8]]);
        // A killed writer leaves u64::MAX as the open chunk's length: never allocate for it.
        if input_len.is_some_and(|total| len > total.saturating_sub(offset + 9)) {
            return Ok(RecoveryEnd::Truncated { offset });
        }
        body.clear();
        read_up_to(input, len, &mut body)?;
        report.input_bytes += body.len() as u64;
        if (body.len() as u64) < len {
            return Ok(RecoveryEnd::Truncated { offset });
        }
        let record = match mcap::parse_record(opcode, &body) {
            Ok(record) => record,
            Err(e) => return Ok(RecoveryEnd::Corrupt { offset, reason: e.to_string() }),
        };
        report.intact_bytes = offset + 9 + len;
        match record {
            Record::DataEnd(_) | Record::Footer(_) => return Ok(RecoveryEnd::Complete),
            Record::Chunk { header, data } => {
                if header.uncompressed_size > MAX_CHUNK_UNCOMPRESSED_BYTES {
                    report.skipped_chunks += 1;
                    continue;
                }
                let records: Result<Vec<Record<'_>>, mcap::McapError> =
                    mcap::read::ChunkReader::new(header, &data).and_then(|reader| reader.collect());
                match records {
                    Ok(records) => {
                        report.chunks += 1;
                        for inner in records {
                            keep(inner.into_owned(), out, report)?;
                        }
                    }
                    Err(_) => report.skipped_chunks += 1,
                }
            }
            other => keep(other.into_owned(), out, report)?,
        }
    }
}

/// Copies one complete record into the output.
fn keep<W: Write + Seek>(
    record: Record<'static>,
    out: &mut mcap::Writer<W>,
    report: &mut RecoveryReport,
) -> Result<(), RecordError> {
    match record {
        Record::Schema { header, data } => {
            let added = out.add_schema_with_id(header.id, &header.name, &header.encoding, &data);
            report.refused_definitions += u64::from(added.is_err());
        }
        Record::Channel(c) => {
            let added = out.add_channel_with_id(c.id, c.schema_id, &c.topic, &c.message_encoding, &c.metadata);
            report.refused_definitions += u64::from(added.is_err());
        }
        Record::Message { header, data } => match out.write_to_known_channel(&header, &data) {
            Ok(()) => report.messages += 1,
            Err(mcap::McapError::UnknownChannel(..)) => report.orphan_messages += 1,
            Err(e) => return Err(RecordError::mcap("writing a recovered message", e)),
        },
        Record::Metadata(m) => {
            out.write_metadata(&m).map_err(|e| RecordError::mcap("writing recovered metadata", e))?;
            report.metadata += 1;
        }
        Record::Attachment { header, data, .. } => {
            let attachment = mcap::Attachment {
                log_time: header.log_time,
                create_time: header.create_time,
                name: header.name,
                media_type: header.media_type,
                data,
            };
            out.attach(&attachment).map_err(|e| RecordError::mcap("writing a recovered attachment", e))?;
            report.attachments += 1;
        }
        // Indexes, statistics and the old header are rebuilt by the new writer; unknown
        // (private) records are not ours to copy.
        _ => {}
    }
    Ok(())
}

/// Appends up to `n` bytes of `input` to `buf` (fewer only at end of input).
fn read_up_to<R: Read>(input: &mut R, n: u64, buf: &mut Vec<u8>) -> Result<(), RecordError> {
    input
        .by_ref()
        .take(n)
        .read_to_end(buf)
        .map(|_| ())
        .map_err(|source| RecordError::Stream { action: "reading the recording to recover", source })
}
