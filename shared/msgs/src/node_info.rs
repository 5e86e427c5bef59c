//! A node (one process) of a run, as listed by [`Bus::nodes`](crate::Bus::nodes).

use crate::NodeLiveness;

/// One iceoryx2 node of the run: its process name, pid and liveness.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct NodeInfo {
    /// The process name given to [`Bus::open`](crate::Bus::open) (empty if unreadable).
    pub name: String,
    /// OS process id, if readable.
    pub pid: Option<u32>,
    /// Alive, dead, or unknown.
    pub liveness: NodeLiveness,
    /// Whether this is the node of the bus that listed it.
    pub is_self: bool,
}
