use nalgebra::Vector3;
use proptest::prelude::*;

use super::*;

fn waypoints_strategy() -> impl Strategy<Value = (Vec<Vector3<f64>>, Vec<f64>)> {
    (2usize..10).prop_flat_map(|m| {
        (
            proptest::collection::vec((-2.0..2.0f64, -2.0..2.0f64, 0.2..1.8f64), m),
            proptest::collection::vec(0.3..2.0f64, m - 1),
        )
            .prop_map(|(w, d)| (w.into_iter().map(|(x, y, z)| Vector3::new(x, y, z)).collect(), d))
    })
}

/// Coefficients (c_0 first, degree 8) of h(t) = t^4 (T - t)^4 / T^8: zero with
/// derivatives 1..3 at both ends of a piece, so adding it keeps waypoints, rest and C3
/// knots.
fn bump(t_end: f64) -> [f64; 9] {
    let binom = [1.0, 4.0, 6.0, 4.0, 1.0];
    let mut c = [0.0; 9];
    for k in 0..=4 {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        c[4 + k] = binom[k] * sign * t_end.powi(4 - k as i32) / t_end.powi(8);
    }
    c
}

fn d4(c: &[f64], t: f64) -> f64 {
    (4..c.len()).map(|j| (j * (j - 1) * (j - 2) * (j - 3)) as f64 * c[j] * t.powi(j as i32 - 4)).sum()
}

/// The integral of |snap|^2 by Simpson's rule (200 intervals per piece), with
/// `eps * bump` added to piece `piece`, axis `axis`.
fn snap_cost(traj: &PiecewisePoly, piece: usize, axis: usize, eps: f64) -> f64 {
    let mut cost = 0.0;
    for (i, p) in traj.pieces.iter().enumerate() {
        let n = 200;
        let h = p.duration_s / n as f64;
        let b = bump(p.duration_s);
        for s in 0..=n {
            let t = s as f64 * h;
            let w = if s == 0 || s == n {
                1.0
            } else if s % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let v: f64 = (0..3)
                .map(|a| {
                    let extra = if i == piece && a == axis { eps * d4(&b, t) } else { 0.0 };
                    (poly_eval(&p.coeffs[a], t, 4) + extra).powi(2)
                })
                .sum();
            cost += w * v * h / 3.0;
        }
    }
    cost
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Passes through every waypoint, at rest at both ends, C⁶ at the knots.
    #[test]
    fn passes_through_waypoints_smoothly((w, d) in waypoints_strategy()) {
        let traj = min_snap(&w, &d).unwrap();
        prop_assert_eq!(traj.pieces.len(), w.len() - 1);
        let mut t = 0.0;
        for (i, p) in w.iter().enumerate() {
            prop_assert!((traj.position(t) - p).norm() < 1e-6, "waypoint {} missed by {}", i, (traj.position(t) - p).norm());
            if i < d.len() { t += d[i]; }
        }
        for k in 1..4 {
            prop_assert!(traj.derivative(0.0, k).norm() < 1e-6);
            prop_assert!(traj.derivative(traj.duration_s(), k).norm() < 1e-5);
        }
        for i in 1..traj.pieces.len() {
            let (a, b) = (&traj.pieces[i - 1], &traj.pieces[i]);
            for k in 0..=6 {
                for axis in 0..3 {
                    let l = poly_eval(&a.coeffs[axis], a.duration_s, k);
                    let r = poly_eval(&b.coeffs[axis], 0.0, k);
                    prop_assert!((l - r).abs() < 1e-5 * (1.0 + l.abs()), "knot {} derivative {}: {} vs {}", i, k, l, r);
                }
            }
        }
    }

    /// The limit check agrees with a dense independent sampling: it accepts limits at
    /// the true peaks (plus a margin), rejects limits 10 % below them, and the timescale
    /// it suggests makes the stretched trajectory pass.
    #[test]
    fn respects_the_limits_it_reports((w, d) in waypoints_strategy()) {
        let traj = min_snap(&w, &d).unwrap();
        let dense = traj.peaks(2000);
        let (v, a) = (dense.speed_mps.0, dense.accel_mps2.0);
        prop_assert!(traj.check_limits(v * 1.01 + 1e-9, a * 1.01 + 1e-9).is_ok());
        if v > 1e-6 {
            prop_assert!(traj.check_limits(v * 0.9, a * 10.0 + 1.0).is_err());
        }
        if a > 1e-6 {
            prop_assert!(traj.check_limits(v * 10.0 + 1.0, a * 0.9).is_err());
        }
        if let Err(TrajectoryError::LimitExceeded { timescale, .. }) = traj.check_limits(0.5, 1.0) {
            let stretched: Vec<f64> = d.iter().map(|x| x * timescale * 1.001).collect();
            let slow = min_snap(&w, &stretched).unwrap();
            prop_assert!(slow.check_limits(0.5, 1.0).is_ok(), "timescale {} not enough", timescale);
        }
    }

    /// Minimum snap: any admissible change (a bump that keeps the waypoints, the knots'
    /// smoothness and the rest at the ends) costs more snap.
    #[test]
    fn no_admissible_perturbation_has_less_snap((w, d) in waypoints_strategy(), eps in 0.01..0.2f64, which in 0usize..64) {
        let traj = min_snap(&w, &d).unwrap();
        let i = which % traj.pieces.len();
        let axis = which % 3;
        let base = snap_cost(&traj, i, axis, 0.0);
        for e in [eps, -eps] {
            let bumped = snap_cost(&traj, i, axis, e);
            prop_assert!(bumped > base, "a bump of {} lowered the snap: {} vs {}", e, bumped, base);
        }
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let p = Vector3::new(0.0, 0.0, 0.5);
    assert_eq!(min_snap(&[p], &[]), Err(TrajectoryError::TooFewWaypoints { got: 1 }));
    assert!(matches!(min_snap(&[p, p], &[1.0, 1.0]), Err(TrajectoryError::DurationCount { .. })));
    assert!(matches!(min_snap(&[p, p], &[0.0]), Err(TrajectoryError::BadDuration { piece: 0, .. })));
    assert!(matches!(min_snap(&[p, p], &[f64::NAN]), Err(TrajectoryError::BadDuration { .. })));
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert_eq!(min_snap(&[p, nan], &[1.0]), Err(TrajectoryError::NonFinite { index: 1 }));
}

#[test]
fn thinning_keeps_the_ends_and_whole_steps() {
    let pts: Vec<Vector3<f64>> = (0..=10).map(|k| Vector3::new(k as f64, 0.0, 0.5)).collect();
    let (w, d) = thin_waypoints(&pts, 0.2, 0.6);
    assert_eq!(w.first(), pts.first());
    assert_eq!(w.last(), pts.last());
    assert!((d.iter().sum::<f64>() - 2.0).abs() < 1e-12);
    assert!(d.iter().all(|x| *x >= 0.39));
}
