//! Explicit iceoryx2 limits of a service (never the small iceoryx2 defaults).

use crate::MAX_AGENTS;

/// iceoryx2 limits a service is created (or opened) with.
///
/// iceoryx2's defaults (2 publishers, 8 subscribers, a buffer of 2) drop samples and refuse
/// planners; every brswarm service is sized for [`MAX_AGENTS`] instead. When a service
/// already exists, these are the *minimum* it must offer, so every process must use the
/// same table ([`TopicId::limits`](crate::TopicId::limits)).
///
/// Who opens what, at [`MAX_AGENTS`] planners (the worst case each table is sized for):
///
/// | service | publishers | subscribers | nodes |
/// |---|---|---|---|
/// | `health` | every process: N planners, coordinator, mocap, bridge, recorder, a lander = N + 5 | coordinator, recorder, launcher, chaos/soak, `top`, `launch --monitor` = 6 | N + 10 (those, the launcher, the tools) |
/// | `control` | launcher (+ a tool) | every process = N + 5 | as `health` |
/// | `ibr/strategy` | N planners (+ a restarted one until its dead node is cleaned) | coordinator, recorder, `top`, monitor | N + 4 |
/// | `ibr/round` | coordinator | N planners, recorder | N + 2 |
/// | the others | 1–2 (the bridge and a lander) | ≤ 9 (the launcher, chaos, the bridge, mocap, coordinator, recorder, `top`, monitor, a lander) | ≤ 10 |
///
/// `health` and `control` are opened by every process and carry small payloads, so
/// they get [`EVERY_PROCESS`](Self::EVERY_PROCESS) (more of everything); the big payloads
/// (`plan`, `ibr/round`: ≈ 50 kB) keep [`STANDARD`](Self::STANDARD), since every
/// subscriber slot costs each publisher `subscriber_max_buffer_size` samples of shared
/// memory. A watcher (`brswarm top`) only ever adds subscribers, each within these
/// limits; publishers never wait for a subscriber (safe overflow: a full buffer drops
/// its oldest sample).
///
/// ```
/// use brswarm_msgs::{TopicLimits, MAX_AGENTS};
/// let l = TopicLimits::STANDARD;
/// assert_eq!(l.max_publishers, MAX_AGENTS + 2);
/// assert_eq!(l.max_subscribers, MAX_AGENTS + 4);
/// assert_eq!(l.subscriber_max_buffer_size, 64);
/// let e = TopicLimits::EVERY_PROCESS;
/// assert_eq!((e.max_publishers, e.max_subscribers, e.max_nodes), (MAX_AGENTS + 8, MAX_AGENTS + 8, MAX_AGENTS + 12));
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

    /// The limits of `health`, which every process publishes: `MAX_AGENTS + 8` publishers
    /// and subscribers, `MAX_AGENTS + 12` nodes (see the table above).
    pub const EVERY_PROCESS: Self = Self {
        max_publishers: MAX_AGENTS + 8,
        max_subscribers: MAX_AGENTS + 8,
        max_nodes: MAX_AGENTS + 12,
        ..Self::STANDARD
    };

    /// The limits of `control`, which every process subscribes to:
    /// [`EVERY_PROCESS`](Self::EVERY_PROCESS) with the history of [`LATCHED`](Self::LATCHED).
    pub const EVERY_PROCESS_LATCHED: Self = Self { history_size: 1, ..Self::EVERY_PROCESS };
}
