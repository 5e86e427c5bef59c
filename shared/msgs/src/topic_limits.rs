//! Explicit iceoryx2 limits of a service (never the small iceoryx2 defaults).

use crate::MAX_AGENTS;

/// iceoryx2 limits a service is created (or opened) with.
///
/// iceoryx2's defaults (2 publishers, 8 subscribers, a buffer of 2) drop samples and refuse
/// planners; every brswarm service is sized for [`MAX_AGENTS`] instead. When a service
/// already exists, these are the *minimum* it must offer, so every process must use the
/// same table ([`TopicId::limits`](crate::TopicId::limits)).
///
/// ```
/// use brswarm_msgs::{TopicLimits, MAX_AGENTS};
/// let l = TopicLimits::STANDARD;
/// assert_eq!(l.max_publishers, MAX_AGENTS + 2);
/// assert_eq!(l.max_subscribers, MAX_AGENTS + 4);
/// assert_eq!(l.subscriber_max_buffer_size, 64);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicLimits {
    /// Publishers (and notifiers of the paired event service): every planner publishes
    /// `ibr/strategy`, plus 2 spare (tools, a restarted process). Default `MAX_AGENTS + 2`.
    pub max_publishers: usize,
    /// Subscribers (and listeners): every planner, the coordinator, the recorder, the bridge
    /// and a tool. Default `MAX_AGENTS + 4`.
    pub max_subscribers: usize,
    /// Nodes (processes, one node each) that may open the service. Default `MAX_AGENTS + 8`.
    pub max_nodes: usize,
    /// Samples a subscriber buffers before the oldest is overwritten (safe overflow).
    /// Default 64: at 10 Hz × 10 iterations × 16 agents a slow reader has ≥ 40 ms of slack.
    pub subscriber_max_buffer_size: usize,
    /// Samples a late subscriber receives on connection. Default 0 (only `control` keeps
    /// its last command so a late process learns the run state).
    pub history_size: usize,
    /// Samples a subscriber may hold at once. Default 2 (the bus copies samples out).
    pub subscriber_max_borrowed_samples: usize,
    /// Samples a publisher may loan at once. Default 2 (the bus loans one per publish).
    pub publisher_max_loaned_samples: usize,
}

impl TopicLimits {
    /// The limits of every brswarm service except `control`.
    pub const STANDARD: Self = Self {
        max_publishers: MAX_AGENTS + 2,
        max_subscribers: MAX_AGENTS + 4,
        max_nodes: MAX_AGENTS + 8,
        subscriber_max_buffer_size: 64,
        history_size: 0,
        subscriber_max_borrowed_samples: 2,
        publisher_max_loaned_samples: 2,
    };

    /// [`STANDARD`](Self::STANDARD) with a history of one sample (late joiners get the last
    /// message).
    pub const LATCHED: Self = Self { history_size: 1, ..Self::STANDARD };
}
