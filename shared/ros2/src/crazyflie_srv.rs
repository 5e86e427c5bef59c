//! `crazyflie_interfaces` services (requests and responses) and `std_srvs/Empty`.
//!
//! ROS 2 gives a message without fields one `uint8` member on the wire
//! (`structure_needs_at_least_one_member`), so the empty responses carry it too.

use serde::{Deserialize, Serialize};

use crate::{Duration, Point, TrajectoryPolynomialPiece};

/// The response of every service here: empty (one padding byte on the wire).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyResponse {
    /// The placeholder member ROS 2 generates for empty messages (always 0).
    pub structure_needs_at_least_one_member: u8,
}

/// `std_srvs/Empty` request (`/all/emergency`, `/<name>/emergency`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyRequest {
    /// The placeholder member ROS 2 generates for empty messages (always 0).
    pub structure_needs_at_least_one_member: u8,
}

/// `crazyflie_interfaces/srv/Takeoff` request: `uint8 group_mask`, `float32 height`
/// (m), `builtin_interfaces/Duration duration`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TakeoffRequest {
    /// Group mask (0 = all drones the service addresses).
    pub group_mask: u8,
    /// Target height, m.
    pub height: f32,
    /// Time to reach it.
    pub duration: Duration,
}

/// `crazyflie_interfaces/srv/Land` request: `uint8 group_mask`, `float32 height` (m),
/// `builtin_interfaces/Duration duration`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LandRequest {
    /// Group mask (0 = all).
    pub group_mask: u8,
    /// Final height, m (0.0 or a few cm: the firmware then cuts the motors).
    pub height: f32,
    /// Time to get there.
    pub duration: Duration,
}

/// `crazyflie_interfaces/srv/GoTo` request: `uint8 group_mask`, `bool relative`,
/// `geometry_msgs/Point goal` (m), `float32 yaw` (rad), `Duration duration`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct GoToRequest {
    /// Group mask (0 = all).
    pub group_mask: u8,
    /// Goal relative to the current position.
    pub relative: bool,
    /// Goal, m.
    pub goal: Point,
    /// Yaw, rad.
    pub yaw: f32,
    /// Time to get there.
    pub duration: Duration,
}

/// `crazyflie_interfaces/srv/NotifySetpointsStop` request: `uint8 group_mask`, `uint32
/// remain_valid_millisecs`. Sent after streaming and before any high-level command.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NotifySetpointsStopRequest {
    /// Group mask (0 = all).
    pub group_mask: u8,
    /// How long the last streamed setpoint stays valid, ms.
    pub remain_valid_millisecs: u32,
}

/// `crazyflie_interfaces/srv/UploadTrajectory` request: `uint8 trajectory_id`, `uint32
/// piece_offset`, `TrajectoryPolynomialPiece[] pieces`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct UploadTrajectoryRequest {
    /// Trajectory slot on the drone.
    pub trajectory_id: u8,
    /// Index of the first piece in the drone's trajectory memory.
    pub piece_offset: u32,
    /// The pieces.
    pub pieces: Vec<TrajectoryPolynomialPiece>,
}

/// `crazyflie_interfaces/srv/StartTrajectory` request: `uint8 group_mask`, `uint8
/// trajectory_id`, `float32 timescale`, `bool reversed`, `bool relative`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StartTrajectoryRequest {
    /// Group mask (0 = all).
    pub group_mask: u8,
    /// Trajectory slot to fly.
    pub trajectory_id: u8,
    /// Time scale (1.0 = as planned; 2.0 = twice as slow).
    pub timescale: f32,
    /// Fly it backwards.
    pub reversed: bool,
    /// Relative to the current position.
    pub relative: bool,
}

impl ros2_client::Message for EmptyResponse {}
impl ros2_client::Message for EmptyRequest {}
impl ros2_client::Message for TakeoffRequest {}
impl ros2_client::Message for LandRequest {}
impl ros2_client::Message for GoToRequest {}
impl ros2_client::Message for NotifySetpointsStopRequest {}
impl ros2_client::Message for UploadTrajectoryRequest {}
impl ros2_client::Message for StartTrajectoryRequest {}
