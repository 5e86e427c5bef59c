//! Single-integrator dynamics with speed limits: p_{k+1} = p_k + dt·a_k.

use nalgebra::Vector3;

/// Clamps the speed of `a` (m/s) to `[a_min, a_max]`, keeping its direction.
/// A zero action stays zero (it has no direction to scale up).
///
/// # Example
/// ```
/// use brswarm_game::dynamics::clamp_speed;
/// use nalgebra::Vector3;
/// let a = clamp_speed(Vector3::new(3.0, 4.0, 0.0), 0.0, 1.0);
/// assert!((a.norm() - 1.0).abs() < 1e-12);
/// ```
pub fn clamp_speed(a: Vector3<f64>, a_min: f64, a_max: f64) -> Vector3<f64> {
    let s = a.norm();
    if s == 0.0 || !s.is_finite() {
        return Vector3::zeros();
    }
    let target = s.clamp(a_min, a_max);
    if target == s { a } else { a * (target / s) }
}

/// One step of the single integrator: `p + dt·a` (m), with the speed of `a` clamped
/// to `[a_min, a_max]` (m/s) and, when `floor_z_m` is set, z clipped at the floor.
pub fn step(
    p: Vector3<f64>,
    a: Vector3<f64>,
    dt_s: f64,
    a_min: f64,
    a_max: f64,
    floor_z_m: Option<f64>,
) -> Vector3<f64> {
    let mut q = p + clamp_speed(a, a_min, a_max) * dt_s;
    if let Some(f) = floor_z_m {
        q.z = q.z.max(f);
    }
    q
}

/// Rolls `actions` (m/s) out from `start` (m) without limits or floor: the predicted
/// trajectory, positions after each action (length = `actions.len()`).
pub fn rollout(start: Vector3<f64>, actions: &[Vector3<f64>], dt_s: f64) -> Vec<Vector3<f64>> {
    let mut p = start;
    actions
        .iter()
        .map(|a| {
            p += a * dt_s;
            p
        })
        .collect()
}

/// The farthest a body moving at `speed_mps` (m/s) can get from where it is in `dt_s`
/// (s) when its acceleration is at most `max_accel_mps2` (m/s²) and its speed at most
/// `max_speed_mps` (or its current speed, when faster): full acceleration up to the speed
/// limit, then the limit, m. The mocap re-acquisition gate and the bridge's reference
/// gate bound a drone's unobserved motion by it (`docs/safety.md`, "Mocap integrity").
/// Non-finite or negative inputs count as 0, except an infinite limit, which makes the
/// reach infinite (no bound).
///
/// # Example
/// ```
/// use brswarm_game::dynamics::reach_m;
/// assert!((reach_m(0.0, 1.5, 3.0, 0.2) - 0.06).abs() < 1e-12); // ½·3·0.2²
/// // at the speed limit after 0.5 s: 0.375 m, then 1.5 m/s
/// assert!((reach_m(0.0, 1.5, 3.0, 1.0) - (0.375 + 0.75)).abs() < 1e-12);
/// assert!((reach_m(1.5, 1.5, 3.0, 0.1) - 0.15).abs() < 1e-12);
/// assert_eq!(reach_m(0.0, f64::INFINITY, 3.0, 0.1), f64::INFINITY);
/// ```
pub fn reach_m(speed_mps: f64, max_speed_mps: f64, max_accel_mps2: f64, dt_s: f64) -> f64 {
    let clean = |x: f64| if x.is_finite() && x > 0.0 { x } else { 0.0 };
    if max_speed_mps == f64::INFINITY || max_accel_mps2 == f64::INFINITY || dt_s == f64::INFINITY {
        return f64::INFINITY;
    }
    let (v0, t, a) = (clean(speed_mps), clean(dt_s), clean(max_accel_mps2));
    let vmax = clean(max_speed_mps).max(v0);
    let t_up = if a > 0.0 { ((vmax - v0) / a).min(t) } else { t };
    let speeding_up = v0 * t_up + 0.5 * a * t_up * t_up;
    let at_limit = if a > 0.0 { vmax * (t - t_up) } else { v0 * (t - t_up) };
    speeding_up + at_limit
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v3() -> impl Strategy<Value = Vector3<f64>> {
        (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        #[test]
        fn clamped_speed_is_within_limits(a in v3(), lo in 0.0..0.5f64, hi in 0.5..2.0f64) {
            let c = clamp_speed(a, lo, hi);
            let s = c.norm();
            prop_assert!(s <= hi + 1e-9);
            if a.norm() > 0.0 { prop_assert!(s >= lo - 1e-9); }
        }

        #[test]
        fn clamping_keeps_direction(a in v3()) {
            prop_assume!(a.norm() > 1e-6);
            let c = clamp_speed(a, 0.0, 1.0);
            prop_assert!((c.normalize() - a.normalize()).norm() < 1e-9);
        }

        #[test]
        fn a_step_moves_at_most_dt_times_a_max(p in v3(), a in v3(), dt in 0.01..1.0f64) {
            let q = step(p, a, dt, 0.0, 1.0, None);
            prop_assert!((q - p).norm() <= dt * 1.0 + 1e-9);
        }

        #[test]
        fn the_floor_is_never_crossed(p in v3(), a in v3()) {
            let p = Vector3::new(p.x, p.y, p.z.abs());
            let q = step(p, a, 0.2, 0.0, 1.0, Some(0.0));
            prop_assert!(q.z >= 0.0);
        }

        #[test]
        fn reach_grows_with_time_and_bounds_every_limited_motion(
            v0 in 0.0..3.0f64, vmax in 0.1..3.0f64, a in 0.1..10.0f64, t1 in 0.0..2.0f64, t2 in 0.0..2.0f64,
        ) {
            let (lo, hi) = (t1.min(t2), t1.max(t2));
            prop_assert!(reach_m(v0, vmax, a, lo) <= reach_m(v0, vmax, a, hi) + 1e-12);
            prop_assert!(reach_m(v0, vmax, a, hi) <= vmax.max(v0) * hi + 1e-12);
            // a body accelerating straight at the limit (1 ms steps, the trapezoid rule: exact
            // for the speed's ramp, never above the integral at its kink) never gets farther
            let (mut x, mut v, dt) = (0.0f64, v0, 1e-3);
            let steps = (hi / dt) as usize;
            for _ in 0..steps {
                let next = (v + a * dt).min(vmax.max(v0));
                x += 0.5 * (v + next) * dt;
                v = next;
            }
            prop_assert!(x <= reach_m(v0, vmax, a, steps as f64 * dt) + 1e-9, "{x}");
        }

        #[test]
        fn rollout_ends_at_start_plus_sum(p in v3(), a in prop::collection::vec(v3(), 1..20), dt in 0.01..1.0f64) {
            let t = rollout(p, &a, dt);
            let end = a.iter().fold(p, |acc, x| acc + x * dt);
            prop_assert!((t[t.len() - 1] - end).norm() < 1e-9);
        }
    }
}
