//! Axis-aligned boxes: static obstacles and workspace bounds.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// An axis-aligned box given by its minimum and maximum corners, in metres.
///
/// Used for static obstacles and for the workspace bounds.
///
/// # Example
/// ```
/// use brswarm_game::Aabb;
/// use nalgebra::Vector3;
/// let b = Aabb::new(Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 2.0, 1.5));
/// assert!(b.contains(&Vector3::new(0.5, 1.0, 1.0)));
/// assert!(!b.contains(&Vector3::new(0.5, 1.0, 1.6)));
/// assert_eq!(b.inflated(0.25).min.x, -0.25);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Minimum corner (m).
    pub min: Vector3<f64>,
    /// Maximum corner (m).
    pub max: Vector3<f64>,
}

impl Aabb {
    /// A box from its two corners (m). The caller guarantees `min <= max` per axis;
    /// [`Aabb::is_valid`] checks it.
    pub fn new(min: Vector3<f64>, max: Vector3<f64>) -> Self {
        Self { min, max }
    }

    /// True when `min <= max` on every axis and all coordinates are finite.
    pub fn is_valid(&self) -> bool {
        (0..3).all(|a| self.min[a].is_finite() && self.max[a].is_finite() && self.min[a] <= self.max[a])
    }

    /// True when `p` lies inside or on the boundary.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|a| p[a] >= self.min[a] && p[a] <= self.max[a])
    }

    /// True when `p` lies strictly inside (not on the boundary).
    pub fn contains_strictly(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|a| p[a] > self.min[a] && p[a] < self.max[a])
    }

    /// The box grown by `margin_m` on every side (shrunk for a negative margin).
    pub fn inflated(&self, margin_m: f64) -> Self {
        let d = Vector3::repeat(margin_m);
        Self { min: self.min - d, max: self.max + d }
    }

    /// Size along each axis (m).
    pub fn extent(&self) -> Vector3<f64> {
        self.max - self.min
    }

    /// Centre of the box (m).
    pub fn center(&self) -> Vector3<f64> {
        (self.min + self.max) * 0.5
    }

    /// The box as `[min_x, min_y, min_z, max_x, max_y, max_z]` in f32, for the sampling kernel.
    pub fn to_f32(&self) -> [f32; 6] {
        [
            self.min.x as f32,
            self.min.y as f32,
            self.min.z as f32,
            self.max.x as f32,
            self.max.y as f32,
            self.max.z as f32,
        ]
    }
}
