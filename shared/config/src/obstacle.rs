//! `[[obstacles]]`: static axis-aligned boxes.

use brswarm_game::Aabb;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::check::corners;

/// One `[[obstacles]]` entry: a static axis-aligned box (not inflated; the game inflates
/// it by half the agent size). In keys it is `obstacles.<n>`, n from 0 in file order.
///
/// # Example
/// ```
/// let o: brswarm_config::ObstacleConfig =
///     toml::from_str("min_m = [0, 0, 0]\nmax_m = [1, 1, 1.5]").unwrap();
/// assert_eq!(o.name, None);
/// assert_eq!(o.aabb().extent().z, 1.5);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleConfig {
    /// `obstacles.<n>.name`: a name for messages and plots. Optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `obstacles.<n>.min_m`: minimum corner `[x, y, z]` (m). Required.
    pub min_m: [f64; 3],
    /// `obstacles.<n>.max_m`: maximum corner `[x, y, z]` (m), ≥ `min_m` on every axis.
    /// Required.
    pub max_m: [f64; 3],
}

impl ObstacleConfig {
    /// The obstacle as a box.
    pub fn aabb(&self) -> Aabb {
        Aabb::new(Vector3::from(self.min_m), Vector3::from(self.max_m))
    }

    /// Checks the entry as `obstacles.<n>`, naming the key, its value and why: both
    /// corners finite, `max_m` ≥ `min_m` on every axis.
    pub fn validate(&self, n: usize) -> Result<(), ConfigError> {
        corners(&format!("obstacles.{n}.min_m"), &format!("obstacles.{n}.max_m"), &self.min_m, &self.max_m)
    }

    /// `obstacle 1 (box2)` or `obstacle 1`, for messages.
    pub fn label(&self, n: usize) -> String {
        match &self.name {
            Some(name) => format!("obstacle {n} ({name})"),
            None => format!("obstacle {n}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::{err, names};

    #[test]
    fn corners_are_finite_and_ordered() {
        let e = err(
            "[[obstacles]]\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1]\n[[obstacles]]\nmin_m = [0, 0, 2]\nmax_m = [1, 1, 1]\n",
            &[],
        );
        names(&e, "obstacles.1.max_m");
        assert!(e.to_string().contains("z: 1.0 < 2.0"), "{e}");
        names(&err("[[obstacles]]\nmin_m = [0, 0, 0]\n", &[]), "obstacles.0.max_m");
        names(&err("[[obstacles]]\nmin_m = [0, 0, 0]\nmax_m = [1, 1, inf]\n", &[]), "obstacles.0.max_m");
        assert!(RunConfig::from_toml_str("[[obstacles]]\nmin_m = [0, 0, 0]\nmax_m = [0.5, 0.5, 1]\n", "ok").is_ok());
    }
}
