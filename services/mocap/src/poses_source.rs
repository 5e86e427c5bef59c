//! The `poses` source: Crazyswarm2's `/poses` (motion_capture_tracking) over ROS 2 DDS.

use std::time::Duration;

use brswarm_config::RunConfig;
use brswarm_msgs::wall_ns;
use brswarm_ros2::ros2_client::Subscription;
use brswarm_ros2::{DdsOptions, NamedPoseArray, Ros2Node, qos, type_names};

use crate::{Frame, PoseNames, Source, SourceError};

const NAME: &str = "poses";
/// Longest sleep of [`PosesSource::wait`], ms (the DDS reader has no wake-up the service
/// can wait on, so it looks every 2 ms: ≤ 2 ms added latency, ~500 cheap wake-ups a second).
pub const POSES_POLL_MS: u64 = 2;

/// Where the `poses` source listens (`mocap.poses_topic`, `mocap.ros_domain_id`).
#[derive(Debug, Clone, PartialEq)]
pub struct PosesParams {
    /// The topic (default `/poses`).
    pub topic: String,
    /// DDS domain and interfaces (domain from `mocap.ros_domain_id`, default 0; loopback
    /// only when the environment has `ROS_LOCALHOST_ONLY=1`, as in ROS 2).
    pub dds: DdsOptions,
}

impl PosesParams {
    /// The parameters of a run config and the process environment.
    pub fn from_config(config: &RunConfig) -> Result<Self, SourceError> {
        let m = &config.mocap;
        let mut dds = DdsOptions::from_values(None, std::env::var("ROS_LOCALHOST_ONLY").ok().as_deref())
            .map_err(|e| ros_error("reading ROS_LOCALHOST_ONLY", &e))?;
        dds.domain_id =
            u16::try_from(m.ros_domain_id).ok().filter(|d| *d <= brswarm_ros2::MAX_DOMAIN_ID).ok_or_else(|| {
                SourceError::BadParameter {
                    source_name: NAME,
                    key: "mocap.ros_domain_id",
                    value: m.ros_domain_id.to_string(),
                    why: "must be a ROS 2 domain id, 0..=232",
                }
            })?;
        Ok(Self { topic: m.poses_topic.clone(), dds })
    }
}

fn ros_error(what: &str, e: &brswarm_ros2::Ros2Error) -> SourceError {
    SourceError::Network { source_name: NAME, what: what.to_string(), error: e.to_string() }
}

/// `mocap.source = "poses"`: subscribes to `motion_capture_tracking_interfaces/
/// NamedPoseArray` on `/poses` (DDS `rt/poses`) with sensor QoS — best effort, volatile,
/// keep last 1 and no requested deadline, so it matches motion_capture_tracking's
/// publisher and any best-effort or reliable writer (Crazyswarm2's own subscriber
/// requests a 10 ms deadline; we do not need one) — and hands each message to
/// [`PoseNames`]. Pure Rust (ros2-client / RustDDS): no ROS 2 installation.
pub struct PosesSource {
    params: PosesParams,
    // Dropped after the subscription (field order): the node owns the participant.
    subscription: Subscription<NamedPoseArray>,
    _node: Ros2Node,
    names: PoseNames,
    messages: u64,
    read_errors: u64,
    last_error: Option<String>,
}

impl std::fmt::Debug for PosesSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PosesSource").field("params", &self.params).field("messages", &self.messages).finish()
    }
}

impl PosesSource {
    /// Joins the ROS 2 graph and subscribes.
    pub fn new(params: PosesParams) -> Result<Self, SourceError> {
        let mut node = Ros2Node::open("/brswarm", "mocap_poses", &params.dds)
            .map_err(|e| ros_error(&format!("joining ROS 2 domain {}", params.dds.domain_id), &e))?;
        let subscription = node
            .subscription::<NamedPoseArray>(&params.topic, type_names::named_pose_array(), qos::sensor())
            .map_err(|e| ros_error(&format!("subscribing to {}", params.topic), &e))?;
        Ok(Self {
            params,
            subscription,
            _node: node,
            names: PoseNames::default(),
            messages: 0,
            read_errors: 0,
            last_error: None,
        })
    }

    /// The source of a run config.
    pub fn from_config(config: &RunConfig) -> Result<Self, SourceError> {
        Self::new(PosesParams::from_config(config)?)
    }

    /// Messages received so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }
}

impl Source for PosesSource {
    fn name(&self) -> &'static str {
        NAME
    }

    fn body_names(&self) -> &[String] {
        self.names.names()
    }

    fn next_frame_due_ns(&self) -> Option<u64> {
        None
    }

    /// The newest message (keep last 1: older ones are gone anyway).
    fn poll_frame(&mut self, now_ns: u64, frame: &mut Frame) -> Result<bool, SourceError> {
        let mut newest = None;
        loop {
            match self.subscription.take() {
                Ok(Some((msg, _info))) => {
                    self.messages += 1;
                    newest = Some(msg);
                }
                Ok(None) => break,
                Err(e) => {
                    // An undecodable sample: count it and go on.
                    self.read_errors += 1;
                    self.last_error = Some(format!("{e:?}"));
                    break;
                }
            }
        }
        let Some(msg) = newest else { return Ok(false) };
        self.names.fill(&msg, now_ns, wall_ns(), frame);
        Ok(true)
    }

    fn wait(&mut self, timeout: Duration) {
        std::thread::sleep(timeout.min(Duration::from_millis(POSES_POLL_MS)));
    }

    fn health_note(&self) -> String {
        let mut text = format!(
            "{} on ROS 2 domain {}: {} messages, {} bodies named, {} bad samples, {} bad poses",
            self.params.topic,
            self.params.dds.domain_id,
            self.messages,
            self.names.names().len(),
            self.read_errors,
            self.names.rejected()
        );
        if let Some(e) = &self.last_error {
            text.push_str(&format!(" (last: {e})"));
        }
        text
    }

    fn bad_input_count(&self) -> u64 {
        self.read_errors + self.names.rejected()
    }
}
