//! Why the coordinator failed.

/// Why the coordinator could not start or run.
#[derive(Debug, thiserror::Error)]
pub enum CoordinatorError {
    /// The shared service scaffolding (signal handler, config, bus, heartbeat) failed.
    #[error(transparent)]
    Service(#[from] brswarm_service::ServiceError),
    /// The bus failed.
    #[error("bus: {0}")]
    Bus(#[from] brswarm_msgs::BusError),
    /// The run config does not describe a valid game.
    #[error("config: {0}")]
    Config(#[from] brswarm_config::ConfigError),
    /// Sleeping in the WaitSet failed.
    #[error("waiting in the WaitSet failed: {0}")]
    Wait(iceoryx2::waitset::WaitSetRunError),
    /// Not everyone was up within the start-up timeout.
    #[error("start-up timed out after {waited_s:.1} s; still missing: {}", missing.join("; "))]
    StartupTimeout {
        /// Seconds waited.
        waited_s: f64,
        /// What was missing, e.g. `heartbeat of planner-2, recorder`.
        missing: Vec<String>,
    },
}
