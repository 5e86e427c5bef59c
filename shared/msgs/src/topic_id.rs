//! The services of the stack as a value (for tools that handle every service alike).

use crate::{TopicLimits, services};

/// One brswarm service, without its payload type (see [`Topic`](crate::Topic) for the typed
/// handle). The recorder iterates [`TopicId::ALL`] to subscribe to everything.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TopicId {
    /// `sim/truth`
    SimTruth,
    /// `mocap/state`
    MocapState,
    /// `ibr/round`
    IbrRound,
    /// `ibr/strategy`
    IbrStrategy,
    /// `plan`
    Plan,
    /// `bridge/setpoints`
    BridgeSetpoints,
    /// `bridge/safety`
    BridgeSafety,
    /// `health`
    Health,
    /// `control`
    Control,
}

impl TopicId {
    /// Every service, in a fixed order.
    pub const ALL: [TopicId; 9] = [
        TopicId::SimTruth,
        TopicId::MocapState,
        TopicId::IbrRound,
        TopicId::IbrStrategy,
        TopicId::Plan,
        TopicId::BridgeSetpoints,
        TopicId::BridgeSafety,
        TopicId::Health,
        TopicId::Control,
    ];

    /// The iceoryx2 service name (the contract, [`services`]).
    ///
    /// ```
    /// assert_eq!(brswarm_msgs::TopicId::IbrStrategy.service_name(), "ibr/strategy");
    /// ```
    pub const fn service_name(self) -> &'static str {
        match self {
            TopicId::SimTruth => services::SIM_TRUTH,
            TopicId::MocapState => services::MOCAP_STATE,
            TopicId::IbrRound => services::IBR_ROUND,
            TopicId::IbrStrategy => services::IBR_STRATEGY,
            TopicId::Plan => services::PLAN,
            TopicId::BridgeSetpoints => services::BRIDGE_SETPOINTS,
            TopicId::BridgeSafety => services::BRIDGE_SAFETY,
            TopicId::Health => services::HEALTH,
            TopicId::Control => services::CONTROL,
        }
    }

    /// The limits the service is created with (the same in every process).
    pub const fn limits(self) -> TopicLimits {
        match self {
            TopicId::Control => TopicLimits::EVERY_PROCESS_LATCHED,
            TopicId::Health => TopicLimits::EVERY_PROCESS,
            _ => TopicLimits::STANDARD,
        }
    }
}

impl core::fmt::Display for TopicId {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.service_name())
    }
}
