//! `plan`: the committed strategy profile of a cycle, coordinator → bridge, recorder.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{ActionSequence, AgentStatus, Header, MAX_AGENTS, StopReason, Trajectory, UnknownVariant, topic};

/// The profile the coordinator committed in cycle `header.cycle`, why IBR stopped, and how
/// every agent's planner did. The bridge executes the first action(s) of each plan.
///
/// `position_m`/`state_valid` are the mocap snapshot the cycle planned from; the last
/// plan of a run has `finished` set. Slots `n_agents..MAX_AGENTS` are zero.
///
/// # Example
/// ```
/// use brswarm_msgs::{AgentStatus, Plan};
/// let mut plan = Plan { n_agents: 2, horizon: 10, iterations: 3, ..Plan::ZERO };
/// plan.position_m[1] = [0.5, -1.0, 0.3]; // m
/// plan.state_valid[1] = true;
/// plan.set_status(0, AgentStatus::Failed);
/// assert!(!plan.finished);
/// assert_eq!(plan.status(0), Ok(AgentStatus::Failed));
/// assert_eq!(plan.status(1), Ok(AgentStatus::Ok));
/// ```
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::Plan")]
pub struct Plan {
    /// Run, cycle and publication time.
    pub header: Header,
    /// IBR iterations played in the cycle (each started one counts, also one the budget cut
    /// short; a Gauss-Seidel iteration is one round per agent).
    pub iterations: u32,
    /// `ibr/round` messages published in the cycle (Jacobi: one per iteration,
    /// Gauss-Seidel: one per agent and iteration).
    pub rounds: u32,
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
    /// True on the last plan of the run (every agent at its goal, the flight time over,
    /// or a stop): the bridge holds, then lands.
    pub finished: bool,
    /// Per agent: an [`AgentStatus`] as `u8` (see [`Plan::status`]).
    pub status: [u8; MAX_AGENTS],
    /// Per agent: whether its mocap state in the snapshot was valid (tracked, not stale);
    /// when false `position_m` is the last valid one.
    pub state_valid: [bool; MAX_AGENTS],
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
    /// Per agent: the rationality level β its committed strategy played (1/utility units):
    /// its own β, or the one its information budget implied; 0 before its first strategy.
    pub beta: [f64; MAX_AGENTS],
    /// Per agent: KL(π̂ ‖ q) its committed strategy reached, bits (0 before its first).
    pub kl_bits: [f64; MAX_AGENTS],
    /// Per agent: the position the cycle planned from (mocap snapshot), metres, world frame.
    pub position_m: [[f64; 3]; MAX_AGENTS],
    /// Committed expected trajectory per agent, metres.
    pub trajectories: [Trajectory; MAX_AGENTS],
    /// Committed expected action sequence per agent, m/s.
    pub actions: [ActionSequence; MAX_AGENTS],
    /// Number of uncontrolled bodies in the run (≤ [`MAX_UNCONTROLLED`](crate::MAX_UNCONTROLLED)).
    pub n_uncontrolled: u32,
    /// Per uncontrolled body: whether the snapshot the cycle planned from saw it.
    pub uncontrolled_valid: [bool; crate::MAX_UNCONTROLLED],
    /// Per uncontrolled body: its position in that snapshot, metres, world frame.
    pub uncontrolled_position_m: [[f64; 3]; crate::MAX_UNCONTROLLED],
}

impl Plan {
    /// All fields zero (stop reason `Converged`, every status `Ok`, no valid state, not
    /// finished).
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        iterations: 0,
        rounds: 0,
        n_agents: 0,
        horizon: 0,
        cycle_elapsed_us: 0,
        budget_us: 0,
        stop_reason: 0,
        finished: false,
        status: [0; MAX_AGENTS],
        state_valid: [false; MAX_AGENTS],
        compute_us: [0; MAX_AGENTS],
        late_rounds: [0; MAX_AGENTS],
        cycle_start_mono_ns: 0,
        snapshot_mono_ns: 0,
        max_move_m: 0.0,
        beta: [0.0; MAX_AGENTS],
        kl_bits: [0.0; MAX_AGENTS],
        position_m: [[0.0; 3]; MAX_AGENTS],
        trajectories: [Trajectory::ZERO; MAX_AGENTS],
        actions: [ActionSequence::ZERO; MAX_AGENTS],
        n_uncontrolled: 0,
        uncontrolled_valid: [false; crate::MAX_UNCONTROLLED],
        uncontrolled_position_m: [[0.0; 3]; crate::MAX_UNCONTROLLED],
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
}

impl_payload!(Plan, topic::PLAN; agents, horizon);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support as s;

    fn full_plan() -> Plan {
        let mut plan = Plan { rounds: 60, finished: true, ..s::plan(9) };
        for i in 0..8 {
            plan.position_m[i] = [0.25 * i as f64, -0.5, 0.125 * i as f64];
            plan.state_valid[i] = i != 5;
        }
        plan
    }

    #[test]
    fn snapshot_and_finished_round_trip_through_postcard() {
        let plan = full_plan();
        let bytes = postcard::to_allocvec(&plan).expect("serialises");
        let back: Plan = postcard::from_bytes(&bytes).expect("decodes");
        assert_eq!(back, plan);
        assert!(back.finished);
        assert_eq!(back.rounds, 60);
        assert_eq!(back.position_m[3], [0.75, -0.5, 0.375]);
        assert!(back.state_valid[4] && !back.state_valid[5] && !back.state_valid[8]);
    }

    #[test]
    fn zero_is_unfinished_without_valid_state() {
        const { assert!(!Plan::ZERO.finished) };
        assert_eq!(Plan::ZERO.rounds, 0);
        assert_eq!(Plan::ZERO.state_valid, [false; MAX_AGENTS]);
        assert_eq!(Plan::ZERO.position_m, [[0.0; 3]; MAX_AGENTS]);
        assert_eq!(Plan::default(), Plan::ZERO);
    }

    #[test]
    fn snapshot_and_finished_cross_the_bus() {
        let run_id = s::TestRun::new("plan-fields");
        let coordinator = crate::Bus::open(&run_id, "coordinator").expect("bus");
        let bridge = crate::Bus::open(&run_id, "bridge").expect("bus");
        let plans = bridge.subscriber(topic::PLAN).expect("sub");
        let publisher = coordinator.publisher(topic::PLAN).expect("pub");
        let plan = full_plan();
        assert_eq!(publisher.publish(&plan).expect("publish"), 1);
        assert_eq!(plans.wait(core::time::Duration::from_secs(2)).expect("wait"), vec![plan]);
    }
}
