//! `[launch]`: how `brswarm launch` places, supervises and restarts processes.

use std::net::SocketAddr;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::ConfigError;

/// What the launcher does when a planner process crashes (`launch.restart`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RestartPolicy {
    /// Never restart: the planner's agent fails, its drone holds, then lands. The default.
    #[default]
    Never,
    /// Restart a crashed or hung planner with back-off (`launch.restart_backoff_s`,
    /// doubling) up to `launch.restart_limit` times per run; its drone holds meanwhile
    /// and resumes when the planner rejoins (at the next cycle).
    Planners,
}

impl RestartPolicy {
    /// Every policy, in the order the docs list them.
    pub const ALL: [Self; 2] = [Self::Never, Self::Planners];

    /// The config spelling: `never` or `planners`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Never => "never",
            Self::Planners => "planners",
        }
    }
}

/// `[launch]`: planner core pinning, the run directory, the watchdog and restarts.
///
/// # Example
/// ```
/// use brswarm_config::{LaunchConfig, RestartPolicy};
/// let l = LaunchConfig::default();
/// assert!(l.cores.is_empty()); // empty: all online cores
/// assert_eq!(l.run_dir, std::path::PathBuf::from("runs"));
/// assert_eq!(l.watchdog_s, 2.0);
/// assert_eq!(l.restart, RestartPolicy::Never);
/// assert_eq!((l.restart_limit, l.restart_backoff_s), (3, 0.5));
/// assert_eq!(l.live, "127.0.0.1:8765");
/// assert_eq!(l.live_addr(), Some("127.0.0.1:8765".parse().unwrap()));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LaunchConfig {
    /// `launch.cores`: CPU core ids the planners are pinned to (round robin), without
    /// duplicates. Default `[]` = all online cores.
    pub cores: Vec<usize>,
    /// `launch.run_dir`: directory that receives `<run-id>/run.mcap`, not empty.
    /// Default `"runs"`.
    pub run_dir: PathBuf,
    /// `launch.watchdog_s`: a process alive but without a heartbeat for this long is
    /// hung and treated like a dead one (s), ≥ 1 (heartbeats come at 5 Hz). Default 2.0.
    pub watchdog_s: f64,
    /// `launch.restart`: `never` | `planners` ([`RestartPolicy`]). Default `never`.
    pub restart: RestartPolicy,
    /// `launch.restart_limit`: restarts per run with `restart = "planners"`, all planners
    /// together. Default 3.
    pub restart_limit: usize,
    /// `launch.restart_backoff_s`: wait before the first restart of a planner (s), ≥ 0;
    /// doubles with each further restart of the same planner. Default 0.5.
    pub restart_backoff_s: f64,
    /// `launch.live`: where the recorder serves the run's Foxglove view live over the
    /// Foxglove WebSocket protocol, `"HOST:PORT"` (an IP address or a host name, resolved
    /// when the config is loaded, e.g. `localhost:8765`; `0.0.0.0:8765` serves the network,
    /// port 0 any free port), or `"off"`. Default `"127.0.0.1:8765"`, the Foxglove app's
    /// default address (`docs/recording.md`, "Live view").
    pub live: String,
}

impl Default for LaunchConfig {
    fn default() -> Self {
        Self {
            cores: Vec::new(),
            run_dir: PathBuf::from("runs"),
            watchdog_s: 2.0,
            restart: RestartPolicy::Never,
            restart_limit: 3,
            restart_backoff_s: 0.5,
            live: DEFAULT_LIVE.to_string(),
        }
    }
}

/// The default of `launch.live`.
pub const DEFAULT_LIVE: &str = "127.0.0.1:8765";

/// The spelling of `launch.live` that turns the live view off.
pub const LIVE_OFF: &str = "off";

impl LaunchConfig {
    /// The live view's address, `None` when `launch.live = "off"` (or when it does not
    /// resolve, which loading the config rejects). A loaded config holds the address its
    /// host name resolved to.
    pub fn live_addr(&self) -> Option<SocketAddr> {
        match self.live.trim() {
            LIVE_OFF => None,
            live => crate::address::resolve("launch.live", live, false).ok(),
        }
    }

    /// Checks every key of the section, naming the key, its value and why.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.live.trim() != LIVE_OFF && crate::address::split_host_port(&self.live).is_none() {
            return Err(ConfigError::invalid(
                "launch.live",
                format!("{:?}", self.live),
                "must be \"off\" or HOST:PORT, an IP address or a host name and a port, e.g. \"127.0.0.1:8765\", \
                 \"localhost:8765\" or \"0.0.0.0:8765\"",
            ));
        }
        for (k, core) in self.cores.iter().enumerate() {
            if self.cores[..k].contains(core) {
                return Err(ConfigError::invalid(
                    "launch.cores",
                    format!("{:?}", self.cores),
                    format!("core {core} is listed twice"),
                ));
            }
        }
        if self.run_dir.as_os_str().is_empty() {
            return Err(ConfigError::invalid("launch.run_dir", "\"\"", "must not be empty"));
        }
        if !(self.watchdog_s.is_finite() && self.watchdog_s >= 1.0) {
            return Err(ConfigError::invalid(
                "launch.watchdog_s",
                format!("{:?}", self.watchdog_s),
                "must be finite and >= 1 s (heartbeats come every 0.2 s; a loaded machine delays them)",
            ));
        }
        if !(self.restart_backoff_s.is_finite() && self.restart_backoff_s >= 0.0) {
            return Err(ConfigError::invalid(
                "launch.restart_backoff_s",
                format!("{:?}", self.restart_backoff_s),
                "must be finite and >= 0 (s)",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::rejects;

    #[test]
    fn cores_once_and_a_run_dir() {
        let e = rejects(&["launch.cores=[0, 1, 0]"], "launch.cores");
        assert!(e.to_string().contains("core 0 is listed twice"), "{e}");
        rejects(&["launch.run_dir="], "launch.run_dir");
        assert!(RunConfig::from_toml_str("[launch]\ncores = [0, 1]\n", "ok").is_ok());
    }

    #[test]
    fn live_is_off_or_an_address() {
        let e = rejects(&["launch.live=localhost"], "launch.live");
        assert!(e.to_string().contains("\"off\" or HOST:PORT"), "{e}");
        rejects(&["launch.live=127.0.0.1"], "launch.live");
        let off = RunConfig::from_toml_str("[launch]\nlive = \"off\"\n", "ok").expect("off");
        assert_eq!(off.launch.live_addr(), None);
        let lan = RunConfig::from_toml_str("[launch]\nlive = \"0.0.0.0:9000\"\n", "ok").expect("lan");
        assert_eq!(lan.launch.live_addr(), Some("0.0.0.0:9000".parse().expect("addr")));
    }

    #[test]
    fn live_takes_a_host_name() {
        let c = RunConfig::from_toml_str("[launch]\nlive = \"localhost:8765\"\n", "ok").expect("localhost");
        let addr = c.launch.live_addr().expect("an address");
        assert!(addr.ip().is_loopback() && addr.port() == 8765, "{addr}");
        assert_eq!(c.launch.live, addr.to_string(), "the loaded config holds the address");
        let e = rejects(&["launch.live=foxglove.invalid:8765"], "launch.live");
        assert!(e.to_string().contains("does not resolve"), "{e}");
    }
}
