//! [`LiveError`]: why the live server could not start.

use std::net::SocketAddr;

/// Why a [`LiveServer`](crate::LiveServer) could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The address is taken or not ours (another run's live view, a Foxglove bridge, ...).
    #[error("cannot serve the live view on {addr}: {source}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The server's runtime thread could not be created.
    #[error("cannot start the live view's runtime: {0}")]
    Runtime(std::io::Error),
    /// The foxglove SDK's server did not start.
    #[error("the foxglove WebSocket server did not start: {0}")]
    Sdk(String),
    /// A channel was refused by the SDK.
    #[error("live channel {topic:?}: {reason}")]
    Channel {
        /// Its topic.
        topic: String,
        /// The SDK's reason.
        reason: String,
    },
}
