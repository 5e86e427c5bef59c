//! A strategy profile: every agent's expected action sequence and trajectory.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::dynamics;

/// Every agent's current expected plan: actions (m/s) and the trajectory (m) they
/// induce from the agent's position, each of length H.
///
/// # Example
/// ```
/// use brswarm_game::Profile;
/// use nalgebra::Vector3;
/// let starts = [Vector3::new(0.0, 0.0, 0.3)];
/// let goals = [Vector3::new(1.0, 0.0, 0.3)];
/// let p = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
/// // 1 m/s towards the goal, stopping on it: 0.2 m a step, there after 5 steps.
/// assert!((p.trajectories[0][0].x - 0.2).abs() < 1e-12);
/// assert!((p.trajectories[0][9].x - 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// `actions[i][k]`: agent i's expected action at step k (m/s).
    pub actions: Vec<Vec<Vector3<f64>>>,
    /// `trajectories[i][k]`: agent i's position after step k (m).
    pub trajectories: Vec<Vec<Vector3<f64>>>,
}

impl Profile {
    /// The IBR start of cycle 0: a straight line to each goal at `speed_mps`, slowing
    /// so as to stop on the goal.
    pub fn straight_to_goals(
        starts: &[Vector3<f64>],
        goals: &[Vector3<f64>],
        horizon: usize,
        dt_s: f64,
        speed_mps: f64,
    ) -> Self {
        let mut actions = Vec::with_capacity(starts.len());
        let mut trajectories = Vec::with_capacity(starts.len());
        for (s, g) in starts.iter().zip(goals) {
            let mut p = *s;
            let mut a = Vec::with_capacity(horizon);
            for _ in 0..horizon {
                let d = g - p;
                let dist = d.norm();
                let v = if dist < 1e-12 { Vector3::zeros() } else { d / dist * speed_mps.min(dist / dt_s) };
                p += v * dt_s;
                a.push(v);
            }
            trajectories.push(dynamics::rollout(*s, &a, dt_s));
            actions.push(a);
        }
        Self { actions, trajectories }
    }

    /// The next cycle's start: every plan shifted one step (first action dropped, last
    /// action repeated) and rolled out from the agents' new positions.
    pub fn shifted(&self, positions: &[Vector3<f64>], dt_s: f64) -> Self {
        let actions: Vec<Vec<Vector3<f64>>> = self
            .actions
            .iter()
            .map(|a| {
                let mut s: Vec<Vector3<f64>> = a.iter().skip(1).copied().collect();
                s.push(a.last().copied().unwrap_or_else(Vector3::zeros));
                s
            })
            .collect();
        let trajectories = actions.iter().zip(positions).map(|(a, p)| dynamics::rollout(*p, a, dt_s)).collect();
        Self { actions, trajectories }
    }

    /// Number of agents.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// True when the profile has no agents.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// The others' predicted trajectories as seen by agent `i`, in id order.
    pub fn others(&self, i: usize) -> Vec<&[Vector3<f64>]> {
        self.trajectories.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, t)| t.as_slice()).collect()
    }

    /// Replaces agent `i`'s plan with `actions` rolled out from `start`.
    pub fn set(&mut self, i: usize, start: Vector3<f64>, actions: Vec<Vector3<f64>>, dt_s: f64) {
        self.trajectories[i] = dynamics::rollout(start, &actions, dt_s);
        self.actions[i] = actions;
    }

    /// Largest distance (m) between corresponding trajectory points of two profiles.
    pub fn max_displacement(&self, other: &Self) -> f64 {
        self.trajectories
            .iter()
            .zip(&other.trajectories)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q).norm()))
            .fold(0.0, f64::max)
    }
}

/// Damped update of a plan: `(1 − damping)·best_response + damping·old`, per step.
pub fn damp(old: &[Vector3<f64>], best_response: &[Vector3<f64>], damping: f64) -> Vec<Vector3<f64>> {
    if damping == 0.0 {
        return best_response.to_vec();
    }
    old.iter().zip(best_response).map(|(o, b)| b * (1.0 - damping) + o * damping).collect()
}
