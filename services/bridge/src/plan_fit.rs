//! Plan-then-fly: every agent's executed path fitted with one *common* time scale.
//!
//! A plan that avoids collisions by timing stays synchronised only if every agent's
//! trajectory is slowed down by the same factor: the largest any agent needs to respect
//! `bridge.max_speed_mps` / `bridge.max_accel_mps2`. (A minimum-snap fit with every
//! duration stretched by `s` is the original fit with time stretched by `s`, so the
//! agents still meet the same points at the same scaled times.)

use nalgebra::Vector3;

use crate::{MAX_PIECES, PiecewisePoly, TrajectoryError, min_snap, thin_waypoints};

/// Samples per piece when looking for a trajectory's speed and acceleration peaks.
pub const PEAK_SAMPLES_PER_PIECE: usize = 100;

/// Margin on the time scale when a fit is too fast (1 %).
pub const STRETCH_MARGIN: f64 = 1.01;

/// Why a plan could not be fitted: the agent and the trajectory error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("agent {agent}: {source}")]
pub struct PlanFitError {
    /// The agent's name.
    pub agent: String,
    /// What went wrong.
    #[source]
    pub source: TrajectoryError,
}

/// Every agent's trajectory, on one time scale.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedPlan {
    /// One trajectory per agent, in agent order.
    pub trajectories: Vec<PiecewisePoly>,
    /// The factor every agent's time was stretched by (1 when none needed it; else the
    /// largest factor any agent needed, times [`STRETCH_MARGIN`]).
    pub stretch: f64,
    /// The factor each agent alone would have needed (≤ 1: none), in agent order.
    pub needed: Vec<f64>,
}

/// The factor by which time must be stretched for `traj` to respect `max_speed_mps`
/// (m/s) and `max_accel_mps2` (m/s²): speeds scale with 1/s, accelerations with 1/s².
/// At most 1 when it already does.
pub fn stretch_needed(traj: &PiecewisePoly, max_speed_mps: f64, max_accel_mps2: f64) -> f64 {
    let p = traj.peaks(PEAK_SAMPLES_PER_PIECE);
    (p.speed_mps.0 / max_speed_mps).max((p.accel_mps2.0 / max_accel_mps2).sqrt())
}

/// Fits every agent's path (`paths[i]`: its positions every `dt_s` s, m) with a
/// minimum-snap trajectory of pieces of about `piece_s` s, then stretches *all* of them
/// by the largest factor any agent needs to respect the limits (see [`FittedPlan`]).
///
/// Errors name the agent (`names[i]`): too few points, too many pieces for the
/// Crazyflie, a singular fit, or a limit still exceeded after the stretch.
///
/// # Example
/// ```
/// use brswarm_bridge::fit_plan;
/// use nalgebra::Vector3;
/// // Agent a flies 2 m in 1 s (too fast for 1.5 m/s), agent b 0.5 m.
/// let a: Vec<_> = (0..=5).map(|k| Vector3::new(0.4 * k as f64, 0.0, 0.5)).collect();
/// let b: Vec<_> = (0..=5).map(|k| Vector3::new(0.0, 1.0 + 0.1 * k as f64, 0.5)).collect();
/// let plan = fit_plan(&["a".into(), "b".into()], &[a, b], 0.2, 0.4, 1.5, 3.0).unwrap();
/// assert!(plan.stretch > 1.0 && plan.needed[1] < plan.needed[0]);
/// // one time scale: both last as long
/// assert_eq!(plan.trajectories[0].duration_s(), plan.trajectories[1].duration_s());
/// ```
pub fn fit_plan(
    names: &[String],
    paths: &[Vec<Vector3<f64>>],
    dt_s: f64,
    piece_s: f64,
    max_speed_mps: f64,
    max_accel_mps2: f64,
) -> Result<FittedPlan, PlanFitError> {
    let err =
        |i: usize, source| PlanFitError { agent: names.get(i).cloned().unwrap_or_else(|| format!("{i}")), source };
    let mut fits = Vec::with_capacity(paths.len());
    for (i, path) in paths.iter().enumerate() {
        let (waypoints, durations) = thin_waypoints(path, dt_s, piece_s);
        if durations.len() > MAX_PIECES {
            return Err(err(i, TrajectoryError::TooManyPieces { pieces: durations.len(), max: MAX_PIECES }));
        }
        let traj = min_snap(&waypoints, &durations).map_err(|e| err(i, e))?;
        fits.push((waypoints, durations, traj));
    }
    let needed: Vec<f64> = fits.iter().map(|(_, _, t)| stretch_needed(t, max_speed_mps, max_accel_mps2)).collect();
    let worst = needed.iter().copied().fold(0.0, f64::max);
    let stretch = if worst > 1.0 { worst * STRETCH_MARGIN } else { 1.0 };
    let mut trajectories = Vec::with_capacity(fits.len());
    for (i, (waypoints, durations, traj)) in fits.into_iter().enumerate() {
        let traj = if stretch > 1.0 {
            let slower: Vec<f64> = durations.iter().map(|d| d * stretch).collect();
            min_snap(&waypoints, &slower).map_err(|e| err(i, e))?
        } else {
            traj
        };
        traj.check_limits(max_speed_mps, max_accel_mps2).map_err(|e| err(i, e))?;
        trajectories.push(traj);
    }
    Ok(FittedPlan { trajectories, stretch, needed })
}
