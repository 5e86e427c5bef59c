//! `[prior]`: the default policy q (`docs/architecture.md`, "Defaults").

use brswarm_game::PriorParams;
use serde::{Deserialize, Serialize};

use crate::ConfigError;

/// `[prior]`: how the uniform default policy q builds action sequences.
///
/// # Example
/// ```
/// let p = brswarm_config::PriorConfig::default();
/// assert_eq!(p.hold, None); // absent: one velocity held for the whole horizon
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PriorConfig {
    /// `prior.hold`: steps each sampled velocity is held, ≥ 1; `1` = i.i.d. per step,
    /// values above the horizon mean the whole horizon. Default absent = the whole
    /// horizon (constant-velocity plans, `docs/architecture.md`, "Defaults").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold: Option<usize>,
}

impl PriorConfig {
    /// The game core's prior parameters.
    pub fn params(&self) -> PriorParams {
        PriorParams { hold: self.hold }
    }

    /// Checks the section's keys, naming the key, its value and why.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.hold == Some(0) {
            return Err(ConfigError::invalid("prior.hold", 0, "must be >= 1 step (absent = the whole horizon)"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::rejects;

    #[test]
    fn hold_is_at_least_one_step() {
        rejects(&["prior.hold=0"], "prior.hold");
        assert!(RunConfig::from_toml_str("[prior]\nhold = 1\n", "ok").is_ok());
    }
}
