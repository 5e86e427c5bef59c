//! `[reward]`: the one-step reward's weights. The section deserialises straight into
//! the game's [`RewardParams`], which documents every key and its default; this file
//! holds its validation.

use brswarm_game::RewardParams;

use crate::ConfigError;
use crate::check::non_negative;

/// Checks the `[reward]` section, naming the key, its value and why: every weight and
/// the collision radius finite and ≥ 0.
///
/// # Example
/// ```
/// use brswarm_game::RewardParams;
/// assert!(brswarm_config::reward::validate(&RewardParams::default()).is_ok());
/// let bad = RewardParams { collision_radius_m: -1.0, ..Default::default() };
/// let e = brswarm_config::reward::validate(&bad).unwrap_err();
/// assert_eq!(e.key(), Some("reward.collision_radius_m"));
/// ```
pub fn validate(r: &RewardParams) -> Result<(), ConfigError> {
    non_negative("reward.goal_weight", r.goal_weight)?;
    non_negative("reward.collision_penalty", r.collision_penalty)?;
    non_negative("reward.collision_radius_m", r.collision_radius_m)?;
    non_negative("reward.obstacle_penalty", r.obstacle_penalty)?;
    non_negative("reward.bounds_penalty", r.bounds_penalty)?;
    non_negative("reward.floor_penalty", r.floor_penalty)
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::rejects;

    #[test]
    fn every_weight_is_finite_and_non_negative() {
        let keys = [
            "goal_weight",
            "collision_penalty",
            "collision_radius_m",
            "obstacle_penalty",
            "bounds_penalty",
            "floor_penalty",
        ];
        for key in keys.map(|k| format!("reward.{k}")) {
            for bad in ["-1", "nan", "inf"] {
                rejects(&[&format!("{key}={bad}")], &key);
            }
            assert!(RunConfig::from_toml_str(&format!("{key} = 0"), "ok").is_ok(), "{key} = 0");
        }
    }
}
