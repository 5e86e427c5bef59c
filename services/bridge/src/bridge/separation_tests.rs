//! The separation filter in the bridge against the simulated drones' truth, on the
//! simulated clock: adversarial plans (two drones sent to one point, head-on at full
//! speed, a whole swarm to the centre, targets clamped onto one fence point) never bring
//! two drones' true centres closer than `game.safety_distance_m`.

use brswarm_config::RunConfig;
use proptest::prelude::*;

use super::tests::{MS, bridge_of, config, fly_with_mocap, mocap_of};
use super::*;
use crate::SimBackend;

/// A plan flying every drone straight from its true position towards `targets[i]` at
/// `speed` (m/s), stopping there: what a planner that ignores the others would send.
fn plan_towards(b: &Bridge<SimBackend>, now_ns: u64, targets: &[Vector3<f64>], speed: f64) -> Plan {
    let n = b.agent_count();
    let mut plan = Plan { n_agents: n as u32, horizon: 10, snapshot_mono_ns: now_ns, ..Plan::ZERO };
    plan.header.cycle = now_ns / (100 * MS);
    for (i, target) in targets.iter().enumerate().take(n) {
        plan.state_valid[i] = true;
        let p0 = b.backend().true_state(i).expect("a drone").position_m;
        let gap = target - p0;
        let dir = if gap.norm() > 1e-9 { gap / gap.norm() } else { Vector3::zeros() };
        let mut prev = 0.0;
        for k in 0..10 {
            let s = (speed * 0.2 * (k + 1) as f64).min(gap.norm());
            // the action that moves the point there in one 0.2 s step (a plan's start is
            // its first point less its first action's step: the drone's true position)
            plan.actions[i].actions[k] = (dir * ((s - prev) / 0.2)).into();
            plan.trajectories[i].points[k] = (p0 + dir * s).into();
            prev = s;
        }
    }
    plan
}

/// Flies `targets` for `seconds` with mocap from the truth; returns the smallest true
/// centre distance of any two drones (m) and the braking episodes of each drone.
fn fly_towards(c: &RunConfig, targets: &[Vector3<f64>], speed: f64, seconds: f64) -> (f64, Vec<u32>) {
    let mut b = bridge_of(c);
    let n = b.agent_count();
    let mut min_m = f64::INFINITY;
    fly_with_mocap(
        &mut b,
        0,
        (seconds * 1e3) as u64 * MS,
        |b, _, t| Some(plan_towards(b, t, targets, speed)),
        |b, _| Some(mocap_of(b, |_| true)),
        |b, _| {
            for i in 0..n {
                for j in i + 1..n {
                    let p = |k| b.backend().true_state(k).expect("a drone").position_m;
                    min_m = min_m.min((p(i) - p(j)).norm());
                }
            }
        },
    );
    for i in 0..n {
        assert_eq!(b.mode(i), Some(AgentMode::Tracking), "drone {i} stopped tracking: {:?}", b.safety().reason(i));
    }
    (min_m, (0..n).map(|i| b.separation_brakes(i)).collect())
}

/// Prints what a case measured and asserts no two true centres came within the safety
/// distance.
fn assert_kept_apart(c: &RunConfig, case: &str, min_m: f64, brakes: &[u32]) {
    eprintln!("{case}: closest {min_m:.3} m, brakes {brakes:?}");
    assert!(min_m >= c.game.safety_distance_m, "true distance {min_m} m < {} m", c.game.safety_distance_m);
}

fn centre(c: &RunConfig) -> Vector3<f64> {
    let s = c.scenario();
    s.agents.iter().map(|a| a.start).sum::<Vector3<f64>>() / s.agents.len() as f64
}

#[test]
fn two_drones_sent_to_one_point_stop_the_safety_distance_apart() {
    let c = config(2);
    let (min_m, brakes) = fly_towards(&c, &[centre(&c), centre(&c)], 1.0, 4.0);
    assert_kept_apart(&c, "two to one point", min_m, &brakes);
    assert!(brakes.iter().all(|n| *n >= 1), "the filter never braked: {brakes:?}");
}

#[test]
fn two_drones_head_on_at_full_speed_stop_the_safety_distance_apart() {
    let mut c = config(2);
    c.scenario.diameter_m = 4.0;
    let starts: Vec<Vector3<f64>> = c.scenario().agents.iter().map(|a| a.start).collect();
    let speed = c.bridge.max_speed_mps;
    let (min_m, brakes) = fly_towards(&c, &[starts[1], starts[0]], speed, 5.0);
    assert_kept_apart(&c, &format!("head-on at {speed} m/s"), min_m, &brakes);
    assert!(brakes.iter().all(|n| *n >= 1), "the filter never braked: {brakes:?}");
}

#[test]
fn a_whole_swarm_sent_to_the_centre_keeps_the_safety_distance() {
    let mut c = config(8);
    c.scenario.diameter_m = 4.0;
    let targets = vec![centre(&c); 8];
    let (min_m, brakes) = fly_towards(&c, &targets, c.bridge.max_speed_mps, 5.0);
    assert_kept_apart(&c, "eight to the centre", min_m, &brakes);
}

#[test]
fn targets_clamped_onto_one_fence_point_keep_the_safety_distance() {
    let mut c = config(2);
    c.workspace.min_m = Some([-1.5, -1.5, 0.0]);
    c.workspace.max_m = Some([1.5, 1.5, 1.5]);
    // both sent far outside the same corner: the plans are clamped onto one fence point
    let corner = Vector3::new(5.0, 5.0, 0.3);
    let (min_m, brakes) = fly_towards(&c, &[corner, corner], 1.0, 5.0);
    assert_kept_apart(&c, "clamped onto one corner", min_m, &brakes);
    assert!(brakes.iter().any(|n| *n >= 1), "the filter never braked: {brakes:?}");
}

/// Plans that pass each other (parallel lanes 0.7 m apart) are never braked.
#[test]
fn drones_passing_in_lanes_wider_than_the_distance_are_not_braked() {
    let mut c = config(2);
    c.scenario.diameter_m = 4.0;
    let starts: Vec<Vector3<f64>> = c.scenario().agents.iter().map(|a| a.start).collect();
    let across = (starts[1] - starts[0]).normalize();
    let side = Vector3::new(-across.y, across.x, 0.0) * 0.35;
    let (min_m, brakes) = fly_towards(&c, &[starts[1] + side, starts[0] - side], 1.0, 5.0);
    eprintln!("lanes: closest {min_m:.3} m, brakes {brakes:?}");
    assert_eq!(brakes, vec![0, 0], "drones passing {min_m:.3} m apart were braked");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Any drones (2–6, 1–4 m circle) sent anywhere (a target shared by several, or
    /// outside the fence) at any speed up to the limit: no two true centres closer than
    /// the safety distance.
    #[test]
    fn adversarial_plans_never_bring_two_drones_within_the_safety_distance(
        n in 2..=6usize, diameter in 1.5..4.0f64, speed in 0.3..1.5f64,
        picks in prop::collection::vec((0..3usize, -2.0..2.0f64, -2.0..2.0f64, 0.2..1.2f64), 6),
        fenced in any::<bool>()
    ) {
        let mut c = config(n);
        c.scenario.diameter_m = diameter;
        if fenced {
            // around the starts (a drone starting outside the fence is landed for
            // pose-outside-fence): the far targets are clamped onto its walls
            let half = (diameter / 2.0 + 0.5).max(1.5);
            c.workspace.min_m = Some([-half, -half, 0.0]);
            c.workspace.max_m = Some([half, half, 1.5]);
        }
        let shared = Vector3::new(picks[0].1, picks[0].2, picks[0].3);
        let targets: Vec<Vector3<f64>> = picks.iter().take(n).map(|(kind, x, y, z)| match kind {
            0 => shared,
            1 => Vector3::new(*x, *y, *z),
            _ => Vector3::new(x * 3.0, y * 3.0, *z),
        }).collect();
        let (min_m, brakes) = fly_towards(&c, &targets, speed, 4.0);
        prop_assert!(min_m >= c.game.safety_distance_m, "true distance {min_m} m (brakes {brakes:?})");
    }
}
