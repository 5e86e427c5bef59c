//! `plan`: the committed strategy profile of a cycle, coordinator → bridge, recorder.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{ActionSequence, AgentStatus, Header, MAX_AGENTS, StopReason, Trajectory, UnknownVariant, topic};

/// The profile the coordinator committed in cycle `header.cycle`, why IBR stopped, and how
/// every agent's planner did. The bridge executes the first action(s) of each plan.
///
/// Slots `n_agents..MAX_AGENTS` are zero.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::Plan")]
pub struct Plan {
    /// Run, cycle and publication time.
    pub header: Header,
    /// IBR rounds played in the cycle.
    pub iterations: u32,
    /// Number of agents in the game (≤ [`MAX_AGENTS`]).
    pub n_agents: u32,
    /// Horizon H in steps (≤ [`MAX_HORIZON`](crate::MAX_HORIZON)).
    pub horizon: u32,
    /// Cycle start to plan publication, µs.
    pub cycle_elapsed_us: u32,
    /// The cycle's budget (`cycle_budget_ms`), µs.
    pub budget_us: u32,
    /// Why IBR stopped: a [`StopReason`] as `u8` (see [`Plan::stop_reason`]).
    pub stop_reason: u8,
    /// Per agent: an [`AgentStatus`] as `u8` (see [`Plan::status`]).
    pub status: [u8; MAX_AGENTS],
    /// Per agent: best-response compute time summed over the cycle's rounds, µs.
    pub compute_us: [u32; MAX_AGENTS],
    /// Per agent: rounds whose strategy missed the deadline in this cycle.
    pub late_rounds: [u32; MAX_AGENTS],
    /// When the cycle started, `CLOCK_MONOTONIC` ns.
    pub cycle_start_mono_ns: u64,
    /// Publication time of the mocap state the cycle planned from, `CLOCK_MONOTONIC` ns.
    pub snapshot_mono_ns: u64,
    /// Largest change of any agent's expected trajectory in the last round, metres
    /// (compared with `convergence_tol_m`).
    pub max_move_m: f64,
    /// Committed expected trajectory per agent, metres.
    pub trajectories: [Trajectory; MAX_AGENTS],
    /// Committed expected action sequence per agent, m/s.
    pub actions: [ActionSequence; MAX_AGENTS],
}

impl Plan {
    /// All fields zero (stop reason `Converged`, every status `Ok`).
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        iterations: 0,
        n_agents: 0,
        horizon: 0,
        cycle_elapsed_us: 0,
        budget_us: 0,
        stop_reason: 0,
        status: [0; MAX_AGENTS],
        compute_us: [0; MAX_AGENTS],
        late_rounds: [0; MAX_AGENTS],
        cycle_start_mono_ns: 0,
        snapshot_mono_ns: 0,
        max_move_m: 0.0,
        trajectories: [Trajectory::ZERO; MAX_AGENTS],
        actions: [ActionSequence::ZERO; MAX_AGENTS],
    };

    /// The decoded stop reason.
    pub fn stop_reason(&self) -> Result<StopReason, UnknownVariant> {
        StopReason::try_from(self.stop_reason)
    }

    /// Sets the stop reason.
    pub fn set_stop_reason(&mut self, reason: StopReason) {
        self.stop_reason = reason.into();
    }

    /// The decoded status of `agent`.
    ///
    /// # Panics
    /// If `agent ≥ MAX_AGENTS`.
    pub fn status(&self, agent: usize) -> Result<AgentStatus, UnknownVariant> {
        AgentStatus::try_from(self.status[agent])
    }

    /// Sets the status of `agent`.
    ///
    /// # Panics
    /// If `agent ≥ MAX_AGENTS`.
    pub fn set_status(&mut self, agent: usize, status: AgentStatus) {
        self.status[agent] = status.into();
    }

    /// `n_agents` clamped to [`MAX_AGENTS`] (safe to index with).
    pub fn agent_count(&self) -> usize {
        (self.n_agents as usize).min(MAX_AGENTS)
    }

    /// `horizon` clamped to [`MAX_HORIZON`](crate::MAX_HORIZON) (safe to index with).
    pub fn horizon_steps(&self) -> usize {
        (self.horizon as usize).min(crate::MAX_HORIZON)
    }
}

impl Default for Plan {
    fn default() -> Self {
        Self::ZERO
    }
}

impl_payload!(Plan, topic::PLAN);
