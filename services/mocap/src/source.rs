//! Where poses come from: the source trait.

use std::time::Duration;

use brswarm_msgs::{Plan, SimTruth};

use crate::{Frame, SourceError};

/// A pose source: the sim (noisy, late, lossy `sim/truth`), OptiTrack NatNet, ROS 2
/// `/poses` or a replayed recording (`mocap.source`).
///
/// The service polls it from one thread: after [`Source::poll_frame`] returns a frame it
/// is filtered and published as `mocap/state`; between frames the service sleeps until
/// [`Source::next_frame_due_ns`]. Bodies are identified by index into
/// [`Source::body_names`] and mapped to agents by name.
///
/// Contract (checked by [`conformance`](crate::conformance) for the sim, natnet and poses
/// sources, in `services/mocap/tests/`; not for replay, which plays a recording back): frames
/// come at the source's rate with increasing numbers and capture times not after the
/// poll time; tracked positions are the true ones within the source's noise; a body
/// out of view is reported untracked (never a stale position marked tracked); nothing
/// panics on any input.
pub trait Source {
    /// The source's config spelling: `"sim"`, `"natnet"`, `"poses"`, `"replay"`.
    fn name(&self) -> &'static str;

    /// Rigid-body names, indexed by [`BodySample::body`](crate::BodySample::body).
    fn body_names(&self) -> &[String];

    /// When the next frame is expected, `CLOCK_MONOTONIC` ns (`None`: as soon as possible).
    fn next_frame_due_ns(&self) -> Option<u64>;

    /// Writes the next frame into `frame` if one is ready at `now_ns` (`CLOCK_MONOTONIC`
    /// ns); `Ok(false)` when none is.
    fn poll_frame(&mut self, now_ns: u64, frame: &mut Frame) -> Result<bool, SourceError>;

    /// True when the source reads the bridge's `sim/truth` (the service then subscribes
    /// and hands every sample to [`Source::on_sim_truth`]).
    fn wants_sim_truth(&self) -> bool {
        false
    }

    /// A `sim/truth` sample (only called when [`Source::wants_sim_truth`]).
    fn on_sim_truth(&mut self, truth: &SimTruth) {
        let _ = truth;
    }

    /// A committed `plan` was published (the sim source times its scripted bodies from the
    /// first cycle's start). Default: nothing.
    fn on_plan(&mut self, plan: &Plan) {
        let _ = plan;
    }

    /// Waits at most `timeout` for input (the service calls it between polls). The
    /// default sleeps; network sources return as soon as a datagram is readable.
    fn wait(&mut self, timeout: Duration) {
        std::thread::sleep(timeout);
    }

    /// What the source has to say about its link and counters, logged by the service
    /// (the heartbeat message is too short for it); empty by default.
    fn health_note(&self) -> String {
        String::new()
    }

    /// Inputs the source rejected so far (malformed packets, undecodable messages);
    /// counted as errors in the health heartbeat. 0 by default.
    fn bad_input_count(&self) -> u64 {
        0
    }
}

impl<S: Source + ?Sized> Source for Box<S> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn body_names(&self) -> &[String] {
        (**self).body_names()
    }
    fn next_frame_due_ns(&self) -> Option<u64> {
        (**self).next_frame_due_ns()
    }
    fn poll_frame(&mut self, now_ns: u64, frame: &mut Frame) -> Result<bool, SourceError> {
        (**self).poll_frame(now_ns, frame)
    }
    fn wants_sim_truth(&self) -> bool {
        (**self).wants_sim_truth()
    }
    fn on_sim_truth(&mut self, truth: &SimTruth) {
        (**self).on_sim_truth(truth)
    }
    fn on_plan(&mut self, plan: &Plan) {
        (**self).on_plan(plan)
    }
    fn wait(&mut self, timeout: Duration) {
        (**self).wait(timeout)
    }
    fn health_note(&self) -> String {
        (**self).health_note()
    }
    fn bad_input_count(&self) -> u64 {
        (**self).bad_input_count()
    }
}
