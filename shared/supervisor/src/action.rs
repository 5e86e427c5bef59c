//! What the supervisor asks the launcher to do.

use brswarm_msgs::SafetyReason;

/// One thing to do, in the order given.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// SIGKILL this process: it is hung (no heartbeat for `launch.watchdog_s`) and dead
    /// from now on. Never a bridge while its drones fly without a lander standing by.
    Kill(String),
    /// Start this planner again (same arguments; its log is appended to).
    Restart(String),
    /// Start a lander that lands every drone from its last known position
    /// (`brswarm-bridge --land-from`): the bridge is lost and no standby lander is left.
    StartLander,
    /// Publish `land` on `control` with this reason.
    Land(SafetyReason),
    /// Emergency stop, motors off: publish `emergency` on `control` and call the
    /// Crazyswarm2 emergency directly (answered with [`Event::EmergencyResult`](crate::Event)).
    Emergency,
    /// Publish `stop` on `control`: every process finishes.
    Stop,
    /// SIGTERM these processes (they did not stop within the stop wait).
    Terminate(Vec<String>),
    /// SIGKILL these processes (they did not end after SIGTERM either).
    KillRemaining(Vec<String>),
    /// A fault of `process` (its log tail goes with it): the run fails naming it.
    Fault {
        /// The process (or `launcher`, `emergency`).
        process: String,
        /// What happened, e.g. `died (killed by signal 9)`.
        what: String,
    },
    /// A line for the operator's console.
    Say(String),
    /// The supervision is over: every process ended. Collect the summary.
    Finish,
}
