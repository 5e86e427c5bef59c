//! Errors of the service scaffolding.

/// Why a service could not start or keep running its scaffolding.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// The run config is bad.
    #[error(transparent)]
    Config(#[from] brswarm_config::ConfigError),
    /// The bus failed.
    #[error(transparent)]
    Bus(#[from] brswarm_msgs::BusError),
    /// The signal handler could not be installed.
    #[error("installing the SIGINT/SIGTERM/SIGHUP handler: {0}")]
    Signal(std::io::Error),
}
