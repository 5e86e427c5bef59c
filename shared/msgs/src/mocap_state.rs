//! `mocap/state`: tracked poses of the agents.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{Header, MAX_AGENTS, MAX_UNCONTROLLED, topic};

/// Tracked state of every agent, published by the mocap service once per mocap frame
/// (sources `sim`, `natnet`, `poses`, `replay`; mocap names are mapped to agents by config).
///
/// Slots `n_agents..MAX_AGENTS` are zero. The uncontrolled bodies (`[[uncontrolled]]`,
/// config order) follow in their own arrays; slots `n_uncontrolled..MAX_UNCONTROLLED` are
/// zero.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::MocapState")]
pub struct MocapState {
    /// Run, cycle (the latest plan cycle seen, 0 before the first) and publication time.
    pub header: Header,
    /// Frame number of the source (NatNet frame id, sim step, replayed frame).
    pub frame: u64,
    /// Number of agents in the run (≤ [`MAX_AGENTS`]).
    pub n_agents: u32,
    /// Position per agent, metres, world frame (the last good one when `stale`).
    pub position_m: [[f64; 3]; MAX_AGENTS],
    /// Velocity estimate per agent, m/s, world frame (finite differences, filtered).
    pub velocity_m_s: [[f64; 3]; MAX_AGENTS],
    /// When each agent's pose was captured, `CLOCK_MONOTONIC` ns (source latency removed
    /// where the source reports it).
    pub stamp_mono_ns: [u64; MAX_AGENTS],
    /// The agent was tracked in this frame and passed outlier rejection.
    pub valid: [bool; MAX_AGENTS],
    /// No fresh pose for longer than the configured stale time; `position_m` is old.
    pub stale: [bool; MAX_AGENTS],
    /// Number of uncontrolled bodies in the run (≤ [`MAX_UNCONTROLLED`]).
    pub n_uncontrolled: u32,
    /// Position per uncontrolled body, metres, world frame (the last good one when not valid).
    pub uncontrolled_position_m: [[f64; 3]; MAX_UNCONTROLLED],
    /// Velocity estimate per uncontrolled body, m/s, world frame.
    pub uncontrolled_velocity_m_s: [[f64; 3]; MAX_UNCONTROLLED],
    /// The body was tracked, passed outlier rejection and is not stale.
    pub uncontrolled_valid: [bool; MAX_UNCONTROLLED],
    /// Per agent: why its pose is not fresh beyond a plain loss, a set of `INTEGRITY_*`
    /// bits (0: none; set only while the agent is not `valid`). Added after the first
    /// recordings: a recording without it decodes by its embedded schema, every agent 0.
    pub integrity: [u8; MAX_AGENTS],
}

impl MocapState {
    /// All fields zero, no valid agent.
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        frame: 0,
        n_agents: 0,
        position_m: [[0.0; 3]; MAX_AGENTS],
        velocity_m_s: [[0.0; 3]; MAX_AGENTS],
        stamp_mono_ns: [0; MAX_AGENTS],
        valid: [false; MAX_AGENTS],
        stale: [false; MAX_AGENTS],
        n_uncontrolled: 0,
        uncontrolled_position_m: [[0.0; 3]; MAX_UNCONTROLLED],
        uncontrolled_velocity_m_s: [[0.0; 3]; MAX_UNCONTROLLED],
        uncontrolled_valid: [false; MAX_UNCONTROLLED],
        integrity: [0; MAX_AGENTS],
    };

    /// Integrity bit: the body's raw pose was bit-identical in `mocap.frozen_frames`
    /// consecutive frames (a frozen stream); it is published stale until it changes.
    pub const INTEGRITY_FROZEN: u8 = 1 << 0;
    /// Integrity bit: the body's re-acquired pose was farther from its last accepted
    /// pose than the drone's braking reach allows (a swap, a ghost): rejected, still stale.
    pub const INTEGRITY_JUMP: u8 = 1 << 1;

    /// `n_uncontrolled` clamped to [`MAX_UNCONTROLLED`] (safe to index with).
    pub fn uncontrolled_count(&self) -> usize {
        (self.n_uncontrolled as usize).min(MAX_UNCONTROLLED)
    }
}

impl_payload!(MocapState, topic::MOCAP_STATE; agents);
