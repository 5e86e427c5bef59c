//! `motion_capture_tracking_interfaces`: `NamedPose`, `NamedPoseArray` (`/poses`).

use serde::{Deserialize, Serialize};

use crate::{Header, Pose};

/// `motion_capture_tracking_interfaces/NamedPose`: `string name`, `geometry_msgs/Pose
/// pose`. A NaN orientation means the mocap tracks the body's position only.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NamedPose {
    /// Rigid-body name (Crazyswarm2: the robot name, e.g. `cf1`).
    pub name: String,
    /// Pose, m.
    pub pose: Pose,
}

/// `motion_capture_tracking_interfaces/NamedPoseArray`: `std_msgs/Header header`,
/// `NamedPose[] poses`, on `/poses` (DDS `rt/poses`) with sensor QoS
/// ([`crate::qos::sensor`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NamedPoseArray {
    /// Stamp and frame.
    pub header: Header,
    /// One entry per tracked body.
    pub poses: Vec<NamedPose>,
}

impl ros2_client::Message for NamedPose {}
impl ros2_client::Message for NamedPoseArray {}
