//! The rules of `docs/safety.md`'s fault table that `tests.rs` leaves out, each on the
//! simulated clock with its own timing: hold points kept apart, `state-invalid`'s
//! landing time and its mocap variant, a planner back in time, the land retry, a drone
//! that never had a plan, and the reasons of the `control` commands.

use brswarm_config::RunConfig;
use brswarm_msgs::{Header, SafetyState};

use super::tests::{FirstSeen, MS, bridge_of, config, fly, fly_with_mocap, mocap_of, plan_from_truth};
use super::*;
use crate::{BackendError, BackendLink, SimBackend, TrueState};

/// True centre distance of drones `i` and `j`, m.
fn true_distance<B: Backend>(b: &Bridge<B>, i: usize, j: usize) -> f64 {
    let p = |k| b.backend().true_state(k).expect("a drone").position_m;
    (p(i) - p(j)).norm()
}

/// Plans flying drones 0 and 1 of `b` towards each other's start at 0.4 m/s each, from
/// their true positions, until their true centres are 0.6 m apart; none after.
fn head_on_until_0_6_m_apart(
    b: &Bridge<SimBackend>,
) -> impl FnMut(&Bridge<SimBackend>, u64, u64) -> Option<Plan> + use<> {
    let starts = b.params().starts.clone();
    let toward = |i: usize, j: usize| (starts[j] - starts[i]).normalize() * 0.4;
    let v = [toward(0, 1), toward(1, 0)];
    let mut planning = true;
    move |b, cycle, t| {
        planning &= true_distance(b, 0, 1) > 0.6;
        planning.then(|| plan_from_truth(b, cycle, t, &v))
    }
}

/// Two drones crossing head-on (0.8 m/s closing) whose plans stop coming when they are
/// 0.6 m apart: they fly the last plan on for the 0.3 s it takes to call it stale and
/// hold about 0.4 m apart, inside `game.safety_distance_m` = 0.5 m (the 0.44 m near-miss of
/// docs/safety.md). The bridge chooses hold points 0.55 m apart, and once the drones have
/// settled on them (0.6 s) they stay ≥ 0.5 m apart, through their landing too. The
/// separation filter is off here: it would have braked them ≥ 0.55 m apart (the next
/// test), and this is the rule behind it.
#[test]
fn two_crossing_drones_hold_at_points_kept_the_safety_distance_apart() {
    let mut c = config(2);
    c.game.safety_distance_m = 0.5;
    let mut b = bridge_of(&c);
    b.params.separation_filter = false;
    let plans = head_on_until_0_6_m_apart(&b);
    let (mut held_at_ns, mut held_apart_m) = (None, f64::NAN);
    let mut min_settled_m = f64::INFINITY;
    fly(&mut b, 0, 5000 * MS, plans, |b, out| {
        let t = (out.seq + 1) * 20 * MS; // the first tick (seq 0) is at 20 ms
        let holding = (0..2).all(|i| matches!(b.mode(i), Some(AgentMode::Holding { .. })));
        if holding && held_at_ns.is_none() {
            held_at_ns = Some(t);
            held_apart_m = true_distance(b, 0, 1);
        }
        if held_at_ns.is_some_and(|h| t >= h + 600 * MS) {
            min_settled_m = min_settled_m.min(true_distance(b, 0, 1));
        }
    });
    let held_at_ns = held_at_ns.expect("both drones held");
    let hold_gap = (b.agents[0].hold_m - b.agents[1].hold_m).norm();
    eprintln!("held {held_apart_m:.3} m apart, hold points {hold_gap:.3} m apart, settled ≥ {min_settled_m:.3} m");
    assert!((0.35..=0.45).contains(&held_apart_m), "the drones held {held_apart_m} m apart, not ≈ 0.4 m");
    let d = b.params().separation_m + 0.05;
    assert!(hold_gap >= d - 1e-9, "hold points {hold_gap} m apart < {d} m");
    assert!(min_settled_m >= 0.5, "settled on their hold points {min_settled_m} m apart < 0.5 m");
    assert!(min_settled_m.is_finite(), "never measured after {} s", held_at_ns as f64 * 1e-9);
    // they then landed for the stale plans (1.5 s after the last one), apart
    for i in 0..2 {
        assert_eq!(b.safety().reason(i), Ok(SafetyReason::PlanStale));
        assert!(b.mode(i).is_some_and(|m| m.is_down_or_going_down()), "drone {i}: {:?}", b.mode(i));
    }
}

/// A drone whose plans stop while it passes over another (0.7 m above it, so ≥ the
/// distance apart in 3D) holds at a point pushed ≥ the safety distance + 5 cm from the
/// other *horizontally*: their vertical landings after the hold never bring one onto the
/// other (true distance ≥ 0.5 m to the end, both landed).
#[test]
fn a_drone_holding_above_another_is_moved_aside_before_both_land() {
    let mut c = config(2);
    c.game.safety_distance_m = 0.5;
    let mut b = bridge_of(&c);
    let starts = b.params().starts.clone();
    let across = Vector3::new(starts[1].x - starts[0].x, starts[1].y - starts[0].y, 0.0);
    let v = [across.normalize() * 0.8 + Vector3::new(0.0, 0.0, 0.7 * 0.8 / across.norm()), Vector3::zeros()];
    let mut planning = true;
    let mut min_m = f64::INFINITY;
    fly(
        &mut b,
        0,
        9000 * MS,
        |b, cycle, t| {
            let p = |k| b.backend().true_state(k).expect("a drone").position_m;
            planning &= Vector3::new(p(0).x - p(1).x, p(0).y - p(1).y, 0.0).norm() > 0.15;
            planning.then(|| plan_from_truth(b, cycle, t, &v))
        },
        |b, _| min_m = min_m.min(true_distance(b, 0, 1)),
    );
    let (h0, h1) = (b.agents[0].hold_m, b.agents[1].hold_m);
    let apart = Vector3::new(h0.x - h1.x, h0.y - h1.y, 0.0).norm();
    eprintln!("hold points {apart:.3} m apart horizontally (z {:.2} / {:.2}), closest {min_m:.3} m", h0.z, h1.z);
    assert!(h0.z - h1.z > 0.4, "drone 0 was not above drone 1: z {} / {}", h0.z, h1.z);
    assert!(apart >= 0.55 - 1e-9, "hold points {apart} m apart horizontally < 0.55 m");
    assert!(min_m >= 0.5, "true distance {min_m} m < 0.5 m");
    for i in 0..2 {
        assert_eq!(b.mode(i), Some(AgentMode::Landed), "drone {i}");
        assert_eq!(b.safety().reason(i), Ok(SafetyReason::PlanStale));
    }
}

/// The same crossing with the separation filter on: the drones brake before their
/// stopping segments come within 0.55 m, hold where they stopped, and their true centres
/// never come within the 0.5 m safety distance.
#[test]
fn with_the_filter_two_crossing_drones_never_come_within_the_safety_distance() {
    let mut c = config(2);
    c.game.safety_distance_m = 0.5;
    let mut b = bridge_of(&c);
    let plans = head_on_until_0_6_m_apart(&b);
    let mut min_m = f64::INFINITY;
    fly(&mut b, 0, 5000 * MS, plans, |b, _| min_m = min_m.min(true_distance(b, 0, 1)));
    eprintln!("closest {min_m:.3} m, brakes {} / {}", b.separation_brakes(0), b.separation_brakes(1));
    assert!(min_m >= 0.5, "true distance {min_m} m < 0.5 m");
    assert!(b.separation_brakes(0) >= 1 && b.separation_brakes(1) >= 1, "the filter never braked");
    let hold_gap = (b.agents[0].hold_m - b.agents[1].hold_m).norm();
    assert!(hold_gap >= 0.55 - 1e-9, "hold points {hold_gap} m apart");
}

/// A drone whose plans come planned from an invalid state holds 3 cycle periods after the
/// last usable plan and lands `safety.plan_land_s` = 1.5 s after it, as `state-invalid`;
/// the other drone flies on.
#[test]
fn plans_from_an_invalid_state_hold_then_land_plan_land_s_after_the_last_usable_one() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.4, 0.0, 0.0), Vector3::zeros()];
    let mut seen = FirstSeen::new();
    fly_with_mocap(
        &mut b,
        0,
        4000 * MS,
        |b, cycle, t| {
            let mut plan = plan_from_truth(b, cycle, t, &v);
            plan.state_valid[0] = t < 1000 * MS;
            Some(plan)
        },
        |b, _| Some(mocap_of(b, |_| true)),
        |b, t| seen.see(b, 0, t),
    );
    // the last usable plan came at 0.905 s (0.9 s + 5 ms): hold once older than 0.3 s
    // (seen at the tick of 1.22 s), land once older than 1.5 s (the tick of 2.42 s)
    let (hold, landing) = (seen.at(SafetyState::Hold), seen.at(SafetyState::Landing));
    assert!((hold - 1.22).abs() < 0.011, "held at {hold} s");
    assert!((landing - 2.42).abs() < 0.011, "landing at {landing} s");
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::StateInvalid));
    assert_eq!(b.safety().state(1), Ok(SafetyState::Flying), "the other drone flies on");
    assert_eq!(b.mode(1), Some(AgentMode::Tracking));
}

/// Plans from an invalid state of a drone whose pose is lost too: it lands for the mocap
/// reason (`mocap-stale`), at the plan rule's time (1.5 s after the last usable plan,
/// before the mocap rule's 1.5 s after the last fresh pose).
#[test]
fn plans_from_an_invalid_state_of_a_lost_pose_land_for_the_mocap_reason() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.4, 0.0, 0.0), Vector3::zeros()];
    let mut seen = FirstSeen::new();
    fly_with_mocap(
        &mut b,
        0,
        4000 * MS,
        |b, cycle, t| {
            let mut plan = plan_from_truth(b, cycle, t, &v);
            plan.state_valid[0] = t < 1000 * MS;
            Some(plan)
        },
        |b, t| Some(mocap_of(b, |i| i != 0 || t < 1000 * MS)),
        |b, t| seen.see(b, 0, t),
    );
    let landing = seen.at(SafetyState::Landing);
    assert!((landing - 2.42).abs() < 0.011, "landing at {landing} s");
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::MocapStale));
    assert_eq!(b.safety().state(1), Ok(SafetyState::Flying), "the other drone flies on");
}

/// A failed planner that is back after 1.5 s (< `safety.planner_land_s` = 3 s): its drone
/// held at once, resumes on the next plan, and is never landed; the other flies on.
#[test]
fn a_planner_back_before_planner_land_s_resumes_its_drone() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.3, 0.0, 0.0), Vector3::new(-0.3, 0.0, 0.0)];
    let failed = 1000 * MS..2500 * MS;
    let mut seen = FirstSeen::new();
    let mut resumed_ns = None;
    fly(
        &mut b,
        0,
        7000 * MS,
        |b, cycle, t| {
            let mut plan = plan_from_truth(b, cycle, t, &v);
            if failed.contains(&t) {
                plan.set_status(1, AgentStatus::Failed);
            }
            Some(plan)
        },
        |b, out| {
            let t = (out.seq + 1) * 20 * MS; // the first tick (seq 0) is at 20 ms
            seen.see(b, 1, t);
            if t > 2500 * MS && resumed_ns.is_none() && b.mode(1) == Some(AgentMode::Tracking) {
                resumed_ns = Some(t);
            }
        },
    );
    // the first failed status arrives at 1.005 s: held at the next tick
    assert!((seen.at(SafetyState::Hold) - 1.02).abs() < 0.011, "held at {}", seen.at(SafetyState::Hold));
    let resumed = resumed_ns.expect("the drone resumed") as f64 * 1e-9;
    assert!((resumed - 2.52).abs() < 0.011, "resumed at {resumed} s");
    assert_eq!(b.mode(1), Some(AgentMode::Tracking));
    assert_eq!(b.safety().state(1), Ok(SafetyState::Flying));
    assert_eq!(b.safety().reason(1), Ok(SafetyReason::None));
    assert!(seen.0.iter().all(|(s, t)| *s == SafetyState::Hold || t.is_none()), "never landing: {:?}", seen.0);
    assert_eq!(b.mode(0), Some(AgentMode::Tracking), "the other flies on");
}

/// A drone that never had a plan is not landed by the plan rule: the sim's drones hover
/// at their starts (waiting) for 5 s of fresh mocap and no plan; a drone whose plans all
/// came from an invalid state is not either. The rule is live: once a plan was flown,
/// its absence lands the drone 1.5 s later.
#[test]
fn a_drone_that_never_had_a_plan_is_not_landed_by_the_plan_rule() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let mut seen = [FirstSeen::new(), FirstSeen::new()];
    fly_with_mocap(
        &mut b,
        0,
        5000 * MS,
        |_, _, _| None,
        |b, _| Some(mocap_of(b, |_| true)),
        |b, t| (0..2).for_each(|i| seen[i].see(b, i, t)),
    );
    for (i, seen) in seen.iter().enumerate() {
        assert!(seen.0.iter().all(|(_, t)| t.is_none()), "drone {i}: {:?}", seen.0);
        assert_eq!(b.mode(i), Some(AgentMode::Waiting));
    }
    // plans from 5 s to 6 s, drone 1's always from an invalid state; then none
    let v = [Vector3::new(0.3, 0.0, 0.0), Vector3::zeros()];
    let mut seen = [FirstSeen::new(), FirstSeen::new()];
    fly_with_mocap(
        &mut b,
        5000 * MS,
        10_000 * MS,
        |b, cycle, t| {
            let mut plan = plan_from_truth(b, cycle, t, &v);
            plan.state_valid[1] = false;
            (t < 6000 * MS).then_some(plan)
        },
        |b, _| Some(mocap_of(b, |_| true)),
        |b, t| (0..2).for_each(|i| seen[i].see(b, i, t)),
    );
    // the last plan (snapshot 5.9 s) came at 5.905 s: drone 0 lands once it is 1.5 s old
    let landing = seen[0].at(SafetyState::Landing);
    assert!((landing - 7.42).abs() < 0.011, "drone 0 landing at {landing} s");
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::PlanStale));
    assert!(seen[1].0.iter().all(|(_, t)| t.is_none()), "drone 1: {:?}", seen[1].0);
    assert_eq!(b.mode(1), Some(AgentMode::Waiting));
}

/// `land` and `stop` on `control` land at once with the command's reason: `operator`
/// (a `land` without one), `process-fault` (the launcher's), `run-end` (a `stop`).
#[test]
fn control_commands_land_at_once_with_their_reason() {
    let c = config(3);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.3, 0.0, 0.0); 3];
    fly(&mut b, 0, 500 * MS, |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)), |_, _| {});
    let only = |agent: usize, control: Control| Control { agents_mask: 1 << agent, ..control };
    b.on_control(&only(0, Control::new(Header::ZERO, 1, Command::Land)), 500 * MS).expect("land");
    let fault = Control::new(Header::ZERO, 2, Command::Land).because(SafetyReason::ProcessFault);
    b.on_control(&only(1, fault), 600 * MS).expect("land");
    b.on_control(&Control::new(Header::ZERO, 3, Command::Stop), 700 * MS).expect("stop");
    let expected = [(SafetyReason::Operator, 500), (SafetyReason::ProcessFault, 600), (SafetyReason::RunEnd, 700)];
    for (i, (reason, at_ms)) in expected.into_iter().enumerate() {
        assert_eq!(b.safety().state(i), Ok(SafetyState::Landing), "drone {i}");
        assert_eq!(b.safety().reason(i), Ok(reason), "drone {i}");
        assert_eq!(b.safety().since_mono_ns[i], at_ms * MS, "drone {i} landing since");
    }
    // a later command does not overwrite the reason of a landing
    b.on_control(&Control::new(Header::ZERO, 4, Command::Stop).because(SafetyReason::ProcessFault), 800 * MS)
        .expect("stop");
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::Operator));
    fly(&mut b, 800 * MS, 3000 * MS, |_, _, _| None, |_, _| {});
    for (i, (reason, _)) in expected.into_iter().enumerate() {
        assert_eq!(b.safety().state(i), Ok(SafetyState::Landed), "drone {i}");
        assert_eq!(b.safety().reason(i), Ok(reason), "drone {i}");
    }
}

/// The sim backend with faults: it refuses the first `refusals` `land` calls (and notes
/// when each came), and its link to the drones is lost from `lose_at_s` on (its
/// `BackendLink::lost`, as the Crazyswarm2 backend reports a server gone).
pub(super) struct FaultySim {
    sim: SimBackend,
    refusals: usize,
    lose_at_s: f64,
    now_s: f64,
    land_calls_s: Vec<f64>,
    /// Every frame handed over for the drones' estimators, with the clock of its last poll.
    pub(super) poses_given: Vec<(f64, MocapState)>,
}

impl FaultySim {
    pub(super) fn new(c: &RunConfig) -> Self {
        let sim = SimBackend::from_config(c).expect("sim");
        Self {
            sim,
            refusals: 0,
            lose_at_s: f64::INFINITY,
            now_s: 0.0,
            land_calls_s: Vec::new(),
            poses_given: Vec::new(),
        }
    }
}

impl Backend for FaultySim {
    fn name(&self) -> &'static str {
        "faulty-sim"
    }
    fn mocap_poses(&mut self, state: &MocapState) -> Result<(), BackendError> {
        self.poses_given.push((self.now_s, *state));
        Ok(())
    }
    fn agent_count(&self) -> usize {
        self.sim.agent_count()
    }
    fn poll(&mut self, now_s: f64) -> Result<(), BackendError> {
        self.now_s = now_s;
        self.sim.poll(now_s)
    }
    fn send_setpoints(&mut self, setpoints: &[Option<Setpoint>]) -> Result<(), BackendError> {
        self.sim.send_setpoints(setpoints)
    }
    fn hold(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        self.sim.hold(agent, position_m)
    }
    fn land(&mut self, agent: usize) -> Result<(), BackendError> {
        self.land_calls_s.push(self.now_s);
        if self.refusals > 0 {
            self.refusals -= 1;
            return Err(BackendError::UnknownAgent { backend: "faulty-sim", agent, agents: 0 });
        }
        self.sim.land(agent)
    }
    fn takeoff(&mut self, agent: usize, height_m: f64) -> Result<(), BackendError> {
        self.sim.takeoff(agent, height_m)
    }
    fn emergency(&mut self) -> Result<(), BackendError> {
        self.sim.emergency()
    }
    fn emergency_one(&mut self, agent: usize) -> Result<(), BackendError> {
        self.sim.emergency_one(agent)
    }
    fn phase(&self, agent: usize) -> DronePhase {
        self.sim.phase(agent)
    }
    fn true_state(&self, agent: usize) -> Option<TrueState> {
        self.sim.true_state(agent)
    }
    fn sim_step(&self) -> Option<u64> {
        self.sim.sim_step()
    }
    fn link(&self) -> BackendLink {
        let mut link = self.sim.link();
        if self.now_s >= self.lose_at_s {
            link.lost = Some("the server is gone (test)".into());
        }
        link
    }
}

/// A `land` the backend refuses is asked again every `LAND_RETRY_S` (0.5 s) until it is
/// taken, counted in the errors, and the drone then lands; nothing is asked after that.
#[test]
fn a_refused_land_is_retried_every_land_retry_s_until_taken() {
    let c = config(2);
    let backend = FaultySim { refusals: 2, ..FaultySim::new(&c) };
    let mut b = Bridge::new(backend, BridgeParams::from_config(&c), 0).expect("bridge");
    let v = [Vector3::new(0.3, 0.0, 0.0), Vector3::zeros()];
    fly(&mut b, 0, 500 * MS, |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)), |_, _| {});
    let mut land = Control::new(Header::ZERO, 1, Command::Land);
    land.agents_mask = 0b01;
    b.on_control(&land, 500 * MS).expect("land");
    assert_eq!(b.safety().state(0), Ok(SafetyState::Landing), "landing from the first refusal on");
    fly(&mut b, 500 * MS, 4000 * MS, |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)), |_, _| {});
    let calls = &b.backend().land_calls_s;
    assert_eq!(calls.len(), 3, "refused twice, taken the third time: {calls:?}");
    for (k, t) in calls.iter().enumerate() {
        let due = 0.5 + LAND_RETRY_S * k as f64;
        // (the bridge is polled every 4 ms: a retry is due at the first poll at or after)
        assert!(*t >= due - 1e-9 && *t < due + 0.004 + 1e-9, "call {k} at {t} s, due at {due} s: {calls:?}");
    }
    assert_eq!(b.errors(), 2);
    assert!(b.last_error().is_some_and(|e| e.contains("landing drone 0")), "{:?}", b.last_error());
    assert_eq!(b.safety().state(0), Ok(SafetyState::Landed));
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::Operator));
    assert_eq!(b.mode(1), Some(AgentMode::Tracking), "the other flies on");
}

/// `link-lost`: the first poll that sees the backend's link lost lands every drone at
/// once (reason `link-lost`, at that instant on the simulated clock), says why once, and
/// the drones land.
#[test]
fn a_lost_link_lands_every_drone_at_the_poll_that_sees_it() {
    let c = config(2);
    let backend = FaultySim { lose_at_s: 1.0, ..FaultySim::new(&c) };
    let mut b = Bridge::new(backend, BridgeParams::from_config(&c), 0).expect("bridge");
    let v = [Vector3::new(0.3, 0.0, 0.0), Vector3::new(-0.3, 0.0, 0.0)];
    let mut out = BridgeSetpoints::ZERO;
    let mut said = Vec::new();
    let mut landing_at = [None; 2];
    let mut t = 0;
    while t < 5000 * MS {
        t += 4 * MS;
        b.poll(t).expect("poll");
        if let Some(why) = b.watch_link(t) {
            said.push((t, why));
        }
        for (i, at) in landing_at.iter_mut().enumerate() {
            if at.is_none() && b.safety().state(i) == Ok(SafetyState::Landing) {
                *at = Some(t);
            }
        }
        if t.is_multiple_of(20 * MS) {
            b.tick(t, &mut out).expect("tick");
        }
        if t.is_multiple_of(100 * MS) && t < 1000 * MS {
            let plan = plan_from_truth(&b, t / (100 * MS), t, &v);
            b.on_plan(&plan, t + 5 * MS);
        }
    }
    assert_eq!(said, [(1000 * MS, "the server is gone (test)".to_string())], "said once, at the first poll at 1 s");
    assert_eq!(b.link_lost(), Some("the server is gone (test)"));
    for (i, at) in landing_at.iter().enumerate() {
        assert_eq!(*at, Some(1000 * MS), "drone {i} landing at once");
        assert_eq!(b.safety().reason(i), Ok(SafetyReason::LinkLost), "drone {i}");
        assert_eq!(b.safety().state(i), Ok(SafetyState::Landed), "drone {i}");
    }
}
