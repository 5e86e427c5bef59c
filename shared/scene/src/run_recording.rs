//! [`RunRecording`]: a run's MCAP file — the raw channels, the Foxglove view derived from
//! them, the run metadata and the config attachment — shared by the recorder service and the
//! offline runner (`brswarm sim --mcap`), so both write the same channels.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use crate::{RunView, SceneTopic, ViewSink, channel_spec};
use brswarm_config::RunConfig;
use brswarm_msgs::{Payload, TopicId};
use brswarm_record::{ChannelId, McapRecorder, RecordError, RecorderOptions, RecorderStats, RunMetadata};

/// Name of the config attachment (the effective config, TOML).
pub const CONFIG_ATTACHMENT: &str = "config.toml";

/// Why a run's recording could not start.
#[derive(Debug, thiserror::Error)]
pub enum RunRecordingError {
    /// The run config does not describe a valid game.
    #[error(transparent)]
    Config(#[from] brswarm_config::ConfigError),
    /// Creating or writing the MCAP file failed.
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// One run's recording: every raw channel ([`channel_spec`], [`TopicId::ALL`] order) plus
/// the Foxglove channels of this crate ([`SceneTopic`]), fed from the raw messages as they are written.
///
/// # Example
/// ```
/// use brswarm_config::RunConfig;
/// use brswarm_msgs::{Plan, TopicId};
/// use brswarm_record::{McapRecorder, RecorderOptions, Recording, RunMetadata};
/// use brswarm_scene::RunRecording;
/// let config = RunConfig::from_toml_str("[scenario]\nagents = 2\n", "inline").unwrap();
/// let metadata = RunMetadata::new("run-1", config.seed(), &config.to_toml_string().unwrap());
/// let recorder = McapRecorder::new(std::io::Cursor::new(Vec::new()), RecorderOptions::default()).unwrap();
/// let mut run = RunRecording::new(recorder, &config, &metadata, 90.0, 1_000).unwrap();
/// run.write_payload(TopicId::Plan, 2_000, &Plan { n_agents: 2, horizon: 10, ..Plan::ZERO }).unwrap();
/// let (_, file) = run.finish().unwrap();
/// let recording = Recording::from_bytes(file.into_inner()).unwrap();
/// assert_eq!(recording.message_count("plan"), 1);
/// assert_eq!(recording.message_count("/diagnostics"), 1);
/// assert!(recording.message_count("/scene/world") >= 1);
/// ```
///
/// With a [`ViewSink`] ([`set_view_sink`](Self::set_view_sink)) every Foxglove message goes
/// there too, with the bytes and log time the file gets.
pub struct RunRecording<W: Write + Seek> {
    recorder: McapRecorder<W>,
    raw: Vec<ChannelId>,
    scene: Vec<ChannelId>,
    view: RunView,
    encode_buf: Vec<u8>,
    sink: Option<Box<dyn ViewSink>>,
}

impl RunRecording<BufWriter<File>> {
    /// Creates the file at `path` (never overwritten) and starts the recording.
    pub fn create(
        path: &Path,
        options: RecorderOptions,
        config: &RunConfig,
        metadata: &RunMetadata,
        budget_ms: f64,
        start_ns: u64,
    ) -> Result<Self, RunRecordingError> {
        Self::new(McapRecorder::create(path, options)?, config, metadata, budget_ms, start_ns)
    }

    /// Finishes the file (stats, summary) and closes it.
    pub fn finish_file(self) -> Result<RecorderStats, RecordError> {
        self.recorder.finish_file()
    }
}

impl<W: Write + Seek> RunRecording<W> {
    /// Starts a recording in `recorder`: metadata, the config attachment, every channel, the
    /// static scene at `start_ns` (ns since the Unix epoch). `budget_ms` is the cycle
    /// budget shown in the diagnostics (0 offline).
    pub fn new(
        mut recorder: McapRecorder<W>,
        config: &RunConfig,
        metadata: &RunMetadata,
        budget_ms: f64,
        start_ns: u64,
    ) -> Result<Self, RunRecordingError> {
        let game = config.game()?;
        let mut metadata = metadata.clone();
        metadata.versions.insert("brswarm-scene".into(), env!("CARGO_PKG_VERSION").into());
        metadata.versions.insert("foxglove".into(), "0.30".into());
        let metadata = &metadata;
        recorder.write_run_metadata(metadata)?;
        recorder.attach(CONFIG_ATTACHMENT, "application/toml", start_ns, metadata.config_toml.as_bytes())?;
        let raw = TopicId::ALL
            .into_iter()
            .map(|id| recorder.add_channel(&channel_spec(id, config)))
            .collect::<Result<Vec<_>, _>>()?;
        let scene = SceneTopic::ALL
            .into_iter()
            .map(|t| recorder.add_channel(&t.channel_spec()))
            .collect::<Result<Vec<_>, _>>()?;
        let mut run =
            Self { recorder, raw, scene, view: RunView::new(&game, budget_ms), encode_buf: Vec::new(), sink: None };
        let start = run.view.start(start_ns);
        run.write_view(start)?;
        run.recorder.flush()?;
        Ok(run)
    }

    /// Sends every Foxglove message written from now on to `sink` too (the same bytes, right
    /// after the file gets them), e.g. a live Foxglove server; replaces a previous sink.
    pub fn set_view_sink(&mut self, sink: Box<dyn ViewSink>) {
        self.sink = Some(sink);
    }

    /// Removes the view sink and gives it back.
    pub fn take_view_sink(&mut self) -> Option<Box<dyn ViewSink>> {
        self.sink.take()
    }

    /// The raw channels, in [`TopicId::ALL`] order.
    pub fn raw_channels(&self) -> &[ChannelId] {
        &self.raw
    }

    /// Writes postcard bytes of raw `channel` (one of [`raw_channels`](Self::raw_channels))
    /// and the Foxglove messages they give.
    pub fn write_raw(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        self.recorder.write(channel, log_time_ns, publish_time_ns, data)?;
        if let Some(k) = self.raw.iter().position(|c| *c == channel) {
            let derived = self.view.observe(TopicId::ALL[k], data, log_time_ns);
            self.write_view(derived)?;
        }
        Ok(())
    }

    /// Postcard-encodes `payload` (of service `topic`) and writes it as
    /// [`write_raw`](Self::write_raw) does; publish time = the payload header's wall time.
    pub fn write_payload<T: Payload>(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        payload: &T,
    ) -> Result<(), RecordError> {
        let mut buf = std::mem::take(&mut self.encode_buf);
        buf.clear();
        let buf = postcard::to_extend(payload, buf)
            .map_err(|source| RecordError::Encode { topic: topic.service_name().to_owned(), source })?;
        let channel = self.raw[TopicId::ALL.iter().position(|t| *t == topic).unwrap_or(0)];
        let result = self.write_raw(channel, log_time_ns, payload.header().wall_ns, &buf);
        self.encode_buf = buf;
        result
    }

    /// Adds `n` known-lost samples to raw `channel`'s stats.
    pub fn add_dropped(&mut self, channel: ChannelId, n: u64) -> Result<(), RecordError> {
        self.recorder.add_dropped(channel, n)
    }

    /// Closes the open chunk if it is due ([`McapRecorder::flush_if_due`]).
    pub fn flush_if_due(&mut self) -> Result<bool, RecordError> {
        self.recorder.flush_if_due()
    }

    /// Writes a metadata record (e.g. results known only at the end).
    pub fn write_metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result<(), RecordError> {
        self.recorder.write_metadata(name, metadata)
    }

    /// Extra stats keys written at the end.
    pub fn stats_extra(&mut self) -> &mut BTreeMap<String, String> {
        &mut self.recorder.stats_mut().extra
    }

    /// Finishes the recording: view decode errors into the stats, then stats and summary.
    pub fn finish(mut self) -> Result<(RecorderStats, W), RecordError> {
        let errors = self.view.decode_errors();
        self.stats_extra().insert("view_decode_errors".into(), errors.to_string());
        self.recorder.finish()
    }

    fn write_view(&mut self, messages: Vec<crate::ViewMessage>) -> Result<(), RecordError> {
        for m in messages {
            self.recorder.write(self.scene[m.topic.index()], m.log_time_ns, m.log_time_ns, &m.data)?;
            if let Some(sink) = self.sink.as_mut() {
                sink.view_message(m.topic, m.log_time_ns, &m.data);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;
    use brswarm_msgs::{MocapState, Plan, SafetyReport};
    use brswarm_record::Recording;

    type Seen = Arc<Mutex<Vec<(SceneTopic, u64, Vec<u8>)>>>;
    struct Collect(Seen);
    impl ViewSink for Collect {
        fn view_message(&mut self, topic: SceneTopic, log_time_ns: u64, data: &[u8]) {
            self.0.lock().expect("lock").push((topic, log_time_ns, data.to_vec()));
        }
    }

    #[test]
    fn the_view_sink_gets_exactly_what_the_file_gets() {
        let config = RunConfig::from_toml_str("[scenario]\nagents = 2\n", "inline").expect("config");
        let metadata = RunMetadata::new("run-1", config.seed(), &config.to_toml_string().expect("toml"));
        let recorder =
            McapRecorder::new(std::io::Cursor::new(Vec::new()), RecorderOptions::default()).expect("recorder");
        let mut run = RunRecording::new(recorder, &config, &metadata, 90.0, 1_000).expect("recording");
        let seen: Seen = Arc::default();
        run.set_view_sink(Box::new(Collect(seen.clone())));
        let mocap = MocapState { n_agents: 2, valid: [true; brswarm_msgs::MAX_AGENTS], ..MocapState::ZERO };
        run.write_payload(TopicId::MocapState, 2_000_000_000, &mocap).expect("mocap");
        run.write_payload(TopicId::Plan, 2_100_000_000, &Plan { n_agents: 2, horizon: 10, ..Plan::ZERO })
            .expect("plan");
        run.write_payload(TopicId::BridgeSafety, 2_200_000_000, &SafetyReport { n_agents: 2, ..SafetyReport::ZERO })
            .expect("safety");
        let (_, file) = run.finish().expect("finish");
        let recording = Recording::from_bytes(file.into_inner()).expect("read back");
        let in_file: Vec<(String, u64, Vec<u8>)> = recording
            .messages()
            .map(|m| m.expect("message"))
            .filter(|m| m.channel.topic.starts_with('/'))
            .filter(|m| m.log_time >= 2_000_000_000)
            .map(|m| (m.channel.topic.clone(), m.log_time, m.data.to_vec()))
            .collect();
        let sent: Vec<(String, u64, Vec<u8>)> =
            seen.lock().expect("lock").iter().map(|(t, l, d)| (t.topic().to_owned(), *l, d.clone())).collect();
        assert_eq!(sent, in_file);
        let topics: Vec<&str> = sent.iter().map(|(t, _, _)| t.as_str()).collect();
        assert_eq!(
            topics,
            ["/scene/world", "/scene/drones", "/tf", "/scene/plan", "/scene/ibr", "/diagnostics", "/safety"]
        );
    }
}
