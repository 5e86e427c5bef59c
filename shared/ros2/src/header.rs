//! `std_msgs/Header`.

use serde::{Deserialize, Serialize};

use crate::Time;

/// `std_msgs/Header`: `builtin_interfaces/Time stamp`, `string frame_id`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was measured or computed.
    pub stamp: Time,
    /// The coordinate frame (Crazyswarm2 uses `"world"`).
    pub frame_id: String,
}

impl Header {
    /// A header stamped now (wall clock) in `frame_id`.
    pub fn now(frame_id: &str) -> Self {
        Self { stamp: Time::now(), frame_id: frame_id.to_owned() }
    }
}

impl ros2_client::Message for Header {}
