//! `ibr/strategy`: one agent's best response, planner i → coordinator.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{ActionSequence, Header, MAX_AGENTS, Trajectory, topic};

/// Agent `agent`'s bounded-rational best response to round (`header.cycle`, `iteration`):
/// the expected action sequence, the trajectory it induces and the sampler's diagnostics.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::IbrStrategy")]
pub struct IbrStrategy {
    /// Run, cycle of the round answered and publication time.
    pub header: Header,
    /// Round answered ([`IbrRound::iteration`](crate::IbrRound::iteration)).
    pub iteration: u32,
    /// The responding agent, 0-based.
    pub agent: u32,
    /// Horizon H in steps (≤ [`MAX_HORIZON`](crate::MAX_HORIZON)).
    pub horizon: u32,
    /// Wall time spent computing the best response, µs.
    pub compute_us: u32,
    /// Samples N_i drawn from the prior.
    pub samples: u64,
    /// Rationality β_i used.
    pub beta: f64,
    /// Effective sample size of the importance weights (1 ..= samples).
    pub ess: f64,
    /// KL divergence of the best response from the prior, bits.
    pub kl_bits: f64,
    /// log of the normalising constant Z = E_q[exp(β·U)] (natural log).
    pub log_z: f64,
    /// Expected action sequence (weighted mean), m/s.
    pub actions: ActionSequence,
    /// Trajectory the expected actions induce from the round's snapshot, metres.
    pub trajectory: Trajectory,
    /// Per agent id, the β (1/utility units) at which this agent predicted that other agent
    /// itself (`agent.<i>.others_beta = "known"` or `"estimated"`): NaN for an other
    /// predicted at its information budget, 0 in its own entry, all 0 when it took the
    /// others' plans as announced.
    pub others_beta: [f64; MAX_AGENTS],
}

impl IbrStrategy {
    /// All fields zero.
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        iteration: 0,
        agent: 0,
        horizon: 0,
        compute_us: 0,
        samples: 0,
        beta: 0.0,
        ess: 0.0,
        kl_bits: 0.0,
        log_z: 0.0,
        actions: ActionSequence::ZERO,
        trajectory: Trajectory::ZERO,
        others_beta: [0.0; MAX_AGENTS],
    };
}

impl_payload!(IbrStrategy, topic::IBR_STRATEGY; horizon);
