//! `[workspace]`: the flyable space (also the bridge's geofence) and the floor.

use brswarm_game::Aabb;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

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

    /// The floor height (m), if there is a floor.
    pub fn floor(&self) -> Option<f64> {
        self.has_floor.then_some(self.floor_z_m)
    }
}
