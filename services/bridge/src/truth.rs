//! `sim/truth` from a simulating backend.

use brswarm_msgs::{MAX_AGENTS, SimTruth};

use crate::Backend;

/// Simulation steps between two `sim/truth` messages at integration rate `rate_hz`:
/// every step below 250 Hz, so that truth flows at ≥ 125 Hz (every 2nd step at the
/// default 250 Hz, 125 Hz; at 1 kHz every 8th).
///
/// ```
/// use brswarm_bridge::truth_every_steps;
/// assert_eq!(truth_every_steps(250.0), 2);
/// assert_eq!(truth_every_steps(200.0), 1);
/// assert_eq!(truth_every_steps(1000.0), 8);
/// ```
pub fn truth_every_steps(rate_hz: f64) -> u64 {
    const TRUTH_MIN_HZ: f64 = 125.0;
    if rate_hz.is_finite() && rate_hz > 0.0 { (rate_hz / TRUTH_MIN_HZ).floor().max(1.0) as u64 } else { 1 }
}

/// Writes `backend`'s true states into `truth` (all but `header`): `step`, `n_agents`,
/// and per drone position, velocity and `valid = true`; other slots zero. Returns false
/// (and leaves `truth` alone) when the backend does not simulate.
pub fn fill_truth<B: Backend + ?Sized>(backend: &B, truth: &mut SimTruth) -> bool {
    let Some(step) = backend.sim_step() else { return false };
    let n = backend.agent_count().min(MAX_AGENTS);
    *truth = SimTruth { header: truth.header, step, n_agents: n as u32, ..SimTruth::ZERO };
    for i in 0..n {
        if let Some(s) = backend.true_state(i) {
            truth.position_m[i] = s.position_m.into();
            truth.velocity_m_s[i] = s.velocity_m_s.into();
            truth.valid[i] = true;
        }
    }
    true
}
