//! A scripted path: where a body the simulation drives (an intruder, a walking person) is
//! at any time, moving along waypoints at a constant speed.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Waypoints flown in order at a constant speed, starting after a delay; the body waits
/// at the first waypoint before `start_s` and stays at the last one after the end.
///
/// # Example
/// ```
/// use brswarm_game::ScriptedPath;
/// use nalgebra::Vector3;
/// let p = ScriptedPath {
///     waypoints_m: vec![Vector3::new(0.0, 0.0, 0.3), Vector3::new(2.0, 0.0, 0.3), Vector3::new(2.0, 1.0, 0.3)],
///     speed_mps: 0.5,
///     start_s: 1.0,
/// };
/// assert_eq!(p.position_at(0.0), Vector3::new(0.0, 0.0, 0.3)); // waiting
/// assert!((p.position_at(3.0) - Vector3::new(1.0, 0.0, 0.3)).norm() < 1e-12);
/// assert!((p.position_at(5.0) - Vector3::new(2.0, 0.0, 0.3)).norm() < 1e-12);
/// assert!((p.position_at(6.0) - Vector3::new(2.0, 0.5, 0.3)).norm() < 1e-12);
/// assert!((p.position_at(99.0) - Vector3::new(2.0, 1.0, 0.3)).norm() < 1e-12);
/// assert!((p.duration_s() - 7.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScriptedPath {
    /// The waypoints (m), at least one.
    pub waypoints_m: Vec<Vector3<f64>>,
    /// The speed along the path (m/s), > 0.
    pub speed_mps: f64,
    /// When the body leaves the first waypoint (s from the start of the run), ≥ 0.
    pub start_s: f64,
}

impl ScriptedPath {
    /// The path's length (m).
    pub fn length_m(&self) -> f64 {
        self.waypoints_m.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// When the body reaches the last waypoint (s from the start of the run).
    pub fn duration_s(&self) -> f64 {
        self.start_s + self.length_m() / self.speed_mps
    }

    /// The position at time `t_s` (s from the start of the run; m). Never panics: an
    /// empty path is at the origin, a non-positive or non-finite speed never leaves the
    /// first waypoint.
    pub fn position_at(&self, t_s: f64) -> Vector3<f64> {
        let Some(first) = self.waypoints_m.first() else { return Vector3::zeros() };
        let travelled = if self.speed_mps > 0.0 && self.speed_mps.is_finite() && t_s > self.start_s {
            (t_s - self.start_s) * self.speed_mps
        } else {
            0.0
        };
        let mut left = travelled;
        let mut at = *first;
        for w in self.waypoints_m.windows(2) {
            let leg = (w[1] - w[0]).norm();
            if left <= leg {
                return if leg > 0.0 { w[0] + (w[1] - w[0]) * (left / leg) } else { w[0] };
            }
            left -= leg;
            at = w[1];
        }
        at
    }

    /// The velocity at time `t_s` (m/s): the speed along the current leg, zero while
    /// waiting or after the end.
    pub fn velocity_at(&self, t_s: f64) -> Vector3<f64> {
        const H: f64 = 1e-6;
        (self.position_at(t_s + H) - self.position_at(t_s)) / H
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    proptest! {
        #[test]
        fn the_body_never_moves_faster_than_its_speed_and_ends_at_the_last_waypoint(
            points in proptest::collection::vec((-5.0f64..5.0, -5.0f64..5.0, 0.0f64..2.0), 1..6),
            speed in 0.05f64..2.0,
            start in 0.0f64..3.0,
            t in 0.0f64..30.0,
            dt in 0.001f64..0.5,
        ) {
            let p = ScriptedPath { waypoints_m: points.iter().map(|&(x, y, z)| v(x, y, z)).collect(), speed_mps: speed, start_s: start };
            let moved = (p.position_at(t + dt) - p.position_at(t)).norm();
            prop_assert!(moved <= speed * dt + 1e-9, "{moved} > {}", speed * dt);
            let last = *p.waypoints_m.last().unwrap();
            prop_assert!((p.position_at(p.duration_s() + 1.0) - last).norm() < 1e-9);
            prop_assert!((p.position_at(start.min(t)) - p.waypoints_m[0]).norm() < 1e-9);
        }
    }

    #[test]
    fn degenerate_paths_do_not_panic() {
        let empty = ScriptedPath { waypoints_m: vec![], speed_mps: 1.0, start_s: 0.0 };
        assert_eq!(empty.position_at(3.0), Vector3::zeros());
        let still =
            ScriptedPath { waypoints_m: vec![v(1.0, 0.0, 0.0), v(2.0, 0.0, 0.0)], speed_mps: 0.0, start_s: 0.0 };
        assert_eq!(still.position_at(3.0), v(1.0, 0.0, 0.0));
        let v1 = ScriptedPath { waypoints_m: vec![v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0)], speed_mps: 0.5, start_s: 0.0 };
        assert!((v1.velocity_at(1.0) - v(0.5, 0.0, 0.0)).norm() < 1e-6);
    }
}
