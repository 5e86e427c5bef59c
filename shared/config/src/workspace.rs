//! `[workspace]`: the flyable space (also the bridge's geofence) and the floor.

use brswarm_game::Aabb;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::check::{check, corners};

/// `[workspace]`: bounds for the agents' boxes and the floor.
///
/// # Example
/// ```
/// let w = brswarm_config::WorkspaceConfig::default();
/// assert_eq!(w.min_m, None); // absent: unbounded
/// assert_eq!(w.max_m, None);
/// assert!(w.has_floor);
/// assert_eq!(w.floor_z_m, 0.0);
/// assert_eq!(w.bounds(), None);
/// assert_eq!(w.floor(), Some(0.0));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorkspaceConfig {
    /// `workspace.min_m`: minimum corner `[x, y, z]` of the workspace (m). Give both
    /// corners or neither. Default absent (unbounded).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_m: Option<[f64; 3]>,
    /// `workspace.max_m`: maximum corner `[x, y, z]` of the workspace (m), ≥ `min_m` on
    /// every axis. Default absent (unbounded).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_m: Option<[f64; 3]>,
    /// `workspace.has_floor`: whether there is a floor at `floor_z_m` (rollouts below it
    /// are penalised, executed positions clipped to it). Default true.
    pub has_floor: bool,
    /// `workspace.floor_z_m`: floor height (m); ignored when `has_floor = false`.
    /// Default 0.0.
    pub floor_z_m: f64,
}

impl Default for WorkspaceConfig {
    fn default() -> Self {
        Self { min_m: None, max_m: None, has_floor: true, floor_z_m: 0.0 }
    }
}

impl WorkspaceConfig {
    /// The workspace box, when both corners are given.
    pub fn bounds(&self) -> Option<Aabb> {
        match (self.min_m, self.max_m) {
            (Some(min), Some(max)) => Some(Aabb::new(Vector3::from(min), Vector3::from(max))),
            _ => None,
        }
    }

    /// Checks the section's keys, naming the key, its value and why: both corners or
    /// neither, finite, `max_m` ≥ `min_m`; a finite floor height.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match (&self.min_m, &self.max_m) {
            (Some(min), Some(max)) => corners("workspace.min_m", "workspace.max_m", min, max)?,
            (Some(_), None) => {
                return Err(ConfigError::Missing {
                    key: "workspace.max_m".into(),
                    why: "workspace.min_m is given: give both corners or neither".into(),
                });
            }
            (None, Some(_)) => {
                return Err(ConfigError::Missing {
                    key: "workspace.min_m".into(),
                    why: "workspace.max_m is given: give both corners or neither".into(),
                });
            }
            (None, None) => {}
        }
        check("workspace.floor_z_m", self.floor_z_m, true, "must be finite")
    }

    /// The floor height (m), if there is a floor.
    pub fn floor(&self) -> Option<f64> {
        self.has_floor.then_some(self.floor_z_m)
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::{err, names};

    #[test]
    fn both_corners_ordered_and_a_finite_floor() {
        names(&err("[workspace]\nmin_m = [0, 0, 0]\n", &[]), "workspace.max_m");
        names(&err("[workspace]\nmax_m = [0, 0, 0]\n", &[]), "workspace.min_m");
        let e = err("[workspace]\nmin_m = [0, 0, 0]\nmax_m = [1, -1, 1]\n", &[]);
        names(&e, "workspace.max_m");
        assert!(e.to_string().contains("y: -1.0 < 0.0"), "{e}");
        names(&err("[workspace]\nfloor_z_m = nan\n", &[]), "workspace.floor_z_m");
        assert!(
            RunConfig::from_toml_str("[workspace]\nmin_m = [-3.5, -3.5, 0]\nmax_m = [3.5, 3.5, 2]\n", "ok").is_ok()
        );
    }
}
