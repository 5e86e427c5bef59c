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
        fn rollout_ends_at_start_plus_sum(p in v3(), a in prop::collection::vec(v3(), 1..20), dt in 0.01..1.0f64) {
            let t = rollout(p, &a, dt);
            let end = a.iter().fold(p, |acc, x| acc + x * dt);
            prop_assert!((t[t.len() - 1] - end).norm() < 1e-9);
        }
    }
}
