//! `[scenario]`: which world the agents play in.

use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::check::{check, positive};

/// How the agents' starts and goals are given (`scenario.kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScenarioKind {
    /// The paper's position swap: `scenario.agents` agents evenly spaced on a
    /// horizontal circle, each flying to the opposite point. The default.
    #[default]
    Swap,
    /// Every agent `agent.<i>` gives its own `start_m` and `goal_m`.
    Explicit,
}

impl ScenarioKind {
    /// Every kind, in the order the docs list them.
    pub const ALL: [Self; 2] = [Self::Swap, Self::Explicit];

    /// The config spelling: `swap` or `explicit`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Swap => "swap",
            Self::Explicit => "explicit",
        }
    }
}

/// `[scenario]`: the kind of scenario and the swap's geometry.
///
/// # Example
/// ```
/// use brswarm_config::{ScenarioConfig, ScenarioKind};
/// let s = ScenarioConfig::default();
/// assert_eq!(s.kind, ScenarioKind::Swap);
/// assert_eq!(s.agents, 6);
/// assert_eq!(s.diameter_m, 6.0);
/// assert_eq!(s.altitude_m, 0.3);
/// assert_eq!(s.agent_size_m, 0.125);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioConfig {
    /// `scenario.kind`: `"swap"` or `"explicit"`. Default `"swap"`.
    pub kind: ScenarioKind,
    /// `scenario.agents`: number of agents of a swap, 1..=16. Ignored for `explicit`
    /// (there the agents are the `[agent.<i>]` tables). Default 6.
    pub agents: usize,
    /// `scenario.diameter_m`: diameter of the swap circle (m), > 0. Default 6.0 (paper).
    pub diameter_m: f64,
    /// `scenario.altitude_m`: height of the swap circle (m). Default 0.3 (`docs/architecture.md`, "Defaults").
    pub altitude_m: f64,
    /// `scenario.agent_size_m`: edge of an agent's cubic collision box (m), > 0; obstacles
    /// are inflated and the workspace shrunk by half of it. Default 0.125 (paper).
    pub agent_size_m: f64,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        Self {
            kind: ScenarioKind::Swap,
            agents: 6,
            diameter_m: 6.0,
            altitude_m: brswarm_game::scenario::DEFAULT_SWAP_ALTITUDE_M,
            agent_size_m: 0.125,
        }
    }
}

impl ScenarioConfig {
    /// Checks the section's own keys, naming the key, its value and why. The agent
    /// count is checked with the `[agent.<i>]` tables (it depends on `kind`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("scenario.diameter_m", self.diameter_m)?;
        check("scenario.altitude_m", self.altitude_m, true, "must be finite")?;
        positive("scenario.agent_size_m", self.agent_size_m)
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::rejects;

    #[test]
    fn ranges_of_scenario_keys() {
        rejects(&["scenario.diameter_m=0"], "scenario.diameter_m");
        rejects(&["scenario.diameter_m=-6"], "scenario.diameter_m");
        rejects(&["scenario.agent_size_m=0"], "scenario.agent_size_m");
        rejects(&["scenario.altitude_m=inf"], "scenario.altitude_m");
        assert!(RunConfig::from_toml_str("[scenario]\ndiameter_m = 4\nagent_size_m = 0.1\n", "ok").is_ok());
    }
}
