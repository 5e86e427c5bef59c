//! The QoS profiles Crazyswarm2 and motion_capture_tracking use.

use std::time::Duration;

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, WhenFull};

/// Deadline motion_capture_tracking's `/poses` subscription requests (10 ms): a writer
/// must offer this or less to match.
pub const POSES_DEADLINE: Duration = Duration::from_millis(10);

/// ROS 2 "sensor data" QoS (best effort, volatile, keep last 1), as Crazyswarm2
/// subscribes to `/poses`. Use it for a `/poses` subscription.
pub fn sensor() -> QosProfile {
    QosProfile::subscription_default()
}

/// Sensor QoS for a `/poses` *writer*: best effort, keep last 1, offering the
/// [`POSES_DEADLINE`] Crazyswarm2 requests.
pub fn sensor_writer() -> QosProfile {
    sensor().deadline(Some(POSES_DEADLINE))
}

/// ROS 2 "system default" QoS as rclcpp resolves it for topics: reliable, volatile, keep
/// last 10 (Crazyswarm2's `cmd_full_state` subscriptions).
pub fn reliable() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Wait(Duration::from_millis(20)))
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// QoS of service requests and replies (reliable, volatile, keep last 10, rclcpp's
/// services default).
pub fn service() -> QosProfile {
    reliable().reliability_reliable(WhenFull::Wait(Duration::from_millis(100)))
}
