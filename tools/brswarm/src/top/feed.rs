//! The watcher's subscriptions on a run's bus, drained into a [`TopState`].

use brswarm_msgs::{
    BridgeSetpoints, Bus, BusError, Health, IbrStrategy, MocapState, NodeInfo, Plan, SafetyReport, Subscriber, topic,
};

use super::TopState;

/// Subscribers on `health`, `plan`, `ibr/strategy`, `mocap/state`, `bridge/setpoints` and
/// `bridge/safety` of a run, on a watcher's node ([`Bus::observe`]: it cleans up after
/// nobody). It publishes nothing: one subscriber slot per topic is all it takes
/// ([`TopicLimits`](brswarm_msgs::TopicLimits)), and a publisher never waits for it (a
/// full buffer drops its oldest sample).
pub struct Feed {
    bus: Bus,
    health: Subscriber<Health>,
    plans: Subscriber<Plan>,
    strategies: Subscriber<IbrStrategy>,
    mocap: Subscriber<MocapState>,
    setpoints: Subscriber<BridgeSetpoints>,
    safety: Subscriber<SafetyReport>,
}

impl Feed {
    /// Joins run `run_id` as watcher `name` and subscribes.
    pub fn open(run_id: &str, name: &str) -> Result<Self, BusError> {
        let bus = Bus::observe(run_id, name)?;
        Ok(Self {
            health: bus.subscriber(topic::HEALTH)?,
            plans: bus.subscriber(topic::PLAN)?,
            strategies: bus.subscriber(topic::IBR_STRATEGY)?,
            mocap: bus.subscriber(topic::MOCAP_STATE)?,
            setpoints: bus.subscriber(topic::BRIDGE_SETPOINTS)?,
            safety: bus.subscriber(topic::BRIDGE_SAFETY)?,
            bus,
        })
    }

    /// Folds every unread message into `state`; returns how many.
    pub fn drain(&self, state: &mut TopState) -> Result<usize, BusError> {
        Ok(self.health.drain_with(|h| state.on_health(h))?
            + self.plans.drain_with(|p| state.on_plan(p))?
            + self.strategies.drain_with(|s| state.on_strategy(s))?
            + self.mocap.drain_with(|m| state.on_mocap(m))?
            + self.setpoints.drain_with(|s| state.on_setpoints(s))?
            + self.safety.drain_with(|r| state.on_safety(r))?)
    }

    /// The run's nodes (processes), this watcher's included (`is_self`).
    pub fn nodes(&self) -> Result<Vec<NodeInfo>, BusError> {
        self.bus.nodes()
    }
}
