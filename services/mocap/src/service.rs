//! The `brswarm-mocap` process: a source, the tracker and the bus.

use std::time::{Duration, Instant};

use brswarm_config::{MocapSource, RunConfig};
use brswarm_msgs::{MocapState, Plan, ProcessKind, SimTruth, monotonic_ns, topic};
use brswarm_service::{HEARTBEAT_PERIOD, ServiceArgs, ServiceContext};

use crate::{
    FilterParams, Frame, MocapError, NatnetSource, PosesSource, ReplaySource, SimSource, Source, SourceError, Tracker,
};

/// The mocap service's node name on the bus.
pub const PROCESS_NAME: &str = "mocap";
/// How long the service stays on the bus after its last messages, so that readers get
/// them (iceoryx2 drops a departed publisher's unread samples).
pub const EXIT_LINGER: Duration = Duration::from_millis(200);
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

/// Runs the mocap service until `control` Stop, SIGINT or SIGTERM; returns `Ok` then
/// (after a last heartbeat and [`EXIT_LINGER`] on the bus).
///
/// Publishes `mocap/state` once per source frame (`mocap.rate_hz` for `sim`), with the
/// header's cycle = the latest `plan` cycle seen, and a `health` heartbeat (kind
/// `Mocap`, message e.g. `"sim: tracked 6/6, stale 0, outliers 0"`).
pub fn run(args: &ServiceArgs) -> Result<(), MocapError> {
    let mut ctx = ServiceContext::start(ProcessKind::Mocap, PROCESS_NAME, None, args)?;
    let source = match make_source(&ctx.config) {
        Ok(s) => s,
        Err(e) => {
            ctx.report_error(&e)?;
            return Err(e.into());
        }
    };
    run_with(&mut ctx, source)
}

/// [`run`] with a given source (tests, other sources).
pub fn run_with<S: Source>(ctx: &mut ServiceContext, mut source: S) -> Result<(), MocapError> {
    let names = ctx.config.scenario().agents.into_iter().map(|a| a.name).collect();
    let mut tracker = Tracker::new(names, FilterParams::from_config(&ctx.config.mocap));
    tracker.set_body_names(source.body_names());

    let truth_sub = if source.wants_sim_truth() { Some(ctx.bus.subscriber(topic::SIM_TRUTH)?) } else { None };
    let plan_sub = ctx.bus.subscriber(topic::PLAN)?;
    let state_pub = ctx.bus.publisher(topic::MOCAP_STATE)?;

    let mut frame = Frame::default();
    let mut state = MocapState::ZERO;
    let mut cycle = 0u64;
    let mut publish_errors = 0u64;
    let mut last_status: Option<Instant> = None;

    while !ctx.should_stop()? {
        let now = monotonic_ns();
        if let Some(sub) = &truth_sub {
            sub.drain_with(|t: &SimTruth| source.on_sim_truth(t))?;
        }
        plan_sub.drain_with(|p: &Plan| cycle = p.header.cycle)?;
        if source.poll_frame(now, &mut frame)? {
            tracker.set_body_names(source.body_names());
            tracker.process(&frame, &mut state);
            state.header = ctx.bus.header(cycle);
            if state_pub.publish(&state).is_err() {
                publish_errors += 1;
            }
        }
        if last_status.is_none_or(|t| t.elapsed() >= HEARTBEAT_PERIOD) {
            let stats = tracker.stats();
            let at = frame.capture_mono_ns;
            let mut text = format!(
                "{}: tracked {}/{}, stale {}, outliers {}",
                source.name(),
                tracker.tracked_count(at),
                tracker.agent_count(),
                tracker.stale_count(at),
                stats.outliers
            );
            let note = source.health_note();
            if !note.is_empty() {
                text.push_str("; ");
                text.push_str(&note);
            }
            let health = ctx.health_mut();
            health.header.cycle = cycle;
            health.errors = publish_errors + source.bad_input_count();
            health.set_message(&text);
            ctx.beat_now()?;
            last_status = Some(Instant::now());
        }
        let now = monotonic_ns();
        let max_sleep = now + MAX_SLEEP_MS * 1_000_000;
        let wake = source.next_frame_due_ns().map_or(max_sleep, |due| due.min(max_sleep));
        if wake > now {
            source.wait(Duration::from_nanos(wake - now));
        }
    }
    let health = ctx.health_mut();
    health.set_message(&format!("{}: stopped", source.name()));
    ctx.beat_now()?;
    std::thread::sleep(EXIT_LINGER);
    Ok(())
}
