//! # brswarm-ros2
//!
//! ROS 2 without a ROS 2 installation: the message and service types Crazyswarm2 and
//! motion_capture_tracking speak, with exactly their ROS 2 field layout (serialised as
//! CDR by serde), and small helpers over the pure-Rust `ros2-client` / RustDDS stack:
//! a [`Ros2Node`] with its discovery spinner, the [`qos`] profiles Crazyswarm2 uses, and
//! a [`ServiceCaller`] that retries (the first call after discovery is often lost).
//!
//! Types: `builtin_interfaces` ([`Time`], [`Duration`]), `std_msgs/Header`
//! ([`Header`]), `geometry_msgs` ([`Point`], [`Quaternion`], [`Pose`], [`Vector3`],
//! [`Twist`]), `crazyflie_interfaces` ([`FullState`], [`Position`],
//! [`TrajectoryPolynomialPiece`], [`Status`] and the requests of `Takeoff`, `Land`, `GoTo`,
//! `NotifySetpointsStop`, `UploadTrajectory`, `StartTrajectory`), `std_srvs/Empty`
//! ([`EmptyRequest`], [`EmptyResponse`]) and `motion_capture_tracking_interfaces`
//! ([`NamedPose`], [`NamedPoseArray`]). Their ROS 2 type names are in [`type_names`].
//!
//! # Example
//! ```no_run
//! use brswarm_ros2::{DdsOptions, FullState, Ros2Node, qos, type_names};
//! let mut node = Ros2Node::open("/brswarm", "example", &DdsOptions::from_env()?)?;
//! let publisher = node.publisher::<FullState>("/cf1/cmd_full_state", type_names::full_state(), qos::reliable())?;
//! publisher.publish(FullState::default()).ok();
//! # Ok::<(), brswarm_ros2::Ros2Error>(())
//! ```

#![warn(missing_docs)]

mod builtin;
mod crazyflie_msg;
mod crazyflie_srv;
mod error;
mod geometry;
mod header;
mod named_pose;
mod node;
mod options;
pub mod qos;
mod service_caller;
pub mod type_names;

pub use builtin::{Duration, Time};
pub use crazyflie_msg::{FullState, Position, Status, TrajectoryPolynomialPiece};
pub use crazyflie_srv::{
    EmptyRequest, EmptyResponse, GoToRequest, LandRequest, NotifySetpointsStopRequest, StartTrajectoryRequest,
    TakeoffRequest, UploadTrajectoryRequest,
};
pub use error::Ros2Error;
pub use geometry::{Point, Pose, Quaternion, Twist, Vector3};
pub use header::Header;
pub use named_pose::{NamedPose, NamedPoseArray};
pub use node::{Ros2Node, block_on_timeout, ros_name};
pub use options::{DdsOptions, MAX_DOMAIN_ID, parse_domain_id, parse_interface};
pub use ros2_client;
pub use ros2_client::ServiceMapping;
pub use service_caller::{CallPolicy, CallStatus, PendingCall, ServiceCaller};
