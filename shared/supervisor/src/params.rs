//! The supervisor's limits.

use brswarm_config::{LaunchConfig, RestartPolicy};

/// The supervisor's rules in numbers (`docs/safety.md`, "The launcher").
///
/// # Example
/// ```
/// use brswarm_supervisor::SupervisorParams;
/// let p = SupervisorParams::from_launch(&brswarm_config::LaunchConfig::default());
/// assert_eq!(p.watchdog_s, 2.0);
/// assert_eq!((p.restart_limit, p.restart_backoff_s, p.restart_reset_s), (3, 0.5, 30.0));
/// assert_eq!((p.land_wait_s, p.stop_wait_s, p.kill_wait_s), (35.0, 10.0, 3.0));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisorParams {
    /// A process alive but without a heartbeat for this long is hung (s), watched from
    /// its second heartbeat. `launch.watchdog_s`, default 2.
    pub watchdog_s: f64,
    /// Whether crashed or hung planners are restarted. `launch.restart`, default `never`.
    pub restart: RestartPolicy,
    /// Restarts per run, all planners together. `launch.restart_limit`, default 3.
    pub restart_limit: usize,
    /// Wait before a planner's first restart (s), doubling per quick restart.
    /// `launch.restart_backoff_s`, default 0.5.
    pub restart_backoff_s: f64,
    /// A planner that ran this long before it failed restarts after the base back-off
    /// again (s). Default 30.
    pub restart_reset_s: f64,
    /// How long after `land` the launcher waits for every drone down before it escalates
    /// (s): the bridge's landing limit (30 s, `brswarm_bridge::LAND_TIMEOUT_S`) + 5 s for a
    /// lander to take over. Default 35.
    pub land_wait_s: f64,
    /// How long after `stop` before SIGTERM (s). Default 10.
    pub stop_wait_s: f64,
    /// How long after SIGTERM before SIGKILL (s). Default 3.
    pub kill_wait_s: f64,
}

impl SupervisorParams {
    /// The rules of `[launch]`, with the defaults above for the rest.
    pub fn from_launch(launch: &LaunchConfig) -> Self {
        Self {
            watchdog_s: launch.watchdog_s,
            restart: launch.restart,
            restart_limit: launch.restart_limit,
            restart_backoff_s: launch.restart_backoff_s,
            restart_reset_s: 30.0,
            land_wait_s: 35.0,
            stop_wait_s: 10.0,
            kill_wait_s: 3.0,
        }
    }
}
