//! Typed service handles: a service name bound to its one payload type.

use core::marker::PhantomData;

use crate::{
    BridgeSetpoints, Control, Health, IbrRound, IbrStrategy, MocapState, Plan, SafetyReport, SimTruth, TopicId,
    TopicLimits,
};

/// A brswarm service together with the payload type it carries.
///
/// Only the constants of [`topic`](crate::topic) exist, so `bus.publisher(topic::PLAN)` can
/// only ever publish a [`Plan`]: a wrong payload type is a compile error, not a runtime
/// `IncompatibleTypes`.
pub struct Topic<T> {
    id: TopicId,
    _payload: PhantomData<fn() -> T>,
}

impl<T> Topic<T> {
    pub(crate) const fn new(id: TopicId) -> Self {
        Self { id, _payload: PhantomData }
    }

    /// The untyped service.
    pub const fn id(&self) -> TopicId {
        self.id
    }

    /// The iceoryx2 service name, e.g. `"ibr/round"`.
    pub const fn service_name(&self) -> &'static str {
        self.id.service_name()
    }

    /// The limits the service is created with.
    pub const fn limits(&self) -> TopicLimits {
        self.id.limits()
    }
}

impl<T> Clone for Topic<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Topic<T> {}

impl<T> core::fmt::Debug for Topic<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Topic({})", self.id.service_name())
    }
}

impl<T> PartialEq for Topic<T> {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id
    }
}

impl<T> Eq for Topic<T> {}

/// `sim/truth` carries [`SimTruth`].
pub const SIM_TRUTH: Topic<SimTruth> = Topic::new(TopicId::SimTruth);
/// `mocap/state` carries [`MocapState`].
pub const MOCAP_STATE: Topic<MocapState> = Topic::new(TopicId::MocapState);
/// `ibr/round` carries [`IbrRound`].
pub const IBR_ROUND: Topic<IbrRound> = Topic::new(TopicId::IbrRound);
/// `ibr/strategy` carries [`IbrStrategy`].
pub const IBR_STRATEGY: Topic<IbrStrategy> = Topic::new(TopicId::IbrStrategy);
/// `plan` carries [`Plan`].
pub const PLAN: Topic<Plan> = Topic::new(TopicId::Plan);
/// `bridge/setpoints` carries [`BridgeSetpoints`].
pub const BRIDGE_SETPOINTS: Topic<BridgeSetpoints> = Topic::new(TopicId::BridgeSetpoints);
/// `bridge/safety` carries [`SafetyReport`].
pub const BRIDGE_SAFETY: Topic<SafetyReport> = Topic::new(TopicId::BridgeSafety);
/// `health` carries [`Health`].
pub const HEALTH: Topic<Health> = Topic::new(TopicId::Health);
/// `control` carries [`Control`].
pub const CONTROL: Topic<Control> = Topic::new(TopicId::Control);
