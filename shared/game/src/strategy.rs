//! A best response: the expected action sequence of π*, its trajectory, diagnostics.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// One agent's bounded-rational strategy as the agents exchange it: the expected
/// action sequence under π* ∝ q·exp(β·U), the trajectory it induces and diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Strategy {
    /// Expected action per step (m/s), length H.
    pub actions: Vec<Vector3<f64>>,
    /// Positions after each expected action (m), length H.
    pub trajectory: Vec<Vector3<f64>>,
    /// Effective sample size of the importance weights, in [1, samples].
    pub ess: f64,
    /// KL(π̂ ‖ q) of the weighted sample, in bits.
    pub kl_bits: f64,
    /// The rationality level β the best response played (1/utility units): the agent's β,
    /// or the β its information budget implied ([`crate::kl_budget`]).
    #[serde(default)]
    pub beta: f64,
    /// log Ẑ = log mean e^{βU} (nats).
    pub log_z: f64,
    /// Samples drawn.
    pub samples: u64,
}
