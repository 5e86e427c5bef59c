//! The separation filter's geometry and its resolution, on made-up occupancies, and the
//! braking step it relies on.

use super::*;
use crate::{Envelope, Geofence, SetpointLimits};
use brswarm_game::Aabb;
use proptest::prelude::*;

fn v3() -> impl Strategy<Value = Vector3<f64>> {
    (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// The distance of two segments by sampling both densely, m (an upper bound).
fn sampled(p0: Vector3<f64>, p1: Vector3<f64>, q0: Vector3<f64>, q1: Vector3<f64>) -> f64 {
    let k = 200;
    let mut best = f64::INFINITY;
    for i in 0..=k {
        let a = p0 + (p1 - p0) * (i as f64 / k as f64);
        for j in 0..=k {
            let b = q0 + (q1 - q0) * (j as f64 / k as f64);
            best = best.min((a - b).norm());
        }
    }
    best
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The closed form is never above any sampled pair of points, and within the
    /// sampling's resolution of the best of them; points and parallel segments included.
    #[test]
    fn segment_distance_is_the_smallest_distance_of_the_two_segments(
        p0 in v3(), p1 in v3(), q0 in v3(), q1 in v3(), point in 0..4u8, parallel in any::<bool>()
    ) {
        let p1 = if point == 1 { p0 } else { p1 };
        let q1 = match (point == 2, parallel) { (true, _) => q0, (false, true) => q0 + (p1 - p0) * 0.7, _ => q1 };
        let d = segment_distance(p0, p1, q0, q1);
        let s = sampled(p0, p1, q0, q1);
        let step = ((p1 - p0).norm() + (q1 - q0).norm()) / 200.0;
        prop_assert!(d <= s + 1e-9, "closed form {d} above a sampled {s}");
        prop_assert!(d >= s - step - 1e-9, "closed form {d} far below the sampled {s}");
        prop_assert!((d - segment_distance(q0, q1, p0, p1)).abs() < 1e-9);
    }

    /// Braking steps from any streamed state stay on the segment from the last setpoint to
    /// its stopping point, keep (or shorten) that stopping point, and come to rest.
    #[test]
    fn braking_steps_stay_on_the_last_stopping_segment(
        p in (-1.5..1.5f64, -1.5..1.5f64, 0.4..1.6f64), v in (-1.0..1.0f64, -1.0..1.0f64, -0.5..0.5f64)
    ) {
        let limits = SetpointLimits {
            geofence: Geofence::new(Some(Aabb::new(Vector3::new(-3.0, -3.0, 0.0), Vector3::new(3.0, 3.0, 2.5))), Some(0.0), 0.2),
            max_speed_mps: 1.5,
            max_accel_mps2: 3.0,
        };
        let mut env = Envelope::default();
        let p0 = Vector3::new(p.0, p.1, p.2);
        env.seed(&limits, &Setpoint { velocity_m_s: Vector3::new(v.0, v.1, v.2), ..Setpoint::hover(p0) }, 0.0);
        let stop0 = env.stop_point(limits.max_accel_mps2).expect("seeded");
        for k in 1..=100 {
            let (s, _) = env.brake(&limits, &[], k as f64 * 0.02).expect("seeded");
            let on = segment_distance(p0, stop0, s.position_m, s.position_m);
            prop_assert!(on < 1e-6, "step {k}: {on} m off the stopping segment");
            let stop = env.stop_point(limits.max_accel_mps2).expect("seeded");
            prop_assert!(segment_distance(p0, stop0, stop, stop) < 1e-6, "step {k}: the stopping point left the segment");
            prop_assert!((stop - p0).norm() <= (stop0 - p0).norm() + 1e-6);
        }
        prop_assert!(env.last().expect("seeded").velocity_m_s.norm() < 1e-9, "not at rest after 2 s");
    }

    /// At the filter's fixpoint no pair with a drone still free to brake is closing in,
    /// and a drone is braked only as part of a pair that was.
    #[test]
    fn the_filter_brakes_exactly_the_drones_of_pairs_closing_in(
        moves in prop::collection::vec((v3(), v3(), any::<bool>()), 2..8)
    ) {
        let n = moves.len();
        let mut f = SeparationFilter::new(n, 0.5);
        let before: Vec<Occupancy> = moves.iter().map(|(p, _, _)| Occupancy::still(*p)).collect();
        let none = vec![None; n];
        f.resolve(&before, &none, 0.0); // remembers where everyone was
        let candidate: Vec<Occupancy> = moves.iter().map(|(p, d, _)| Occupancy::still(p + d * 0.2)).collect();
        let braked: Vec<Option<Occupancy>> = moves.iter().map(|(p, _, s)| s.then_some(Occupancy::still(*p))).collect();
        let brake = f.resolve(&candidate, &braked, 0.02);
        let chosen: Vec<Occupancy> = (0..n).map(|i| if brake[i] { before[i] } else { candidate[i] }).collect();
        for i in 0..n {
            prop_assert!(!brake[i] || braked[i].is_some(), "drone {i} braked though not streamed");
            for j in i + 1..n {
                let d = chosen[i].distance(&chosen[j]);
                let closing = d < 0.5 && d < before[i].distance(&before[j]);
                let free = (!brake[i] && braked[i].is_some()) || (!brake[j] && braked[j].is_some());
                prop_assert!(!(closing && free), "pair {i}-{j} closes in to {d} m with a drone free to brake");
            }
            if brake[i] {
                let cause = (0..n).filter(|j| *j != i).any(|j| {
                    candidate[i].distance(&candidate[j]).min(candidate[i].distance(&chosen[j])) < 0.5
                });
                prop_assert!(cause, "drone {i} braked with nobody near");
            }
        }
    }
}

#[test]
fn the_occupancy_of_a_braking_drone_runs_to_where_it_stops() {
    let s = Setpoint { velocity_m_s: Vector3::new(0.0, -1.5, 0.0), ..Setpoint::hover(Vector3::new(1.0, 1.0, 0.5)) };
    let o = Occupancy::braking(&s, 3.0, Some((Vector3::new(1.0, 1.1, 0.5), Vector3::zeros())));
    // 1.5²/(2·3) = 0.375 m braking, 1.5 · RESPONSE_LAG_S = 0.3 m of lag
    assert!((o.stop_m - Vector3::new(1.0, 0.325, 0.5)).norm() < 1e-12);
    // the measured pose counts in the whole distance, not in the commanded one
    let other = Occupancy::still(Vector3::new(1.0, 1.4, 0.5));
    assert!((o.commanded_distance(&other) - 0.4).abs() < 1e-12);
    assert!((o.distance(&other) - 0.3).abs() < 1e-12);
}

#[test]
fn two_drones_closing_head_on_both_brake_and_one_braking_episode_is_counted_once() {
    let mut f = SeparationFilter::new(2, 0.3);
    let head_on = |x0: f64, x1: f64| {
        let s0 = Setpoint { velocity_m_s: Vector3::new(1.0, 0.0, 0.0), ..Setpoint::hover(Vector3::new(x0, 0.0, 0.5)) };
        let s1 = Setpoint { velocity_m_s: Vector3::new(-1.0, 0.0, 0.0), ..Setpoint::hover(Vector3::new(x1, 0.0, 0.5)) };
        [Occupancy::braking(&s0, 2.0, None), Occupancy::braking(&s1, 2.0, None)]
    };
    // 2 m apart, each 0.25 m + 1 m/s · RESPONSE_LAG_S = 0.45 m from rest: 1.1 m between
    // the stopping segments
    assert_eq!(f.resolve(&head_on(-1.0, 1.0), &[None, None], 0.0)[..2], [false, false]);
    let near = head_on(-0.61, 0.61); // 0.32 m between the segments: not yet below
    let still = [Occupancy::still(Vector3::new(-0.61, 0.0, 0.5)), Occupancy::still(Vector3::new(0.61, 0.0, 0.5))];
    assert_eq!(f.resolve(&near, &[Some(still[0]), Some(still[1])], 0.02)[..2], [false, false]);
    let closer = head_on(-0.59, 0.59);
    assert_eq!(f.resolve(&closer, &[Some(still[0]), Some(still[1])], 0.04)[..2], [true, true]);
    assert_eq!(f.resolve(&closer, &[Some(still[0]), Some(still[1])], 0.06)[..2], [true, true]);
    // released for less than EPISODE_GAP_S and braked again: the same episode
    assert_eq!(f.resolve(&near, &[Some(still[0]), Some(still[1])], 0.08)[..2], [false, false]);
    assert_eq!(f.resolve(&closer, &[Some(still[0]), Some(still[1])], 0.10)[..2], [true, true]);
    assert_eq!((f.interventions(0), f.interventions(1)), (1, 1));
    assert_eq!((f.braked_periods(0), f.braked_periods(1)), (3, 3));
    // free for longer: a new one
    assert_eq!(f.resolve(&near, &[Some(still[0]), Some(still[1])], 0.12)[..2], [false, false]);
    assert_eq!(f.resolve(&near, &[Some(still[0]), Some(still[1])], 0.12 + EPISODE_GAP_S)[..2], [false, false]);
    assert_eq!(f.resolve(&closer, &[Some(still[0]), Some(still[1])], 0.14 + EPISODE_GAP_S)[..2], [true, true]);
    assert_eq!((f.interventions(0), f.interventions(1)), (2, 2));
    // a drone that is not streamed is never braked: its partner brakes alone
    let mut f = SeparationFilter::new(2, 0.3);
    f.resolve(&near, &[None, None], 0.0);
    assert_eq!(f.resolve(&closer, &[Some(still[0]), None], 0.02)[..2], [true, false]);
}
