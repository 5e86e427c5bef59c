//! The coordinator's messages: `ibr/round` and `plan` from the cycle's state.

use brswarm_game::Profile;
use brswarm_msgs::{AgentStatus, Header, IbrRound, MAX_AGENTS, Plan, StopReason};
use brswarm_wire::profile_wire::{write_positions, write_profile, write_uncontrolled};
use nalgebra::Vector3;

use crate::{RoundRequest, Snapshot};

/// The `ibr/round` of `request`, carrying the cycle's snapshot and `profile`.
///
/// # Example
/// ```
/// use brswarm_coordinator::{RoundRequest, Snapshot, messages::round_message};
/// use brswarm_game::Profile;
/// use brswarm_msgs::Header;
/// use nalgebra::Vector3;
/// let snapshot = Snapshot { valid: vec![true, false], ..Snapshot::new(2) };
/// let profile = Profile::straight_to_goals(&snapshot.positions, &[Vector3::x(), Vector3::y()], 10, 0.2, 1.0);
/// let req = RoundRequest { iteration: 2, mask: 0b10, deadline_ns: 123 };
/// let m = round_message(Header { cycle: 4, ..Header::ZERO }, &req, &snapshot, &profile, &[]);
/// assert_eq!((m.header.cycle, m.iteration, m.n_agents, m.horizon, m.deadline_mono_ns), (4, 2, 2, 10, 123));
/// assert!(m.should_respond(1) && !m.should_respond(0));
/// assert_eq!(m.state_valid[..2], [true, false]);
/// ```
pub fn round_message(
    header: Header,
    request: &RoundRequest,
    snapshot: &Snapshot,
    profile: &Profile,
    uncontrolled: &[Option<Vec<Vector3<f64>>>],
) -> IbrRound {
    let mut m = IbrRound {
        header,
        iteration: request.iteration,
        n_agents: count(snapshot.positions.len()),
        horizon: count(profile.actions.first().map_or(0, Vec::len)),
        respond_mask: request.mask,
        deadline_mono_ns: request.deadline_ns,
        ..IbrRound::ZERO
    };
    write_positions(&snapshot.positions, &mut m.position_m);
    write_positions(&snapshot.velocities, &mut m.velocity_m_s);
    for (slot, v) in m.state_valid.iter_mut().zip(&snapshot.valid) {
        *slot = *v;
    }
    write_profile(profile, &mut m.trajectories, &mut m.actions);
    write_uncontrolled(uncontrolled, &mut m);
    m
}

/// Everything a `plan` reports about a cycle besides the profile.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanReport {
    /// Why IBR stopped.
    pub stop: StopReason,
    /// IBR iterations played.
    pub iterations: u32,
    /// Rounds published.
    pub rounds: u32,
    /// Largest trajectory change in the last iteration (m).
    pub max_move_m: f64,
    /// Per agent: status.
    pub status: Vec<AgentStatus>,
    /// Per agent: compute time summed over the cycle (µs).
    pub compute_us: Vec<u32>,
    /// Per agent: rounds late in the cycle.
    pub late_rounds: Vec<u32>,
    /// Per agent: the β its latest accepted strategy played and the KL (bits) it reached.
    pub rationality: Vec<[f64; 2]>,
    /// When the cycle started, `CLOCK_MONOTONIC` ns.
    pub cycle_start_mono_ns: u64,
    /// Cycle start to plan publication (µs).
    pub cycle_elapsed_us: u32,
    /// The cycle budget (µs).
    pub budget_us: u32,
    /// The last plan of the run.
    pub finished: bool,
}

/// The `plan` of a cycle: the committed `profile`, the snapshot it was planned from and
/// the report.
///
/// # Example
/// ```
/// use brswarm_coordinator::{Snapshot, messages::{PlanReport, plan_message}};
/// use brswarm_game::Profile;
/// use brswarm_msgs::{AgentStatus, Header, StopReason};
/// use nalgebra::Vector3;
/// let snapshot = Snapshot { valid: vec![true], ..Snapshot::new(1) };
/// let profile = Profile::straight_to_goals(&snapshot.positions, &[Vector3::x()], 10, 0.2, 1.0);
/// let report = PlanReport {
///     stop: StopReason::Converged, iterations: 3, rounds: 3, max_move_m: 0.01,
///     status: vec![AgentStatus::Late], compute_us: vec![4_900], late_rounds: vec![1],
///     rationality: vec![[0.05, 3.2]],
///     cycle_start_mono_ns: 5, cycle_elapsed_us: 41_000, budget_us: 90_000, finished: false,
/// };
/// let plan = plan_message(Header::ZERO, &snapshot, &profile, &report);
/// assert_eq!(plan.stop_reason(), Ok(StopReason::Converged));
/// assert_eq!(plan.status(0), Ok(AgentStatus::Late));
/// assert_eq!((plan.n_agents, plan.horizon, plan.iterations, plan.late_rounds[0]), (1, 10, 3, 1));
/// assert!(plan.state_valid[0] && !plan.finished);
/// assert_eq!((plan.beta[0], plan.kl_bits[0]), (0.05, 3.2));
/// ```
pub fn plan_message(header: Header, snapshot: &Snapshot, profile: &Profile, report: &PlanReport) -> Plan {
    let mut plan = Plan {
        header,
        iterations: report.iterations,
        rounds: report.rounds,
        n_agents: count(snapshot.positions.len()),
        horizon: count(profile.actions.first().map_or(0, Vec::len)),
        cycle_elapsed_us: report.cycle_elapsed_us,
        budget_us: report.budget_us,
        finished: report.finished,
        cycle_start_mono_ns: report.cycle_start_mono_ns,
        snapshot_mono_ns: snapshot.mono_ns,
        max_move_m: report.max_move_m,
        ..Plan::ZERO
    };
    plan.set_stop_reason(report.stop);
    for i in 0..snapshot.positions.len().min(MAX_AGENTS) {
        plan.set_status(i, report.status.get(i).copied().unwrap_or(AgentStatus::Ok));
        plan.compute_us[i] = report.compute_us.get(i).copied().unwrap_or(0);
        plan.late_rounds[i] = report.late_rounds.get(i).copied().unwrap_or(0);
        [plan.beta[i], plan.kl_bits[i]] = report.rationality.get(i).copied().unwrap_or_default();
        plan.state_valid[i] = snapshot.valid[i];
    }
    write_positions(&snapshot.positions, &mut plan.position_m);
    write_profile(profile, &mut plan.trajectories, &mut plan.actions);
    plan.n_uncontrolled = count(snapshot.bodies.len().min(brswarm_msgs::MAX_UNCONTROLLED));
    for (b, seen) in snapshot.bodies.iter().take(brswarm_msgs::MAX_UNCONTROLLED).enumerate() {
        if let Some(o) = seen {
            plan.uncontrolled_valid[b] = true;
            plan.uncontrolled_position_m[b] = o.position.into();
        }
    }
    plan
}

fn count(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}
