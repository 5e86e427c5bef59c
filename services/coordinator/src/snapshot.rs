//! The mocap state a cycle plans from.

use brswarm_game::BodyObservation;
use brswarm_msgs::{MAX_AGENTS, MocapState};
use nalgebra::Vector3;

/// Every agent's last known position and velocity, and whether this cycle's mocap state
/// had it valid.
///
/// # Example
/// ```
/// use brswarm_coordinator::Snapshot;
/// use brswarm_msgs::{MAX_AGENTS, MocapState};
/// let mut s = Snapshot::new(2);
/// let mut m = MocapState { n_agents: 2, ..MocapState::ZERO };
/// m.position_m[0] = [1.0, 2.0, 0.3];
/// m.valid[0] = true;
/// m.position_m[1] = [9.0, 9.0, 9.0]; // not valid: ignored
/// s.update(&m);
/// assert_eq!(s.valid, vec![true, false]);
/// assert_eq!(s.positions[0].x, 1.0);
/// assert_eq!(s.positions[1].x, 0.0); // last known (none yet)
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Position per agent (m): this state's if valid, else the last valid one.
    pub positions: Vec<Vector3<f64>>,
    /// Velocity estimate per agent (m/s), zero while invalid.
    pub velocities: Vec<Vector3<f64>>,
    /// Whether the agent was tracked and not stale in the latest state.
    pub valid: Vec<bool>,
    /// Publication time of the latest state, `CLOCK_MONOTONIC` ns (0: none yet).
    pub mono_ns: u64,
    /// What is seen of every uncontrolled body (config order): `None` when it is not
    /// tracked, stale or not finite.
    pub bodies: Vec<Option<BodyObservation>>,
}

impl Snapshot {
    /// `n` agents at the origin, none valid.
    pub fn new(n: usize) -> Self {
        Self {
            positions: vec![Vector3::zeros(); n],
            velocities: vec![Vector3::zeros(); n],
            valid: vec![false; n],
            mono_ns: 0,
            bodies: Vec::new(),
        }
    }

    /// Takes in the latest mocap state: valid (tracked, not stale, finite) agents get its
    /// position and velocity; the others keep their last position and are marked invalid.
    pub fn update(&mut self, m: &MocapState) {
        self.mono_ns = m.header.mono_ns;
        self.bodies = (0..m.uncontrolled_count())
            .map(|b| {
                let p = Vector3::from(m.uncontrolled_position_m[b]);
                let v = Vector3::from(m.uncontrolled_velocity_m_s[b]);
                let finite = p.iter().chain(v.iter()).all(|x| x.is_finite());
                (m.uncontrolled_valid[b] && finite).then_some(BodyObservation { position: p, velocity: Some(v) })
            })
            .collect();
        let n = m.agent_count();
        for i in 0..self.positions.len().min(MAX_AGENTS) {
            let p = Vector3::from(m.position_m[i]);
            let v = Vector3::from(m.velocity_m_s[i]);
            let ok = i < n && m.valid[i] && !m.stale[i] && p.iter().all(|x| x.is_finite());
            self.valid[i] = ok;
            if ok {
                self.positions[i] = p;
                self.velocities[i] = if v.iter().all(|x| x.is_finite()) { v } else { Vector3::zeros() };
            } else {
                self.velocities[i] = Vector3::zeros();
            }
        }
    }

    /// Marks every agent invalid when the latest state is older than `max_age_ns` at
    /// `now_ns` (the mocap service stopped publishing; it flags staleness itself while
    /// it runs). Returns whether it did.
    ///
    /// ```
    /// let mut s = brswarm_coordinator::Snapshot { valid: vec![true], mono_ns: 1_000, ..brswarm_coordinator::Snapshot::new(1) };
    /// assert!(!s.expire(50_000, 100_000));
    /// assert!(s.expire(200_000, 100_000));
    /// assert_eq!(s.valid, vec![false]);
    /// ```
    pub fn expire(&mut self, now_ns: u64, max_age_ns: u64) -> bool {
        if now_ns.saturating_sub(self.mono_ns) <= max_age_ns {
            return false;
        }
        self.valid.iter_mut().for_each(|v| *v = false);
        self.velocities.iter_mut().for_each(|v| *v = Vector3::zeros());
        self.bodies.iter_mut().for_each(|b| *b = None);
        true
    }
}
