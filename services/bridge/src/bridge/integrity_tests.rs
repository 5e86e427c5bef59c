//! Mocap integrity (`docs/safety.md`, "Mocap integrity"), each rule on the simulated
//! clock with its own timing: a lost pose named by the mocap service's integrity bits
//! (`mocap-frozen`, `pose-jump`), the bridge's re-acquisition gate against the drone's
//! reference (`pose-jump`), a pose outside the fence (`pose-outside-fence`), a pose off
//! its reference (`tracking-error`), a plan that starts far from the drone (`plan-far`),
//! and a normal flight that trips none of them.

use brswarm_msgs::SafetyState;

use super::tests::{FirstSeen, MS, bridge_of, config, fly_with_mocap, mocap_of, plan_from_truth};
use super::*;
use crate::SimBackend;

/// Two drones 4 m apart (a 4 m circle: a ghost of the other drone is far out of reach),
/// flying across at 0.4 m/s and standing.
fn two_drones() -> (Bridge<SimBackend>, [Vector3<f64>; 2]) {
    let mut c = config(2);
    c.scenario.diameter_m = 4.0;
    (bridge_of(&c), [Vector3::new(0.0, 0.4, 0.0), Vector3::zeros()])
}

/// Mocap of the truth with every pose lost from 1.0 to 1.15 s, then drone 1's body under
/// drone 0's name (a mocap swap).
fn swapped_after_a_gap<B: Backend>(b: &Bridge<B>, t: u64) -> MocapState {
    let gap = (1000 * MS..1150 * MS).contains(&t);
    let mut m = mocap_of(b, |_| !gap);
    if t >= 1150 * MS {
        m.position_m[0] = truth(b, 1).into();
    }
    m
}

/// The true position of drone `i`, m.
fn truth<B: Backend>(b: &Bridge<B>, i: usize) -> Vector3<f64> {
    b.backend().true_state(i).expect("a drone").position_m
}

/// A mocap state lost for drone `agent` (stale) with the mocap service's `bits`, from
/// `from_ns` on; every other drone fresh at its true position.
fn lost_from<B: Backend>(b: &Bridge<B>, t: u64, agent: usize, from_ns: u64, bits: u8) -> MocapState {
    let mut m = mocap_of(b, |i| i != agent || t < from_ns);
    if t >= from_ns {
        m.integrity[agent] = bits;
    }
    m
}

/// A pose lost with the mocap service's frozen bit (bit-identical poses) holds 0.3 s after
/// its last fresh pose and lands 1.5 s after it, as `mocap-frozen`; with the jump bit (a
/// re-acquisition out of reach), as `pose-jump`; without a bit, `mocap-stale` (the rule
/// is the mocap rule, the reason names why). The other drone flies on.
#[test]
fn a_lost_pose_holds_and_lands_for_the_reason_of_its_integrity_bits() {
    for (bits, reason) in [
        (MocapState::INTEGRITY_FROZEN, SafetyReason::MocapFrozen),
        (MocapState::INTEGRITY_JUMP, SafetyReason::PoseJump),
        (0, SafetyReason::MocapStale),
    ] {
        let (mut b, v) = two_drones();
        let mut seen = FirstSeen::new();
        fly_with_mocap(
            &mut b,
            0,
            4000 * MS,
            |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
            |b, t| Some(lost_from(b, t, 0, 1000 * MS, bits)),
            |b, t| seen.see(b, 0, t),
        );
        // last fresh pose at 0.99 s: hold once older than 0.3 s, land once older than 1.5 s
        let (hold, landing) = (seen.at(SafetyState::Hold), seen.at(SafetyState::Landing));
        assert!((hold - 1.3).abs() < 0.03, "{reason}: held at {hold} s");
        assert!((landing - 2.5).abs() < 0.03, "{reason}: landing at {landing} s");
        assert_eq!(b.safety().reason(0), Ok(reason));
        assert_eq!(b.safety().state(0), Ok(SafetyState::Landed), "{reason}");
        assert_eq!(b.safety().state(1), Ok(SafetyState::Flying), "{reason}: the other drone flies on");
    }
}

/// A mocap swap seen by the bridge: drone 0's pose is lost for 0.15 s (stale, as when the
/// mocap service's velocity gate held the jump out) and comes back at drone 1's position,
/// 4 m away. The bridge's gate rejects it (farther from the drone's reference than 0.3 m
/// plus the braking reach of the time since its last good pose), so drone 0 holds 0.3 s after
/// its last good pose and lands 1.5 s after it, as `pose-jump`, on its own estimate: no
/// setpoint toward the ghost is ever streamed. Drone 1, lost for the same 0.15 s and back
/// where it is, is re-acquired and flies on.
#[test]
fn a_reacquired_pose_out_of_reach_of_the_reference_is_rejected_and_lands_for_pose_jump() {
    let (mut b, v) = two_drones();
    let start0 = b.params().starts[0];
    let mut seen = FirstSeen::new();
    let mut nearest_ghost_m = f64::INFINITY;
    fly_with_mocap(
        &mut b,
        0,
        4000 * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |b, t| Some(swapped_after_a_gap(b, t)),
        |b, t| {
            seen.see(b, 0, t);
            // what drone 0 is told, against where the ghost is
            if let Some(s) = b.agents[0].envelope.last() {
                nearest_ghost_m = nearest_ghost_m.min((s.position_m - truth(b, 1)).norm());
            }
        },
    );
    let (hold, landing) = (seen.at(SafetyState::Hold), seen.at(SafetyState::Landing));
    assert!((hold - 1.3).abs() < 0.03, "held at {hold} s");
    assert!((landing - 2.5).abs() < 0.03, "landing at {landing} s");
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::PoseJump));
    assert!(nearest_ghost_m > 3.0, "drone 0 was streamed to {nearest_ghost_m} m from the ghost");
    assert!((truth(&b, 0) - start0).norm() < 1.0, "drone 0 stayed near its path: {:?}", truth(&b, 0));
    assert_eq!(b.safety().state(1), Ok(SafetyState::Flying), "drone 1 was re-acquired where it is");
    assert_eq!(b.mode(1), Some(AgentMode::Tracking));
}

/// The drones' own estimators get only the poses the bridge accepts: drone 0's body
/// swapped for drone 1's after a 150 ms gap is rejected by the re-acquisition gate, and
/// is never handed to the backend for drone 0 (Crazyswarm2's `/poses` with the natnet
/// source), while drone 1's poses keep coming.
#[test]
fn a_rejected_pose_never_reaches_the_drones_estimators() {
    let mut c = config(2);
    c.scenario.diameter_m = 4.0;
    let backend = super::rule_tests::FaultySim::new(&c);
    let mut b = Bridge::new(backend, BridgeParams::from_config(&c), 0).expect("bridge");
    let v = [Vector3::new(0.0, 0.4, 0.0), Vector3::zeros()];
    fly_with_mocap(
        &mut b,
        0,
        3000 * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |b, t| Some(swapped_after_a_gap(b, t)),
        |_, _| {},
    );
    let given = &b.backend().poses_given;
    assert!(given.iter().any(|(t, m)| *t < 1.0 && m.valid[0]), "drone 0's poses were given before the gap");
    let swapped: Vec<f64> = given.iter().filter(|(t, m)| *t >= 1.15 && m.valid[0]).map(|(t, _)| *t).collect();
    assert!(swapped.is_empty(), "drone 0 was given the swapped pose at {:?} s", &swapped[..swapped.len().min(5)]);
    assert!(given.iter().any(|(t, m)| *t > 2.9 && m.valid[1]), "drone 1's poses keep coming");
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::PoseJump));
}

/// A fresh pose 0.2 m outside the geofence (more than `safety.fence_margin_m` = 0.1 m)
/// holds its drone at once and lands it `FAULT_LAND_S` = 1.0 s later, as
/// `pose-outside-fence`, even though its poses come back inside; 0.05 m outside (within
/// the margin) is nothing. The other drone flies on.
#[test]
fn a_pose_outside_the_fence_holds_at_once_and_lands_fault_land_s_later() {
    for (outside_m, trips) in [(0.2, true), (0.05, false)] {
        let mut c = config(2);
        c.workspace.min_m = Some([-3.0, -3.0, 0.0]);
        c.workspace.max_m = Some([3.0, 3.0, 2.0]);
        let mut b = bridge_of(&c);
        let fence_max_x = b.params().limits.geofence.max_m.x;
        let v = [Vector3::new(0.0, 0.4, 0.0), Vector3::zeros()];
        let mut seen = FirstSeen::new();
        fly_with_mocap(
            &mut b,
            0,
            3500 * MS,
            |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
            |b, t| {
                let mut m = mocap_of(b, |_| true);
                if (1000 * MS..1100 * MS).contains(&t) {
                    m.position_m[0][0] = fence_max_x + outside_m; // a reflection beyond the wall
                }
                Some(m)
            },
            |b, t| seen.see(b, 0, t),
        );
        if !trips {
            assert_eq!(b.safety().state(0), Ok(SafetyState::Flying), "{outside_m} m outside is within the margin");
            continue;
        }
        let (hold, landing) = (seen.at(SafetyState::Hold), seen.at(SafetyState::Landing));
        // the pose at 1.0 s; the hold at the next tick, the landing 1.0 s after the pose
        assert!((hold - 1.0).abs() < 0.021, "held at {hold} s");
        assert!((landing - 2.0).abs() < 0.021, "landing at {landing} s");
        assert_eq!(b.safety().reason(0), Ok(SafetyReason::PoseOutsideFence));
        assert_eq!(b.safety().state(1), Ok(SafetyState::Flying), "the other drone flies on");
    }
}

/// Fresh poses 0.4 m off the drone's reference (more than `safety.tracking_error_m` =
/// 0.3 m) from 1.0 s on hold it once they have been off for `safety.tracking_error_s` =
/// 1.0 s and land it `FAULT_LAND_S` = 1.0 s later, as `tracking-error`; 0.25 m off, or
/// 0.4 m off for 0.9 s, is nothing. The other drone flies on.
#[test]
fn poses_off_the_reference_for_tracking_error_s_hold_then_land_for_tracking_error() {
    for (off_m, for_ms, trips) in [(0.4, 3000, true), (0.25, 3000, false), (0.4, 900, false)] {
        let (mut b, v) = two_drones();
        let mut seen = FirstSeen::new();
        fly_with_mocap(
            &mut b,
            0,
            4000 * MS,
            |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
            |b, t| {
                let mut m = mocap_of(b, |_| true);
                if (1000 * MS..(1000 + for_ms) * MS).contains(&t) {
                    m.position_m[0][2] += off_m; // a pose that drifted up (or a drone that did)
                }
                Some(m)
            },
            |b, t| seen.see(b, 0, t),
        );
        let label = format!("{off_m} m off for {for_ms} ms");
        if !trips {
            assert_eq!(b.safety().state(0), Ok(SafetyState::Flying), "{label}");
            assert_eq!(b.mode(0), Some(AgentMode::Tracking), "{label}");
            continue;
        }
        let (hold, landing) = (seen.at(SafetyState::Hold), seen.at(SafetyState::Landing));
        assert!((hold - 2.0).abs() < 0.021, "{label}: held at {hold} s");
        assert!((landing - 3.0).abs() < 0.021, "{label}: landing at {landing} s");
        assert_eq!(b.safety().reason(0), Ok(SafetyReason::TrackingError));
        assert_eq!(b.safety().state(1), Ok(SafetyState::Flying), "{label}: the other drone flies on");
    }
}

/// Plans for drone 0 that start 1 m from it (planned from a ghost) from 1.0 s on are
/// refused: each counted as an error, the drone keeps its reference (it flies its last
/// usable plan on, then holds), holds 3 cycle periods after its last usable plan and lands
/// `safety.plan_land_s` = 1.5 s after it, as `plan-far`. Plans starting 0.4 m off
/// (within `safety.plan_start_m` = 0.5 m) for 0.3 s are flown. The other drone flies on.
#[test]
fn plans_starting_far_from_the_reference_are_refused_and_land_for_plan_far() {
    for (off_m, until_ms, refused) in [(1.0, 4000, true), (0.4, 1300, false)] {
        let (mut b, v) = two_drones();
        let mut seen = FirstSeen::new();
        let mut reference_end = None;
        fly_with_mocap(
            &mut b,
            0,
            4000 * MS,
            |b, cycle, t| {
                let mut plan = plan_from_truth(b, cycle, t, &v);
                if (1000 * MS..until_ms * MS).contains(&t) {
                    for p in &mut plan.trajectories[0].points[..10] {
                        p[0] += off_m;
                    }
                }
                Some(plan)
            },
            |b, _| Some(mocap_of(b, |_| true)),
            |b, t| {
                seen.see(b, 0, t);
                if t == 1000 * MS {
                    reference_end = Some(b.reference(0).expect("drone 0").end_m());
                }
            },
        );
        if !refused {
            assert_eq!(b.safety().state(0), Ok(SafetyState::Flying), "{off_m} m off is flown");
            assert_eq!(b.errors(), 0);
            continue;
        }
        let (hold, landing) = (seen.at(SafetyState::Hold), seen.at(SafetyState::Landing));
        // the last usable plan came at 0.905 s: hold at the tick of 1.22 s, land at 2.42 s
        assert!((hold - 1.22).abs() < 0.011, "held at {hold} s");
        assert!((landing - 2.42).abs() < 0.011, "landing at {landing} s");
        assert_eq!(b.safety().reason(0), Ok(SafetyReason::PlanFar));
        // the refused plans never moved its reference (three came before the hold)
        assert!(b.errors() >= 3, "{} errors", b.errors());
        assert!(b.last_error().is_some_and(|e| e.contains("refused for drone 0")), "{:?}", b.last_error());
        let end = reference_end.expect("sampled at 1.0 s");
        assert!((end.x - b.params().starts[0].x).abs() < 0.01, "the reference went toward the far plan: {end:?}");
        assert_eq!(b.safety().state(1), Ok(SafetyState::Flying), "the other drone flies on");
    }
}

/// Normal flight trips none of the rules: six drones crossing a 4 m circle at the speed
/// limit (1.5 m/s) with an about-turn every second, the sim's noise on, mocap at the truth
/// (100 Hz) with a dropout every 7th frame per drone and a 0.15 s loss (stale) of one
/// drone mid-flight. Prints the largest pose-to-setpoint distance (the figure behind
/// `safety.tracking_error_m`'s default).
#[test]
fn normal_flight_at_the_limits_trips_no_integrity_rule() {
    let mut c = config(6);
    c.scenario.diameter_m = 4.0;
    c.bridge.sim_noise_m = 0.0005;
    let mut b = bridge_of(&c);
    let starts = b.params().starts.clone();
    let speed = b.params().limits.max_speed_mps;
    let mut worst_m: f64 = 0.0;
    fly_with_mocap(
        &mut b,
        0,
        6000 * MS,
        |b, cycle, t| {
            let sign = if (t / (1000 * MS)).is_multiple_of(2) { 1.0 } else { -1.0 };
            let v: Vec<Vector3<f64>> =
                starts.iter().map(|s| -Vector3::new(s.x, s.y, 0.0).normalize() * speed * sign).collect();
            Some(plan_from_truth(b, cycle, t, &v))
        },
        |b, t| {
            let frame = t / (10 * MS);
            let lost = (3000 * MS..3150 * MS).contains(&t);
            let mut m = mocap_of(b, |i| !((frame + i as u64).is_multiple_of(7) || i == 2 && lost));
            for i in 0..6 {
                m.stale[i] = i == 2 && lost; // a dropout is not stale
            }
            Some(m)
        },
        |b, _| {
            for i in 0..6 {
                if let Some(s) = b.agents[i].envelope.last() {
                    worst_m = worst_m.max((truth(b, i) - s.position_m).norm());
                }
            }
        },
    );
    eprintln!("largest distance of a drone from its streamed setpoint: {worst_m:.3} m");
    for i in 0..6 {
        assert_eq!(b.safety().state(i), Ok(SafetyState::Flying), "drone {i}: {:?}", b.safety().reason(i));
        assert_eq!(b.mode(i), Some(AgentMode::Tracking), "drone {i}");
    }
    assert!(worst_m < b.params().tracking_error_m, "{worst_m} m");
    assert_eq!(b.errors(), 0, "{:?}", b.last_error());
}
