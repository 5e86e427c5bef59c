//! A strategy profile between its message form (fixed arrays of `ibr/round` and `plan`)
//! and the game's [`Profile`].
//!
//! # Example
//! ```
//! use brswarm_game::Profile;
//! use brswarm_msgs::IbrRound;
//! use brswarm_wire::profile_wire;
//! use nalgebra::Vector3;
//! let starts = [Vector3::new(0.0, 0.0, 0.3), Vector3::new(1.0, 0.0, 0.3)];
//! let goals = [Vector3::new(1.0, 0.0, 0.3), Vector3::new(0.0, 0.0, 0.3)];
//! let profile = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
//! let mut round = IbrRound { n_agents: 2, horizon: 10, ..IbrRound::ZERO };
//! profile_wire::write_positions(&starts, &mut round.position_m);
//! profile_wire::write_profile(&profile, &mut round.trajectories, &mut round.actions);
//! let (positions, back) = profile_wire::round_profile(&round);
//! assert_eq!(positions, starts);
//! assert_eq!(back, profile);
//! ```

use brswarm_game::Profile;
use brswarm_msgs::{ActionSequence, IbrRound, MAX_AGENTS, MAX_HORIZON, MAX_UNCONTROLLED, Trajectory};
use nalgebra::Vector3;

/// The first `h` (≤ [`MAX_HORIZON`]) actions of a sequence, m/s.
pub fn actions_from(seq: &ActionSequence, h: usize) -> Vec<Vector3<f64>> {
    seq.actions[..h.min(MAX_HORIZON)].iter().map(|a| Vector3::from(*a)).collect()
}

/// The first `h` (≤ [`MAX_HORIZON`]) points of a trajectory, m.
pub fn trajectory_from(traj: &Trajectory, h: usize) -> Vec<Vector3<f64>> {
    traj.points[..h.min(MAX_HORIZON)].iter().map(|p| Vector3::from(*p)).collect()
}

/// Writes `actions` (m/s; beyond [`MAX_HORIZON`] dropped) into `seq`, zeroing the rest.
pub fn write_actions(actions: &[Vector3<f64>], seq: &mut ActionSequence) {
    *seq = ActionSequence::ZERO;
    for (slot, a) in seq.actions.iter_mut().zip(actions) {
        *slot = [a.x, a.y, a.z];
    }
}

/// Writes `points` (m; beyond [`MAX_HORIZON`] dropped) into `traj`, zeroing the rest.
pub fn write_trajectory(points: &[Vector3<f64>], traj: &mut Trajectory) {
    *traj = Trajectory::ZERO;
    for (slot, p) in traj.points.iter_mut().zip(points) {
        *slot = [p.x, p.y, p.z];
    }
}

/// The first `n` (≤ [`MAX_AGENTS`]) positions of a snapshot array, m.
pub fn positions_from(position_m: &[[f64; 3]; MAX_AGENTS], n: usize) -> Vec<Vector3<f64>> {
    position_m[..n.min(MAX_AGENTS)].iter().map(|p| Vector3::from(*p)).collect()
}

/// Writes `positions` (m; beyond [`MAX_AGENTS`] dropped) into a snapshot array, zeroing
/// the rest.
pub fn write_positions(positions: &[Vector3<f64>], position_m: &mut [[f64; 3]; MAX_AGENTS]) {
    *position_m = [[0.0; 3]; MAX_AGENTS];
    for (slot, p) in position_m.iter_mut().zip(positions) {
        *slot = [p.x, p.y, p.z];
    }
}

/// The profile of `n` agents over `h` steps held in message arrays.
pub fn profile_from(
    trajectories: &[Trajectory; MAX_AGENTS],
    actions: &[ActionSequence; MAX_AGENTS],
    n: usize,
    h: usize,
) -> Profile {
    let n = n.min(MAX_AGENTS);
    Profile {
        actions: actions[..n].iter().map(|a| actions_from(a, h)).collect(),
        trajectories: trajectories[..n].iter().map(|t| trajectory_from(t, h)).collect(),
    }
}

/// Writes `profile` into message arrays (agents beyond [`MAX_AGENTS`] and steps beyond
/// [`MAX_HORIZON`] dropped; the game never has them), zeroing unused slots.
pub fn write_profile(
    profile: &Profile,
    trajectories: &mut [Trajectory; MAX_AGENTS],
    actions: &mut [ActionSequence; MAX_AGENTS],
) {
    for i in 0..MAX_AGENTS {
        write_trajectory(profile.trajectories.get(i).map_or(&[], Vec::as_slice), &mut trajectories[i]);
        write_actions(profile.actions.get(i).map_or(&[], Vec::as_slice), &mut actions[i]);
    }
}

/// A round's snapshot positions (m) and profile, for its `n_agents` and `horizon`
/// (both clamped to the message capacity).
pub fn round_profile(round: &IbrRound) -> (Vec<Vector3<f64>>, Profile) {
    let (n, h) = (round.agent_count(), round.horizon_steps());
    (positions_from(&round.position_m, n), profile_from(&round.trajectories, &round.actions, n, h))
}

/// Writes the uncontrolled bodies' predicted trajectories of a cycle (m; `None`: not
/// predicted) into `round` (at most [`MAX_UNCONTROLLED`] bodies, [`MAX_HORIZON`] points).
///
/// # Example
/// ```
/// use brswarm_msgs::IbrRound;
/// use brswarm_wire::profile_wire::{round_uncontrolled, write_uncontrolled};
/// use nalgebra::Vector3;
/// let mut round = IbrRound { horizon: 2, ..IbrRound::ZERO };
/// let body = vec![Vector3::new(1.0, 0.0, 0.3), Vector3::new(1.2, 0.0, 0.3)];
/// write_uncontrolled(&[None, Some(body.clone())], &mut round);
/// assert_eq!((round.n_uncontrolled, round.uncontrolled_predicted[..2].to_vec()), (2, vec![false, true]));
/// assert_eq!(round_uncontrolled(&round), vec![body]);
/// ```
pub fn write_uncontrolled(predicted: &[Option<Vec<Vector3<f64>>>], round: &mut IbrRound) {
    let n = predicted.len().min(MAX_UNCONTROLLED);
    round.n_uncontrolled = n as u32;
    round.uncontrolled_predicted = [false; MAX_UNCONTROLLED];
    round.uncontrolled = [Trajectory::ZERO; MAX_UNCONTROLLED];
    for (b, p) in predicted.iter().take(n).enumerate() {
        if let Some(points) = p {
            round.uncontrolled_predicted[b] = true;
            write_trajectory(points, &mut round.uncontrolled[b]);
        }
    }
}

/// The predicted trajectories of the uncontrolled bodies a round carries (m, `horizon`
/// points each), in body order, those without a prediction left out: what every best
/// response of the round keeps clear of.
pub fn round_uncontrolled(round: &IbrRound) -> Vec<Vec<Vector3<f64>>> {
    let h = round.horizon_steps();
    let n = (round.n_uncontrolled as usize).min(MAX_UNCONTROLLED);
    (0..n).filter(|&b| round.uncontrolled_predicted[b]).map(|b| trajectory_from(&round.uncontrolled[b], h)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unused_slots_are_zeroed_and_capacities_clamped() {
        let mut round = IbrRound::ZERO;
        round.trajectories[5].points[3] = [9.0; 3];
        round.actions[0].actions[20] = [9.0; 3];
        let p = Profile { actions: vec![vec![Vector3::new(1.0, 2.0, 3.0); 10]], trajectories: vec![vec![]] };
        write_profile(&p, &mut round.trajectories, &mut round.actions);
        assert_eq!(round.trajectories[5], Trajectory::ZERO);
        assert_eq!(round.actions[0].actions[9], [1.0, 2.0, 3.0]);
        assert_eq!(round.actions[0].actions[20], [0.0; 3]);
        // a foreign writer's oversized counts are clamped, never out of bounds
        round.n_agents = 1000;
        round.horizon = 1000;
        let (positions, profile) = round_profile(&round);
        assert_eq!(positions.len(), MAX_AGENTS);
        assert_eq!(profile.actions[0].len(), MAX_HORIZON);
        let long = vec![Vector3::new(1.0, 0.0, 0.0); MAX_HORIZON + 5];
        let mut seq = ActionSequence::ZERO;
        write_actions(&long, &mut seq);
        assert_eq!(actions_from(&seq, MAX_HORIZON + 5).len(), MAX_HORIZON);
    }
}
