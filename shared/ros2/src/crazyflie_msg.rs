//! `crazyflie_interfaces` messages: `FullState`, `Position`, `TrajectoryPolynomialPiece`.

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

impl ros2_client::Message for FullState {}
impl ros2_client::Message for Position {}
impl ros2_client::Message for TrajectoryPolynomialPiece {}
