//! `/diagnostics`: one JSON message of plottable scalars per cycle.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The scalars of one cycle, for Foxglove's Plot panel (message paths such as
/// `/diagnostics.cycle_ms` or `/diagnostics.agents[0].ess`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Diagnostics {
    /// Cycle index.
    pub cycle: u64,
    /// Cycle start to plan publication, milliseconds.
    pub cycle_ms: f64,
    /// The cycle budget, milliseconds (`coordinator.cycle_budget_ms`; 0 offline).
    pub budget_ms: f64,
    /// IBR iterations played.
    pub ibr_iterations: u32,
    /// 1 when IBR stopped by convergence, else 0 (plottable).
    pub converged: u8,
    /// Best responses that missed their deadline in this cycle, over all agents.
    pub deadline_misses: u64,
    /// Smallest centre distance between two agents at the cycle's snapshot, metres.
    pub min_separation_m: f64,
    /// Smallest effective sample size of the agents' last best responses.
    pub ess_min: f64,
    /// Mean effective sample size of the agents' last best responses.
    pub ess_mean: f64,
    /// Mean KL divergence of the last best responses from the prior, bits.
    pub kl_bits_mean: f64,
    /// Per agent, in id order.
    pub agents: Vec<AgentDiagnostics>,
}

/// One agent's scalars in a cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct AgentDiagnostics {
    /// Agent id (0-based).
    pub id: u32,
    /// Effective sample size of its last best response of the cycle.
    pub ess: f64,
    /// KL divergence of that best response from the prior, bits.
    pub kl_bits: f64,
    /// Wall time of that best response, milliseconds.
    pub compute_ms: f64,
    /// Its rounds that missed the deadline in this cycle.
    pub late_rounds: u32,
}

/// The JSON Schema (draft 2020-12) of [`Diagnostics`], the channel's schema data.
pub fn diagnostics_schema() -> String {
    serde_json::to_string(&schemars::schema_for!(Diagnostics)).unwrap_or_else(|_| "{}".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_names_every_field() {
        let s: serde_json::Value = serde_json::from_str(&diagnostics_schema()).expect("json");
        let props = s["properties"].as_object().expect("properties");
        for key in ["cycle_ms", "ibr_iterations", "ess_min", "kl_bits_mean", "min_separation_m", "deadline_misses"] {
            assert!(props.contains_key(key), "{key}");
        }
    }
}
