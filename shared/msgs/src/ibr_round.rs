//! `ibr/round`: one round of iterated best responses, coordinator → planners.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{ActionSequence, Header, MAX_AGENTS, Trajectory, topic};

/// One IBR round: the state snapshot of the cycle and the current strategy profile; the
/// agents in `respond_mask` best-respond to it before `deadline_mono_ns`.
///
/// Jacobi sets every agent's bit; Gauss-Seidel sets one agent (or a set of agents whose
/// horizons cannot interact) per round. Slots `n_agents..MAX_AGENTS` are zero.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::IbrRound")]
pub struct IbrRound {
    /// Run, cycle and publication time.
    pub header: Header,
    /// Round within the cycle, 0 = first round.
    pub iteration: u32,
    /// Number of agents in the game (≤ [`MAX_AGENTS`]).
    pub n_agents: u32,
    /// Planning horizon H in steps (≤ [`MAX_HORIZON`](crate::MAX_HORIZON)).
    pub horizon: u32,
    /// Bit i set: agent i must publish an [`IbrStrategy`](crate::IbrStrategy) for this round.
    pub respond_mask: u32,
    /// Strategies must arrive by this `CLOCK_MONOTONIC` time, ns; later ones are counted late.
    pub deadline_mono_ns: u64,
    /// Snapshot of every agent's position at the start of the cycle, metres.
    pub position_m: [[f64; 3]; MAX_AGENTS],
    /// Snapshot of every agent's velocity estimate, m/s.
    pub velocity_m_s: [[f64; 3]; MAX_AGENTS],
    /// Whether the snapshot of the agent was valid (tracked and not stale).
    pub state_valid: [bool; MAX_AGENTS],
    /// Profile: every agent's current expected trajectory, metres.
    pub trajectories: [Trajectory; MAX_AGENTS],
    /// Profile: every agent's current expected action sequence, m/s.
    pub actions: [ActionSequence; MAX_AGENTS],
    /// Number of uncontrolled bodies the coordinator predicted this cycle
    /// (≤ [`MAX_UNCONTROLLED`](crate::MAX_UNCONTROLLED)).
    pub n_uncontrolled: u32,
    /// Whether body b's slot holds a prediction (false: ignored or not seen this cycle).
    pub uncontrolled_predicted: [bool; crate::MAX_UNCONTROLLED],
    /// Every uncontrolled body's predicted trajectory for this cycle (metres, position
    /// after step k at index k), which every best response keeps clear of.
    pub uncontrolled: [Trajectory; crate::MAX_UNCONTROLLED],
}

impl IbrRound {
    /// All fields zero, nobody asked to respond.
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        iteration: 0,
        n_agents: 0,
        horizon: 0,
        respond_mask: 0,
        deadline_mono_ns: 0,
        position_m: [[0.0; 3]; MAX_AGENTS],
        velocity_m_s: [[0.0; 3]; MAX_AGENTS],
        state_valid: [false; MAX_AGENTS],
        trajectories: [Trajectory::ZERO; MAX_AGENTS],
        actions: [ActionSequence::ZERO; MAX_AGENTS],
        n_uncontrolled: 0,
        uncontrolled_predicted: [false; crate::MAX_UNCONTROLLED],
        uncontrolled: [Trajectory::ZERO; crate::MAX_UNCONTROLLED],
    };

    /// Whether `agent` must best-respond in this round (false for agents ≥ 32).
    pub fn should_respond(&self, agent: usize) -> bool {
        agent < 32 && self.respond_mask & (1 << agent) != 0
    }

    /// Sets or clears `agent`'s bit in `respond_mask`.
    ///
    /// # Panics
    /// If `agent ≥ MAX_AGENTS`.
    pub fn set_respond(&mut self, agent: usize, respond: bool) {
        assert!(agent < MAX_AGENTS, "agent {agent} ≥ MAX_AGENTS ({MAX_AGENTS})");
        if respond {
            self.respond_mask |= 1 << agent;
        } else {
            self.respond_mask &= !(1 << agent);
        }
    }
}

impl_payload!(IbrRound, topic::IBR_ROUND; agents, horizon);
