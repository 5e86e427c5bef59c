//! The reference generator: through the plan's points, continuous across replans.

use super::*;
use proptest::prelude::*;

const DT: f64 = 0.2;

/// A plan whose points lie on `f(t)` (t from the snapshot), 10 steps.
fn track(t0_s: f64, f: impl Fn(f64) -> Vector3<f64>) -> PlanTrack {
    PlanTrack { t0_s, dt_s: DT, points: (0..=10).map(|k| f(k as f64 * DT)).collect() }
}

fn arc(t: f64) -> Vector3<f64> {
    Vector3::new(1.5 * (0.5 * t).cos(), 1.5 * (0.5 * t).sin(), 0.3 + 0.05 * t)
}

fn assert_same_state(a: &Setpoint, b: &Setpoint, what: &str) {
    assert!((a.position_m - b.position_m).norm() < 1e-9, "{what}: position {a:?} vs {b:?}");
    assert!((a.velocity_m_s - b.velocity_m_s).norm() < 1e-8, "{what}: velocity {a:?} vs {b:?}");
    assert!((a.acceleration_m_s2 - b.acceleration_m_s2).norm() < 1e-6, "{what}: acceleration {a:?} vs {b:?}");
}

#[test]
fn passes_through_every_plan_point_after_the_blend() {
    let plan = track(0.0, arc);
    let mut r = Reference::hover(arc(0.0) + Vector3::new(0.03, -0.02, 0.0));
    r.replan(0.12, &plan, REPLAN_BLEND_S);
    // the first point at or after 0.12 + 0.3 s is knot 3 (0.6 s)
    for k in 3..=10 {
        let t = plan.knot_time_s(k);
        let err = (r.sample(t).position_m - plan.points[k]).norm();
        assert!(err < 1e-12, "knot {k}: {err} m off");
    }
    // between knots it stays close to the smooth curve the points sample (up to the
    // last segment, which stops on the last point)
    for i in 0..=120 {
        let t = 0.6 + i as f64 * 0.01;
        let err = (r.sample(t).position_m - arc(t)).norm();
        assert!(err < 0.01, "t = {t}: {err} m from the arc");
    }
    assert_eq!(r.end_time_s(), Some(2.0));
    assert_same_state(&r.sample(5.0), &Setpoint::hover(plan.points[10]), "after the end");
}

#[test]
fn a_straight_plan_gives_its_constant_velocity() {
    let v = Vector3::new(0.6, -0.8, 0.0); // 1 m/s
    let start = Vector3::new(-1.0, 2.0, 0.3);
    let plan = track(0.0, |t| start + v * t);
    let mut r = Reference::hover(start);
    r.replan_from(0.0, Setpoint { velocity_m_s: v, ..Setpoint::hover(start) }, &plan, REPLAN_BLEND_S);
    for i in 0..=160 {
        let t = i as f64 * 0.01; // up to the last segment, which stops
        let s = r.sample(t);
        assert!((s.position_m - (start + v * t)).norm() < 1e-9, "t = {t}");
        assert!((s.velocity_m_s - v).norm() < 1e-9, "t = {t}");
        assert!(s.acceleration_m_s2.norm() < 1e-8, "t = {t}");
    }
}

#[test]
fn replanning_keeps_position_velocity_and_acceleration_continuous() {
    let mut r = Reference::hover(arc(0.0));
    let mut plan = track(0.0, arc);
    r.replan(0.0, &plan, REPLAN_BLEND_S);
    for cycle in 1..40 {
        let t_r = 0.1 * cycle as f64 + 0.013;
        // each new plan starts from a "measured" point a few cm off the reference
        let offset = Vector3::new(0.02 * (cycle as f64).sin(), -0.015, 0.01 * (cycle % 3) as f64);
        let snapshot = t_r - 0.05;
        let heading = 0.3 * cycle as f64;
        let from = r.sample(snapshot).position_m + offset;
        plan = track(snapshot, |t| from + Vector3::new(heading.cos(), heading.sin(), 0.0) * (0.8 * t));
        let before = r.sample(t_r);
        r.replan(t_r, &plan, REPLAN_BLEND_S);
        assert_same_state(&before, &r.sample(t_r), &format!("replan {cycle}"));
        // and just after, the state has moved only a little
        let after = r.sample(t_r + 1e-6);
        assert!((after.position_m - before.position_m).norm() < 1e-5);
    }
}

#[test]
fn a_plan_that_is_already_over_blends_into_a_hover_at_its_end() {
    let plan = track(0.0, arc);
    let mut r = Reference::hover(arc(0.0));
    r.replan(1.9, &plan, REPLAN_BLEND_S); // the last point (2.0 s) is < 0.3 s ahead
    assert_eq!(r.end_time_s(), Some(1.9 + REPLAN_BLEND_S));
    assert_same_state(&r.sample(1.9), &Setpoint::hover(arc(0.0)), "start");
    assert_same_state(&r.sample(2.2), &Setpoint::hover(plan.points[10]), "end");
    r.replan(10.0, &plan, REPLAN_BLEND_S);
    assert_same_state(&r.sample(10.3), &Setpoint::hover(plan.points[10]), "stale plan");
}

#[test]
fn an_empty_track_hovers_where_the_reference_is() {
    let mut r = Reference::hover(Vector3::new(1.0, 1.0, 1.0));
    r.replan(0.0, &PlanTrack { t0_s: 0.0, dt_s: DT, points: vec![] }, REPLAN_BLEND_S);
    assert_eq!(r.sample(3.0), Setpoint::hover(Vector3::new(1.0, 1.0, 1.0)));
}

fn v3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

proptest! {
    /// Random plans arriving with random latencies: never a jump, always finite, and the
    /// reference is on the newest plan's points once blended in.
    #[test]
    fn random_replans_are_continuous(
        plans in proptest::collection::vec((v3(2.0), v3(1.0), 0.0..0.15f64, 0.05..0.2f64), 1..12),
    ) {
        let mut r = Reference::hover(Vector3::zeros());
        let mut t = 0.0;
        for (start, velocity, latency, gap) in plans {
            t += gap;
            let p = track(t - latency, |s| start + velocity * s);
            let before = r.sample(t);
            r.replan(t, &p, REPLAN_BLEND_S);
            let after = r.sample(t);
            prop_assert!((before.position_m - after.position_m).norm() < 1e-9);
            prop_assert!((before.velocity_m_s - after.velocity_m_s).norm() < 1e-8);
            prop_assert!((before.acceleration_m_s2 - after.acceleration_m_s2).norm() < 1e-6);
            for k in 0..p.len() {
                let tk = p.knot_time_s(k);
                if tk >= t + REPLAN_BLEND_S {
                    prop_assert!((r.sample(tk).position_m - p.points[k]).norm() < 1e-9);
                }
            }
            for i in 0..50 {
                prop_assert!(r.sample(t + 0.01 * i as f64).is_finite());
            }
        }
    }
}

#[test]
fn a_join_stays_within_the_acceleration_limit_when_the_plan_allows() {
    // From rest into a 1 m/s plan that assumes the motion started at the snapshot.
    let start = Vector3::new(0.0, 0.0, 0.3);
    let plan = track(0.0, |t| start + Vector3::new(1.0, 0.0, 0.0) * t);
    let mut unlimited = Reference::hover(start);
    unlimited.replan(0.1, &plan, REPLAN_BLEND_S);
    let mut limited = Reference::hover(start).with_join_accel_limit(3.0);
    limited.replan(0.1, &plan, REPLAN_BLEND_S);
    let peak =
        |r: &Reference| (0..200).map(|i| r.sample(0.1 + 0.005 * i as f64).acceleration_m_s2.norm()).fold(0.0, f64::max);
    assert!(peak(&unlimited) > 3.0, "the shortest join needs {} m/s²", peak(&unlimited));
    assert!(peak(&limited) <= 3.0, "the limited join needs {} m/s²", peak(&limited));
    // it joins a later point of the plan, and passes through the rest
    let join_end = limited.segments[0].t1_s;
    assert!(join_end > 0.4 + 1e-9 && join_end < 2.0, "joins at {join_end} s");
    for k in (0..=10).filter(|&k| plan.knot_time_s(k) >= join_end - 1e-9) {
        assert!((limited.sample(plan.knot_time_s(k)).position_m - plan.points[k]).norm() < 1e-9, "knot {k}");
    }
    // holding keeps the limit
    limited.hover_at(start);
    limited.replan(5.0, &track(5.0, |t| start + Vector3::new(1.0, 0.0, 0.0) * t), REPLAN_BLEND_S);
    assert!((0..200).all(|i| limited.sample(5.0 + 0.005 * i as f64).acceleration_m_s2.norm() <= 3.0));
}
