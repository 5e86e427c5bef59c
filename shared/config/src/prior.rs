//! `[prior]`: the default policy q (DESIGN §10).

use brswarm_game::PriorParams;
use serde::{Deserialize, Serialize};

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
    /// horizon (constant-velocity plans, DESIGN §10).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold: Option<usize>,
}

impl PriorConfig {
    /// The game core's prior parameters.
    pub fn params(&self) -> PriorParams {
        PriorParams { hold: self.hold }
    }
}
