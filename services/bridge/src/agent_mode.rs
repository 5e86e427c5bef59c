//! What the bridge is doing with one agent's drone.

/// Why a drone holds its position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HoldReason {
    /// No plan for longer than the stale time (3 cycle periods).
    StalePlan,
    /// The agent's planner failed ([`AgentStatus::Failed`](brswarm_msgs::AgentStatus)): hold,
    /// then land.
    Failed,
}

/// The bridge's mode for one agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AgentMode {
    /// No plan yet: nothing is streamed; the drone hovers where the backend put it (the
    /// sim: its start position).
    Waiting,
    /// Streaming the agent's reference.
    Tracking,
    /// Hovering at a fixed point through [`Backend::hold`](crate::Backend::hold), nothing
    /// streamed.
    Holding {
        /// When the hold began, s (bridge clock).
        since_s: f64,
        /// Why.
        reason: HoldReason,
    },
    /// Landing (commanded; the backend descends).
    Landing,
    /// Down, and staying down.
    Landed,
}

impl AgentMode {
    /// Lower-case name, as in the health message.
    pub const fn as_str(&self) -> &'static str {
        match self {
            Self::Waiting => "waiting",
            Self::Tracking => "tracking",
            Self::Holding { .. } => "holding",
            Self::Landing => "landing",
            Self::Landed => "landed",
        }
    }

    /// True for `Landing` and `Landed` (a landing is never undone by a plan).
    pub const fn is_down_or_going_down(&self) -> bool {
        matches!(self, Self::Landing | Self::Landed)
    }
}

/// The bridge as a whole, for the `health` message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BridgeState {
    /// At least one drone is in the air and not landing.
    Flying,
    /// Every airborne drone is landing.
    Landing,
    /// Every drone is on the floor.
    Landed,
}

impl BridgeState {
    /// `"flying"`, `"landing"` or `"landed"`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Flying => "flying",
            Self::Landing => "landing",
            Self::Landed => "landed",
        }
    }
}
