//! Where IBR starts in a cycle: a straight line at cycle 0, the last plan advanced after.

use brswarm_game::Profile;
use nalgebra::Vector3;

/// Replaces agent `i`'s plan by "hold at `position`": zero actions, every trajectory
/// point at `position` (m). What the others see of a failed agent.
///
/// # Example
/// ```
/// use brswarm_coordinator::initial_profile::hold;
/// use brswarm_game::Profile;
/// use nalgebra::Vector3;
/// let p0 = Vector3::new(1.0, 2.0, 0.3);
/// let mut p = Profile::straight_to_goals(&[p0], &[Vector3::zeros()], 10, 0.2, 1.0);
/// hold(&mut p, 0, p0, 0.2);
/// assert!(p.actions[0].iter().all(|a| *a == Vector3::zeros()));
/// assert!(p.trajectories[0].iter().all(|q| *q == p0));
/// ```
pub fn hold(profile: &mut Profile, i: usize, position: Vector3<f64>, dt_s: f64) {
    let h = profile.actions.get(i).map_or(0, Vec::len);
    if i < profile.len() {
        profile.set(i, position, vec![Vector3::zeros(); h], dt_s);
    }
}

/// The IBR start of a cycle, for agents at `positions` (m):
///
/// - no previous plan (cycle 0): a straight line to each goal at `speed_mps`
///   ([`Profile::straight_to_goals`]);
/// - otherwise the previous committed plan advanced by `elapsed_s` (the time since its
///   cycle began) and rolled out from the new positions ([`Profile::advanced`]).
///
/// Agents with `active[i] == false` (failed planners) [`hold`] at their position.
///
/// # Example
/// ```
/// use brswarm_coordinator::initial_profile::initial_profile;
/// use nalgebra::Vector3;
/// let starts = [Vector3::new(0.0, 0.0, 0.3), Vector3::new(4.0, 0.0, 0.3)];
/// let goals = [starts[1], starts[0]];
/// let p0 = initial_profile(None, &starts, &goals, &[true, false], 10, 0.2, 1.0);
/// assert!((p0.trajectories[0][0].x - 0.2).abs() < 1e-12); // 1 m/s for 0.2 s
/// assert_eq!(p0.trajectories[1][0], starts[1]); // failed: holds
/// let moved = [Vector3::new(0.1, 0.0, 0.3), starts[1]];
/// let p1 = initial_profile(Some((&p0, 0.1)), &moved, &goals, &[true, false], 10, 0.2, 1.0);
/// assert!((p1.trajectories[0][0].x - 0.3).abs() < 1e-12);
/// ```
pub fn initial_profile(
    previous: Option<(&Profile, f64)>,
    positions: &[Vector3<f64>],
    goals: &[Vector3<f64>],
    active: &[bool],
    horizon: usize,
    dt_s: f64,
    speed_mps: f64,
) -> Profile {
    let mut profile = match previous {
        Some((plan, elapsed_s)) if plan.len() == positions.len() => plan.advanced(positions, elapsed_s, dt_s),
        _ => Profile::straight_to_goals(positions, goals, horizon, dt_s, speed_mps),
    };
    for (i, &a) in active.iter().enumerate() {
        if !a {
            hold(&mut profile, i, positions[i], dt_s);
        }
    }
    profile
}
