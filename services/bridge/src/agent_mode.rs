//! What the bridge is doing with one agent's drone.

use brswarm_msgs::{SafetyReason, SafetyState};

/// Why a drone holds its position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HoldReason {
    /// No plan for longer than the stale time (3 cycle periods).
    StalePlan,
    /// The agent's planner failed ([`AgentStatus::Failed`](brswarm_msgs::AgentStatus)): hold,
    /// then land after `safety.planner_land_s` unless it is back.
    Failed,
    /// This drone's mocap pose is not fresh (`safety.mocap_hold_s`).
    MocapStale,
    /// No `mocap/state` at all for `safety.mocap_hold_s`.
    MocapSilent,
    /// The coordinator planned from an invalid state of this drone (`state_valid = false`).
    StateInvalid,
    /// This drone's pose is not fresh because its stream froze (bit-identical poses).
    MocapFrozen,
    /// This drone's pose is not fresh because its re-acquired pose was out of reach.
    PoseJump,
    /// This drone's pose was outside the geofence (latched: it lands).
    OutsideFence,
    /// This drone's pose stayed off its reference (latched: it lands).
    TrackingError,
    /// Its plans started too far from its reference and were refused.
    PlanFar,
}

impl HoldReason {
    /// The reason as the safety report records it.
    pub const fn safety_reason(self) -> SafetyReason {
        match self {
            Self::StalePlan => SafetyReason::PlanStale,
            Self::Failed => SafetyReason::PlannerFailed,
            Self::MocapStale => SafetyReason::MocapStale,
            Self::MocapSilent => SafetyReason::MocapSilent,
            Self::StateInvalid => SafetyReason::StateInvalid,
            Self::MocapFrozen => SafetyReason::MocapFrozen,
            Self::PoseJump => SafetyReason::PoseJump,
            Self::OutsideFence => SafetyReason::PoseOutsideFence,
            Self::TrackingError => SafetyReason::TrackingError,
            Self::PlanFar => SafetyReason::PlanFar,
        }
    }

    /// The hold reason of a mocap-side cause: a not-fresh pose (`mocap-stale`,
    /// `mocap-frozen`, `pose-jump`) or a latched pose fault (`pose-outside-fence`,
    /// `tracking-error`); `None` for any other reason.
    pub const fn of_pose(reason: SafetyReason) -> Option<Self> {
        match reason {
            SafetyReason::MocapStale => Some(Self::MocapStale),
            SafetyReason::MocapFrozen => Some(Self::MocapFrozen),
            SafetyReason::PoseJump => Some(Self::PoseJump),
            SafetyReason::PoseOutsideFence => Some(Self::OutsideFence),
            SafetyReason::TrackingError => Some(Self::TrackingError),
            _ => None,
        }
    }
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
    /// Motors cut by an emergency stop; staying down.
    Emergency,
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
            Self::Emergency => "emergency",
        }
    }

    /// True for `Landing`, `Landed` and `Emergency` (never undone by a plan).
    pub const fn is_down_or_going_down(&self) -> bool {
        matches!(self, Self::Landing | Self::Landed | Self::Emergency)
    }

    /// The state of the safety state machine this mode is in (`Waiting` and `Tracking`
    /// are `Flying`).
    pub const fn safety_state(&self) -> SafetyState {
        match self {
            Self::Waiting | Self::Tracking => SafetyState::Flying,
            Self::Holding { .. } => SafetyState::Hold,
            Self::Landing => SafetyState::Landing,
            Self::Landed => SafetyState::Landed,
            Self::Emergency => SafetyState::Emergency,
        }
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
