//! The `replay` source: `mocap/state` of a recorded run, played back at real or
//! accelerated speed.

use std::path::{Path, PathBuf};

use brswarm_config::RunConfig;
use brswarm_msgs::topic;
use brswarm_record::{CONFIG_METADATA, Recording};
use nalgebra::Vector3;
use serde::Deserialize;

use crate::{BodySample, Frame, Source, SourceError};

const NAME: &str = "replay";

/// What the `replay` source plays (`[mocap]` `replay_*` keys).
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayParams {
    /// The recorded run (`mocap.replay_file`).
    pub file: PathBuf,
    /// Playback speed, > 0: 1.0 = real time (`mocap.replay_speed`, default 1.0).
    pub speed: f64,
    /// Start over at the end (`mocap.replay_loop`, default false).
    pub looping: bool,
}

impl ReplayParams {
    /// The parameters of a run config.
    pub fn from_config(config: &RunConfig) -> Self {
        let m = &config.mocap;
        Self { file: PathBuf::from(&m.replay_file), speed: m.replay_speed, looping: m.replay_loop }
    }
}

/// The fields of a recorded `mocap/state` the replay needs (decoded through the schema
/// embedded in the file, so an older recording with other fields still plays).
#[derive(Debug, Deserialize)]
struct RecordedState {
    header: RecordedHeader,
    n_agents: u32,
    position_m: Vec<[f64; 3]>,
    valid: Vec<bool>,
    stale: Vec<bool>,
}

#[derive(Debug, Deserialize)]
struct RecordedHeader {
    mono_ns: u64,
}

/// One recorded frame: its publication time and every agent's position (`None`: not
/// valid or stale when recorded).
#[derive(Debug, Clone, PartialEq)]
struct RecordedFrame {
    t_ns: u64,
    positions: Vec<Option<Vector3<f64>>>,
}

/// Plays back the `mocap/state` messages of a recording made by our recorder.
///
/// Body *i* is agent slot *i* of the recording, named after the recorded run's config
/// (metadata `brswarm.config`), so the replay maps to the current run's agents by
/// name. An agent is tracked in a frame when it was valid and not stale when recorded.
/// Frame *k* is delivered `(t_k − t_0) / speed` after the first poll, `t` being the
/// recorded publication times; its capture time is that delivery time. A poll that
/// comes late delivers the newest due frame, not a burst. At the end the replay stops
/// (every agent goes stale) or, with `looping`, starts over one mean frame period later.
///
/// # Example
/// ```
/// use brswarm_mocap::{Frame, ReplayParams, ReplaySource, Source};
/// use brswarm_msgs::MocapState;
/// use brswarm_record::{ChannelSpec, McapRecorder, RecorderOptions};
/// let dir = tempfile::tempdir().unwrap();
/// let file = dir.path().join("run.mcap");
/// let mut recorder = McapRecorder::create(&file, RecorderOptions::default()).unwrap();
/// let channel = recorder.add_channel(&ChannelSpec::of::<MocapState>("mocap/state")).unwrap();
/// for k in 0..10u64 {
///     let mut s = MocapState { n_agents: 1, ..MocapState::ZERO };
///     s.header.mono_ns = k * 10_000_000; // 100 Hz
///     s.position_m[0] = [0.01 * k as f64, 0.0, 0.3];
///     s.valid[0] = true;
///     recorder.write_value(channel, k, k, &s).unwrap();
/// }
/// recorder.finish_file().unwrap();
///
/// let params = ReplayParams { file, speed: 2.0, looping: false };
/// let mut replay = ReplaySource::open(&params, &["cf1".into()]).unwrap();
/// assert_eq!(replay.body_names(), ["cf1".to_string()]);
/// let mut frame = Frame::default();
/// assert!(replay.poll_frame(1_000_000_000, &mut frame).unwrap()); // first frame at once
/// assert_eq!(replay.next_frame_due_ns(), Some(1_005_000_000)); // 10 ms at 2x speed
/// assert!(!replay.poll_frame(1_004_000_000, &mut frame).unwrap());
/// assert!(replay.poll_frame(1_005_000_000, &mut frame).unwrap());
/// assert_eq!(frame.bodies[0].position_m.x, 0.01);
/// ```
#[derive(Debug)]
pub struct ReplaySource {
    params: ReplayParams,
    names: Vec<String>,
    frames: Vec<RecordedFrame>,
    next: usize,
    lap_start_ns: Option<u64>,
    number: u64,
    laps: u64,
    skipped: u64,
}

impl ReplaySource {
    /// Reads the recording; `fallback_names` name the bodies when the recording holds no
    /// readable config (slot *i* → `fallback_names[i]`, else `agent<i>`).
    pub fn open(params: &ReplayParams, fallback_names: &[String]) -> Result<Self, SourceError> {
        let fail = |why: String| SourceError::Replay { file: params.file.clone(), why };
        if !(params.speed.is_finite() && params.speed > 0.0) {
            return Err(SourceError::BadParameter {
                source_name: NAME,
                key: "mocap.replay_speed",
                value: params.speed.to_string(),
                why: "must be finite and > 0",
            });
        }
        let recording = Recording::open(&params.file).map_err(|e| fail(e.to_string()))?;
        let name = topic::MOCAP_STATE.service_name();
        if recording.channel(name).is_none() {
            return Err(fail(format!("it has no {name} channel (was it recorded with mocap running?)")));
        }
        let mut frames = Vec::new();
        let mut n_agents = 0usize;
        for message in recording.messages() {
            let message = message.map_err(|e| fail(e.to_string()))?;
            if message.channel.topic != name {
                continue;
            }
            let value = recording.decode(&message).map_err(|e| fail(e.to_string()))?;
            let s: RecordedState = serde_json::from_value(value).map_err(|e| {
                fail(format!("{name} message {} does not read as a mocap state: {e}", message.sequence))
            })?;
            let n = (s.n_agents as usize).min(s.position_m.len()).min(s.valid.len()).min(s.stale.len());
            n_agents = n_agents.max(n);
            let positions = (0..n)
                .map(|i| {
                    let p = Vector3::from(s.position_m[i]);
                    (s.valid[i] && !s.stale[i] && p.iter().all(|x| x.is_finite())).then_some(p)
                })
                .collect();
            // Publication times must increase; a repeated or earlier one is a duplicate.
            if frames.last().is_some_and(|f: &RecordedFrame| s.header.mono_ns <= f.t_ns) {
                continue;
            }
            frames.push(RecordedFrame { t_ns: s.header.mono_ns, positions });
        }
        if frames.is_empty() {
            return Err(fail(format!("its {name} channel has no messages")));
        }
        let recorded_names = recorded_agent_names(&recording);
        let names = (0..n_agents)
            .map(|i| {
                recorded_names
                    .as_ref()
                    .and_then(|n| n.get(i))
                    .or_else(|| fallback_names.get(i))
                    .cloned()
                    .unwrap_or_else(|| format!("agent{i}"))
            })
            .collect();
        Ok(Self { params: params.clone(), names, frames, next: 0, lap_start_ns: None, number: 0, laps: 0, skipped: 0 })
    }

    /// The source of a run config (bodies named by the recording, else by this config).
    pub fn from_config(config: &RunConfig) -> Result<Self, SourceError> {
        let names: Vec<String> = config.scenario().agents.into_iter().map(|a| a.name).collect();
        Self::open(&ReplayParams::from_config(config), &names)
    }

    /// Frames in the recording.
    pub fn frame_count(&self) -> usize {
        self.frames.len()
    }

    /// Recorded span from the first to the last frame, s.
    pub fn duration_s(&self) -> f64 {
        let first = self.frames.first().map_or(0, |f| f.t_ns);
        let last = self.frames.last().map_or(0, |f| f.t_ns);
        (last - first) as f64 * 1e-9
    }

    /// Where recorded frame `k` is due, ns, in the current lap.
    fn due_ns(&self, k: usize) -> Option<u64> {
        let start = self.lap_start_ns?;
        let t0 = self.frames.first()?.t_ns;
        let t = self.frames.get(k)?.t_ns;
        Some(start + ((t - t0) as f64 / self.params.speed) as u64)
    }

    fn mean_period_ns(&self) -> u64 {
        let n = self.frames.len() as f64;
        ((self.duration_s() * 1e9 / (n - 1.0).max(1.0)) / self.params.speed).max(1.0) as u64
    }
}

/// The agent names of the recorded run's config, if it has a readable one.
fn recorded_agent_names<B: AsRef<[u8]>>(recording: &Recording<B>) -> Option<Vec<String>> {
    let meta = recording.metadata_named(CONFIG_METADATA).ok()??;
    let config = RunConfig::from_toml_str(meta.get("toml")?, "recorded config").ok()?;
    Some(config.scenario().agents.into_iter().map(|a| a.name).collect())
}

impl Source for ReplaySource {
    fn name(&self) -> &'static str {
        NAME
    }

    fn body_names(&self) -> &[String] {
        &self.names
    }

    fn next_frame_due_ns(&self) -> Option<u64> {
        match self.lap_start_ns {
            None => None,
            Some(_) => self.due_ns(self.next),
        }
    }

    fn poll_frame(&mut self, now_ns: u64, frame: &mut Frame) -> Result<bool, SourceError> {
        if self.lap_start_ns.is_none() {
            self.lap_start_ns = Some(now_ns);
        }
        if self.next >= self.frames.len() {
            if !self.params.looping {
                return Ok(false);
            }
            let end = self.due_ns(self.frames.len() - 1).unwrap_or(now_ns);
            self.lap_start_ns = Some(end + self.mean_period_ns());
            self.next = 0;
            self.laps += 1;
        }
        let Some(due) = self.due_ns(self.next) else { return Ok(false) };
        if now_ns < due {
            return Ok(false);
        }
        // The newest frame due now (a late poll skips, it does not burst).
        let mut k = self.next;
        while self.due_ns(k + 1).is_some_and(|d| d <= now_ns) {
            k += 1;
        }
        self.skipped += (k - self.next) as u64;
        let recorded = &self.frames[k];
        frame.number = self.number;
        self.number += 1;
        frame.capture_mono_ns = self.due_ns(k).unwrap_or(now_ns);
        frame.bodies.clear();
        for (body, p) in recorded.positions.iter().enumerate() {
            frame.bodies.push(BodySample { body, position_m: p.unwrap_or_else(Vector3::zeros), tracked: p.is_some() });
        }
        self.next = k + 1;
        Ok(true)
    }

    fn health_note(&self) -> String {
        let state = if self.next >= self.frames.len() && !self.params.looping { ", ended" } else { "" };
        format!(
            "{} at {}x: frame {}/{} of lap {}{state}, {} skipped",
            display(&self.params.file),
            self.params.speed,
            self.next,
            self.frames.len(),
            self.laps + 1,
            self.skipped
        )
    }
}

fn display(p: &Path) -> String {
    p.display().to_string()
}

#[cfg(test)]
mod tests;
