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

    /// The start of a cycle that begins `elapsed_s` after this profile was planned: every
    /// plan advanced in time and rolled out from the agents' new `positions` (m).
    ///
    /// A plan is piecewise constant: action k (m/s) holds over [k·dt, (k+1)·dt), the last
    /// action beyond the horizon. Step k of the advanced plan covers
    /// [elapsed + k·dt, elapsed + (k+1)·dt) of the old one, and its action is the old
    /// action resampled over that interval (its time average, so the advanced plan moves
    /// the agent exactly as far as the old one did over the same time). When `elapsed_s`
    /// is a multiple of `dt_s` this is a shift by whole steps; `elapsed_s = dt_s` is
    /// [`Self::shifted`]. The stack needs the general case because its cycle (0.1 s) is
    /// shorter than the game's step (0.2 s). A negative or non-finite `elapsed_s`, or a
    /// non-positive `dt_s`, advances by nothing.
    ///
    /// # Example
    /// ```
    /// use brswarm_game::Profile;
    /// use nalgebra::Vector3;
    /// let x = |v: f64| Vector3::new(v, 0.0, 0.0);
    /// let p = Profile { actions: vec![vec![x(1.0), x(0.0), x(0.5)]], trajectories: vec![vec![x(0.0); 3]] };
    /// // Half a step (0.1 s of 0.2 s steps) later: each action averages two old ones.
    /// let a = p.advanced(&[x(0.1)], 0.1, 0.2);
    /// assert_eq!(a.actions[0], vec![x(0.5), x(0.25), x(0.5)]);
    /// assert!((a.trajectories[0][0].x - 0.2).abs() < 1e-12); // where the old plan was at 0.3 s
    /// ```
    pub fn advanced(&self, positions: &[Vector3<f64>], elapsed_s: f64, dt_s: f64) -> Self {
        let shift = if dt_s > 0.0 && elapsed_s.is_finite() && elapsed_s > 0.0 { elapsed_s / dt_s } else { 0.0 };
        // Whole steps and the fraction of the next one; snap float noise (0.2 / 0.2 · 3 …).
        let mut whole = shift.floor();
        let mut frac = shift - whole;
        if frac > 1.0 - 1e-9 {
            whole += 1.0;
            frac = 0.0;
        } else if frac < 1e-9 {
            frac = 0.0;
        }
        let whole = if whole < usize::MAX as f64 { whole as usize } else { usize::MAX };
        let actions: Vec<Vec<Vector3<f64>>> = self
            .actions
            .iter()
            .map(|a| {
                let Some(last) = a.len().checked_sub(1) else { return Vec::new() };
                let at = |j: usize| a[j.min(last)];
                (0..a.len())
                    .map(|k| {
                        let j = whole.saturating_add(k);
                        if frac == 0.0 { at(j) } else { at(j) * (1.0 - frac) + at(j.saturating_add(1)) * frac }
                    })
                    .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Profile {
        let starts = [Vector3::new(0.0, 0.0, 0.3), Vector3::new(2.0, 1.0, 0.3)];
        let actions = vec![
            (0..10).map(|k| Vector3::new(1.0 - 0.1 * k as f64, 0.05 * k as f64, 0.0)).collect::<Vec<_>>(),
            (0..10).map(|k| Vector3::new(-0.5, 0.0, if k % 2 == 0 { 0.2 } else { -0.2 })).collect::<Vec<_>>(),
        ];
        let trajectories = actions.iter().zip(&starts).map(|(a, s)| dynamics::rollout(*s, a, 0.2)).collect();
        Profile { actions, trajectories }
    }

    /// Where plan `a` from `start` is at time `t` (s), holding the last action beyond it.
    fn position_at(start: Vector3<f64>, a: &[Vector3<f64>], dt: f64, t: f64) -> Vector3<f64> {
        let mut p = start;
        let mut clock = 0.0;
        let mut k = 0;
        while clock < t - 1e-12 {
            let step = dt.min(t - clock);
            p += a[k.min(a.len() - 1)] * step;
            clock += step;
            k += 1;
        }
        p
    }

    #[test]
    fn advancing_by_one_step_is_shifting() {
        let p = plan();
        let positions = [Vector3::new(0.2, 0.0, 0.3), Vector3::new(1.9, 1.0, 0.35)];
        assert_eq!(p.advanced(&positions, 0.2, 0.2), p.shifted(&positions, 0.2));
        // float noise in elapsed / dt does not change the whole-step shift
        assert_eq!(p.advanced(&positions, 0.6, 0.2), p.advanced(&positions, 0.6000000000001, 0.2));
        assert_eq!(p.advanced(&positions, 0.6, 0.2).actions[0][0], p.actions[0][3]);
    }

    #[test]
    fn advancing_by_nothing_keeps_the_actions() {
        let p = plan();
        let starts = [p.trajectories[0][0] - p.actions[0][0] * 0.2, p.trajectories[1][0] - p.actions[1][0] * 0.2];
        for elapsed in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let a = p.advanced(&starts, elapsed, 0.2);
            assert_eq!(a.actions, p.actions, "{elapsed}");
            for (t, u) in a.trajectories.iter().zip(&p.trajectories) {
                for (x, y) in t.iter().zip(u) {
                    assert!((x - y).norm() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn half_a_step_follows_the_old_trajectory() {
        // From where the old plan is at 0.1 s, the advanced plan passes through the old
        // plan's positions at 0.1 s + (k + 1)·0.2 s.
        let p = plan();
        let dt = 0.2;
        for elapsed in [0.1, 0.3, 0.05] {
            let starts: Vec<Vector3<f64>> = (0..2)
                .map(|i| position_at(p.trajectories[i][0] - p.actions[i][0] * dt, &p.actions[i], dt, elapsed))
                .collect();
            let a = p.advanced(&starts, elapsed, dt);
            for i in 0..2 {
                let start = p.trajectories[i][0] - p.actions[i][0] * dt;
                for k in 0..10 {
                    let expected = position_at(start, &p.actions[i], dt, elapsed + (k + 1) as f64 * dt);
                    assert!((a.trajectories[i][k] - expected).norm() < 1e-9, "{elapsed} {i} {k}");
                }
            }
        }
        let a = p.advanced(&[Vector3::zeros(), Vector3::zeros()], 0.1, dt);
        assert!((a.actions[0][0] - (p.actions[0][0] + p.actions[0][1]) * 0.5).norm() < 1e-12);
        assert_eq!(a.actions[0][9], p.actions[0][9], "the last action is held beyond the horizon");
    }

    #[test]
    fn empty_plans_stay_empty() {
        let p = Profile { actions: vec![Vec::new()], trajectories: vec![Vec::new()] };
        let a = p.advanced(&[Vector3::zeros()], 0.1, 0.2);
        assert!(a.actions[0].is_empty() && a.trajectories[0].is_empty());
    }
}
