//! Write, read back (with the mcap crate itself and with [`Recording`]), recover.

use std::io::Cursor;
use std::time::Duration;

use postcard_schema::Schema;
use proptest::prelude::*;
use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use crate::*;

/// Like `brswarm::Header`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
struct Stamp {
    run_id: u64,
    cycle: u64,
    mono_ns: u64,
    wall_ns: u64,
}

/// Small and frequent, like `mocap/state`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
struct Pose {
    header: Stamp,
    frame: u64,
    position_m: [[f64; 3]; 4],
    valid: [bool; 4],
}

/// Big, like `ibr/round`: nested fixed arrays behind serde-big-array.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
struct Round {
    header: Stamp,
    iteration: u32,
    #[serde(with = "BigArray")]
    points: [[f64; 3]; 64],
    respond_mask: u32,
}

/// Text and enums-as-u8, like `health`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema)]
struct Beat {
    header: Stamp,
    kind: u8,
    message: String,
    late: Option<u32>,
}

fn stamp(i: u64) -> Stamp {
    Stamp { run_id: 0xdead_beef, cycle: i / 10, mono_ns: 1_000 + i, wall_ns: 1_700_000_000_000_000_000 + i * 1_000 }
}

fn pose(i: u64) -> Pose {
    let x = i as f64 * 0.01;
    Pose { header: stamp(i), frame: i, position_m: [[x, -x, 0.3]; 4], valid: [true, !i.is_multiple_of(3), false, true] }
}

fn round(i: u64) -> Round {
    let mut points = [[0.0; 3]; 64];
    for (k, p) in points.iter_mut().enumerate() {
        *p = [k as f64 * 0.1 + i as f64, (k as f64).sin(), -(i as f64) / 7.0];
    }
    Round { header: stamp(i), iteration: (i % 10) as u32, points, respond_mask: 0b1011 }
}

fn beat(i: u64) -> Beat {
    Beat {
        header: stamp(i),
        kind: 4,
        message: format!("planner {i}: β=0.05"),
        late: i.is_multiple_of(2).then_some(i as u32),
    }
}

/// A recorded message, as the test wrote it.
#[derive(Debug, Clone, PartialEq)]
struct Sent {
    topic: &'static str,
    log_time: u64,
    publish_time: u64,
    data: Vec<u8>,
    json: serde_json::Value,
}

struct Channels {
    pose: ChannelId,
    round: ChannelId,
    beat: ChannelId,
}

fn add_channels<W: std::io::Write + std::io::Seek>(r: &mut McapRecorder<W>) -> Channels {
    Channels {
        pose: r.add_channel(&ChannelSpec::of::<Pose>("mocap/state").with_metadata("expected_rate_hz", "100")).unwrap(),
        round: r.add_channel(&ChannelSpec::of::<Round>("ibr/round")).unwrap(),
        beat: r.add_channel(&ChannelSpec::of::<Beat>("health")).unwrap(),
    }
}

/// Writes `n` steps of the mix (every step a pose, every 3rd a round, every 10th a beat).
fn write_mix<W: std::io::Write + std::io::Seek>(
    r: &mut McapRecorder<W>,
    c: &Channels,
    steps: std::ops::Range<u64>,
    sent: &mut Vec<Sent>,
) {
    fn one<W: std::io::Write + std::io::Seek, T: Serialize>(
        r: &mut McapRecorder<W>,
        channel: ChannelId,
        topic: &'static str,
        log_time: u64,
        value: &T,
        sent: &mut Vec<Sent>,
    ) {
        let data = postcard::to_allocvec(value).unwrap();
        let publish_time = log_time - 500;
        r.write(channel, log_time, publish_time, &data).unwrap();
        sent.push(Sent { topic, log_time, publish_time, data, json: serde_json::to_value(value).unwrap() });
    }
    for i in steps {
        let t = 1_700_000_000_000_000_000 + i * 1_000_000;
        one(r, c.pose, "mocap/state", t, &pose(i), sent);
        if i.is_multiple_of(3) {
            one(r, c.round, "ibr/round", t + 10, &round(i), sent);
        }
        if i.is_multiple_of(10) {
            one(r, c.beat, "health", t + 20, &beat(i), sent);
        }
    }
}

fn run_metadata() -> RunMetadata {
    let mut m = RunMetadata::new("test-run-1", 42, "[game]\nbeta = 0.1\nsamples = 20000\n");
    m.core_assignment = "planner-0=0,planner-1=1".into();
    m.git_revision = "0123456789abcdef".into(); // not the live checkout: others edit it meanwhile
    m.host = "lab-pc".into();
    m.started_wall_ns = 1_700_000_000_000_000_000;
    m.versions.insert("brswarm-recorder".into(), "0.1.0".into());
    m
}

fn small_chunks() -> RecorderOptions {
    RecorderOptions { chunk_size_bytes: 16 << 10, flush_interval: None, ..RecorderOptions::default() }
}

/// A finished recording of `steps` steps, and what was written into it.
fn finished(steps: u64, options: RecorderOptions) -> (Vec<u8>, Vec<Sent>, RecorderStats) {
    let mut r = McapRecorder::new(Cursor::new(Vec::new()), options).unwrap();
    r.write_run_metadata(&run_metadata()).unwrap();
    let c = add_channels(&mut r);
    let mut sent = Vec::new();
    write_mix(&mut r, &c, 0..steps, &mut sent);
    r.add_dropped(c.round, 2).unwrap();
    r.stats_mut().extra.insert("stop_reason".into(), "control-stop".into());
    let (stats, cursor) = r.finish().unwrap();
    (cursor.into_inner(), sent, stats)
}

#[test]
fn the_mcap_crate_reads_back_channels_schemas_counts_and_order() {
    let (bytes, sent, stats) = finished(300, small_chunks());
    let summary = mcap::Summary::read(&bytes).unwrap().expect("finished file has a summary");

    let mut topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (c.topic.clone(), c.message_encoding.clone(), s.name.clone(), s.encoding.clone())
        })
        .collect();
    topics.sort();
    let expect =
        |t: &str, n: &str| (t.to_string(), "postcard".to_string(), n.to_string(), "postcard-schema".to_string());
    assert_eq!(topics, vec![expect("health", "Beat"), expect("ibr/round", "Round"), expect("mocap/state", "Pose")]);
    let pose_channel = summary.channels.values().find(|c| c.topic == "mocap/state").unwrap();
    assert_eq!(pose_channel.metadata["expected_rate_hz"], "100");

    let statistics = summary.stats.as_ref().expect("statistics");
    assert_eq!(statistics.message_count, sent.len() as u64);
    for (id, channel) in &summary.channels {
        let n = sent.iter().filter(|s| s.topic == channel.topic).count() as u64;
        assert_eq!(statistics.channel_message_counts[id], n, "{}", channel.topic);
    }
    assert!(summary.chunk_indexes.len() > 10, "16 KiB chunks: {} chunks", summary.chunk_indexes.len());
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "zstd"));
    assert!(summary.chunk_indexes.iter().all(|c| c.compressed_size < c.uncompressed_size));

    let read: Vec<mcap::Message> = mcap::MessageStream::new(&bytes).unwrap().map(Result::unwrap).collect();
    assert_eq!(read.len(), sent.len());
    for (m, s) in read.iter().zip(&sent) {
        assert_eq!((m.channel.topic.as_str(), m.log_time, m.publish_time), (s.topic, s.log_time, s.publish_time));
        assert_eq!(&m.data[..], &s.data[..]);
    }
    assert!(read.windows(2).all(|w| w[0].log_time <= w[1].log_time), "log-time order");
    // Per-channel sequence numbers count from 0.
    let rounds: Vec<u32> = read.iter().filter(|m| m.channel.topic == "ibr/round").map(|m| m.sequence).collect();
    assert_eq!(rounds, (0..rounds.len() as u32).collect::<Vec<_>>());

    assert_eq!(stats.messages_total(), sent.len() as u64);
    assert_eq!(stats.chunks as usize, summary.chunk_indexes.len());
}

#[test]
fn messages_decode_without_the_types_to_the_original_json() {
    let (bytes, sent, _) = finished(100, RecorderOptions::default());
    let recording = Recording::from_bytes(bytes).unwrap();
    let decoded: Vec<DecodedMessage> = recording.decoded_messages().collect::<Result<_, _>>().unwrap();
    assert_eq!(decoded.len(), sent.len());
    for (d, s) in decoded.iter().zip(&sent) {
        assert_eq!(d.topic, s.topic);
        assert_eq!(d.log_time_ns, s.log_time);
        assert_eq!(d.value, s.json, "{} at {}", s.topic, s.log_time);
    }
    let round = recording.channel("ibr/round").unwrap();
    assert_eq!(round.schema.as_ref().unwrap(), &postcard_schema::schema::owned::OwnedNamedType::from(Round::SCHEMA));
    assert_eq!(recording.message_count("ibr/round"), sent.iter().filter(|s| s.topic == "ibr/round").count() as u64);
}

#[test]
fn run_metadata_and_stats_are_in_the_file() {
    let (bytes, sent, stats) = finished(50, RecorderOptions::default());
    let recording = Recording::from_bytes(bytes).unwrap();
    assert_eq!(recording.run_metadata().unwrap(), Some(run_metadata()));
    let names: Vec<String> = recording.metadata().unwrap().into_iter().map(|m| m.name).collect();
    assert_eq!(names, [RUN_METADATA, CONFIG_METADATA, STATS_METADATA]);
    let read = recording.recorder_stats().unwrap().expect("stats written");
    assert_eq!(read, stats);
    assert_eq!(read.messages_total(), sent.len() as u64);
    assert_eq!(read.channel("ibr/round").unwrap().dropped, 2);
    assert_eq!(read.dropped_total(), 2);
    assert_eq!(read.extra["stop_reason"], "control-stop");
    let config = recording.metadata_named(CONFIG_METADATA).unwrap().unwrap();
    assert_eq!(config["toml"], "[game]\nbeta = 0.1\nsamples = 20000\n");
}

#[test]
fn the_reorder_window_sorts_interleaved_sources_by_log_time() {
    let options = RecorderOptions { reorder_window_ns: 1_000, ..RecorderOptions::default() };
    let mut r = McapRecorder::new(Cursor::new(Vec::new()), options).unwrap();
    let c = add_channels(&mut r);
    // Two sources whose log times interleave by up to 600 ns, then one message 15 µs late.
    let arrivals = [1_000, 500, 1_600, 1_100, 9_000, 4_000, 20_000, 5_000];
    for t in arrivals {
        r.write_value(c.pose, t, t, &pose(t)).unwrap();
    }
    let (stats, cursor) = r.finish().unwrap();
    let bytes = cursor.into_inner();
    let times: Vec<u64> = mcap::MessageStream::new(&bytes).unwrap().map(|m| m.unwrap().log_time).collect();
    // Within the window everything is sorted; 5000 arrived after 20000 had released 9000.
    assert_eq!(times, [500, 1_000, 1_100, 1_600, 4_000, 9_000, 5_000, 20_000]);
    assert_eq!(stats.out_of_order, 1);
}

#[test]
fn without_a_window_backward_log_times_are_counted() {
    let mut r = McapRecorder::new(Cursor::new(Vec::new()), RecorderOptions::default()).unwrap();
    let c = add_channels(&mut r);
    for t in [10, 20, 15, 30] {
        r.write_value(c.pose, t, t, &pose(t)).unwrap();
    }
    assert_eq!(r.stats().out_of_order, 1);
}

#[test]
fn the_flush_interval_closes_quiet_chunks() {
    let options = RecorderOptions { flush_interval: Some(Duration::from_millis(20)), ..RecorderOptions::default() };
    let mut r = McapRecorder::new(Cursor::new(Vec::new()), options).unwrap();
    let c = add_channels(&mut r);
    r.write_value(c.pose, 1, 1, &pose(1)).unwrap();
    assert!(!r.flush_if_due().unwrap());
    std::thread::sleep(Duration::from_millis(30));
    assert!(r.flush_if_due().unwrap());
    assert!(!r.flush_if_due().unwrap(), "nothing open any more");
    assert_eq!(r.stats().chunks, 1);
}

#[test]
fn a_recording_is_never_overwritten_and_unknown_channels_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    std::fs::write(&path, b"precious").unwrap();
    assert!(matches!(McapRecorder::create(&path, RecorderOptions::default()), Err(RecordError::Io { .. })));
    assert_eq!(std::fs::read(&path).unwrap(), b"precious");

    let mut a = McapRecorder::new(Cursor::new(Vec::new()), RecorderOptions::default()).unwrap();
    let mut b = McapRecorder::new(Cursor::new(Vec::new()), RecorderOptions::default()).unwrap();
    let _ = add_channels(&mut a);
    let foreign = add_channels(&mut a).beat;
    assert_eq!(foreign.index(), 2, "adding the same spec again returns the same channel");
    assert!(matches!(b.write(foreign, 1, 1, &[]), Err(RecordError::UnknownChannel { .. })));
}

#[test]
fn unfinished_and_foreign_files_are_refused_with_a_reason() {
    assert!(matches!(Recording::from_bytes(b"not an mcap".to_vec()), Err(RecordError::NotMcap { .. })));
    let (bytes, _, _) = finished(20, RecorderOptions::default());
    let cut = bytes[..bytes.len() / 2].to_vec();
    assert!(matches!(Recording::from_bytes(cut), Err(RecordError::Unfinished { .. })));
    assert!(matches!(
        recover_stream(&b"GIF89a..."[..], None, Cursor::new(Vec::new())),
        Err(RecordError::NotMcap { .. })
    ));
}

/// What a SIGKILL leaves: the file as it is on disk while the recorder still runs.
#[test]
fn a_killed_recording_recovers_every_closed_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let options = RecorderOptions { chunk_size_bytes: 64 << 10, flush_interval: None, ..RecorderOptions::default() };
    let mut r = McapRecorder::create(&path, options).unwrap();
    r.write_run_metadata(&run_metadata()).unwrap();
    let c = add_channels(&mut r);
    let mut sent = Vec::new();
    write_mix(&mut r, &c, 0..200, &mut sent);
    r.flush().unwrap();
    let safe = sent.len();
    write_mix(&mut r, &c, 200..230, &mut sent); // an open chunk, partly written to the file
    let on_disk = std::fs::read(&path).unwrap();
    std::mem::forget(r); // no finish: the process "died" here

    assert!(matches!(Recording::from_bytes(on_disk.clone()), Err(RecordError::Unfinished { .. })));
    let killed = dir.path().join("killed.mcap");
    std::fs::write(&killed, &on_disk).unwrap();
    let recovered = dir.path().join("recovered.mcap");
    let report = recover(&killed, &recovered).unwrap();
    assert_eq!(report.messages, safe as u64);
    assert_eq!(report.metadata, 2);
    assert!(matches!(report.end, RecoveryEnd::Truncated { .. }), "{:?}", report.end);
    assert!(report.chunks > 1);

    let recording = Recording::open(&recovered).unwrap();
    let decoded: Vec<DecodedMessage> = recording.decoded_messages().collect::<Result<_, _>>().unwrap();
    assert_eq!(decoded.len(), safe);
    for (d, s) in decoded.iter().zip(&sent) {
        assert_eq!((d.topic.as_str(), d.log_time_ns, &d.value), (s.topic, s.log_time, &s.json));
    }
    assert_eq!(recording.run_metadata().unwrap(), Some(run_metadata()));
    assert_eq!(recording.recorder_stats().unwrap(), None, "the killed recorder wrote no stats");
    let about = recording.metadata_named(RECOVERY_METADATA).unwrap().expect("recovery noted");
    assert_eq!(about["messages"], safe.to_string());
    assert!(matches!(recover(&killed, &recovered), Err(RecordError::Io { action: "creating", .. })));
}

#[test]
fn recovering_a_finished_file_keeps_everything() {
    let (bytes, sent, _) = finished(120, small_chunks());
    let (report, out) = recover_stream(&bytes[..], Some(bytes.len() as u64), Cursor::new(Vec::new())).unwrap();
    assert_eq!(report.end, RecoveryEnd::Complete);
    assert_eq!(report.messages, sent.len() as u64);
    assert_eq!(report.metadata, 3);
    assert_eq!(report.skipped_chunks, 0);
    let recording = Recording::from_bytes(out.into_inner()).unwrap();
    assert_eq!(recording.recorder_stats().unwrap().unwrap().messages_total(), sent.len() as u64);
}

#[test]
fn a_corrupt_chunk_is_skipped_and_the_rest_kept() {
    let (mut bytes, sent, _) = finished(120, small_chunks());
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let second = &summary.chunk_indexes[1];
    let in_second = summary.stream_chunk(&bytes, second).unwrap().count() as u64;
    // Flip a byte in the middle of the second chunk's compressed data.
    let at = (second.chunk_start_offset + second.chunk_length - second.compressed_size / 2) as usize;
    bytes[at] ^= 0x55;
    let (report, _) = recover_stream(&bytes[..], Some(bytes.len() as u64), Cursor::new(Vec::new())).unwrap();
    assert_eq!(report.skipped_chunks, 1);
    assert_eq!(report.messages, sent.len() as u64 - in_second);
    assert_eq!(report.end, RecoveryEnd::Complete);
}

/// The test file for truncation: many chunks and metadata, plus where each complete chunk and
/// metadata record ends and how many messages each chunk holds.
struct Truncatable {
    bytes: Vec<u8>,
    sent: Vec<Sent>,
    chunk_ends: Vec<(u64, u64)>,
    metadata_ends: Vec<u64>,
    data_end: u64,
}

fn truncatable() -> &'static Truncatable {
    static FILE: std::sync::OnceLock<Truncatable> = std::sync::OnceLock::new();
    FILE.get_or_init(|| {
        let (bytes, sent, _) = finished(150, small_chunks());
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let chunk_ends = summary
            .chunk_indexes
            .iter()
            .map(|c| {
                let n = summary.stream_chunk(&bytes, c).unwrap().count() as u64;
                (c.chunk_start_offset + c.chunk_length, n)
            })
            .collect();
        let metadata_ends = summary.metadata_indexes.iter().map(|m| m.offset + m.length).collect();
        let data_end = summary.chunk_indexes.iter().map(|c| c.chunk_start_offset + c.chunk_length).max().unwrap();
        Truncatable { bytes, sent, chunk_ends, metadata_ends, data_end }
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn truncation_anywhere_recovers_every_complete_chunk(fraction in 0.0f64..1.0, with_len in any::<bool>()) {
        let file = truncatable();
        let cut = ((file.data_end as f64 + 64.0) * fraction) as usize;
        let cut = cut.min(file.bytes.len());
        let input = &file.bytes[..cut];
        let len = with_len.then_some(cut as u64);
        let (report, out) = recover_stream(input, len, Cursor::new(Vec::new())).unwrap();

        let complete: u64 = file.chunk_ends.iter().filter(|(end, _)| *end <= cut as u64).map(|(_, n)| n).sum();
        let metadata = file.metadata_ends.iter().filter(|end| **end <= cut as u64).count() as u64;
        prop_assert_eq!(report.messages, complete);
        prop_assert_eq!(report.metadata, metadata);
        prop_assert_eq!(report.skipped_chunks, 0);

        // The recovered file is a finished MCAP holding exactly the first `complete` messages.
        let out = out.into_inner();
        prop_assert!(mcap::Summary::read(&out).unwrap().is_some());
        let read: Vec<mcap::Message> = mcap::MessageStream::new(&out).unwrap().map(Result::unwrap).collect();
        prop_assert_eq!(read.len() as u64, complete);
        for (m, s) in read.iter().zip(&file.sent) {
            prop_assert_eq!((m.channel.topic.as_str(), m.log_time), (s.topic, s.log_time));
            prop_assert_eq!(&m.data[..], &s.data[..]);
        }
    }
}
