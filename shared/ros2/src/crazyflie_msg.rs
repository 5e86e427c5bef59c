//! `crazyflie_interfaces` messages: `FullState`, `Position`, `TrajectoryPolynomialPiece`,
//! `Status`.

use serde::{Deserialize, Serialize};

use crate::{Duration, Header, Pose, Twist, Vector3};

/// `crazyflie_interfaces/FullState`, streamed on `/<name>/cmd_full_state`
/// (DDS `rt/<name>/cmd_full_state`, type `crazyflie_interfaces::msg::dds_::FullState_`).
///
/// Fields, in ROS order: `std_msgs/Header header`, `geometry_msgs/Pose pose` (m),
/// `geometry_msgs/Twist twist` (m/s, rad/s), `geometry_msgs/Vector3 acc` (m/s²).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FullState {
    /// Stamp and frame (`"world"`).
    pub header: Header,
    /// Desired position (m) and attitude.
    pub pose: Pose,
    /// Desired velocity (m/s) and body rates (rad/s).
    pub twist: Twist,
    /// Desired acceleration, m/s².
    pub acc: Vector3,
}

/// `crazyflie_interfaces/Position`: `Header header`, `float32 x, y, z` (m), `float32 yaw`
/// (rad), on `/<name>/cmd_position`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Position {
    /// Stamp and frame.
    pub header: Header,
    /// x, m.
    pub x: f32,
    /// y, m.
    pub y: f32,
    /// z, m.
    pub z: f32,
    /// Yaw, rad.
    pub yaw: f32,
}

/// `crazyflie_interfaces/TrajectoryPolynomialPiece`: one piece of a Crazyflie
/// trajectory, a degree-7 polynomial per axis in the piece's local time `t ∈ [0,
/// duration]`: `float32[] poly_x, poly_y, poly_z, poly_yaw` (8 coefficients each, `c_0`
/// first: `x(t) = Σ c_k t^k`), `builtin_interfaces/Duration duration`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPolynomialPiece {
    /// x coefficients, m/s^k.
    pub poly_x: Vec<f32>,
    /// y coefficients, m/s^k.
    pub poly_y: Vec<f32>,
    /// z coefficients, m/s^k.
    pub poly_z: Vec<f32>,
    /// yaw coefficients, rad/s^k.
    pub poly_yaw: Vec<f32>,
    /// The piece's duration.
    pub duration: Duration,
}

/// `crazyflie_interfaces/Status` (Crazyswarm2 f6154e2), published by `crazyflie_server`
/// on `/<name>/status` (reliable, keep last 10; 1 Hz by default, its `status.frequency`
/// parameter), `header.frame_id` = the robot's name. Fields in ROS order (the stand-in's
/// `Status` in `tests/peers/crazyswarm2_server.py` is the same layout).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Status {
    /// Stamp and frame (the robot's name).
    pub header: Header,
    /// The firmware supervisor's bits (`supervisor.info`): 1 can be armed, 2 is armed,
    /// 4 auto-arm, 8 can fly, 16 is flying, 32 is tumbled, 64 is locked.
    pub supervisor_info: u16,
    /// Battery voltage, V (`pm.vbat`: under load while the motors run).
    pub battery_voltage: f32,
    /// Power state (the firmware's `pm.state`): 0 on battery, 3 low power, 4 shutdown
    /// (the stand-in's model, `tests/peers/crazyflie_model.py`).
    pub pm_state: u8,
    /// The radio link's RSSI as the server reports it (the stand-in always sends 40).
    pub rssi: u8,
    /// Broadcast packets received by the drone since the last status.
    pub num_rx_broadcast: u32,
    /// Broadcast packets sent.
    pub num_tx_broadcast: u32,
    /// Unicast packets received by the drone since the last status.
    pub num_rx_unicast: u32,
    /// Unicast packets sent.
    pub num_tx_unicast: u32,
    /// Round-trip latency of unicast packets, ms.
    pub latency_unicast: u16,
}

impl ros2_client::Message for FullState {}
impl ros2_client::Message for Status {}
impl ros2_client::Message for Position {}
impl ros2_client::Message for TrajectoryPolynomialPiece {}
