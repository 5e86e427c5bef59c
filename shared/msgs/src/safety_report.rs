//! `bridge/safety`: every drone's safety state, published by the bridge.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{Header, MAX_AGENTS, SafetyReason, SafetyState, UnknownVariant, topic};

/// The safety state of every drone (the bridge's state machine, see [`SafetyState`]).
///
/// Published on every transition (`changed` has a bit per drone that moved) and as a
/// heartbeat with `changed = 0` (5 Hz), so the recording holds every transition with its
/// reason and a late reader learns the current states. Slots `n_agents..MAX_AGENTS` are
/// zero.
///
/// # Example
/// ```
/// use brswarm_msgs::{SafetyReason, SafetyReport, SafetyState};
/// let mut r = SafetyReport { n_agents: 2, ..SafetyReport::ZERO };
/// r.set(1, SafetyState::Hold, SafetyReason::MocapStale, 1_500_000_000);
/// assert_eq!(r.state(1), Ok(SafetyState::Hold));
/// assert_eq!(r.reason(1), Ok(SafetyReason::MocapStale));
/// assert_eq!(r.changed, 0b10);
/// assert_eq!(r.state(0), Ok(SafetyState::Flying));
/// ```
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::SafetyReport")]
pub struct SafetyReport {
    /// Run, cycle of the plan being executed and publication time.
    pub header: Header,
    /// Report counter, +1 per published report (loss detection).
    pub seq: u64,
    /// Transitions since the bridge started (all drones).
    pub transitions: u64,
    /// Number of agents in the run (≤ [`MAX_AGENTS`]).
    pub n_agents: u32,
    /// Bit i set: drone i changed state since the previous report.
    pub changed: u32,
    /// Per agent: a [`SafetyState`] as `u8` (see [`SafetyReport::state`]).
    pub states: [u8; MAX_AGENTS],
    /// Per agent: the [`SafetyReason`] of the last transition, as `u8`.
    pub reasons: [u8; MAX_AGENTS],
    /// Per agent: when the current state began, `CLOCK_MONOTONIC` ns (0: since start).
    pub since_mono_ns: [u64; MAX_AGENTS],
    /// Per agent: when the drone touched down, `CLOCK_MONOTONIC` ns (0: not landed).
    pub landed_mono_ns: [u64; MAX_AGENTS],
    /// Per agent: how many times the bridge's separation filter made the drone brake
    /// (braking episodes since start; `docs/safety.md`, "The separation filter").
    pub separation_brakes: [u32; MAX_AGENTS],
    /// Per agent: its last reported battery voltage, V (Crazyswarm2's `/<name>/status`;
    /// 0: no status yet, or a backend without one, the sim).
    pub battery_v: [f32; MAX_AGENTS],
    /// Per agent: the age of its last status when the report was made, ms (the link
    /// figure: a status comes every second at Crazyswarm2's default; the bridge lands a
    /// drone past `safety.link_lost_s`). Meaningful when `battery_v > 0`.
    pub status_age_ms: [u32; MAX_AGENTS],
    /// Per agent: the radio link's RSSI from its last status (0: no status).
    pub rssi: [u8; MAX_AGENTS],
}

impl SafetyReport {
    /// All fields zero: every drone flying, no reason, nothing changed.
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        seq: 0,
        transitions: 0,
        n_agents: 0,
        changed: 0,
        states: [0; MAX_AGENTS],
        reasons: [0; MAX_AGENTS],
        since_mono_ns: [0; MAX_AGENTS],
        landed_mono_ns: [0; MAX_AGENTS],
        separation_brakes: [0; MAX_AGENTS],
        battery_v: [0.0; MAX_AGENTS],
        status_age_ms: [0; MAX_AGENTS],
        rssi: [0; MAX_AGENTS],
    };

    /// The decoded state of `agent` (`Flying` for an unused slot).
    ///
    /// # Panics
    /// If `agent ≥ MAX_AGENTS`.
    pub fn state(&self, agent: usize) -> Result<SafetyState, UnknownVariant> {
        SafetyState::try_from(self.states[agent])
    }

    /// The decoded reason of `agent`'s last transition.
    ///
    /// # Panics
    /// If `agent ≥ MAX_AGENTS`.
    pub fn reason(&self, agent: usize) -> Result<SafetyReason, UnknownVariant> {
        SafetyReason::try_from(self.reasons[agent])
    }

    /// Records a transition of `agent` to `state` for `reason` at `mono_ns`: sets its
    /// `changed` bit, counts it, and stamps `landed_mono_ns` when the state is `Landed`.
    ///
    /// # Panics
    /// If `agent ≥ MAX_AGENTS`.
    pub fn set(&mut self, agent: usize, state: SafetyState, reason: SafetyReason, mono_ns: u64) {
        self.states[agent] = state.into();
        self.reasons[agent] = reason.into();
        self.since_mono_ns[agent] = mono_ns;
        if matches!(state, SafetyState::Landed | SafetyState::Emergency) && self.landed_mono_ns[agent] == 0 {
            self.landed_mono_ns[agent] = mono_ns;
        }
        self.changed |= 1 << agent;
        self.transitions += 1;
    }

    /// True when every drone of the run is in a final state (landed or cut).
    pub fn all_down(&self) -> bool {
        (0..self.agent_count()).all(|i| self.state(i).is_ok_and(SafetyState::is_final))
    }
}

impl_payload!(SafetyReport, topic::BRIDGE_SAFETY; agents);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_postcard_and_reports_all_down() {
        let mut r = SafetyReport { n_agents: 3, ..SafetyReport::ZERO };
        assert!(!r.all_down());
        r.set(0, SafetyState::Landed, SafetyReason::RunEnd, 10);
        r.set(1, SafetyState::Emergency, SafetyReason::Emergency, 20);
        r.set(2, SafetyState::Landed, SafetyReason::MocapSilent, 30);
        assert!(r.all_down());
        assert_eq!((r.transitions, r.changed), (3, 0b111));
        assert_eq!(r.landed_mono_ns[..3], [10, 20, 30]);
        // a later transition does not move the touchdown time
        r.set(0, SafetyState::Landed, SafetyReason::Operator, 99);
        assert_eq!(r.landed_mono_ns[0], 10);
        let bytes = postcard::to_allocvec(&r).expect("serialises");
        let back: SafetyReport = postcard::from_bytes(&bytes).expect("decodes");
        assert_eq!(back, r);
        assert_eq!(back.reason(2), Ok(SafetyReason::MocapSilent));
    }
}
