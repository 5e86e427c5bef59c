//! A recorded run, loaded for analysis: its config, metadata and typed payloads.

use std::path::Path;

use anyhow::{Context, bail};
use brswarm_config::RunConfig;
use brswarm_msgs::{IbrRound, IbrStrategy, MocapState, Plan, SimTruth, TopicId};
use brswarm_record::{RUN_METADATA, Recording, RunMetadata};
use postcard_schema::Schema;
use postcard_schema::schema::owned::OwnedNamedType;

use crate::sim_recording::{SIM_METADATA, SIM_SOURCE};

/// Where a recording came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunSource {
    /// `brswarm launch` (the recorder service).
    Launch,
    /// `brswarm sim --mcap`.
    Sim,
}

/// One message of a raw channel, decoded into its payload type.
#[derive(Debug, Clone)]
pub struct Timed<T> {
    /// Log time, ns since the Unix epoch.
    pub log_time_ns: u64,
    /// The payload.
    pub value: T,
}

/// A run's recording with what the analysis needs in memory (rounds stay in the file:
/// they are ≈ 50 KB each; [`RunFile::rounds`] streams them).
pub struct RunFile {
    /// The file.
    pub recording: Recording<memmap2::Mmap>,
    /// `brswarm.run`.
    pub metadata: RunMetadata,
    /// The effective config (from the metadata's TOML).
    pub config: RunConfig,
    /// The config the run was started with, as the summary names it.
    pub config_label: String,
    /// Launch or sim.
    pub source: RunSource,
    /// `plan`, in file order.
    pub plans: Vec<Timed<Plan>>,
    /// `mocap/state`, in file order.
    pub mocap: Vec<Timed<MocapState>>,
    /// `sim/truth`, in file order.
    pub truth: Vec<Timed<SimTruth>>,
    /// Shield interventions (sim runs; from `brswarm.sim`).
    pub shield_interventions: usize,
}

/// Why `path` cannot be opened, with the one hint that helps: `--recover` only for an
/// MCAP file cut short (no summary: the recorder was killed), not for a file that is no
/// MCAP at all, nor for one that cannot be read.
fn open_error(path: &Path, e: brswarm_record::RecordError) -> anyhow::Error {
    let hint = match e {
        brswarm_record::RecordError::Unfinished { .. } => format!(
            "; it was cut short (the recorder killed?): `brswarm analyze --recover {}` recovers it up to its last \
             complete chunk",
            path.display()
        ),
        brswarm_record::RecordError::NotMcap { .. } => "; give a run's run.mcap (runs/<run-id>/run.mcap)".into(),
        _ => String::new(),
    };
    anyhow::anyhow!("opening {}: {e}{hint}", path.display())
}

impl RunFile {
    /// Opens and loads `path`.
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        let recording = Recording::map(path).map_err(|e| open_error(path, e))?;
        let metadata = recording.run_metadata()?.with_context(|| {
            format!("{}: no `{RUN_METADATA}` metadata: not a brswarm run recording", path.display())
        })?;
        let config = RunConfig::from_toml_str(&metadata.config_toml, &format!("{} (recorded config)", path.display()))
            .with_context(|| format!("{}: the recorded config", path.display()))?;
        let config_label = metadata
            .extra
            .get("config_source")
            .or_else(|| metadata.extra.get("config_path"))
            .cloned()
            .unwrap_or_else(|| path.display().to_string());
        let source = if metadata.extra.get("source").map(String::as_str) == Some(SIM_SOURCE) {
            RunSource::Sim
        } else {
            RunSource::Launch
        };
        let shield_interventions = recording
            .metadata_named(SIM_METADATA)?
            .and_then(|m| m.get("shield_interventions").and_then(|v| v.parse().ok()))
            .unwrap_or(0);
        let mut file = Self {
            plans: Vec::new(),
            mocap: Vec::new(),
            truth: Vec::new(),
            recording,
            metadata,
            config,
            config_label,
            source,
            shield_interventions,
        };
        file.plans = file.load(TopicId::Plan)?;
        file.mocap = file.load(TopicId::MocapState)?;
        file.truth = file.load(TopicId::SimTruth)?;
        Ok(file)
    }

    /// Every message of raw `topic`, decoded as `T` (the recorded schema must be `T`'s).
    pub fn load<T: Schema + serde::de::DeserializeOwned>(&self, topic: TopicId) -> anyhow::Result<Vec<Timed<T>>> {
        let mut out = Vec::new();
        self.for_each(topic, |t: Timed<T>| {
            out.push(t);
            Ok(true)
        })?;
        Ok(out)
    }

    /// Strategies, streamed in file order: `f` returns `false` to stop.
    pub fn strategies(&self, f: impl FnMut(Timed<IbrStrategy>) -> anyhow::Result<bool>) -> anyhow::Result<()> {
        self.for_each(TopicId::IbrStrategy, f)
    }

    /// Rounds, streamed in file order: `f` returns `false` to stop.
    pub fn rounds(&self, f: impl FnMut(Timed<IbrRound>) -> anyhow::Result<bool>) -> anyhow::Result<()> {
        self.for_each(TopicId::IbrRound, f)
    }

    fn for_each<T: Schema + serde::de::DeserializeOwned>(
        &self,
        topic: TopicId,
        mut f: impl FnMut(Timed<T>) -> anyhow::Result<bool>,
    ) -> anyhow::Result<()> {
        let name = topic.service_name();
        let Some(channel) = self.recording.channel(name) else { return Ok(()) };
        let expected = OwnedNamedType::from(T::SCHEMA);
        if channel.schema.as_ref() != Some(&expected) {
            bail!(
                "channel {name}: recorded with schema {:?}, which is not this build's {}; \
                 decode it with brswarm_record::Recording::decoded_messages (JSON) instead",
                channel.schema_name,
                expected.name
            );
        }
        for m in self.recording.messages() {
            let m = m?;
            if m.channel.topic != name {
                continue;
            }
            let value: T = postcard::from_bytes(&m.data)
                .with_context(|| format!("channel {name}: message {} at log time {} ns", m.sequence, m.log_time))?;
            if !f(Timed { log_time_ns: m.log_time, value })? {
                break;
            }
        }
        Ok(())
    }

    /// The committed plans, one per cycle, in cycle order (a repeated cycle counts once).
    pub fn cycle_plans(&self) -> Vec<&Timed<Plan>> {
        let mut plans: Vec<&Timed<Plan>> = self.plans.iter().collect();
        plans.sort_by_key(|p| p.value.header.cycle);
        plans.dedup_by_key(|p| p.value.header.cycle);
        plans
    }

    /// The simulated truths, one per step, in step order (a repeated step counts once).
    pub fn truth_steps(&self) -> Vec<&Timed<SimTruth>> {
        let mut truth: Vec<&Timed<SimTruth>> = self.truth.iter().collect();
        truth.sort_by_key(|t| t.value.step);
        truth.dedup_by_key(|t| t.value.step);
        truth
    }

    /// Log time of the first message, ns (0 for an empty file).
    pub fn start_ns(&self) -> u64 {
        self.recording.summary().stats.as_ref().map_or(0, |s| s.message_start_time)
    }
}
