//! Whether a node's process is alive.

/// What iceoryx2 knows about the process behind a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NodeLiveness {
    /// The process is running.
    Alive,
    /// The process died without cleaning up (crash, SIGKILL); its resources are stale.
    Dead,
    /// This process may not inspect the node (another user's node).
    Inaccessible,
    /// The node's resources are inconsistent (should not happen).
    Undefined,
}
