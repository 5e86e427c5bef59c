//! # brswarm-bridge
//!
//! The Crazyswarm bridge (`docs/architecture.md`, "Processes and topics"): turns each agent's committed [`Plan`](brswarm_msgs::Plan)
//! into a smooth position/velocity/acceleration [`Reference`], streams it as full-state
//! [`Setpoint`]s at `bridge.setpoint_hz` to a [`Backend`] through each agent's
//! [`Envelope`] (the position itself rate-limited to the speed and acceleration limits
//! of [`SetpointLimits`], kept in the [`Geofence`] and out of the obstacles), and
//! decides when drones hold and land ([`Bridge`]).
//!
//! Backends: `sim` ([`SimBackend`]: simulated Crazyflies with a PD + feed-forward
//! controller, lagged and limited acceleration, speed limit, seeded noise; they start
//! airborne at the scenario's starts and publish `sim/truth`), and `crazyswarm2`
//! ([`Crazyswarm2Backend`]: Crazyswarm2's own ROS 2 interfaces over pure-Rust DDS; with
//! `bridge.dry_run` the [`DryRunBackend`] flies simulated drones and mirrors the flight
//! on the wire). The [`conformance`] suite runs against the sim backend.
//!
//! A landing ends when mocap confirms the touch-down ([`Touchdown`]: on the floor and
//! still), else it is retried and escalated to the drone's own emergency stop
//! ([`Bridge`], `docs/safety.md`). Beside the bridge runs the standby lander
//! ([`run_standby`], `brswarm-bridge --standby`): connected before take-off, it takes the
//! landing over when the bridge's `bridge/setpoints` stop ([`Takeover`]).
//!
//! Everything but [`run`], [`run_lander`] and [`run_standby`] is free of IPC and testable
//! in-process.
//!
//! # Example
//! ```
//! use brswarm_bridge::{PlanTrack, Reference, SetpointLimits, Geofence};
//! use nalgebra::Vector3;
//! // A plan 1 m/s along x from the origin, points every 0.2 s, arriving at t = 0.1 s.
//! let points = (0..=10).map(|k| Vector3::new(0.2 * k as f64, 0.0, 0.3)).collect();
//! let track = PlanTrack { t0_s: 0.0, dt_s: 0.2, points };
//! let mut reference = Reference::hover(Vector3::new(0.0, 0.0, 0.3));
//! reference.replan(0.1, &track, 0.3);
//! let limits = SetpointLimits { geofence: Geofence::new(None, Some(0.0), 0.125), max_speed_mps: 1.5, max_accel_mps2: 3.0 };
//! let (setpoint, clamps) = limits.clamp(&reference.sample(1.0));
//! assert!((setpoint.position_m.x - 1.0).abs() < 1e-12 && clamps == 0);
//! ```

#![warn(missing_docs)]

mod agent_mode;
mod backend;
mod bridge;
// The backends' conformance suite: always built (it is small), so that a `cargo build`
// and a `cargo test` of the workspace resolve the same features and share every
// dependency's build (a test-only feature rebuilt this crate and all above it).
pub mod conformance;
mod crazyflies_yaml;
mod crazyswarm2_backend;
mod crazyswarm2_probe;
mod dry_run_backend;
mod envelope;
mod error;
mod geofence;
mod limits;
mod min_snap;
mod params;
mod plan_check;
mod plan_fit;
mod plan_track;
mod quintic;
mod reference;
mod run_loop;
mod separation;
mod service;
mod setpoint;
mod sim_backend;
mod sim_drone;
mod standby;
mod takeover;
mod touchdown;
mod trajectory_csv;
mod truth;

pub use agent_mode::{AgentMode, BridgeState, HoldReason};
pub use backend::{Backend, BackendLink, DronePhase, RobotStatus, TrueState};
pub use bridge::Bridge;
pub use crazyflies_yaml::CrazyfliesYaml;
pub use crazyswarm2_backend::fallback as crazyswarm2_fallback;
pub use crazyswarm2_backend::{
    CS2_LAND_SPEED_MPS, Crazyswarm2Backend, Crazyswarm2Params, DRY_RUN_GROUP_MASK, GO_TO_SPEED_MPS, LAND_HEIGHT_M,
    REMAIN_VALID_MS, SERVER_LOST_AFTER_FAILED_CALLS, SERVER_LOST_AFTER_S, SERVER_UP_SERVICE, TAKEOFF_SPEED_MPS,
    WireStats,
};
pub use crazyswarm2_probe::{Crazyswarm2Probe, RobotProbe, probe_crazyswarm2};
pub use dry_run_backend::DryRunBackend;
pub use envelope::{ENVELOPE_EPS_M, Envelope, MAX_ENVELOPE_DT_S, OBSTACLE_STANDOFF_M};
pub use error::{BackendError, BridgeError, PlanError};
pub use geofence::Geofence;
pub use limits::SetpointLimits;
pub use min_snap::{
    COEFFS, MAX_PIECES, Peaks, PiecewisePoly, PolyPiece, TrajectoryError, min_snap, poly_eval, thin_waypoints,
};
pub use params::{
    BridgeParams, FAULT_LAND_S, LAND_RETRY_S, LAND_TIMEOUT_S, MAX_RELANDS, STALE_PLAN_CYCLES, TOUCHDOWN_CONFIRM_S,
    TOUCHDOWN_LIMIT_S,
};
pub use plan_check::{
    FlightPhase, GoToMove, GoToPlan, MIN_GO_TO_S, PLAN_CHECK_HZ, PLAN_CHECK_TOLERANCE_M, PlanCheck, PlanSafetyError,
};
pub use plan_fit::{FittedPlan, PEAK_SAMPLES_PER_PIECE, PlanFitError, STRETCH_MARGIN, fit_plan, stretch_needed};
pub use plan_track::PlanTrack;
pub use quintic::QuinticSegment;
pub use reference::{REPLAN_BLEND_S, Reference};
pub use separation::{
    Occupancy, POSE_NOISE_M, RESPONSE_LAG_S, SEPARATION_MARGIN_M, SeparationFilter, segment_distance,
};
pub use service::{LANDER_NAME, PROCESS_NAME, make_backend, run, run_lander, run_with};
pub use setpoint::Setpoint;
pub use sim_backend::{MAX_CATCH_UP_S, SIM_NOISE_STREAM, SimBackend};
pub use sim_drone::{
    DAMPING_RATIO, LAG_FREQUENCY_PRODUCT, LAND_SPEED_MPS, MAX_NATURAL_FREQUENCY_RAD_S, SIM_MAX_SPEED_MPS, SimDrone,
    SimDroneParams, TOUCHDOWN_M,
};
pub use standby::{STANDBY_POLL, run_standby};
pub use takeover::{FINISH_WAIT_S, FinishCause, StandbyAction, StandbyEnd, TAKEOVER_SILENCE_S, Takeover};
pub use touchdown::{TOUCHDOWN_HEIGHT_M, TOUCHDOWN_MAX_GAP_S, TOUCHDOWN_SPEED_MPS, TOUCHDOWN_STILL_S, Touchdown};
pub use trajectory_csv::{
    CSV_COLUMNS, CsvError, parse_trajectory_csv, read_trajectory_csv, trajectory_csv, write_trajectory_csv,
};
pub use truth::{fill_truth, truth_every_steps};
