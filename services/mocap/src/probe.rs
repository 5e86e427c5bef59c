//! The pre-flight look at the mocap source (`brswarm check`): the run's own source and
//! tracker ([`make_source`], [`Tracker`]), as the service runs them, for a few seconds,
//! without the bus.

use std::time::{Duration, Instant};

use brswarm_config::RunConfig;
use brswarm_msgs::{MocapState, monotonic_ns};

use crate::{FilterParams, Frame, Source, SourceError, Tracker, make_source};

/// What the mocap source delivered while it was probed.
#[derive(Debug, Clone, PartialEq)]
pub struct MocapProbe {
    /// The source (`natnet`, `poses`, `replay`, `sim`).
    pub source: &'static str,
    /// How long it was listened to, s.
    pub waited_s: f64,
    /// Frames received.
    pub frames: u64,
    /// Frames per second while they came, Hz (0 with fewer than two).
    pub rate_hz: f64,
    /// The rigid-body names the source knows (NatNet model definitions, `/poses` names).
    pub bodies: Vec<String>,
    /// Per agent, in agent order.
    pub agents: Vec<AgentProbe>,
    /// The source's own account of its link (e.g. NatNet's connection state).
    pub note: String,
    /// Inputs the source rejected (malformed packets).
    pub bad_inputs: u64,
}

/// One agent's body, as the tracker saw it.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentProbe {
    /// The agent's name (= its rigid body's).
    pub name: String,
    /// Frames in which its body was tracked and passed the tracker's checks.
    pub tracked_frames: u64,
    /// Tracked (valid, not stale) in the last frame.
    pub tracked_now: bool,
    /// Its last tracked position, m.
    pub position_m: Option<[f64; 3]>,
}

/// Runs the source of `config` (`mocap.source`) and the tracker for `wait`; what came.
/// Errors when the source cannot start (a socket, the recording) or fails reading.
pub fn probe(config: &RunConfig, wait: Duration) -> Result<MocapProbe, SourceError> {
    let mut source = make_source(config)?;
    let names: Vec<String> = config.scenario().agents.into_iter().map(|a| a.name).collect();
    let mut tracker = Tracker::new(names.clone(), FilterParams::for_agents(config));
    tracker.set_body_names(source.body_names());
    let (mut frame, mut state) = (Frame::default(), MocapState::ZERO);
    let mut agents: Vec<AgentProbe> = names
        .iter()
        .map(|n| AgentProbe { name: n.clone(), tracked_frames: 0, tracked_now: false, position_m: None })
        .collect();
    let (mut frames, mut first_ns, mut last_ns) = (0u64, 0u64, 0u64);
    let start = Instant::now();
    while let Some(left) = wait.checked_sub(start.elapsed()) {
        let now = monotonic_ns();
        if source.poll_frame(now, &mut frame)? {
            tracker.set_body_names(source.body_names());
            tracker.process(&frame, &mut state);
            frames += 1;
            first_ns = if frames == 1 { now } else { first_ns };
            last_ns = now;
            for (i, a) in agents.iter_mut().enumerate() {
                a.tracked_now = state.valid[i] && !state.stale[i];
                if a.tracked_now {
                    a.tracked_frames += 1;
                    a.position_m = Some(state.position_m[i]);
                }
            }
            continue;
        }
        let due = source.next_frame_due_ns().map_or(Duration::from_millis(20), |d| {
            Duration::from_nanos(d.saturating_sub(monotonic_ns())).min(Duration::from_millis(20))
        });
        source.wait(due.min(left).max(Duration::from_millis(1)));
    }
    let rate_hz =
        if frames > 1 && last_ns > first_ns { (frames - 1) as f64 / ((last_ns - first_ns) as f64 * 1e-9) } else { 0.0 };
    Ok(MocapProbe {
        source: source.name(),
        waited_s: wait.as_secs_f64(),
        frames,
        rate_hz,
        bodies: source.body_names().to_vec(),
        agents,
        note: source.health_note(),
        bad_inputs: source.bad_input_count(),
    })
}
