//! `[mocap]`: where the poses come from.

use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::check::{check, non_negative, num, positive};

/// The pose source (`mocap.source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MocapSource {
    /// Poses of the simulated drones (`sim/truth`) with noise, latency and dropouts.
    /// The default.
    #[default]
    Sim,
    /// A NatNet (OptiTrack Motive) stream.
    Natnet,
    /// The ROS 2 `/poses` topic (e.g. from Crazyswarm2's motion-capture node).
    Poses,
    /// Poses replayed from a recorded run.
    Replay,
}

impl MocapSource {
    /// Every source, in the order the docs list them.
    pub const ALL: [Self; 4] = [Self::Sim, Self::Natnet, Self::Poses, Self::Replay];

    /// The config spelling: `sim`, `natnet`, `poses` or `replay`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Sim => "sim",
            Self::Natnet => "natnet",
            Self::Poses => "poses",
            Self::Replay => "replay",
        }
    }
}

/// `[mocap]`: the pose source and, for `sim`, its imperfections.
///
/// # Example
/// ```
/// use brswarm_config::{MocapConfig, MocapSource, NatnetConnection};
/// let m = MocapConfig::default();
/// assert_eq!(m.source, MocapSource::Sim);
/// assert_eq!(m.noise_m, 0.001);
/// assert_eq!(m.latency_ms, 5.0);
/// assert_eq!(m.dropout, 0.0);
/// assert_eq!(m.rate_hz, 100.0);
/// assert_eq!(m.stale_after_ms, 100.0);
/// assert_eq!(m.frozen_frames, 30);
/// assert_eq!(m.natnet_server, "127.0.0.1:1510");
/// assert_eq!(m.natnet_local, "0.0.0.0");
/// assert_eq!(m.natnet_connection, NatnetConnection::Auto);
/// assert_eq!(m.natnet_multicast_group, "239.255.42.99");
/// assert_eq!(m.natnet_data_port, 1511);
/// assert_eq!(m.natnet_version, "auto");
/// assert_eq!(m.natnet_retry_ms, 1000.0);
/// assert_eq!(m.poses_topic, "/poses");
/// assert_eq!(m.ros_domain_id, 0);
/// assert_eq!(m.replay_file, "");
/// assert_eq!(m.replay_speed, 1.0);
/// assert!(!m.replay_loop);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MocapConfig {
    /// `mocap.source`: `"sim"`, `"natnet"`, `"poses"` or `"replay"`. Default `"sim"`.
    pub source: MocapSource,
    /// `mocap.noise_m`: standard deviation of the simulated position noise (m), ≥ 0.
    /// Default 0.001.
    pub noise_m: f64,
    /// `mocap.latency_ms`: simulated measurement latency (ms), ≥ 0. Default 5.0.
    pub latency_ms: f64,
    /// `mocap.dropout`: probability that a simulated body is missing from a frame, in
    /// [0, 1). Default 0.0.
    pub dropout: f64,
    /// `mocap.rate_hz`: frames per second (Hz), > 0. Default 100.0.
    pub rate_hz: f64,
    /// `mocap.stale_after_ms`: a pose older than this counts as lost (ms), at least one
    /// frame period 1000 / `rate_hz`. Default 100.0.
    pub stale_after_ms: f64,
    /// `mocap.frozen_frames`: a body whose raw pose is bit-identical in this many
    /// consecutive frames of a real source (`natnet`, `poses`) is frozen: published stale
    /// until its pose changes (frames), 0 (off) or ≥ 2. Default 30: a real mocap's
    /// measurement noise makes bit-identical poses of a tracked body in consecutive frames
    /// practically impossible, and 30 frames is 0.08–0.25 s at 120–360 Hz (0.3 s at
    /// 100 Hz), within the bridge's `safety.mocap_hold_s`. Not applied to `sim` (its
    /// noise may be configured to 0, and a hovering simulated drone then repeats its pose
    /// exactly) nor to `replay` (it plays recorded, filtered poses).
    pub frozen_frames: u32,
    /// `mocap.natnet_server`: the NatNet server's (Motive's) command address `"HOST:PORT"`,
    /// HOST an IPv4 address or a host name (resolved to its IPv4 address when the config is
    /// loaded with `mocap.source = "natnet"`). Default `"127.0.0.1:1510"` (1510 is NatNet's
    /// command port).
    pub natnet_server: String,
    /// `mocap.natnet_local`: IPv4 address of the local interface that talks to the
    /// server (command socket, multicast membership). Default `"0.0.0.0"` (any; the
    /// multicast group is then joined on the system's default interface).
    pub natnet_local: String,
    /// `mocap.natnet_connection`: how frames are streamed: `"auto"` (as the server's
    /// ServerInfo reply says), `"multicast"` or `"unicast"`. Default `"auto"`.
    pub natnet_connection: NatnetConnection,
    /// `mocap.natnet_multicast_group`: the IPv4 multicast group of the frames when the
    /// server does not say (no ServerInfo yet) or `natnet_connection = "multicast"`.
    /// Default `"239.255.42.99"` (Motive's default).
    pub natnet_multicast_group: String,
    /// `mocap.natnet_data_port`: UDP port of the frame stream when the server does not
    /// say, 1..=65535. Default 1511 (Motive's default).
    pub natnet_data_port: u32,
    /// `mocap.natnet_version`: the NatNet bitstream version to decode frames with:
    /// `"auto"` (the server's ServerInfo reply) or `"3.0"`, `"3.1"`, `"4.0"`, `"4.1"`.
    /// Default `"auto"`.
    pub natnet_version: String,
    /// `mocap.natnet_retry_ms`: while the server has not answered, NAT_CONNECT and the
    /// model-definition request are re-sent this often (ms), > 0. Default 1000.
    pub natnet_retry_ms: f64,
    /// `mocap.poses_topic`: the ROS 2 topic of `motion_capture_tracking`'s
    /// `NamedPoseArray` (source `poses`), absolute. Default `"/poses"`.
    pub poses_topic: String,
    /// `mocap.ros_domain_id`: deprecated spelling of `ros2.domain_id` (giving both with
    /// different values is an error). After loading it holds the ROS 2 domain in force
    /// ([`crate::ros2`]), which the `poses` source joins, 0..=232; it is not written back
    /// (the effective config names the domain in `ros2.domain_id`). Default 0.
    #[serde(skip_serializing)]
    pub ros_domain_id: u32,
    /// `mocap.replay_file`: the recorded run (`run.mcap`) whose `mocap/state` the
    /// `replay` source plays back; a path relative to the working directory. Default
    /// `""` (must be given when `mocap.source = "replay"`).
    pub replay_file: String,
    /// `mocap.replay_speed`: playback speed of `replay`, > 0 (1.0 = real time, 2.0 =
    /// twice as fast). Default 1.0.
    pub replay_speed: f64,
    /// `mocap.replay_loop`: start the recording over when it ends (`replay`); otherwise
    /// the source stops delivering frames and every agent goes stale. Default false.
    pub replay_loop: bool,
}

/// Allowed `mocap.natnet_version` values: `auto` and the NatNet bitstream layouts the
/// `natnet` source decodes.
pub const NATNET_VERSIONS: [&str; 5] = ["auto", "3.0", "3.1", "4.0", "4.1"];

/// How NatNet frames reach us (`mocap.natnet_connection`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NatnetConnection {
    /// As the server's ServerInfo reply says (multicast group and data port included).
    /// The default.
    #[default]
    Auto,
    /// Join `mocap.natnet_multicast_group` on `mocap.natnet_data_port`.
    Multicast,
    /// Unicast: frames to our data port and to the command socket.
    Unicast,
}

impl NatnetConnection {
    /// Every connection mode, in the order the docs list them.
    pub const ALL: [Self; 3] = [Self::Auto, Self::Multicast, Self::Unicast];

    /// The config spelling: `auto`, `multicast` or `unicast`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Multicast => "multicast",
            Self::Unicast => "unicast",
        }
    }
}

impl Default for MocapConfig {
    fn default() -> Self {
        Self {
            source: MocapSource::Sim,
            noise_m: 0.001,
            latency_ms: 5.0,
            dropout: 0.0,
            rate_hz: 100.0,
            stale_after_ms: 100.0,
            frozen_frames: 30,
            natnet_server: "127.0.0.1:1510".into(),
            natnet_local: "0.0.0.0".into(),
            natnet_connection: NatnetConnection::Auto,
            natnet_multicast_group: "239.255.42.99".into(),
            natnet_data_port: 1511,
            natnet_version: "auto".into(),
            natnet_retry_ms: 1000.0,
            poses_topic: "/poses".into(),
            ros_domain_id: 0,
            replay_file: String::new(),
            replay_speed: 1.0,
            replay_loop: false,
        }
    }
}

impl MocapConfig {
    /// Checks the section's keys, naming the key, its value and why. The keys of the
    /// real sources (`natnet`, `poses`, `replay`) are checked whatever the source, except
    /// that `replay_file` must be given only for `replay`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        non_negative("mocap.noise_m", self.noise_m)?;
        non_negative("mocap.latency_ms", self.latency_ms)?;
        check(
            "mocap.dropout",
            self.dropout,
            (0.0..1.0).contains(&self.dropout),
            "is a probability: must be in [0, 1)",
        )?;
        positive("mocap.rate_hz", self.rate_hz)?;
        positive("mocap.stale_after_ms", self.stale_after_ms)?;
        let frame_ms = 1000.0 / self.rate_hz;
        if self.stale_after_ms < frame_ms {
            return Err(ConfigError::invalid(
                "mocap.stale_after_ms",
                num(self.stale_after_ms),
                format!(
                    "is shorter than one frame ({frame_ms:?} ms at mocap.rate_hz = {:?}): every pose would be stale",
                    self.rate_hz
                ),
            ));
        }
        if self.frozen_frames == 1 {
            return Err(ConfigError::invalid(
                "mocap.frozen_frames",
                self.frozen_frames,
                "must be 0 (off) or at least 2: a single frame cannot repeat itself",
            ));
        }
        self.validate_sources()
    }

    /// The keys of the real sources.
    fn validate_sources(&self) -> Result<(), ConfigError> {
        let server_ok = crate::address::split_host_port(&self.natnet_server).is_some_and(|(_, port)| port != 0);
        if !server_ok {
            return Err(ConfigError::invalid(
                "mocap.natnet_server",
                format!("{:?}", self.natnet_server),
                "must be HOST:PORT, an IPv4 address or a host name and a port, e.g. \"192.168.1.10:1510\" or \"motive:1510\"",
            ));
        }
        if self.natnet_local.parse::<std::net::Ipv4Addr>().is_err() {
            return Err(ConfigError::invalid(
                "mocap.natnet_local",
                format!("{:?}", self.natnet_local),
                "must be an IPv4 address, e.g. \"0.0.0.0\" or \"192.168.1.20\"",
            ));
        }
        if !self.natnet_multicast_group.parse::<std::net::Ipv4Addr>().is_ok_and(|a| a.is_multicast()) {
            return Err(ConfigError::invalid(
                "mocap.natnet_multicast_group",
                format!("{:?}", self.natnet_multicast_group),
                "must be an IPv4 multicast address (224.0.0.0/4), e.g. \"239.255.42.99\"",
            ));
        }
        if !(1..=65535).contains(&self.natnet_data_port) {
            return Err(ConfigError::invalid(
                "mocap.natnet_data_port",
                self.natnet_data_port,
                "must be a UDP port, 1..=65535",
            ));
        }
        if !NATNET_VERSIONS.contains(&self.natnet_version.as_str()) {
            return Err(ConfigError::invalid(
                "mocap.natnet_version",
                format!("{:?}", self.natnet_version),
                format!("must be one of {NATNET_VERSIONS:?}"),
            ));
        }
        positive("mocap.natnet_retry_ms", self.natnet_retry_ms)?;
        let topic = &self.poses_topic;
        let topic_ok = topic.len() > 1
            && topic.starts_with('/')
            && !topic.ends_with('/')
            && !topic.contains("//")
            && topic.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'/');
        if !topic_ok {
            return Err(ConfigError::invalid(
                "mocap.poses_topic",
                format!("{topic:?}"),
                "must be an absolute ROS 2 topic name of letters, digits, '_' and '/', e.g. \"/poses\"",
            ));
        }
        if self.ros_domain_id > 232 {
            return Err(ConfigError::invalid(
                "mocap.ros_domain_id",
                self.ros_domain_id,
                "must be a ROS 2 domain id, 0..=232",
            ));
        }
        if self.source == MocapSource::Replay && self.replay_file.is_empty() {
            return Err(ConfigError::invalid(
                "mocap.replay_file",
                "\"\"",
                "must name a recorded run.mcap when mocap.source = \"replay\"",
            ));
        }
        positive("mocap.replay_speed", self.replay_speed)
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::rejects;

    #[test]
    fn mocap_keys() {
        for key in ["mocap.rate_hz", "mocap.stale_after_ms"] {
            rejects(&[&format!("{key}=0")], key);
            rejects(&[&format!("{key}=-1")], key);
        }
        for key in ["mocap.noise_m", "mocap.latency_ms"] {
            rejects(&[&format!("{key}=-0.1")], key);
        }
        rejects(&["mocap.dropout=1"], "mocap.dropout");
        rejects(&["mocap.dropout=-0.01"], "mocap.dropout");
        assert!(RunConfig::from_toml_str("[mocap]\ndropout = 0.5\n", "ok").is_ok());
        rejects(&["mocap.stale_after_ms=5"], "mocap.stale_after_ms");
        rejects(&["mocap.frozen_frames=1"], "mocap.frozen_frames");
        assert!(RunConfig::from_toml_str("[mocap]\nfrozen_frames = 0\n", "ok").is_ok());
        for (set, key) in [
            ("mocap.natnet_server=10.0.0.1", "mocap.natnet_server"),
            ("mocap.natnet_server=motive", "mocap.natnet_server"),
            ("mocap.natnet_server=10.0.0.1:0", "mocap.natnet_server"),
            ("mocap.natnet_local=eth0", "mocap.natnet_local"),
            ("mocap.natnet_multicast_group=10.0.0.1", "mocap.natnet_multicast_group"),
            ("mocap.natnet_data_port=0", "mocap.natnet_data_port"),
            ("mocap.natnet_data_port=70000", "mocap.natnet_data_port"),
            ("mocap.natnet_version=2.9", "mocap.natnet_version"),
            ("mocap.natnet_retry_ms=0", "mocap.natnet_retry_ms"),
            ("mocap.poses_topic=poses", "mocap.poses_topic"),
            ("mocap.poses_topic=/po ses", "mocap.poses_topic"),
            ("mocap.ros_domain_id=233", "mocap.ros_domain_id"),
            ("mocap.replay_speed=0", "mocap.replay_speed"),
            ("mocap.source=replay", "mocap.replay_file"),
        ] {
            rejects(&[set], key);
        }
        let ok = RunConfig::from_toml_str(
            "[mocap]\nsource = \"replay\"\nreplay_file = \"runs/x/run.mcap\"\nreplay_speed = 4\nreplay_loop = true\n\
             natnet_server = \"192.168.1.10:1510\"\nnatnet_connection = \"unicast\"\nnatnet_version = \"3.1\"\n",
            "ok",
        );
        assert!(ok.is_ok(), "{ok:?}");
    }

    #[test]
    fn the_natnet_server_may_be_a_host_name() {
        let c = RunConfig::from_toml_str("[mocap]\nsource = \"natnet\"\nnatnet_server = \"localhost:1510\"\n", "ok")
            .expect("localhost");
        let addr: std::net::SocketAddrV4 = c.mocap.natnet_server.parse().expect("resolved to an IPv4 address");
        assert!(addr.ip().is_loopback() && addr.port() == 1510, "{addr}");
        let e = rejects(&["mocap.source=natnet", "mocap.natnet_server=motive.invalid:1510"], "mocap.natnet_server");
        assert!(e.to_string().contains("does not resolve"), "{e}");
        // Only the source that uses it resolves it: a sim run does not need Motive's name.
        let sim = RunConfig::from_toml_str("[mocap]\nnatnet_server = \"motive.invalid:1510\"\n", "ok").expect("sim");
        assert_eq!(sim.mocap.natnet_server, "motive.invalid:1510");
    }
}
