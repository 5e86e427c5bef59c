//! `/safety`: every drone's safety state, one JSON message per `bridge/safety` report.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The bridge's safety report in a form Foxglove shows (Raw Messages, State Transitions on
/// `/safety.agents[0].state`, Plot on `.state_code`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Safety {
    /// The report's counter (`bridge/safety` `seq`).
    pub seq: u64,
    /// Transitions since the bridge started, all drones.
    pub transitions: u64,
    /// Per drone, in id order.
    pub agents: Vec<AgentSafety>,
}

/// One drone's safety state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct AgentSafety {
    /// Agent id (0-based).
    pub id: u32,
    /// The drone's name (`cf1`, ...).
    pub name: String,
    /// `flying`, `hold`, `landing`, `landed` or `emergency` (`unknown(N)` for a code this
    /// version does not know).
    pub state: String,
    /// The state as its code (0 flying, 1 hold, 2 landing, 3 landed, 4 emergency), plottable.
    pub state_code: u8,
    /// The reason of the last transition (`none`, `mocap-stale`, `run-end`, ...).
    pub reason: String,
    /// True when the drone changed state in this report.
    pub changed: bool,
    /// True once the drone touched down (landed or cut).
    pub landed: bool,
    /// How many times the bridge's separation filter made the drone brake (episodes).
    #[serde(default)]
    pub separation_brakes: u32,
    /// Its last reported battery voltage, V (Crazyswarm2's `/<name>/status`; 0: no status
    /// yet, or the sim backend, which has none).
    #[serde(default)]
    pub battery_v: f64,
    /// The age of its last status when the report was made, ms (the link; meaningful when
    /// `battery_v > 0`).
    #[serde(default)]
    pub status_age_ms: u32,
    /// The radio link's RSSI from its last status (0: no status).
    #[serde(default)]
    pub rssi: u8,
}

/// The JSON Schema (draft 2020-12) of [`Safety`], the channel's schema data.
pub fn safety_schema() -> String {
    serde_json::to_string(&schemars::schema_for!(Safety)).unwrap_or_else(|_| "{}".into())
}
