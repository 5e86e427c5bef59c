//! iceoryx2 service names: the **contract** of `docs/architecture.md`, "Processes and topics".
//!
//! Each name is used twice: for the publish-subscribe service that carries the payload and
//! for the paired event service (same name, messaging pattern *event*) that wakes the
//! subscribers up. iceoryx2 keys services by name *and* pattern, so they never clash.

/// True states of the simulated drones ([`SimTruth`](crate::SimTruth)), from the sim bridge.
pub const SIM_TRUTH: &str = "sim/truth";
/// Tracked poses ([`MocapState`](crate::MocapState)), from the mocap service.
pub const MOCAP_STATE: &str = "mocap/state";
/// One IBR round ([`IbrRound`](crate::IbrRound)), from the coordinator to the planners.
pub const IBR_ROUND: &str = "ibr/round";
/// One best response ([`IbrStrategy`](crate::IbrStrategy)), from planner i.
pub const IBR_STRATEGY: &str = "ibr/strategy";
/// The committed plan of a cycle ([`Plan`](crate::Plan)), from the coordinator.
pub const PLAN: &str = "plan";
/// What the bridge sent to each drone ([`BridgeSetpoints`](crate::BridgeSetpoints)).
pub const BRIDGE_SETPOINTS: &str = "bridge/setpoints";
/// Every drone's safety state and its transitions ([`SafetyReport`](crate::SafetyReport)),
/// from the bridge.
pub const BRIDGE_SAFETY: &str = "bridge/safety";
/// Heartbeats and error counters ([`Health`](crate::Health)), from every process.
pub const HEALTH: &str = "health";
/// Run-level commands ([`Control`](crate::Control)), from the launcher.
pub const CONTROL: &str = "control";

/// Every service name, in [`TopicId::ALL`](crate::TopicId::ALL) order.
pub const ALL: [&str; 9] =
    [SIM_TRUTH, MOCAP_STATE, IBR_ROUND, IBR_STRATEGY, PLAN, BRIDGE_SETPOINTS, BRIDGE_SAFETY, HEALTH, CONTROL];
