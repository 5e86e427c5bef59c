//! ROS 2 type names of the messages and services here (DDS names follow from them,
//! e.g. `crazyflie_interfaces::msg::dds_::FullState_`).

use ros2_client::{MessageTypeName, ServiceTypeName};

/// Package of the Crazyswarm2 interfaces.
pub const CRAZYFLIE_INTERFACES: &str = "crazyflie_interfaces";
/// Package of `NamedPoseArray`.
pub const MOTION_CAPTURE_INTERFACES: &str = "motion_capture_tracking_interfaces";

/// `crazyflie_interfaces/msg/FullState`.
pub fn full_state() -> MessageTypeName {
    MessageTypeName::new(CRAZYFLIE_INTERFACES, "FullState")
}
/// `crazyflie_interfaces/msg/Position`.
pub fn position() -> MessageTypeName {
    MessageTypeName::new(CRAZYFLIE_INTERFACES, "Position")
}
/// `crazyflie_interfaces/msg/Status` (`/<name>/status`).
pub fn status() -> MessageTypeName {
    MessageTypeName::new(CRAZYFLIE_INTERFACES, "Status")
}
/// `motion_capture_tracking_interfaces/msg/NamedPoseArray`.
pub fn named_pose_array() -> MessageTypeName {
    MessageTypeName::new(MOTION_CAPTURE_INTERFACES, "NamedPoseArray")
}
/// `crazyflie_interfaces/srv/Takeoff`.
pub fn takeoff() -> ServiceTypeName {
    ServiceTypeName::new(CRAZYFLIE_INTERFACES, "Takeoff")
}
/// `crazyflie_interfaces/srv/Land`.
pub fn land() -> ServiceTypeName {
    ServiceTypeName::new(CRAZYFLIE_INTERFACES, "Land")
}
/// `crazyflie_interfaces/srv/GoTo`.
pub fn go_to() -> ServiceTypeName {
    ServiceTypeName::new(CRAZYFLIE_INTERFACES, "GoTo")
}
/// `crazyflie_interfaces/srv/NotifySetpointsStop`.
pub fn notify_setpoints_stop() -> ServiceTypeName {
    ServiceTypeName::new(CRAZYFLIE_INTERFACES, "NotifySetpointsStop")
}
/// `crazyflie_interfaces/srv/UploadTrajectory`.
pub fn upload_trajectory() -> ServiceTypeName {
    ServiceTypeName::new(CRAZYFLIE_INTERFACES, "UploadTrajectory")
}
/// `crazyflie_interfaces/srv/StartTrajectory`.
pub fn start_trajectory() -> ServiceTypeName {
    ServiceTypeName::new(CRAZYFLIE_INTERFACES, "StartTrajectory")
}
/// `std_srvs/srv/Empty` (`emergency`).
pub fn empty() -> ServiceTypeName {
    ServiceTypeName::new("std_srvs", "Empty")
}
