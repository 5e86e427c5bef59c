//! One agent's committed plan as timed knots.

use brswarm_msgs::Plan;
use nalgebra::Vector3;

use crate::{PlanError, Setpoint};

/// One agent's expected trajectory from a [`Plan`], as positions at known times:
/// `points[k]` is where the agent should be at `t0_s + k·dt_s`, `points[0]` the snapshot
/// position the plan starts from.
///
/// In the plan message `trajectories[i].points[k]` is p_{k+1} (after action k) and the
/// snapshot position is implicit: it is recovered as p_0 = p_1 − dt·a_0 (exact, the
/// trajectory is the rollout of the actions). The times are the plan's
/// `snapshot_mono_ns` plus multiples of `game.dt_s`.
///
/// # Example
/// ```
/// use brswarm_bridge::PlanTrack;
/// use brswarm_msgs::Plan;
/// let mut plan = Plan { n_agents: 1, horizon: 2, snapshot_mono_ns: 1_000_000_000, ..Plan::ZERO };
/// plan.actions[0].actions[0] = [1.0, 0.0, 0.0];
/// plan.actions[0].actions[1] = [1.0, 0.0, 0.0];
/// plan.trajectories[0].points[0] = [1.2, 0.0, 0.3];
/// plan.trajectories[0].points[1] = [1.4, 0.0, 0.3];
/// let track = PlanTrack::from_plan(&plan, 0, 0.2, 1.0).unwrap();
/// assert_eq!(track.len(), 3);
/// assert!((track.points[0].x - 1.0).abs() < 1e-12); // the snapshot position
/// assert!((track.knot_time_s(2) - 1.4).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct PlanTrack {
    /// Time of `points[0]` (the plan's snapshot), s on the bridge clock.
    pub t0_s: f64,
    /// Time between points, s (`game.dt_s`).
    pub dt_s: f64,
    /// Positions p_0..p_H, m.
    pub points: Vec<Vector3<f64>>,
}

impl PlanTrack {
    /// Agent `agent`'s track in `plan`, with `dt_s` between points and the snapshot at
    /// `t0_s` (bridge clock).
    ///
    /// Errors when the agent is not in the plan, its horizon is 0, `dt_s` is not
    /// positive, or a point or action is not finite.
    pub fn from_plan(plan: &Plan, agent: usize, dt_s: f64, t0_s: f64) -> Result<Self, PlanError> {
        if agent >= plan.agent_count() {
            return Err(PlanError::MissingAgent { agent, n_agents: plan.agent_count() });
        }
        let horizon = plan.horizon_steps();
        if horizon == 0 {
            return Err(PlanError::EmptyHorizon { agent });
        }
        if !(dt_s.is_finite() && dt_s > 0.0 && t0_s.is_finite()) {
            return Err(PlanError::BadTiming { dt_s, t0_s });
        }
        let v = |p: [f64; 3]| Vector3::new(p[0], p[1], p[2]);
        let trajectory = &plan.trajectories[agent].points[..horizon];
        let a0 = v(plan.actions[agent].actions[0]);
        let mut points = Vec::with_capacity(horizon + 1);
        points.push(v(trajectory[0]) - a0 * dt_s);
        points.extend(trajectory.iter().map(|p| v(*p)));
        if let Some(step) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(PlanError::NonFinite { agent, step });
        }
        Ok(Self { t0_s, dt_s, points })
    }

    /// Number of points (H + 1).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Time of point `k`, s.
    pub fn knot_time_s(&self, k: usize) -> f64 {
        self.t0_s + k as f64 * self.dt_s
    }

    /// The full state at point `k` the reference passes through: the position, and
    /// velocity and acceleration from central differences of the neighbours (one-sided
    /// velocity and zero acceleration at the first point; the last point is a stop:
    /// zero velocity and acceleration). `k` past the end gives the last point.
    pub fn knot(&self, k: usize) -> Setpoint {
        let n = self.points.len();
        let Some(last) = n.checked_sub(1) else {
            return Setpoint::hover(Vector3::zeros());
        };
        let k = k.min(last);
        let p = self.points[k];
        if k == last {
            return Setpoint::hover(p);
        }
        let dt = self.dt_s;
        if k == 0 {
            let velocity_m_s = (self.points[1] - p) / dt;
            return Setpoint { velocity_m_s, ..Setpoint::hover(p) };
        }
        let (prev, next) = (self.points[k - 1], self.points[k + 1]);
        Setpoint {
            position_m: p,
            velocity_m_s: (next - prev) / (2.0 * dt),
            acceleration_m_s2: (next - p * 2.0 + prev) / (dt * dt),
        }
    }
}

#[cfg(test)]
mod tests;
