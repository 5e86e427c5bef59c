//! Errors of the mocap service and its sources.

/// A pose source failed or is not available.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SourceError {
    /// A socket could not be opened or joined.
    #[error("{source_name} source: {what}: {error}")]
    Network {
        /// The source's name.
        source_name: &'static str,
        /// What we tried (naming addresses and ports).
        what: String,
        /// The OS error.
        error: String,
    },
    /// The recording to replay cannot be read or holds no mocap states.
    #[error("replay source: cannot replay {}: {why}", file.display())]
    Replay {
        /// The recording (`mocap.replay_file`).
        file: std::path::PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A parameter is out of range (the config's validation should have caught it).
    #[error("{source_name} source: {key} = {value} is invalid: {why}")]
    BadParameter {
        /// The source's name.
        source_name: &'static str,
        /// The config key.
        key: &'static str,
        /// The value, as text.
        value: String,
        /// What is wrong.
        why: &'static str,
    },
}

/// Why the mocap service stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum MocapError {
    /// The service scaffolding failed (config, bus, signal handler).
    #[error(transparent)]
    Service(#[from] brswarm_service::ServiceError),
    /// The bus failed.
    #[error(transparent)]
    Bus(#[from] brswarm_msgs::BusError),
    /// The pose source failed.
    #[error(transparent)]
    Source(#[from] SourceError),
}
