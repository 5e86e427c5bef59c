//! `bridge/setpoints`: what the bridge actually sent to each drone.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{Header, MAX_AGENTS, topic};

/// The full-state setpoints the bridge streamed to the drones (at `setpoint_hz`), after
/// clamping to the geofence and the speed and acceleration limits.
///
/// Slots `n_agents..MAX_AGENTS` are zero.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::BridgeSetpoints")]
pub struct BridgeSetpoints {
    /// Run, cycle of the plan being executed and publication time.
    pub header: Header,
    /// Setpoint counter since start (one per setpoint period).
    pub seq: u64,
    /// Number of agents in the run (≤ [`MAX_AGENTS`]).
    pub n_agents: u32,
    /// Position setpoint per agent, metres, world frame.
    pub position_m: [[f64; 3]; MAX_AGENTS],
    /// Velocity setpoint per agent, m/s.
    pub velocity_m_s: [[f64; 3]; MAX_AGENTS],
    /// Acceleration setpoint per agent, m/s².
    pub acceleration_m_s2: [[f64; 3]; MAX_AGENTS],
    /// A setpoint was sent to this drone in this period (false: holding, landed, unused).
    pub sent: [bool; MAX_AGENTS],
    /// Per agent: which clamps were applied, a set of `CLAMP_*` bits (the position was
    /// rate-limited or kept in the fence, the velocity or its change limited, an
    /// obstacle avoided, braked for another drone).
    pub clamps: [u8; MAX_AGENTS],
}

impl BridgeSetpoints {
    /// Clamp bit: the position was moved inside the geofence.
    pub const CLAMP_POSITION: u8 = 1 << 0;
    /// Clamp bit: the velocity was limited to the speed limit.
    pub const CLAMP_VELOCITY: u8 = 1 << 1;
    /// Clamp bit: the acceleration was limited.
    pub const CLAMP_ACCELERATION: u8 = 1 << 2;
    /// Clamp bit: the position was kept out of an obstacle (inflated by half the agent
    /// size): braked ahead of it, or the step cut at its face.
    pub const CLAMP_OBSTACLE: u8 = 1 << 3;
    /// Clamp bit: the separation filter made the drone brake (its next setpoint would
    /// have closed in on another drone below the safety distance + margin).
    pub const CLAMP_SEPARATION: u8 = 1 << 4;

    /// All fields zero, nothing sent.
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        seq: 0,
        n_agents: 0,
        position_m: [[0.0; 3]; MAX_AGENTS],
        velocity_m_s: [[0.0; 3]; MAX_AGENTS],
        acceleration_m_s2: [[0.0; 3]; MAX_AGENTS],
        sent: [false; MAX_AGENTS],
        clamps: [0; MAX_AGENTS],
    };
}

impl_payload!(BridgeSetpoints, topic::BRIDGE_SETPOINTS; agents);
