//! The `brswarm-mocap` process: a source, the tracker and the bus.

use std::time::{Duration, Instant};

use brswarm_config::{MocapSource, RunConfig};
use brswarm_msgs::{MocapState, Plan, ProcessKind, SimTruth, monotonic_ns, topic};
use brswarm_service::{ServiceArgs, ServiceContext, Ticker};

use crate::{
    FilterParams, Frame, MocapError, NatnetSource, PosesSource, ReplaySource, SimSource, Source, SourceError, Tracker,
};

/// The mocap service's node name on the bus.
pub const PROCESS_NAME: &str = "mocap";
/// The source's [`Source::health_note`] goes to stderr (the run's log) this often.
pub const LOG_PERIOD: Duration = Duration::from_secs(10);
/// ... and sooner when new bad input arrived or the bodies' names changed, but not more
/// often than this.
pub const MIN_LOG_PERIOD: Duration = Duration::from_secs(1);
/// Longest sleep between two looks at the source and the stop flag, ms.
const MAX_SLEEP_MS: u64 = 20;

/// The source `config.mocap.source` names: `sim` ([`SimSource`]), `natnet`
/// ([`NatnetSource`]), `poses` ([`PosesSource`]) or `replay` ([`ReplaySource`]); an
/// error names what kept it from starting (a socket, the recording).
pub fn make_source(config: &RunConfig) -> Result<Box<dyn Source>, SourceError> {
    match config.mocap.source {
        MocapSource::Sim => Ok(Box::new(SimSource::from_config(config)?)),
        MocapSource::Natnet => Ok(Box::new(NatnetSource::from_config(&config.mocap)?)),
        MocapSource::Replay => Ok(Box::new(ReplaySource::from_config(config)?)),
        MocapSource::Poses => Ok(Box::new(PosesSource::from_config(config)?)),
    }
}

/// Runs the mocap service until `control` Stop, or a signal (SIGINT, SIGTERM, SIGHUP) once
/// every drone is down ([`ServiceContext::outlive_flight`]); returns `Ok` then
/// (after a last heartbeat and [`EXIT_LINGER`](brswarm_service::EXIT_LINGER) on the bus).
///
/// Publishes `mocap/state` once per source frame (`mocap.rate_hz` for `sim`), with the
/// header's cycle = the latest `plan` cycle seen, and a `health` heartbeat (kind
/// `Mocap`, message e.g. `"sim: tracked 6/6, stale 0, outliers 0"`, with `", bad N"`
/// when the source rejected input; `errors` counts failed publications and rejected
/// input). The source's [`Source::health_note`] (link state, counters, the last bad
/// packet's error) is logged to stderr every [`LOG_PERIOD`], and within
/// [`MIN_LOG_PERIOD`] of new bad input or a change in the number of named bodies.
pub fn run(args: &ServiceArgs) -> Result<(), MocapError> {
    let mut ctx = ServiceContext::start(ProcessKind::Mocap, PROCESS_NAME, None, args)?;
    // a signal (the launcher's death, a closed terminal) stops mocap only once every drone
    // is down: the bridge lands on it and confirms touch-down by it
    ctx.outlive_flight()?;
    let source = make_source(&ctx.config).map_err(|e| ctx.fail(e))?;
    run_with(&mut ctx, source)
}

/// [`run`] with a given source (tests, other sources).
pub fn run_with<S: Source>(ctx: &mut ServiceContext, mut source: S) -> Result<(), MocapError> {
    let names = ctx.config.scenario().agents.into_iter().map(|a| a.name).collect();
    let bodies = ctx.config.uncontrolled.iter().map(|b| b.name.clone()).collect();
    let mut tracker = Tracker::new(names, FilterParams::for_agents(&ctx.config)).with_uncontrolled(bodies);
    tracker.set_body_names(source.body_names());

    let truth_sub = if source.wants_sim_truth() { Some(ctx.bus.subscriber(topic::SIM_TRUTH)?) } else { None };
    let plan_sub = ctx.bus.subscriber(topic::PLAN)?;
    let state_pub = ctx.bus.publisher(topic::MOCAP_STATE)?;

    let mut frame = Frame::default();
    let mut state = MocapState::ZERO;
    let mut cycle = 0u64;
    let mut publish_errors = 0u64;
    let mut status = Ticker::heartbeat();
    let mut last_log: Option<Instant> = None;
    let (mut logged_bad, mut logged_named) = (0u64, 0usize);

    while !ctx.should_stop()? {
        let now = monotonic_ns();
        if let Some(sub) = &truth_sub {
            sub.drain_with(|t: &SimTruth| source.on_sim_truth(t))?;
        }
        plan_sub.drain_with(|p: &Plan| {
            cycle = p.header.cycle;
            source.on_plan(p);
        })?;
        if source.poll_frame(now, &mut frame)? {
            tracker.set_body_names(source.body_names());
            tracker.process(&frame, &mut state);
            state.header = ctx.bus.header(cycle);
            if state_pub.publish(&state).is_err() {
                publish_errors += 1;
            }
        }
        if status.due() {
            let stats = tracker.stats();
            let at = frame.capture_mono_ns;
            let bad = source.bad_input_count();
            let mut text = format!(
                "{}: tracked {}/{}, stale {}, outliers {}",
                source.name(),
                tracker.tracked_count(at),
                tracker.agent_count(),
                tracker.stale_count(at),
                stats.outliers
            );
            let frozen = tracker.frozen_count();
            if frozen > 0 {
                text.push_str(&format!(", frozen {frozen}"));
            }
            if stats.jumps > 0 {
                text.push_str(&format!(", jumps {}", stats.jumps));
            }
            if bad > 0 {
                text.push_str(&format!(", bad {bad}"));
            }
            // The heartbeat's message is short; the source's full story goes to the log.
            let note = source.health_note();
            let named = source.body_names().len();
            let news =
                (bad > logged_bad || named != logged_named) && last_log.is_none_or(|t| t.elapsed() >= MIN_LOG_PERIOD);
            if !note.is_empty() && (news || last_log.is_none_or(|t| t.elapsed() >= LOG_PERIOD)) {
                eprintln!("mocap: {text}; {note}");
                last_log = Some(Instant::now());
                (logged_bad, logged_named) = (bad, named);
            }
            let health = ctx.health_mut();
            health.header.cycle = cycle;
            health.errors = publish_errors + bad;
            health.set_message(&text);
            ctx.beat_now()?;
        }
        let now = monotonic_ns();
        let max_sleep = now + MAX_SLEEP_MS * 1_000_000;
        let wake = source.next_frame_due_ns().map_or(max_sleep, |due| due.min(max_sleep));
        if wake > now {
            source.wait(Duration::from_nanos(wake - now));
        }
    }
    ctx.leave(&format!("{}: stopped", source.name()))?;
    Ok(())
}
