//! How the importance samples of a best response are drawn from the uniform prior q.

use serde::{Deserialize, Serialize};

/// The sampling scheme of the best response (`game.sampling`). Every scheme draws each
/// sample's uniforms marginally uniform, so every scheme estimates the same
/// π*(a) ∝ q(a)·exp(β·U(a)); they differ only in how samples are correlated.
///
/// # Example
/// ```
/// use brswarm_game::Sampling;
/// assert_eq!(Sampling::default(), Sampling::Iid);
/// assert_eq!(Sampling::Antithetic.as_str(), "antithetic");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Sampling {
    /// Independent samples (the paper's estimator). The default.
    #[default]
    Iid,
    /// Antithetic pairs: samples 2m and 2m + 1 share their speeds and have opposite
    /// directions (each velocity block v and −v), so a linear part of the integrand
    /// cancels within a pair.
    Antithetic,
    /// Randomised quasi-Monte Carlo: a Kronecker (R_d, Roberts 2018) low-discrepancy
    /// sequence over the prior's uniforms with one random shift per best response.
    Rqmc,
}

impl Sampling {
    /// Every scheme, in the config's order.
    pub const ALL: [Sampling; 3] = [Sampling::Iid, Sampling::Antithetic, Sampling::Rqmc];

    /// The config spelling: `iid`, `antithetic` or `rqmc`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Iid => "iid",
            Self::Antithetic => "antithetic",
            Self::Rqmc => "rqmc",
        }
    }
}
