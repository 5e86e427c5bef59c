//! `[reward]`: the one-step reward's weights (DESIGN §10).

use brswarm_game::RewardParams;
use serde::{Deserialize, Serialize};

/// `[reward]`: weights of the one-step reward. Every penalty is per step; all are
/// finite and ≥ 0.
///
/// # Example
/// ```
/// let r = brswarm_config::RewardConfig::default();
/// assert_eq!(r.goal_weight, 100.0);
/// assert_eq!(r.collision_penalty, 1000.0);
/// assert_eq!(r.collision_radius_m, 1.0);
/// assert_eq!(r.obstacle_penalty, 1000.0);
/// assert_eq!(r.bounds_penalty, 1000.0);
/// assert_eq!(r.floor_penalty, 1000.0);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// `reward.goal_weight`: goal term −w·‖p − g‖ per step (1/m). Default 100.0.
    pub goal_weight: f64,
    /// `reward.collision_penalty`: penalty per step per other agent within
    /// `collision_radius_m`. Default 1000.0.
    pub collision_penalty: f64,
    /// `reward.collision_radius_m`: radius of the step-shaped collision penalty, centre to
    /// centre (m). Default 1.0 (not the safety distance: see DESIGN §10).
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

impl Default for RewardConfig {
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

impl RewardConfig {
    /// The game core's reward parameters.
    pub fn params(&self) -> RewardParams {
        RewardParams {
            goal_weight: self.goal_weight,
            collision_penalty: self.collision_penalty,
            collision_radius_m: self.collision_radius_m,
            obstacle_penalty: self.obstacle_penalty,
            bounds_penalty: self.bounds_penalty,
            floor_penalty: self.floor_penalty,
        }
    }
}
