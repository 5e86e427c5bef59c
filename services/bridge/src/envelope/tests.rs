//! The envelope: rate limits, fence and obstacles for any reference, and sliding.

use super::*;
use crate::Geofence;
use proptest::prelude::*;

const DT: f64 = 0.02;
const EPS: f64 = 1e-9;

fn lab() -> SetpointLimits {
    let bounds = Aabb::new(Vector3::new(-2.1, -2.7, 0.0), Vector3::new(2.1, 2.7, 2.0));
    SetpointLimits { geofence: Geofence::new(Some(bounds), Some(0.0), 0.5), max_speed_mps: 1.5, max_accel_mps2: 3.0 }
}

/// Two boxes inflated by 0.25 m, one of them touching the floor and one the +x wall.
fn boxes() -> Vec<Aabb> {
    vec![
        Aabb::new(Vector3::new(-0.5, -0.5, 0.0), Vector3::new(0.5, 0.5, 1.5)).inflated(0.25),
        Aabb::new(Vector3::new(1.4, 1.0, 0.0), Vector3::new(2.1, 1.6, 2.0)).inflated(0.25),
    ]
}

fn inside_any(p: &Vector3<f64>, obstacles: &[Aabb]) -> bool {
    obstacles.iter().any(|b| b.contains_strictly(p))
}

#[test]
fn a_smooth_reference_within_the_limits_is_followed_closely_without_flags() {
    let limits = lab();
    let mut env = Envelope::default();
    // 1 m/s along y, accelerating at 1 m/s² from rest for 1 s, then cruising.
    let at = |t: f64| {
        let (p, v) = if t < 1.0 { (0.5 * t * t, t) } else { (0.5 + (t - 1.0), 1.0) };
        Setpoint {
            position_m: Vector3::new(-1.5, -2.0 + p, 1.0),
            velocity_m_s: Vector3::new(0.0, v, 0.0),
            acceleration_m_s2: Vector3::zeros(),
        }
    };
    env.seed(&limits, &at(0.0), 0.0);
    let mut worst: f64 = 0.0;
    for k in 1..=150 {
        let t = k as f64 * DT;
        let (s, flags) = env.step(&limits, &boxes(), &at(t), t);
        assert_eq!(flags, 0, "t = {t}");
        worst = worst.max((s.position_m - at(t).position_m).norm());
    }
    assert!(worst < 0.01, "lag {worst} m");
}

#[test]
fn a_teleport_is_flown_within_speed_and_acceleration_and_without_overshoot() {
    let limits = lab();
    let mut env = Envelope::default();
    env.seed(&limits, &Setpoint::hover(Vector3::new(-1.5, 0.0, 1.0)), 0.0);
    let goal = Setpoint::hover(Vector3::new(-1.5, 2.0, 1.0));
    let (mut prev, mut prev_v) = (Vector3::new(-1.5, 0.0, 1.0), Vector3::zeros());
    let mut max_y: f64 = f64::MIN;
    for k in 1..=300 {
        let (s, _) = env.step(&limits, &[], &goal, k as f64 * DT);
        let v = (s.position_m - prev) / DT;
        assert!(v.norm() <= 1.5 + EPS);
        assert!((v - prev_v).norm() <= 3.0 * DT + EPS, "k {k}: {prev_v:?} -> {v:?}");
        assert!((s.velocity_m_s - v).norm() < 1e-9, "sent velocity is the implied one");
        (prev, prev_v) = (s.position_m, v);
        max_y = max_y.max(s.position_m.y);
    }
    assert!((prev - goal.position_m).norm() < 1e-6, "arrived: {prev:?}");
    assert!(max_y <= 2.0 + 1e-6, "overshoot to {max_y}");
}

#[test]
fn slides_along_an_obstacle_face_instead_of_stopping() {
    // Box x, y ∈ [-0.75, 0.75]; the drone at x = -1.2 is sent diagonally through it.
    let limits = lab();
    let obstacles = boxes();
    let mut env = Envelope::default();
    env.seed(&limits, &Setpoint::hover(Vector3::new(-1.2, -0.3, 1.0)), 0.0);
    let target = Setpoint::hover(Vector3::new(0.0, 0.5, 1.0)); // inside the box
    let mut last = Vector3::zeros();
    for k in 1..=250 {
        let (s, _) = env.step(&limits, &obstacles, &target, k as f64 * DT);
        assert!(!inside_any(&s.position_m, &obstacles), "{s:?}");
        last = s.position_m;
    }
    // It stops before the face (x ≤ -0.75, by the standoff) but has moved along it to
    // the target's y.
    assert!(last.x <= -0.75 - OBSTACLE_STANDOFF_M + 1e-3 && last.x > -0.80, "{last:?}");
    assert!((last.y - 0.5).abs() < 1e-3, "slid along the face to y = 0.5: {last:?}");
}

#[test]
fn brakes_ahead_of_an_obstacle_within_the_acceleration_limit() {
    let limits = lab();
    let obstacles = boxes();
    let mut env = Envelope::default();
    // Cruising at 1.5 m/s along +x towards the face x = -0.75.
    env.seed(
        &limits,
        &Setpoint { velocity_m_s: Vector3::new(1.5, 0.0, 0.0), ..Setpoint::hover(Vector3::new(-1.8, 0.0, 1.0)) },
        0.0,
    );
    let (mut prev, mut prev_v) = (Vector3::new(-1.8, 0.0, 1.0), Vector3::new(1.5, 0.0, 0.0));
    let mut obstacle_flags = 0;
    for k in 1..=100 {
        let t = k as f64 * DT;
        let reference = Setpoint {
            velocity_m_s: Vector3::new(1.5, 0.0, 0.0),
            ..Setpoint::hover(Vector3::new(-1.8 + 1.5 * t, 0.0, 1.0))
        };
        let (s, flags) = env.step(&limits, &obstacles, &reference, t);
        let v = (s.position_m - prev) / DT;
        assert!((v - prev_v).norm() <= 3.0 * DT + EPS, "k {k}: {prev_v:?} -> {v:?}");
        if flags & BridgeSetpoints::CLAMP_OBSTACLE != 0 {
            obstacle_flags += 1;
        }
        (prev, prev_v) = (s.position_m, v);
    }
    assert!(obstacle_flags > 5);
    // Stopped OBSTACLE_STANDOFF_M before the face x = -0.75.
    let stop = -0.75 - OBSTACLE_STANDOFF_M;
    assert!((prev.x - stop).abs() < 1e-3 && prev_v.norm() < 1e-6, "{prev:?} {prev_v:?}");
}

#[test]
fn nan_and_repeated_times_hold_still() {
    let limits = lab();
    let mut env = Envelope::default();
    let p = Vector3::new(0.0, -2.0, 1.0);
    env.seed(&limits, &Setpoint::hover(p), 0.0);
    let nan = Setpoint::hover(Vector3::repeat(f64::NAN));
    let (s, flags) = env.step(&limits, &[], &nan, DT);
    assert_eq!(s.position_m, p);
    assert!(s.is_finite() && flags & BridgeSetpoints::CLAMP_POSITION != 0);
    let (s, flags) = env.step(&limits, &[], &Setpoint::hover(Vector3::zeros()), DT);
    assert_eq!((s.position_m, flags), (p, 0), "same time: the last setpoint again");
    assert_eq!(env.hold_point(&limits, &nan).position_m, p);
    assert!(!env.is_seeded());
}

#[test]
fn a_long_gap_moves_at_most_max_dt_worth() {
    let limits = lab();
    let mut env = Envelope::default();
    env.seed(
        &limits,
        &Setpoint { velocity_m_s: Vector3::new(0.0, 1.5, 0.0), ..Setpoint::hover(Vector3::zeros()) },
        0.0,
    );
    let (s, _) = env.step(&limits, &[], &Setpoint::hover(Vector3::new(0.0, 2.0, 0.5)), 10.0);
    assert!((s.position_m - Vector3::new(0.0, 0.0, 0.25)).norm() <= 1.5 * MAX_ENVELOPE_DT_S + EPS, "{s:?}");
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -4.0..4.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => -1e6..1e6f64,
    ]
}

fn any_v3() -> impl Strategy<Value = Vector3<f64>> {
    (any_f64(), any_f64(), any_f64()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A reference sample and how long after the previous one it comes (s).
fn any_sample() -> impl Strategy<Value = (Setpoint, f64)> {
    (any_v3(), any_v3(), any_v3(), prop_oneof![8 => Just(DT), 1 => 0.0..0.3f64, 1 => Just(0.0)])
        .prop_map(|(p, v, a, dt)| (Setpoint { position_m: p, velocity_m_s: v, acceleration_m_s2: a }, dt))
}

/// A reference that mostly moves smoothly towards a point and sometimes teleports.
fn any_reference() -> impl Strategy<Value = Vec<(Setpoint, f64)>> {
    prop::collection::vec((any_sample(), 0usize..20), 1..20).prop_map(|segments| {
        let mut out = Vec::new();
        for ((s, dt), hold) in segments {
            for _ in 0..=hold {
                out.push((s, dt));
            }
        }
        out
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn any_reference_moves_within_the_speed_stays_in_the_fence_and_out_of_obstacles(
        start in (-2.0..2.0f64, -2.6..2.6f64, 0.0..2.0f64),
        reference in any_reference(),
    ) {
        let limits = lab();
        let obstacles = boxes();
        let start = limits.geofence.clamp(&Vector3::new(start.0, start.1, start.2));
        prop_assume!(!inside_any(&start, &obstacles));
        let mut env = Envelope::default();
        env.seed(&limits, &Setpoint::hover(start), 0.0);
        let (mut t, mut prev) = (0.0, start);
        for (sample, dt) in reference {
            t += dt;
            let (s, _) = env.step(&limits, &obstacles, &sample, t);
            prop_assert!(s.is_finite());
            let step = (s.position_m - prev).norm();
            prop_assert!(step <= 1.5 * dt + EPS, "step {step} m in {dt} s");
            prop_assert!(limits.geofence.contains(&s.position_m), "{:?}", s.position_m);
            prop_assert!(!inside_any(&s.position_m, &obstacles), "{:?} inside an obstacle", s.position_m);
            prop_assert!(s.velocity_m_s.norm() <= 1.5 + 1e-6 && s.acceleration_m_s2.norm() <= 3.0 + 1e-6);
            prev = s.position_m;
        }
    }

    #[test]
    fn without_obstacles_or_walls_in_the_way_the_acceleration_bound_holds(
        reference in any_reference(),
    ) {
        // An open fence far away: only the rate limits act.
        let limits = SetpointLimits { geofence: Geofence::new(None, None, 0.0), max_speed_mps: 1.5, max_accel_mps2: 3.0 };
        let mut env = Envelope::default();
        env.seed(&limits, &Setpoint::hover(Vector3::zeros()), 0.0);
        let (mut t, mut prev, mut prev_v) = (0.0, Vector3::zeros(), Vector3::zeros());
        for (sample, dt) in reference {
            t += dt;
            let (s, _) = env.step(&limits, &[], &sample, t);
            if dt > 0.0 {
                let v = (s.position_m - prev) / dt.min(MAX_ENVELOPE_DT_S);
                prop_assert!((v - prev_v).norm() <= 3.0 * dt + 1e-6, "{prev_v:?} -> {v:?} in {dt} s");
                prev_v = v;
            }
            prev = s.position_m;
        }
    }
}

/// Through the bridge: a plan straight through an obstacle is streamed around its face,
/// never inside it inflated by half the agent size, and flagged.
#[test]
fn the_bridge_streams_no_setpoint_into_an_obstacle() {
    use crate::{Backend, Bridge, SimBackend};
    use brswarm_msgs::Plan;
    let mut c = brswarm_config::RunConfig::default();
    c.scenario.agents = 2;
    c.scenario.diameter_m = 2.0; // starts (1, 0) and (-1, 0) at 0.3 m
    c.scenario.agent_size_m = 0.5;
    c.game.safety_distance_m = 0.5;
    c.bridge.sim_noise_m = 0.0;
    c.obstacles.push(brswarm_config::ObstacleConfig { name: None, min_m: [-0.2, -0.3, 0.0], max_m: [0.2, 0.3, 1.0] });
    c.validate().expect("valid");
    let params = crate::BridgeParams::from_config(&c);
    let inflated = params.obstacles.clone();
    assert_eq!(inflated[0].min.x, -0.45);
    let mut b = Bridge::new(SimBackend::from_config(&c).expect("sim"), params, 0).expect("bridge");
    let starts = b.params().starts.clone();
    let mut out = BridgeSetpoints::ZERO;
    let mut obstacle_flags = 0;
    for k in 1..=200u64 {
        let t = k * 20_000_000;
        b.poll(t).expect("poll");
        b.tick(t, &mut out).expect("tick");
        for i in 0..2 {
            let p = Vector3::from(out.position_m[i]);
            if out.sent[i] {
                assert!(!inside_any(&p, &inflated), "agent {i} at {p:?}, t = {k}");
            }
            if out.clamps[i] & BridgeSetpoints::CLAMP_OBSTACLE != 0 {
                obstacle_flags += 1;
            }
        }
        if k % 5 == 0 {
            // Both fly towards each other's start at 0.8 m/s, straight through the box.
            let mut plan = Plan { n_agents: 2, horizon: 10, snapshot_mono_ns: t, ..Plan::ZERO };
            plan.state_valid = [true; brswarm_msgs::MAX_AGENTS];
            plan.header.cycle = k;
            for (i, s) in starts.iter().enumerate() {
                let here = b.backend().true_state(i).expect("drone").position_m;
                let dir = (starts[1 - i] - s).normalize();
                for j in 0..10 {
                    plan.actions[i].actions[j] = (dir * 0.8).into();
                    plan.trajectories[i].points[j] = (here + dir * (0.8 * 0.2 * (j + 1) as f64)).into();
                }
            }
            b.on_plan(&plan, t + 1);
        }
    }
    assert!(obstacle_flags > 10, "{obstacle_flags}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Through the bridge, for any sequence of wild plans (teleports, NaN, points inside
    /// the obstacle or outside the fence, late and missing plans): what is streamed moves
    /// within the speed limit, stays in the fence and out of the inflated obstacle.
    #[test]
    fn the_bridge_streams_safe_setpoints_for_any_plans(
        first in prop::collection::vec(finite_v3(), 10),
        more in prop::collection::vec((prop::collection::vec(plan_point(), 10), any::<bool>(), 1u64..12), 0..12),
    ) {
        let mut plans = vec![(first, false, 5)];
        plans.extend(more);
        let mut sent = 0;
        use crate::{Backend, Bridge, SimBackend};
        use brswarm_msgs::Plan;
        let mut c = brswarm_config::RunConfig::default();
        c.scenario.agents = 2;
        c.scenario.diameter_m = 2.0;
        c.scenario.agent_size_m = 0.5;
        c.game.safety_distance_m = 0.5;
        c.bridge.sim_noise_m = 0.0;
        // the `plan-far` rule would refuse the teleports: this is the envelope behind it
        c.safety.plan_start_m = 1e9;
        c.workspace.min_m = Some([-2.0, -2.0, 0.0]);
        c.workspace.max_m = Some([2.0, 2.0, 1.5]);
        c.obstacles.push(brswarm_config::ObstacleConfig { name: None, min_m: [-0.2, -0.3, 0.0], max_m: [0.2, 0.3, 1.0] });
        let params = crate::BridgeParams::from_config(&c);
        let (fence, inflated, vmax) = (params.limits.geofence, params.obstacles.clone(), params.limits.max_speed_mps);
        let mut b = Bridge::new(SimBackend::from_config(&c).expect("sim"), params, 0).expect("bridge");
        let mut out = BridgeSetpoints::ZERO;
        let mut last: [Option<(Vector3<f64>, u64)>; 2] = [None, None];
        let mut t = 0u64;
        for (cycle, (points, teleport, gap_cycles)) in plans.into_iter().enumerate() {
            let mut plan = Plan { n_agents: 2, horizon: 10, snapshot_mono_ns: t + 1, ..Plan::ZERO };
            plan.state_valid = [true; brswarm_msgs::MAX_AGENTS];
            plan.header.cycle = cycle as u64 + 1;
            for i in 0..2 {
                let here = b.backend().true_state(i).expect("drone").position_m;
                for (k, p) in points.iter().enumerate() {
                    let q = if teleport { *p } else { here + p * 0.1 * (k + 1) as f64 };
                    plan.trajectories[i].points[k] = q.into();
                }
            }
            b.on_plan(&plan, t + 1);
            for _ in 0..gap_cycles * 5 {
                t += 20_000_000;
                b.poll(t).expect("poll");
                b.tick(t, &mut out).expect("tick");
                for (i, prev) in last.iter_mut().enumerate() {
                    if !out.sent[i] {
                        *prev = None;
                        continue;
                    }
                    sent += 1;
                    let p = Vector3::from(out.position_m[i]);
                    prop_assert!(fence.contains(&p), "{p:?}");
                    prop_assert!(!inside_any(&p, &inflated), "{p:?} inside the obstacle");
                    if let Some((q, tq)) = *prev {
                        let dt = (t - tq) as f64 * 1e-9;
                        prop_assert!((p - q).norm() <= vmax * dt + EPS, "{q:?} -> {p:?} in {dt} s");
                    }
                    *prev = Some((p, t));
                }
            }
        }
        prop_assert!(sent > 0);
    }
}

fn finite_v3() -> impl Strategy<Value = Vector3<f64>> {
    (-4.0..4.0f64, -4.0..4.0f64, -1.0..3.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// Mostly finite plan points (a plan with a NaN is rejected whole), some wild.
fn plan_point() -> impl Strategy<Value = Vector3<f64>> {
    prop_oneof![40 => finite_v3(), 1 => any_v3()]
}
