//! `[agent.<i>]`: per-agent overrides, keyed by the agent index from 0.

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use brswarm_game::OthersBeta;

use crate::ConfigError;
use crate::check::{beta, finite3, kl_bits, num, samples, vec3};

/// One `[agent.<i>]` table: what agent `i` does differently from `[game]` and the swap.
///
/// For `scenario.kind = "swap"` every field is optional (`start_m`/`goal_m` move the
/// agent off the circle). For `"explicit"`, agents `0..n` must all give `start_m` and
/// `goal_m`, where `n` is one more than the largest index that gives either.
///
/// # Example
/// ```
/// let a = brswarm_config::AgentConfig::default();
/// assert_eq!(a.name, None); // absent: cf<i+1>
/// assert_eq!(a.beta, None); // absent: game.beta
/// assert_eq!(a.kl_bits, None); // absent: game.kl_bits, or the agent's β
/// assert_eq!(a.samples, None); // absent: game.samples
/// assert_eq!(a.others_beta, None); // absent: "announced"
/// assert_eq!(a.start_m, None);
/// assert_eq!(a.goal_m, None);
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentConfig {
    /// `agent.<i>.name`: the agent's name, also its Crazyflie and mocap rigid-body name;
    /// unique, not empty. Default `cf<i+1>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `agent.<i>.beta`: this agent's rationality level β, finite, ≥ 0. Default `game.beta`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// `agent.<i>.kl_bits`: this agent's information budget K (bits), finite, ≥ 0, played
    /// instead of a β (see `game.kl_bits`); not together with `agent.<i>.beta`. Default
    /// `game.kl_bits`, unless `agent.<i>.beta` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kl_bits: Option<f64>,
    /// `agent.<i>.samples`: this agent's samples per best response, ≥ 1.
    /// Default `game.samples`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// `agent.<i>.others_beta`: where this agent's picture of the other agents comes
    /// from: `"announced"` (their plans as they announce them, the paper's IBR), `"known"`
    /// (its own predictions of each as a best response at its true β) or `"estimated"`
    /// (the same at the β it estimates online from their plans;
    /// `brswarm_game::beta_estimate`). Default `"announced"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub others_beta: Option<OthersBeta>,
    /// `agent.<i>.start_m`: start position `[x, y, z]` (m). Default: on the swap circle;
    /// required for `explicit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_m: Option<[f64; 3]>,
    /// `agent.<i>.goal_m`: goal position `[x, y, z]` (m). Default: opposite the start on
    /// the swap circle; required for `explicit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_m: Option<[f64; 3]>,
}

impl AgentConfig {
    /// The keys this table sets with their values as TOML text, in schema order
    /// (`name`, `beta`, `kl_bits`, `samples`, `others_beta`, `start_m`, `goal_m`).
    pub fn given(&self) -> Vec<(&'static str, String)> {
        [
            ("name", self.name.as_ref().map(|n| format!("{n:?}"))),
            ("beta", self.beta.map(num)),
            ("kl_bits", self.kl_bits.map(num)),
            ("samples", self.samples.map(|s| s.to_string())),
            ("others_beta", self.others_beta.map(|m| format!("{:?}", m.as_str()))),
            ("start_m", self.start_m.as_ref().map(vec3)),
            ("goal_m", self.goal_m.as_ref().map(vec3)),
        ]
        .into_iter()
        .filter_map(|(key, value)| value.map(|v| (key, v)))
        .collect()
    }

    /// Checks the table as `agent.<i>`, naming the key, its value and why: β finite and
    /// ≥ 0, the information budget finite and ≥ 0 and not with a β, samples ≥ 1, positions
    /// finite. That `i` is an agent of the scenario, that the
    /// names are unique and where the positions lie are checked with the whole config.
    pub fn validate(&self, i: usize) -> Result<(), ConfigError> {
        if let Some(b) = self.beta {
            beta(&format!("agent.{i}.beta"), b)?;
        }
        if let Some(k) = self.kl_bits {
            kl_bits(&format!("agent.{i}.kl_bits"), k)?;
            if self.beta.is_some() {
                return Err(ConfigError::invalid(
                    format!("agent.{i}.kl_bits"),
                    num(k),
                    format!("agent.{i}.beta is given too: an agent plays a β or an information budget, not both"),
                ));
            }
        }
        if let Some(s) = self.samples {
            samples(&format!("agent.{i}.samples"), s)?;
        }
        if let Some(start) = &self.start_m {
            finite3(&format!("agent.{i}.start_m"), start)?;
        }
        if let Some(goal) = &self.goal_m {
            finite3(&format!("agent.{i}.goal_m"), goal)?;
        }
        Ok(())
    }

    /// True when the table gives a start or a goal (it defines an explicit agent).
    pub fn gives_position(&self) -> bool {
        self.start_m.is_some() || self.goal_m.is_some()
    }
}

/// Parses an `[agent.<i>]` table key: the decimal agent index, without sign or leading
/// zeros (`0`, `1`, … `15`).
pub fn parse_index(key: &str) -> Option<usize> {
    let canonical = !key.is_empty() && key.bytes().all(|b| b.is_ascii_digit()) && (key == "0" || !key.starts_with('0'));
    if canonical { key.parse().ok() } else { None }
}

/// Serde for the `agent` table: TOML keys are strings, in memory they are indices.
pub(crate) mod index_map {
    use super::*;

    pub fn serialize<S: Serializer>(map: &BTreeMap<usize, AgentConfig>, s: S) -> Result<S::Ok, S::Error> {
        let as_strings: BTreeMap<String, &AgentConfig> = map.iter().map(|(i, a)| (i.to_string(), a)).collect();
        as_strings.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<BTreeMap<usize, AgentConfig>, D::Error> {
        let as_strings = BTreeMap::<String, AgentConfig>::deserialize(d)?;
        as_strings
            .into_iter()
            .map(|(k, a)| match parse_index(&k) {
                Some(i) => Ok((i, a)),
                None => Err(serde::de::Error::custom(format!(
                    "`agent.{k}`: agent tables are keyed by the agent index from 0"
                ))),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_canonical_decimals() {
        assert_eq!(parse_index("0"), Some(0));
        assert_eq!(parse_index("15"), Some(15));
        for bad in ["", "01", "-1", "+1", "a", "1.0", " 1", "99999999999999999999999"] {
            assert_eq!(parse_index(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn per_agent_keys() {
        use crate::test_support::rejects;
        let e = rejects(&["agent.3.beta=-1"], "agent.3.beta");
        assert!(e.to_string().contains("agent.3.beta = -1.0"), "{e}");
        rejects(&["agent.3.beta=nan"], "agent.3.beta");
        rejects(&["agent.1.samples=0"], "agent.1.samples");
        rejects(&["agent.0.start_m=[0, 0, nan]"], "agent.0.start_m");
        rejects(&["agent.2.kl_bits=-0.5"], "agent.2.kl_bits");
        rejects(&["game.kl_bits=inf"], "game.kl_bits");
        let e = rejects(&["agent.1.kl_bits=4", "agent.1.beta=0.1"], "agent.1.kl_bits");
        assert!(e.to_string().contains("not both"), "{e}");
    }

    #[test]
    fn information_budgets_reach_the_scenario_most_specific_first() {
        let load = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            crate::RunConfig::from_toml_str_with_sets("[scenario]\nagents = 3\n", "inline", &sets)
                .expect("valid")
                .scenario()
        };
        let s = load(&["agent.0.kl_bits=4"]);
        assert_eq!(s.agents.iter().map(|a| a.kl_bits).collect::<Vec<_>>(), [Some(4.0), None, None]);
        // game.kl_bits for every agent; an agent's β or K overrides it
        let s = load(&["game.kl_bits=2", "agent.1.beta=0.03", "agent.2.kl_bits=6"]);
        assert_eq!(s.agents.iter().map(|a| a.kl_bits).collect::<Vec<_>>(), [Some(2.0), None, Some(6.0)]);
        assert_eq!(s.agents[1].beta, 0.03);
    }

    #[test]
    fn how_an_agent_models_the_others_reaches_the_scenario() {
        let sets = ["agent.2.others_beta=estimated".to_string(), "game.others_samples=512".to_string()];
        let c = crate::RunConfig::from_toml_str_with_sets("[scenario]\nagents = 3\n", "inline", &sets).expect("valid");
        let modes: Vec<OthersBeta> = c.scenario().agents.iter().map(|a| a.others_beta).collect();
        assert_eq!(modes, [OthersBeta::Announced, OthersBeta::Announced, OthersBeta::Estimated]);
        assert_eq!(c.game_params().others.samples, 512);
        let e = crate::test_support::rejects(&["agent.0.others_beta=guessed"], "agent.0.others_beta");
        assert!(e.to_string().contains("estimated"), "names the choices: {e}");
    }
}
