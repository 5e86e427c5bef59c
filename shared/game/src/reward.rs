//! The one-step reward r_i(p_k, others_k) and the utility U_i = Σ_k r_i.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::Scenario;

/// Weights of the one-step reward; every penalty is per step. In a run config they are
/// the `[reward]` section, each field the key `reward.<field>`, every value finite and ≥ 0.
///
/// # Example
/// ```
/// let r = brswarm_game::RewardParams::default();
/// assert_eq!(r.goal_weight, 100.0);
/// assert_eq!(r.collision_penalty, 1000.0);
/// assert_eq!(r.collision_radius_m, 1.0);
/// assert_eq!(r.obstacle_penalty, 1000.0);
/// assert_eq!(r.bounds_penalty, 1000.0);
/// assert_eq!(r.floor_penalty, 1000.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardParams {
    /// `reward.goal_weight`: goal term −w·‖p − g‖ per step (1/m). Default 100.0.
    pub goal_weight: f64,
    /// `reward.collision_penalty`: penalty per step per other agent whose predicted
    /// position is within `collision_radius_m`. Default 1000.0.
    pub collision_penalty: f64,
    /// `reward.collision_radius_m`: radius of the step-shaped collision penalty, centre to
    /// centre (m). Default 1.0 (not the safety distance `game.safety_distance_m`).
    pub collision_radius_m: f64,
    /// `reward.obstacle_penalty`: penalty per step inside an obstacle inflated by half the
    /// agent size. Default 1000.0.
    pub obstacle_penalty: f64,
    /// `reward.bounds_penalty`: penalty per step outside the workspace shrunk by half the
    /// agent size. Default 1000.0.
    pub bounds_penalty: f64,
    /// `reward.floor_penalty`: penalty per step below the floor. Default 1000.0.
    pub floor_penalty: f64,
}

impl Default for RewardParams {
    fn default() -> Self {
        Self {
            goal_weight: 100.0,
            collision_penalty: 1000.0,
            collision_radius_m: 1.0,
            obstacle_penalty: 1000.0,
            bounds_penalty: 1000.0,
            floor_penalty: 1000.0,
        }
    }
}

/// The reward compiled for the sampling kernel: f32 boxes already inflated (obstacles)
/// or shrunk (bounds) by half the agent size.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardModel {
    /// The weights.
    pub params: RewardParams,
    /// Obstacles inflated by half the agent size, `[min xyz, max xyz]`.
    pub obstacles: Vec<[f32; 6]>,
    /// Bounds shrunk by half the agent size, if any.
    pub bounds: Option<[f32; 6]>,
    /// Floor height (m), if any.
    pub floor_z_m: Option<f32>,
}

impl RewardModel {
    /// Compiles the reward of `scenario` with weights `params`.
    pub fn new(scenario: &Scenario, params: RewardParams) -> Self {
        let half = scenario.agent_size_m / 2.0;
        Self {
            params,
            obstacles: scenario.obstacles.iter().map(|o| o.inflated(half).to_f32()).collect(),
            bounds: scenario.bounds.map(|b| b.inflated(-half).to_f32()),
            floor_z_m: scenario.floor_z_m.map(|f| f as f32),
        }
    }

    /// The reward terms that do not depend on other agents (goal, obstacles, bounds,
    /// floor) at position `p` with goal `g`, in f32 as the kernel computes them.
    #[inline(always)]
    pub fn static_terms(&self, p: [f32; 3], g: [f32; 3]) -> f32 {
        let (dx, dy, dz) = (p[0] - g[0], p[1] - g[1], p[2] - g[2]);
        let mut r = -(self.params.goal_weight as f32) * (dx * dx + dy * dy + dz * dz).sqrt();
        for o in &self.obstacles {
            if p[0] > o[0] && p[0] < o[3] && p[1] > o[1] && p[1] < o[4] && p[2] > o[2] && p[2] < o[5] {
                r -= self.params.obstacle_penalty as f32;
            }
        }
        if let Some(b) = &self.bounds
            && (p[0] < b[0] || p[0] > b[3] || p[1] < b[1] || p[1] > b[4] || p[2] < b[2] || p[2] > b[5])
        {
            r -= self.params.bounds_penalty as f32;
        }
        if let Some(f) = self.floor_z_m
            && p[2] < f
        {
            r -= self.params.floor_penalty as f32;
        }
        r
    }

    /// The one-step reward at `p` (m) with goal `g` against the others' positions at
    /// the same step, in f64 (reference for tests and analysis).
    pub fn reward(&self, p: &Vector3<f64>, g: &Vector3<f64>, others: &[Vector3<f64>]) -> f64 {
        let pf = [p.x as f32, p.y as f32, p.z as f32];
        let gf = [g.x as f32, g.y as f32, g.z as f32];
        let r2 = self.params.collision_radius_m * self.params.collision_radius_m;
        let near = others.iter().filter(|o| (*o - p).norm_squared() < r2).count();
        f64::from(self.static_terms(pf, gf)) - self.params.collision_penalty * near as f64
    }

    /// The utility U = Σ_k r(p_k) of a trajectory `traj` (positions after each action)
    /// against the others' predicted trajectories (`others[j][k]`).
    pub fn utility(&self, traj: &[Vector3<f64>], g: &Vector3<f64>, others: &[&[Vector3<f64>]]) -> f64 {
        traj.iter()
            .enumerate()
            .map(|(k, p)| {
                let at_k: Vec<Vector3<f64>> = others.iter().map(|o| o[k]).collect();
                self.reward(p, g, &at_k)
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Aabb, Scenario};
    use proptest::prelude::*;

    fn model() -> RewardModel {
        let mut s = Scenario::swap(2, 4.0, 0.3, 0.1, 100);
        s.obstacles.push(Aabb::new(Vector3::new(-0.5, -0.5, 0.0), Vector3::new(0.5, 0.5, 1.0)));
        s.bounds = Some(Aabb::new(Vector3::new(-3.0, -3.0, 0.0), Vector3::new(3.0, 3.0, 2.0)));
        RewardModel::new(&s, RewardParams::default())
    }

    proptest! {
        #[test]
        fn reward_falls_with_goal_distance(d1 in 0.0..5.0f64, extra in 0.01..5.0f64) {
            let m = RewardModel::new(&Scenario::swap(2, 4.0, 0.3, 0.1, 100), RewardParams::default());
            let g = Vector3::new(0.0, 10.0, 1.0);
            let near = m.reward(&(g + Vector3::new(d1, 0.0, 0.0)), &g, &[]);
            let far = m.reward(&(g + Vector3::new(d1 + extra, 0.0, 0.0)), &g, &[]);
            prop_assert!(far < near);
        }

        #[test]
        fn more_agents_nearby_never_raise_the_reward(n in 0usize..6, d in 0.0..2.0f64) {
            let m = model();
            let p = Vector3::new(2.0, 2.0, 1.0);
            let g = Vector3::new(-2.0, -2.0, 1.0);
            let mut others: Vec<Vector3<f64>> = (0..n).map(|i| p + Vector3::new(d, 0.0, 0.1 * i as f64)).collect();
            let r0 = m.reward(&p, &g, &others);
            others.push(p + Vector3::new(0.0, d, 0.0));
            prop_assert!(m.reward(&p, &g, &others) <= r0);
        }
    }

    #[test]
    fn obstacles_bounds_and_floor_are_penalised() {
        let m = model();
        let g = Vector3::new(0.0, 0.0, 1.5);
        let free = m.reward(&Vector3::new(0.0, 0.0, 1.5), &g, &[]);
        assert_eq!(free, 0.0);
        // inside the obstacle inflated by 0.0625 m, at the same goal distance
        let p = Vector3::new(0.0, 0.55, 0.95);
        let inside = m.reward(&p, &g, &[]);
        let goal_term = -100.0 * (p - g).norm();
        assert!((inside - (goal_term - 1000.0)).abs() < 1e-2, "{inside}");
        let below = m.reward(&Vector3::new(2.0, 2.0, -0.1), &Vector3::new(2.0, 2.0, -0.1), &[]);
        assert!(below <= -2000.0 + 1e-3, "outside the bounds and below the floor: {below}");
    }
}
