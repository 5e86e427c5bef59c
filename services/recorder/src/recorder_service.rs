//! The recorder process: subscribe to everything, sleep in a WaitSet, write, finalise.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use brswarm_config::RunConfig;
use brswarm_msgs::{
    BridgeSetpoints, Bus, Control, Health, IbrRound, IbrStrategy, MocapState, Plan, ProcessKind, SafetyReport,
    SimTruth, TopicId, topic,
};
use brswarm_record::{ChannelId, RecorderOptions, RecorderStats, RunMetadata};
use brswarm_service::{HEARTBEAT_PERIOD, ServiceContext};
use iceoryx2::prelude::CallbackProgression;

use crate::topic_tap::{Sink, Tap, TopicTap};
use crate::writer_thread::WriterThread;
use brswarm_scene::RunRecording;

use crate::{ReceiveClock, RecorderArgs, RecorderError, RecorderProgress};

/// Messages in flight between the receiving loop and the writer (≈ 1 s of a 10-agent run;
/// at most ≈ 50 MB when all of them are 50 KB rounds).
const WRITER_QUEUE: usize = 1024;

/// The `health` message once the recorder subscribed to every topic (a launcher may wait
/// for it before starting the run).
pub const READY_MESSAGE: &str = "recording";

/// Topics that do not wake the recorder (they arrive in bursts during IBR) and are drained
/// at least every [`BURST_DRAIN_PERIOD`] instead.
pub const BURST_TOPICS: [TopicId; 2] = [TopicId::IbrRound, TopicId::IbrStrategy];

/// Longest time between two drains of [`BURST_TOPICS`]: 2 ms. A subscriber buffers 64
/// samples, so nothing is lost below 32 000 rounds (or replies) per second; a round of
/// the stack takes ≥ 0.1 ms of exchange alone. 500 wake-ups a second cost the recorder
/// well under 1 % of a core, against two per round when every message woke it.
pub const BURST_DRAIN_PERIOD: Duration = Duration::from_millis(2);

/// Why the recorder stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// A `control` stop command (recorded as the last `control` message).
    ControlStop,
    /// SIGINT or SIGTERM.
    Signal,
}

impl StopCause {
    /// The spelling in the stats record (`stop_reason`).
    pub fn as_str(self) -> &'static str {
        match self {
            StopCause::ControlStop => "control-stop",
            StopCause::Signal => "signal",
        }
    }
}

/// What a finished recording run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOutcome {
    /// The finalised MCAP file.
    pub output: PathBuf,
    /// The stats written as its last metadata record.
    pub stats: RecorderStats,
    /// Why recording stopped.
    pub stop: StopCause,
}

/// Runs the recorder until a `control` stop or a signal; see [`run_with_progress`].
pub fn run(args: &RecorderArgs) -> Result<RecorderOutcome, RecorderError> {
    run_with_progress(args, Arc::new(RecorderProgress::default()))
}

/// Runs the recorder, updating `progress` as it goes:
///
/// 1. starts the service (config, bus `recorder`, heartbeat kind `Recorder`), creates the
///    output (never overwriting) with its run metadata and one channel per
///    [`TopicId::ALL`] (`channel_spec`);
/// 2. subscribes to every topic, attaches all but the `BURST_TOPICS` (`ibr/round`, `ibr/strategy`) to one WaitSet and
///    beats [`READY_MESSAGE`];
/// 3. sleeps in the WaitSet (waking at least every `BURST_DRAIN_PERIOD` (2 ms)), and on every wake-up
///    drains every subscriber: stamps each sample with the receive time ([`ReceiveClock`]),
///    postcard-encodes it straight from shared memory and queues it for the writer thread,
///    counting sequence gaps ([`LossTracker`](crate::LossTracker)) and full buffers;
/// 4. on a `control` stop, or on a signal (SIGTERM, SIGHUP, SIGINT: a closed terminal,
///    the launcher's death) once every drone is down
///    ([`ServiceContext::outlive_flight`]: the landing is in the file), drains what is
///    pending, writes the stats and the summary, and returns.
pub fn run_with_progress(
    args: &RecorderArgs,
    progress: Arc<RecorderProgress>,
) -> Result<RecorderOutcome, RecorderError> {
    let mut ctx = ServiceContext::start(ProcessKind::Recorder, "recorder", None, &args.service)?;
    ctx.outlive_flight()?;
    ctx.health_mut().set_message("opening the recording");

    if let Some(parent) = args.output.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|source| RecorderError::CreateDir { path: parent.to_path_buf(), source })?;
    }
    let options = RecorderOptions {
        compression: args.compression.codec(),
        chunk_size_bytes: args.chunk_kib.max(1) << 10,
        flush_interval: Some(Duration::from_millis(args.flush_interval_ms.max(1))),
        ..RecorderOptions::default()
    };
    let clock = ReceiveClock::start();
    let metadata = run_metadata(args, &ctx.config, clock.start_wall_ns())?;
    let budget_ms = ctx.config.coordinator.budget_ms();
    let recorder =
        RunRecording::create(&args.output, options, &ctx.config, &metadata, budget_ms, clock.start_wall_ns())?;
    let channels = recorder.raw_channels().to_vec();
    let live = args.live.and_then(|addr| crate::live_view::start_live(addr, args.live_backlog));
    let mut writer = WriterThread::spawn(recorder, WRITER_QUEUE, progress.clone(), live.clone())?;

    let received = receive(&mut ctx, &channels, &mut writer, clock, &progress, live.as_deref());
    let (stop, dropped, extra) = match received {
        Ok(r) => r,
        Err(e) => {
            // Let the writer finalise what it has ("receiver-failed"), then report.
            let _ = writer.join();
            return Err(e);
        }
    };
    let stats = writer.finish(dropped, extra)?;
    if let Some(live) = live.and_then(|l| Arc::try_unwrap(l).ok()) {
        let s = live.stop();
        eprintln!(
            "brswarm-recorder: live view {}: {} clients, {} messages sent, {} dropped for slow clients",
            s.url(),
            s.clients_total,
            s.sent,
            s.dropped
        );
    }
    ctx.health_mut().header.cycle = stats.messages_total();
    ctx.health_mut().set_message(&format!("finished: {} written", stats.messages_total()));
    ctx.beat_now()?;
    Ok(RecorderOutcome { output: args.output.clone(), stats, stop })
}

type Received = (StopCause, Vec<(ChannelId, u64)>, BTreeMap<String, String>);

/// Steps 2–4 of [`run_with_progress`] up to the finish: subscribe, wait, drain.
fn receive(
    ctx: &mut ServiceContext,
    channels: &[ChannelId],
    writer: &mut WriterThread,
    clock: ReceiveClock,
    progress: &RecorderProgress,
    live: Option<&brswarm_live::LiveServer>,
) -> Result<Received, RecorderError> {
    let taps = subscribe_all(&ctx.bus, channels)?;
    let waitset = ctx.bus.waitset()?;
    // The IBR topics come in bursts (a round and a reply every few hundred µs while the
    // planners compute): they do not wake the recorder, which drains them on every other
    // wake-up and at least every BURST_DRAIN_PERIOD, so recording takes no CPU from a
    // best response in mid-round.
    let guards = taps
        .iter()
        .filter(|t| !BURST_TOPICS.contains(&t.topic()))
        .map(|t| t.attach(&waitset))
        .collect::<Result<Vec<_>, _>>()?;
    let started = Instant::now();
    progress.set_ready();
    ctx.health_mut().set_message(READY_MESSAGE);
    ctx.beat_now()?;
    let mut last_beat = Instant::now();

    let mut sink = Sink { writer, clock, progress, stop_requested: false };
    let stop = loop {
        let timeout =
            HEARTBEAT_PERIOD.saturating_sub(last_beat.elapsed()).clamp(Duration::from_millis(1), BURST_DRAIN_PERIOD);
        // Signals are handled by ctrlc (the WaitSet's own handling is disabled): an interrupted
        // wait just returns early, like a timeout.
        waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout)
            .map_err(RecorderError::Wait)?;
        drain_all(&taps, &mut sink)?;
        if sink.stop_requested {
            break StopCause::ControlStop;
        }
        if ctx.should_stop()? {
            break if ctx.shutdown.is_requested() { StopCause::Signal } else { StopCause::ControlStop };
        }
        if last_beat.elapsed() >= HEARTBEAT_PERIOD {
            let health = ctx.health_mut();
            health.header.cycle = progress.written();
            health.errors = progress.lost();
            let mut text = format!("{READY_MESSAGE}: {} written, {} lost", progress.written(), progress.lost());
            if let Some(l) = live {
                let s = l.stats();
                text.push_str(&format!("; live {} clients, {} dropped", s.clients_now, s.dropped));
            }
            health.set_message(&text);
            ctx.heartbeat()?;
            last_beat = Instant::now();
        }
    };
    // Whatever arrived meanwhile (e.g. samples published just before the stop).
    while drain_all(&taps, &mut sink)? > 0 {}
    drop(guards);

    let mut dropped = Vec::with_capacity(taps.len());
    let mut extra = BTreeMap::new();
    for tap in &taps {
        let counts = tap.counts();
        let name = tap.topic().service_name();
        dropped.push((tap.channel(), counts.tracker.lost()));
        extra.insert(format!("buffer_full.{name}"), counts.buffer_full.to_string());
        extra.insert(format!("dead_publishers.{name}"), counts.dead_publishers.to_string());
    }
    extra.insert("stop_reason".into(), stop.as_str().into());
    extra.insert("received_total".into(), progress.received().to_string());
    extra.insert("duration_s".into(), format!("{:.3}", started.elapsed().as_secs_f64()));
    extra.insert("log_time".into(), "receive time: CLOCK_MONOTONIC mapped to the wall clock at start".into());
    Ok((stop, dropped, extra))
}

/// Drains every topic once; returns the samples read.
fn drain_all(taps: &[Box<dyn Tap>], sink: &mut Sink<'_>) -> Result<usize, RecorderError> {
    let mut n = 0;
    for tap in taps {
        n += tap.drain(sink)?;
    }
    Ok(n)
}

/// One tap per topic, in [`TopicId::ALL`] order (`channels` is in the same order).
fn subscribe_all(bus: &Bus, channels: &[ChannelId]) -> Result<Vec<Box<dyn Tap>>, RecorderError> {
    let mut taps: Vec<Box<dyn Tap>> = Vec::with_capacity(TopicId::ALL.len());
    for (id, &channel) in TopicId::ALL.into_iter().zip(channels) {
        taps.push(match id {
            TopicId::SimTruth => Box::new(TopicTap::<SimTruth>::new(bus.subscriber(topic::SIM_TRUTH)?, channel)),
            TopicId::MocapState => Box::new(TopicTap::<MocapState>::new(bus.subscriber(topic::MOCAP_STATE)?, channel)),
            TopicId::IbrRound => Box::new(TopicTap::<IbrRound>::new(bus.subscriber(topic::IBR_ROUND)?, channel)),
            TopicId::IbrStrategy => {
                Box::new(TopicTap::<IbrStrategy>::new(bus.subscriber(topic::IBR_STRATEGY)?, channel))
            }
            TopicId::Plan => Box::new(TopicTap::<Plan>::new(bus.subscriber(topic::PLAN)?, channel)),
            TopicId::BridgeSetpoints => {
                Box::new(TopicTap::<BridgeSetpoints>::new(bus.subscriber(topic::BRIDGE_SETPOINTS)?, channel))
            }
            TopicId::BridgeSafety => {
                Box::new(TopicTap::<SafetyReport>::new(bus.subscriber(topic::BRIDGE_SAFETY)?, channel))
            }
            TopicId::Health => Box::new(TopicTap::<Health>::new(bus.subscriber(topic::HEALTH)?, channel)),
            TopicId::Control => Box::new(TopicTap::<Control>::new(bus.subscriber(topic::CONTROL)?, channel)),
        });
    }
    Ok(taps)
}

/// The run metadata of this recording.
fn run_metadata(args: &RecorderArgs, config: &RunConfig, started_wall_ns: u64) -> Result<RunMetadata, RecorderError> {
    let mut m = RunMetadata::new(&args.service.run_id, config.seed(), &config.to_toml_string()?);
    m.core_assignment = args.core_assignment.clone().unwrap_or_else(|| configured_cores(config));
    m.started_wall_ns = started_wall_ns;
    m.versions.insert("brswarm-recorder".into(), env!("CARGO_PKG_VERSION").into());
    m.versions.insert("iceoryx2".into(), "0.10".into());
    m.versions.insert("postcard-schema".into(), "0.2".into());
    m.extra.insert("config_path".into(), args.service.config.display().to_string());
    m.extra.insert("config_sets".into(), args.service.set.join(" "));
    if let Some(source) = &args.config_source {
        m.extra.insert("config_source".into(), source.clone());
    }
    m.extra.insert("source".into(), "launch".into());
    m.extra.insert("output".into(), args.output.display().to_string());
    m.extra.insert("recorder_pid".into(), std::process::id().to_string());
    m.extra.insert("agents".into(), config.agent_count().to_string());
    Ok(m)
}

/// The core assignment when the launcher did not pass one: what `launch.cores` asks for.
///
/// ```text
/// launch.cores = [0, 1]  →  "planners on launch.cores [0, 1] (assignment not passed)"
/// ```
fn configured_cores(config: &RunConfig) -> String {
    // `brswarm launch` passes the assignment it applied (`--core-assignment`); a recorder
    // started by hand only knows what the config asks for.
    if config.launch.cores.is_empty() {
        "planners on all online cores (launch.cores empty; assignment not passed)".to_string()
    } else {
        format!("planners on launch.cores {:?} (assignment not passed)", config.launch.cores)
    }
}
