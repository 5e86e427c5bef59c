//! When the run is over.

use nalgebra::Vector3;

/// Why the run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// Every agent that is still flying (not failed) is within `game.goal_tolerance_m` of
    /// its goal.
    GoalsReached,
    /// The flight time `game.steps × game.dt_s` has passed.
    FlightTimeOver,
    /// Every planner failed.
    AllFailed,
    /// A `control` Stop or SIGINT/SIGTERM.
    Stopped,
}

impl core::fmt::Display for RunEnd {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::GoalsReached => "every agent reached its goal",
            Self::FlightTimeOver => "the flight time is over",
            Self::AllFailed => "every planner failed",
            Self::Stopped => "stopped",
        })
    }
}

/// Whether the run is over with agents at `positions` (m, from mocap), `elapsed_s` (s)
/// after the first cycle began.
///
/// # Example
/// ```
/// use brswarm_coordinator::{RunEnd, run_end::run_end};
/// use nalgebra::Vector3;
/// let goals = [Vector3::new(1.0, 0.0, 0.3), Vector3::new(-1.0, 0.0, 0.3)];
/// let near = [Vector3::new(0.95, 0.0, 0.3), Vector3::new(0.0, 0.0, 0.3)];
/// assert_eq!(run_end(&near, &goals, &[true, true], 0.1, 3.0, 16.0), None);
/// // agent 1 failed (landing): only agent 0 must arrive
/// assert_eq!(run_end(&near, &goals, &[true, false], 0.1, 3.0, 16.0), Some(RunEnd::GoalsReached));
/// assert_eq!(run_end(&near, &goals, &[true, true], 0.1, 16.0, 16.0), Some(RunEnd::FlightTimeOver));
/// assert_eq!(run_end(&near, &goals, &[false, false], 0.1, 3.0, 16.0), Some(RunEnd::AllFailed));
/// ```
pub fn run_end(
    positions: &[Vector3<f64>],
    goals: &[Vector3<f64>],
    active: &[bool],
    goal_tolerance_m: f64,
    elapsed_s: f64,
    flight_time_s: f64,
) -> Option<RunEnd> {
    if !active.iter().any(|a| *a) {
        return Some(RunEnd::AllFailed);
    }
    let arrived = positions.iter().zip(goals).zip(active).all(|((p, g), a)| !a || (p - g).norm() <= goal_tolerance_m);
    if arrived {
        Some(RunEnd::GoalsReached)
    } else if elapsed_s >= flight_time_s {
        Some(RunEnd::FlightTimeOver)
    } else {
        None
    }
}
