//! # brswarm-mocap
//!
//! The mocap service (`docs/architecture.md`, "Processes and topics"): a pose [`Source`] delivers [`Frame`]s of rigid bodies;
//! the [`Tracker`] maps bodies to agents by name ([`BodyMap`]), filters each agent's
//! track ([`BodyFilter`]: alpha-beta velocity estimate, outlier rejection, stale
//! detection) and fills `mocap/state`.
//!
//! Sources (`mocap.source`): `sim` ([`SimSource`]: the bridge's `sim/truth` with
//! latency, Gaussian noise and seeded dropouts); `natnet` ([`NatnetSource`]: OptiTrack
//! Motive over NatNet 3.x/4.x UDP, multicast or unicast, decoded by the pure
//! [`decode_packet`]); `poses` ([`PosesSource`]: Crazyswarm2's `/poses`
//! `NamedPoseArray` over ROS 2 DDS, pure Rust); `replay` ([`ReplaySource`]: the
//! `mocap/state` of a recorded run at any speed). The live sources pass the same
//! [`conformance`] suite (`sim` in-process, `natnet` and `poses` against real peers
//! over loopback); `replay` plays what was recorded, so it is tested against
//! recordings instead.
//!
//! Everything but [`run`] is free of IPC and testable in-process.
//!
//! # Example
//! ```
//! use brswarm_mocap::{FilterParams, SimSource, SimSourceParams, Source, Frame, Tracker};
//! use brswarm_msgs::{MocapState, SimTruth};
//! let params = SimSourceParams { noise_m: 0.0, latency_ms: 0.0, dropout: 0.0, rate_hz: 100.0, seed: 1 };
//! let mut source = SimSource::new(params, vec!["cf1".into()]).unwrap();
//! let mut tracker = Tracker::new(vec!["cf1".into()], FilterParams::new(100.0));
//! tracker.set_body_names(source.body_names());
//! let (mut frame, mut state) = (Frame::default(), MocapState::ZERO);
//! for k in 0..50u64 {
//!     let now = k * 10_000_000;
//!     let mut truth = SimTruth { n_agents: 1, ..SimTruth::ZERO };
//!     truth.header.mono_ns = now;
//!     truth.position_m[0] = [0.005 * k as f64, 0.0, 0.3]; // 0.5 m/s
//!     truth.valid[0] = true;
//!     source.on_sim_truth(&truth);
//!     if source.poll_frame(now, &mut frame).unwrap() {
//!         tracker.process(&frame, &mut state);
//!     }
//! }
//! assert!(state.valid[0]);
//! assert!((state.velocity_m_s[0][0] - 0.5).abs() < 1e-6);
//! ```

#![warn(missing_docs)]

mod body_filter;
mod body_map;
mod byte_reader;
// The sources' conformance suite: always built (it is small), so that a `cargo build`
// and a `cargo test` of the workspace resolve the same features and share every
// dependency's build (a test-only feature rebuilt this crate and all above it).
pub mod conformance;
mod error;
mod frame;
mod natnet_client;
mod natnet_error;
mod natnet_packet;
mod natnet_source;
mod pose_names;
mod poses_source;
mod probe;
mod replay_source;
mod service;
mod sim_source;
mod source;
mod tracker;

pub use body_filter::{
    ALPHA, BodyFilter, FilterParams, OUTLIER_SLACK_M, OUTLIER_SPEED_MPS, REACQUIRE_SLACK_M, TrackState, Update,
    beta_for_alpha,
};
pub use body_map::BodyMap;
pub use error::{MocapError, SourceError};
pub use frame::{BodySample, Frame};
pub use natnet_client::{NATNET_RESTART_FRAMES, NatnetClient, NatnetStats};
pub use natnet_error::NatnetError;
pub use natnet_packet::{
    ConnectionInfo, FrameTiming, NAT_CONNECT, NAT_FRAMEOFDATA, NAT_KEEPALIVE, NAT_MODELDEF, NAT_REQUEST_MODELDEF,
    NAT_SERVERINFO, NatnetFrame, NatnetVersion, Packet, RigidBodyPose, ServerInfo, decode_packet, request,
};
pub use natnet_source::{NatnetParams, NatnetSource};
pub use pose_names::{MAX_STAMP_AGE_NS, PoseNames};
pub use poses_source::{POSES_POLL_MS, PosesParams, PosesSource};
pub use probe::{AgentProbe, MocapProbe, probe};
pub use replay_source::{ReplayParams, ReplaySource};
pub use service::{LOG_PERIOD, MIN_LOG_PERIOD, PROCESS_NAME, make_source, run, run_with};
pub use sim_source::{MAX_EXTRAPOLATE_NS, SIM_MOCAP_STREAM, SimSource, SimSourceParams, TRUTH_QUEUE_LEN};
pub use source::Source;
pub use tracker::{Tracker, TrackerStats};
