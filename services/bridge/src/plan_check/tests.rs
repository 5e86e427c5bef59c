//! Plan checks: unsafe pairs refused with who, when and how close; safe swaps pass;
//! go_to moves sequenced when they would conflict.

use super::*;
use crate::{fit_plan, min_snap};
use proptest::prelude::*;

fn lab() -> PlanCheck {
    let bounds = Aabb::new(Vector3::new(-2.1, -2.7, 0.0), Vector3::new(2.1, 2.7, 2.0));
    PlanCheck {
        geofence: Geofence::new(Some(bounds), Some(0.0), 0.5),
        obstacles: vec![Aabb::new(Vector3::new(1.0, 1.0, 0.0), Vector3::new(1.5, 1.5, 1.0)).inflated(0.25)],
        safety_distance_m: 0.5,
    }
}

fn names(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("cf{i}")).collect()
}

fn v(x: f64, y: f64) -> Vector3<f64> {
    Vector3::new(x, y, 0.5)
}

#[test]
fn a_head_on_pair_is_refused_naming_the_pair_the_time_and_the_distance() {
    // cf2 and cf3 cross at (0, -1) at t = 3 s (a 6 s straight swap), cf1 is far away.
    let t1 = min_snap(&[v(-1.5, 1.5), v(-1.5, 2.0)], &[6.0]).unwrap();
    let t2 = min_snap(&[v(-1.0, -1.0), v(1.0, -1.0)], &[6.0]).unwrap();
    let t3 = min_snap(&[v(1.0, -1.0), v(-1.0, -1.0)], &[6.0]).unwrap();
    let e = lab().check_trajectories(&names(3), &[t1, t2, t3]).unwrap_err();
    let PlanSafetyError::TooClose { a, b, t_s, distance_m, min_m, phase } = &e else { panic!("{e}") };
    assert_eq!((a.as_str(), b.as_str(), *phase), ("cf2", "cf3", FlightPhase::Trajectories));
    assert!((t_s - 3.0).abs() <= 0.5 / PLAN_CHECK_HZ && *distance_m < 0.01 && *min_m == 0.5, "{e}");
    let text = e.to_string();
    assert!(text.contains("cf2 and cf3") && text.contains("t = 3.00 s") && text.contains("0.000 m"), "{text}");
}

#[test]
fn a_swap_offset_by_the_safety_distance_passes_and_one_closer_fails() {
    let a = min_snap(&[v(-1.0, 0.0), v(1.0, 0.0)], &[4.0]).unwrap();
    let ok = min_snap(&[v(1.0, 0.51), v(-1.0, 0.51)], &[4.0]).unwrap();
    let close = min_snap(&[v(1.0, 0.45), v(-1.0, 0.45)], &[4.0]).unwrap();
    assert_eq!(lab().check_trajectories(&names(2), &[a.clone(), ok]), Ok(()));
    let e = lab().check_trajectories(&names(2), &[a, close]).unwrap_err();
    assert!(matches!(e, PlanSafetyError::TooClose { distance_m, .. } if (distance_m - 0.45).abs() < 1e-6), "{e}");
}

#[test]
fn timing_matters_a_path_crossed_later_is_safe() {
    // Both pass (0, 0), cf2 only after cf1 has long left it.
    let a = min_snap(&[v(-1.0, 0.0), v(0.0, 0.0), v(1.0, 0.0)], &[2.0, 2.0]).unwrap();
    let b = min_snap(&[v(0.0, -1.5), v(0.0, -1.5), v(0.0, 1.5)], &[4.0, 4.0]).unwrap();
    assert_eq!(lab().check_trajectories(&names(2), &[a, b]), Ok(()));
}

#[test]
fn leaving_the_fence_or_entering_an_obstacle_is_refused() {
    let out = min_snap(&[v(0.0, 0.0), v(2.0, 0.0)], &[4.0]).unwrap(); // fence x ≤ 1.85
    let e = lab().check_trajectories(&names(1), &[out]).unwrap_err();
    assert!(matches!(&e, PlanSafetyError::OutsideFence { agent, t_s, .. } if agent == "cf1" && *t_s > 2.0), "{e}");
    let through = min_snap(&[v(0.0, 1.25), v(1.8, 1.25)], &[4.0]).unwrap();
    let e = lab().check_trajectories(&names(1), &[through]).unwrap_err();
    assert!(matches!(&e, PlanSafetyError::InObstacle { obstacle: 0, .. }), "{e}");
}

#[test]
fn crossing_go_tos_are_sequenced_and_impossible_ones_refused() {
    let check = lab();
    // Two drones swap sides on their way to the starts: at once they would collide.
    let from = [v(-1.0, 0.0), v(1.0, 0.0), v(0.0, -2.0)];
    let to = [v(1.0, 0.0), v(-1.0, 0.1), v(0.0, -1.5)];
    assert!(check.check_group(&names(3), &moves(&from, &to), &[0, 1, 2], &[], 0, 1).is_err());
    // ... and one after the other they collide too (each passes the other's hover point),
    // so each must move when the other is not in its way: impossible here.
    let e = check.plan_go_to(&names(3), &from, &to, 0.5).unwrap_err();
    assert!(matches!(e, PlanSafetyError::TooClose { phase: FlightPhase::GoTo { .. }, .. }), "{e}");
    // Moves that cross at the same time but not each other's end points: two groups.
    let from = [v(-1.0, 0.0), v(0.0, -1.0), v(1.5, 2.0)];
    let to = [v(1.0, 0.0), v(0.0, 1.0), v(1.5, 1.8)];
    let plan = check.plan_go_to(&names(3), &from, &to, 0.5).unwrap();
    assert_eq!(plan.groups.len(), 2, "{plan:?}");
    let agents: Vec<Vec<usize>> = plan.groups.iter().map(|g| g.iter().map(|m| m.agent).collect()).collect();
    assert_eq!(agents, [vec![0, 2], vec![1]]);
    assert!((plan.group_duration_s(0) - 4.0).abs() < 1e-12);
    // Far apart: all at once.
    let from = [v(-1.0, 0.0), v(1.0, 0.0)];
    let to = [v(-1.0, -1.0), v(1.0, -1.0)];
    assert_eq!(check.plan_go_to(&names(2), &from, &to, 0.5).unwrap().groups.len(), 1);
}

fn moves(from: &[Vector3<f64>], to: &[Vector3<f64>]) -> Vec<GoToMove> {
    (0..from.len()).map(|i| GoToMove::new(i, from[i], to[i], 0.5)).collect()
}

#[test]
fn the_go_to_profile_is_rest_to_rest_along_the_line() {
    let m = GoToMove::new(0, v(0.0, 0.0), v(2.0, 0.0), 0.5);
    assert_eq!(m.duration_s, 4.0);
    assert_eq!(m.position(0.0), v(0.0, 0.0));
    assert!((m.position(2.0) - v(1.0, 0.0)).norm() < 1e-12);
    assert_eq!(m.position(9.0), v(2.0, 0.0));
    assert_eq!(GoToMove::new(0, v(0.0, 0.0), v(0.1, 0.0), 0.5).duration_s, MIN_GO_TO_S);
}

#[test]
fn one_common_time_scale_keeps_a_timed_plan_synchronised() {
    // cf1 is too fast (1.8 m/s for 2 s), cf2 is slow: both are stretched by cf1's factor.
    let dt = 0.2;
    let p1: Vec<_> = (0..=20).map(|k| v(-1.8 + 0.36 * (k.min(10) as f64), 0.0)).collect();
    let p2: Vec<_> = (0..=20).map(|k| v(0.0, -1.0 + 0.04 * k as f64)).collect();
    let fitted = fit_plan(&names(2), &[p1.clone(), p2.clone()], dt, 0.4, 1.5, 3.0).unwrap();
    assert!(fitted.needed[0] > 1.0 && fitted.needed[1] < 1.0, "{:?}", fitted.needed);
    assert!((fitted.stretch - fitted.needed[0] * crate::STRETCH_MARGIN).abs() < 1e-12);
    let [a, b] = [&fitted.trajectories[0], &fitted.trajectories[1]];
    assert!((a.duration_s() - b.duration_s()).abs() < 1e-9, "one time scale");
    // Position of each at scaled time s·t is the unscaled fit's at t.
    let orig = fit_plan(&names(2), &[p1, p2], dt, 0.4, 1e9, 1e9).unwrap();
    for t in [0.5, 1.0, 1.7, 3.0] {
        for i in 0..2 {
            let d = (fitted.trajectories[i].position(t * fitted.stretch) - orig.trajectories[i].position(t)).norm();
            assert!(d < 1e-6, "agent {i} at {t}: {d}");
        }
    }
    assert!(fitted.trajectories.iter().all(|t| t.check_limits(1.5, 3.0).is_ok()));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Whatever the check accepts is safe on a finer grid too (up to what the drones
    /// can move between two samples), and whatever it refuses has the pair it names
    /// closer than the safety distance at the time it names.
    #[test]
    fn findings_are_real(
        pts in prop::collection::vec((-1.8..1.8f64, -2.4..2.4f64), 6),
        durations in (1.0..4.0f64, 1.0..4.0f64),
    ) {
        let check = PlanCheck { obstacles: vec![], ..lab() };
        let a = min_snap(&[v(pts[0].0, pts[0].1), v(pts[1].0, pts[1].1), v(pts[2].0, pts[2].1)], &[durations.0, durations.1]).unwrap();
        let b = min_snap(&[v(pts[3].0, pts[3].1), v(pts[4].0, pts[4].1), v(pts[5].0, pts[5].1)], &[durations.1, durations.0]).unwrap();
        match check.check_trajectories(&names(2), &[a.clone(), b.clone()]) {
            Ok(()) => {
                let vmax = a.peaks(100).speed_mps.0 + b.peaks(100).speed_mps.0;
                let slack = vmax / PLAN_CHECK_HZ / 2.0;
                let end = a.duration_s().max(b.duration_s());
                for k in 0..=(end * 1000.0) as usize {
                    let t = k as f64 / 1000.0;
                    prop_assert!((a.position(t) - b.position(t)).norm() >= 0.5 - slack - 1e-9);
                }
            }
            Err(PlanSafetyError::TooClose { t_s, distance_m, .. }) => {
                prop_assert!(distance_m < 0.5);
                prop_assert!(((a.position(t_s) - b.position(t_s)).norm() - distance_m).abs() < 1e-9);
            }
            Err(e) => prop_assert!(matches!(e, PlanSafetyError::OutsideFence { .. }), "{e}"),
        }
    }
}
