//! `sim/truth`: the true states of the simulated drones.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{Header, MAX_AGENTS, topic};

/// True states of the simulated drones, published by the sim bridge every simulation step
/// (the mocap `sim` source adds noise, latency and dropouts to it).
///
/// Slots `n_agents..MAX_AGENTS` are zero.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::SimTruth")]
pub struct SimTruth {
    /// Run, cycle (the plan cycle being executed) and publication time.
    pub header: Header,
    /// Simulation step counter (steps of the bridge's simulation clock since start).
    pub step: u64,
    /// Number of agents in the run (≤ [`MAX_AGENTS`]).
    pub n_agents: u32,
    /// True position per agent, metres, world frame.
    pub position_m: [[f64; 3]; MAX_AGENTS],
    /// True velocity per agent, m/s, world frame.
    pub velocity_m_s: [[f64; 3]; MAX_AGENTS],
    /// Whether the agent's slot holds a simulated drone (false: slot unused or drone removed).
    pub valid: [bool; MAX_AGENTS],
}

impl SimTruth {
    /// All fields zero, no valid agent.
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        step: 0,
        n_agents: 0,
        position_m: [[0.0; 3]; MAX_AGENTS],
        velocity_m_s: [[0.0; 3]; MAX_AGENTS],
        valid: [false; MAX_AGENTS],
    };
}

impl_payload!(SimTruth, topic::SIM_TRUTH; agents);
