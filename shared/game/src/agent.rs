//! One agent of the game: where it starts, where it goes, how rational it is.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::OthersBeta;

/// One agent: its name, start and goal positions, rationality level β (or information
/// budget in bits) and sample budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentSpec {
    /// Name, e.g. the Crazyflie's name `cf1` (also its mocap rigid-body name).
    pub name: String,
    /// Start position (m).
    pub start: Vector3<f64>,
    /// Goal position (m).
    pub goal: Vector3<f64>,
    /// Rationality level β ≥ 0 (1/utility units). β = 0 plays the prior.
    pub beta: f64,
    /// Importance samples drawn per best response (≥ 1).
    pub samples: usize,
    /// The information budget K ≥ 0 (bits) the agent plays instead of `beta`, if any:
    /// each best response plays the β at which KL(π̂ ‖ q) is K ([`crate::kl_budget`]).
    /// Default `None` (play `beta`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kl_bits: Option<f64>,
    /// Where the agent's picture of the other agents comes from: their announced plans, or
    /// its own predictions at their known or estimated β ([`crate::others_beta`]).
    /// Default [`OthersBeta::Announced`].
    #[serde(default)]
    pub others_beta: OthersBeta,
}
