//! `[bridge]`: where the committed plans go (simulated drones or Crazyswarm2).

use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::check::{at_least_one, check, non_negative, positive};

/// The bridge backend (`bridge.backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BridgeBackend {
    /// Simulated drones (first-order lag, acceleration limit, noise). The default.
    #[default]
    Sim,
    /// Real Crazyflies through Crazyswarm2 (ROS 2 DDS).
    Crazyswarm2,
}

impl BridgeBackend {
    /// Every backend, in the order the docs list them.
    pub const ALL: [Self; 2] = [Self::Sim, Self::Crazyswarm2];

    /// The config spelling: `sim` or `crazyswarm2`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Sim => "sim",
            Self::Crazyswarm2 => "crazyswarm2",
        }
    }
}

/// How ROS 2 service requests and replies are framed on DDS (`bridge.service_mapping`):
/// it depends on the RMW the Crazyswarm2 server runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ServiceMappingKind {
    /// `rmw_cyclonedds_cpp` (`RMW_IMPLEMENTATION=rmw_cyclonedds_cpp`). The default.
    #[default]
    Cyclone,
    /// Fast DDS (`rmw_fastrtps_cpp`, ROS 2 Jazzy's default RMW): RPC-over-DDS "enhanced".
    Enhanced,
    /// RPC-over-DDS "basic" (RTI Connext).
    Basic,
}

impl ServiceMappingKind {
    /// The config spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Cyclone => "cyclone",
            Self::Enhanced => "enhanced",
            Self::Basic => "basic",
        }
    }
}

/// `[bridge]`: setpoints to the drones. The geofence is the `[workspace]`.
///
/// # Example
/// ```
/// use brswarm_config::{BridgeBackend, BridgeConfig};
/// let b = BridgeConfig::default();
/// assert_eq!(b.backend, BridgeBackend::Sim);
/// assert_eq!(b.setpoint_hz, 50.0);
/// assert_eq!(b.takeoff_height_m, 0.3);
/// assert_eq!(b.sim_lag_s, 0.1);
/// assert_eq!(b.sim_max_accel_mps2, 4.0);
/// assert_eq!(b.sim_noise_m, 0.0005);
/// assert_eq!(b.sim_rate_hz, 250.0);
/// assert_eq!(b.max_speed_mps, 1.5);
/// assert_eq!(b.max_accel_mps2, 3.0);
/// assert_eq!(b.crazyflies_yaml, "");
/// assert_eq!(b.service_mapping, brswarm_config::ServiceMappingKind::Cyclone);
/// assert_eq!(b.dds_interface, "");
/// assert_eq!(b.server_timeout_s, 20.0);
/// assert_eq!(b.service_timeout_s, 0.5);
/// assert_eq!(b.service_attempts, 5);
/// assert!(!b.dry_run);
/// assert!(b.publish_poses);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BridgeConfig {
    /// `bridge.backend`: `"sim"` or `"crazyswarm2"`. Default `"sim"`.
    pub backend: BridgeBackend,
    /// `bridge.setpoint_hz`: full-state setpoints sent per second per drone (Hz), > 0.
    /// Default 50.0.
    pub setpoint_hz: f64,
    /// `bridge.takeoff_height_m`: height of the take-off before the run (m), > 0, inside
    /// the workspace. Default 0.3 (the swap altitude).
    pub takeoff_height_m: f64,
    /// `bridge.sim_lag_s`: time constant of the simulated drones' first-order tracking
    /// lag (s), ≥ 0. Default 0.1.
    pub sim_lag_s: f64,
    /// `bridge.sim_max_accel_mps2`: acceleration limit of the simulated drones (m/s²),
    /// > 0. Default 4.0.
    pub sim_max_accel_mps2: f64,
    /// `bridge.sim_noise_m`: standard deviation of the simulated drones' position
    /// disturbance per step (m), ≥ 0. Default 0.0005 (≈ 3 mm hover jitter at 250 Hz).
    pub sim_noise_m: f64,
    /// `bridge.sim_rate_hz`: integration rate of the simulated drones (Hz), ≥ 200.
    /// Default 250.0.
    pub sim_rate_hz: f64,
    /// `bridge.max_speed_mps`: speed limit of every streamed setpoint (m/s), > 0, ≥
    /// `game.speed_max_mps`: the position setpoint itself moves no faster (and the
    /// velocity sent is that motion's; limited setpoints are flagged in
    /// `bridge/setpoints`). Default 1.5 (room above `game.speed_max_mps` for the
    /// bridge's blend into a new plan).
    pub max_speed_mps: f64,
    /// `bridge.max_accel_mps2`: acceleration limit of every streamed setpoint (m/s²), > 0:
    /// the streamed velocity changes no faster, and the setpoints brake ahead of fence
    /// faces and obstacles. Default 3.0 (below `sim_max_accel_mps2`, so the drones can
    /// follow).
    pub max_accel_mps2: f64,
    /// `bridge.crazyflies_yaml`: Crazyswarm2's `crazyflies.yaml` (path; relative paths from
    /// the working directory). Its *enabled* robots are matched to the agents by name
    /// (`agent.<i>.name`), and their `initial_position`s are where the drones sit before
    /// take-off. Default `""`: no file, the robots are the agents' names sitting under
    /// their starts (crazyswarm2 backend only).
    pub crazyflies_yaml: String,
    /// `bridge.service_mapping`: how ROS 2 services are framed on DDS, by the Crazyswarm2
    /// server's RMW: `"cyclone"` (rmw_cyclonedds_cpp), `"enhanced"` (Fast DDS) or
    /// `"basic"`. Default `"cyclone"`.
    pub service_mapping: ServiceMappingKind,
    /// `bridge.dds_interface`: IPv4 address of the local interface DDS uses (e.g. the lab
    /// network's, or `"127.0.0.1"`). Default `""`: every interface
    /// (`ROS_LOCALHOST_ONLY=1` means loopback). The DDS domain is `ROS_DOMAIN_ID`
    /// (default 0), as for every ROS 2 program.
    pub dds_interface: String,
    /// `bridge.server_timeout_s`: how long the bridge waits for the Crazyswarm2 server
    /// (its `/all/emergency` service, announced last) before it gives up (s), > 0.
    /// Default 20.0.
    pub server_timeout_s: f64,
    /// `bridge.service_timeout_s`: how long one service request waits for its reply
    /// before it is sent again (s), > 0. Default 0.5.
    pub service_timeout_s: f64,
    /// `bridge.service_attempts`: requests per service call before the call fails, ≥ 1
    /// (the first call after discovery is often lost). Default 5.
    pub service_attempts: u64,
    /// `bridge.dry_run`: the closed loop flies local simulated drones while the
    /// crazyswarm2 backend mirrors the whole flight sequence on the wire, high-level
    /// commands addressed to the unused group 8 (README, "Dry run"). Set by
    /// `brswarm launch --dry-run`. Default false.
    pub dry_run: bool,
    /// `bridge.publish_poses`: with `bridge.backend = "crazyswarm2"` and
    /// `mocap.source = "natnet"` (brswarm reads Motive itself), the bridge publishes every
    /// mocap frame's tracked poses on `/poses` (`motion_capture_tracking_interfaces/
    /// NamedPoseArray`, as `motion_capture_tracking` does), so that the Crazyswarm2
    /// server feeds them to the drones' estimators and one mocap client serves both.
    /// Never in a dry run (its mocap is simulated) or with `mocap.source = "poses"` (the
    /// poses come from `/poses` already). `false`: another program publishes `/poses`.
    /// Default true.
    pub publish_poses: bool,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        Self {
            backend: BridgeBackend::Sim,
            setpoint_hz: 50.0,
            takeoff_height_m: 0.3,
            sim_lag_s: 0.1,
            sim_max_accel_mps2: 4.0,
            sim_noise_m: 0.0005,
            sim_rate_hz: 250.0,
            max_speed_mps: 1.5,
            max_accel_mps2: 3.0,
            crazyflies_yaml: String::new(),
            service_mapping: ServiceMappingKind::Cyclone,
            dds_interface: String::new(),
            server_timeout_s: 20.0,
            service_timeout_s: 0.5,
            service_attempts: 5,
            dry_run: false,
            publish_poses: true,
        }
    }
}

impl BridgeConfig {
    /// Checks the section's keys, naming the key, its value and why. The take-off height
    /// against the workspace and `game.speed_max_mps` against `max_speed_mps` are checked
    /// with the whole config.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("bridge.setpoint_hz", self.setpoint_hz)?;
        positive("bridge.takeoff_height_m", self.takeoff_height_m)?;
        non_negative("bridge.sim_lag_s", self.sim_lag_s)?;
        positive("bridge.sim_max_accel_mps2", self.sim_max_accel_mps2)?;
        non_negative("bridge.sim_noise_m", self.sim_noise_m)?;
        positive("bridge.sim_rate_hz", self.sim_rate_hz)?;
        check(
            "bridge.sim_rate_hz",
            self.sim_rate_hz,
            self.sim_rate_hz >= 200.0,
            "is too slow: the simulated drones integrate at >= 200 Hz",
        )?;
        positive("bridge.max_speed_mps", self.max_speed_mps)?;
        positive("bridge.max_accel_mps2", self.max_accel_mps2)?;
        if self.backend == BridgeBackend::Crazyswarm2 {
            check(
                "bridge.setpoint_hz",
                self.setpoint_hz,
                (30.0..=100.0).contains(&self.setpoint_hz),
                "must be in [30, 100] Hz for the crazyswarm2 backend (Crazyswarm2 streams cmd_full_state at 30-100 Hz; the firmware levels out after 0.5 s without setpoints)",
            )?;
        }
        if !self.dds_interface.is_empty() && self.dds_interface.trim().parse::<std::net::Ipv4Addr>().is_err() {
            return Err(ConfigError::invalid(
                "bridge.dds_interface",
                format!("{:?}", self.dds_interface),
                "is not an IPv4 address (e.g. \"127.0.0.1\" or the lab network's address); \"\" = every interface",
            ));
        }
        positive("bridge.server_timeout_s", self.server_timeout_s)?;
        positive("bridge.service_timeout_s", self.service_timeout_s)?;
        at_least_one("bridge.service_attempts", self.service_attempts as usize, "requests")
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::rejects;

    #[test]
    fn bridge_keys() {
        for key in [
            "bridge.setpoint_hz",
            "bridge.sim_rate_hz",
            "bridge.sim_max_accel_mps2",
            "bridge.takeoff_height_m",
            "bridge.max_speed_mps",
            "bridge.max_accel_mps2",
        ] {
            rejects(&[&format!("{key}=0")], key);
            rejects(&[&format!("{key}=-1")], key);
        }
        for key in ["bridge.sim_lag_s", "bridge.sim_noise_m"] {
            rejects(&[&format!("{key}=-0.1")], key);
        }
        rejects(&["bridge.sim_rate_hz=150"], "bridge.sim_rate_hz");
        rejects(&["bridge.backend=\"crazyswarm2\"", "bridge.setpoint_hz=20"], "bridge.setpoint_hz");
        rejects(&["bridge.backend=\"crazyswarm2\"", "bridge.setpoint_hz=150"], "bridge.setpoint_hz");
        assert!(RunConfig::from_toml_str("[bridge]\nbackend = \"crazyswarm2\"\nsetpoint_hz = 100\n", "ok").is_ok());
        rejects(&["bridge.dds_interface=\"lo\""], "bridge.dds_interface");
        assert!(RunConfig::from_toml_str("[bridge]\ndds_interface = \"127.0.0.1\"\n", "ok").is_ok());
        rejects(&["bridge.service_mapping=\"fast\""], "bridge.service_mapping");
        rejects(&["bridge.server_timeout_s=0"], "bridge.server_timeout_s");
        rejects(&["bridge.service_timeout_s=-1"], "bridge.service_timeout_s");
        rejects(&["bridge.service_attempts=0"], "bridge.service_attempts");
    }
}
