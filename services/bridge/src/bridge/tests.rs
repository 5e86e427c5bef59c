//! The bridge core against the sim backend: following, holding, landing, clamping.

use super::*;
use crate::SimBackend;
use brswarm_config::RunConfig;
use brswarm_msgs::{Header, SafetyState};

/// One millisecond, ns.
pub(super) const MS: u64 = 1_000_000;

/// A run config of `agents` drones on a 2 m circle, without sim noise.
pub(super) fn config(agents: usize) -> RunConfig {
    let mut c = RunConfig::default();
    c.scenario.agents = agents;
    c.scenario.diameter_m = 2.0;
    c.bridge.sim_noise_m = 0.0;
    c
}

/// A bridge over the sim backend of `c`, its clock starting at 0.
pub(super) fn bridge_of(c: &RunConfig) -> Bridge<SimBackend> {
    let backend = SimBackend::from_config(c).expect("sim backend");
    Bridge::new(backend, BridgeParams::from_config(c), 0).expect("bridge")
}

/// A plan with every agent flying at `velocities[i]` from its true position now.
pub(super) fn plan_from_truth<B: Backend>(b: &Bridge<B>, cycle: u64, now_ns: u64, velocities: &[Vector3<f64>]) -> Plan {
    let n = b.agent_count();
    let mut plan = Plan { n_agents: n as u32, horizon: 10, snapshot_mono_ns: now_ns, ..Plan::ZERO };
    plan.header.cycle = cycle;
    for (i, v) in velocities.iter().enumerate().take(n) {
        plan.state_valid[i] = true;
        let p0 = b.backend().true_state(i).expect("a drone").position_m;
        for k in 0..10 {
            plan.actions[i].actions[k] = (*v).into();
            plan.trajectories[i].points[k] = (p0 + v * (0.2 * (k + 1) as f64)).into();
        }
    }
    plan
}

/// Runs the bridge like the service: poll every 4 ms, setpoints every 20 ms, and a plan
/// from `make_plan` every 100 ms while it returns one.
pub(super) fn fly<B: Backend>(
    b: &mut Bridge<B>,
    from_ns: u64,
    to_ns: u64,
    mut make_plan: impl FnMut(&Bridge<B>, u64, u64) -> Option<Plan>,
    mut each_tick: impl FnMut(&Bridge<B>, &BridgeSetpoints),
) {
    let mut out = BridgeSetpoints::ZERO;
    let mut t = from_ns;
    while t < to_ns {
        t += 4 * MS;
        b.poll(t).expect("poll");
        if t.is_multiple_of(20 * MS) {
            b.tick(t, &mut out).expect("tick");
            each_tick(b, &out);
        }
        // After this instant's setpoints: the plan arrives 5 ms after its snapshot.
        if t.is_multiple_of(100 * MS)
            && let Some(plan) = make_plan(b, t / (100 * MS), t)
        {
            b.on_plan(&plan, t + 5 * MS);
        }
    }
}

#[test]
fn follows_plans_and_streams_every_period() {
    let c = config(3);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(0.0, -0.4, 0.1), Vector3::zeros()];
    let starts = b.params().starts.clone();
    let mut ticks = 0;
    fly(
        &mut b,
        0,
        3000 * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |_, out| {
            ticks += 1;
            if out.seq >= 5 {
                // from the first plan (at 0.105 s) on
                assert!(out.sent[..3].iter().all(|s| *s), "seq {}: {:?}", out.seq, out.sent);
            }
            assert_eq!(out.clamps[..3], [0, 0, 0]);
        },
    );
    assert_eq!(ticks, 150);
    for i in 0..3 {
        assert_eq!(b.mode(i), Some(AgentMode::Tracking));
        let p = b.backend().true_state(i).expect("drone").position_m;
        // Plans run from 0.1 s on; every plan starts where the drone is, so the time the
        // drone needed to speed up (< 0.5 s) is not made up.
        let d = p - starts[i];
        let along = if v[i].norm() > 0.0 { d.dot(&v[i]) / v[i].norm() } else { 0.0 };
        assert!(along >= v[i].norm() * 2.4 && along <= v[i].norm() * 2.9 + 0.02, "agent {i} moved {d:?}");
        assert!(
            (d - v[i].try_normalize(1e-12).unwrap_or_default() * along).norm() < 0.02,
            "agent {i} off its line: {d:?}"
        );
        let vel = b.backend().true_state(i).expect("drone").velocity_m_s;
        assert!((vel - v[i]).norm() < 0.05, "agent {i} velocity {vel:?}");
    }
    assert_eq!(b.errors(), 0);
    assert_eq!(b.cycle(), 30);
    assert_eq!(b.state(), BridgeState::Flying);
    assert_eq!(b.status_message(), "flying: tracking 3");
}

#[test]
fn a_stale_plan_holds_and_a_fresh_one_resumes() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.6, 0.0, 0.0), Vector3::zeros()];
    fly(&mut b, 0, 1000 * MS, |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)), |_, _| {});
    // The coordinator goes quiet for 1 s (less than safety.plan_land_s): after 3 cycle
    // periods (0.3 s) the drones hold.
    let mut held_at = None;
    fly(
        &mut b,
        1000 * MS,
        2000 * MS,
        |_, _, _| None,
        |b, out| {
            if held_at.is_none() && matches!(b.mode(0), Some(AgentMode::Holding { .. })) {
                held_at = Some(out.seq);
                assert!(!out.sent[0] && !out.sent[1], "nothing is streamed while holding");
            }
        },
    );
    let held_at = held_at.expect("the drones held");
    // last plan at 1.0 s (+5 ms), hold once older than 0.3 s: the tick at 1.32 s (seq 65)
    assert!((64..=66).contains(&held_at), "held at tick {held_at}");
    assert!(matches!(b.mode(0), Some(AgentMode::Holding { reason: HoldReason::StalePlan, .. })));
    let p = b.backend().true_state(0).expect("drone");
    assert!(p.velocity_m_s.norm() < 0.05, "the drone stopped: {:?}", p.velocity_m_s);
    let x_hold = p.position_m.x;
    let moved = x_hold - b.params().starts[0].x;
    // (the hold point is the last streamed setpoint, up to a period behind the reference)
    assert!(moved > 0.6 * 0.95 && moved < 0.6 * 1.4, "held after {moved} m");
    // A plan again: tracking resumes from the hold point without a jump.
    let mut first = true;
    fly(
        &mut b,
        2000 * MS,
        3000 * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |b, out| {
            if out.sent[0] && first {
                first = false;
                let p0 = nalgebra::Vector3::from(out.position_m[0]);
                assert!((p0.x - x_hold).abs() < 0.02, "resumed at {p0:?}, held at {x_hold}");
                assert!(nalgebra::Vector3::from(out.velocity_m_s[0]).norm() < 0.2);
            }
            let _ = b;
        },
    );
    assert_eq!(b.mode(0), Some(AgentMode::Tracking));
    assert!(b.backend().true_state(0).expect("drone").position_m.x > x_hold + 0.3);
}

#[test]
fn a_failed_agent_holds_planner_land_s_then_lands() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.5, 0.0, 0.0), Vector3::new(-0.5, 0.0, 0.0)];
    let mut failed_from_ns = None;
    let mut landing_seen_ns = None;
    fly(
        &mut b,
        0,
        6000 * MS,
        |b, cycle, t| {
            let mut plan = plan_from_truth(b, cycle, t, &v);
            if t >= 1000 * MS {
                plan.set_status(1, AgentStatus::Failed);
            }
            Some(plan)
        },
        |b, out| {
            let t = out.seq * 20 * MS;
            if failed_from_ns.is_none() && matches!(b.mode(1), Some(AgentMode::Holding { .. })) {
                failed_from_ns = Some(t);
            }
            if landing_seen_ns.is_none() && b.mode(1).is_some_and(|m| m.is_down_or_going_down()) {
                landing_seen_ns = Some(t);
            }
        },
    );
    let held = failed_from_ns.expect("agent 1 held");
    let landing = landing_seen_ns.expect("agent 1 landed");
    let hold_s = (landing - held) as f64 * 1e-9;
    assert!((hold_s - 3.0).abs() < 0.03, "held {hold_s} s before landing");
    assert_eq!(b.safety().state(1), Ok(SafetyState::Landed));
    assert_eq!(b.safety().reason(1), Ok(SafetyReason::PlannerFailed));
    assert_eq!(b.mode(1), Some(AgentMode::Landed));
    assert_eq!(b.backend().phase(1), DronePhase::Landed);
    assert_eq!(b.backend().true_state(1).expect("drone").position_m.z, 0.0);
    assert_eq!(b.mode(0), Some(AgentMode::Tracking), "the others fly on");
}

#[test]
fn land_addresses_agents_and_stop_lands_everyone() {
    let c = config(3);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.3, 0.0, 0.0); 3];
    fly(&mut b, 0, 500 * MS, |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)), |_, _| {});
    let mut land = Control::new(Header::ZERO, 1, Command::Land);
    land.agents_mask = 0b010;
    b.on_control(&land, 500 * MS).expect("land");
    assert_eq!(b.mode(1), Some(AgentMode::Landing));
    fly(
        &mut b,
        500 * MS,
        2500 * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |_, out| {
            assert!(!out.sent[1], "nothing streamed to a landing drone");
        },
    );
    assert_eq!(b.mode(1), Some(AgentMode::Landed), "a plan does not revive a landed drone");
    assert_eq!(b.mode(0), Some(AgentMode::Tracking));
    assert_eq!(b.status_message(), "flying: tracking 2, landed 1");

    b.on_control(&Control::new(Header::ZERO, 2, Command::Stop), 2500 * MS).expect("stop");
    assert_eq!(b.state(), BridgeState::Landing);
    fly(&mut b, 2500 * MS, 4500 * MS, |_, _, _| None, |_, _| {});
    assert_eq!(b.state(), BridgeState::Landed);
    assert_eq!(b.airborne_count(), 0);
    assert_eq!(b.status_message(), "landed: landed 3");
    // Start does not lift drones that were told to land.
    b.on_control(&Control::new(Header::ZERO, 3, Command::Start), 4500 * MS).expect("start");
    assert!((0..3).all(|i| b.backend().phase(i) == DronePhase::Landed));
}

#[test]
fn start_takes_off_a_drone_found_on_the_floor() {
    let c = config(2);
    let mut b = bridge_of(&c);
    b.backend_mut().land(0).expect("land");
    fly(&mut b, 0, 2000 * MS, |_, _, _| None, |_, _| {});
    assert_eq!(b.backend().phase(0), DronePhase::Landed);
    // a plan for a drone on the floor waits for its take-off
    let plan = plan_from_truth(&b, 1, 2000 * MS, &[Vector3::new(0.5, 0.0, 0.0), Vector3::zeros()]);
    assert_eq!(b.on_plan(&plan, 2000 * MS), 1);
    assert_eq!(b.mode(0), Some(AgentMode::Waiting));
    b.on_control(&Control::new(Header::ZERO, 1, Command::Start), 2000 * MS).expect("start");
    fly(&mut b, 2000 * MS, 4000 * MS, |_, _, _| None, |_, _| {});
    assert_eq!(b.backend().phase(0), DronePhase::Flying);
    assert!((b.backend().true_state(0).expect("drone").position_m.z - 0.3).abs() < 0.02);
}

#[test]
fn setpoints_stay_inside_the_geofence_and_clamps_are_counted() {
    let mut c = config(2);
    c.workspace.min_m = Some([-1.5, -1.5, 0.0]);
    c.workspace.max_m = Some([1.5, 1.5, 1.0]);
    let mut b = bridge_of(&c);
    let fence = b.params().limits.geofence;
    assert_eq!(fence.max_m.x, 1.5 - 0.0625);
    // agent 0 starts at (1, 0, 0.3) and is planned straight through the +x wall
    let v = [Vector3::new(1.0, 0.0, 0.0), Vector3::zeros()];
    let (mut clamped_ticks, mut position_clamps) = (0, 0);
    fly(
        &mut b,
        0,
        3000 * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |b, out| {
            let p = nalgebra::Vector3::from(out.position_m[0]);
            assert!(fence.contains(&p), "setpoint {p:?} outside the fence");
            if out.clamps[0] != 0 {
                clamped_ticks += 1;
            }
            if out.clamps[0] & BridgeSetpoints::CLAMP_POSITION != 0 {
                position_clamps += 1;
            }
            if p.x >= fence.max_m.x - 1e-9 {
                assert!(
                    out.velocity_m_s[0][0] <= 1e-3,
                    "no feed-forward through the wall: {:?} at {p:?}",
                    out.velocity_m_s[0]
                );
            }
            let x = b.backend().true_state(0).expect("drone").position_m.x;
            // The reference stops at the fence; braking from 0.8 m/s with a 0.1 s acceleration
            // lag the drone overshoots it by ≈ 3 cm, inside the half-agent margin (6.25 cm).
            assert!(x < fence.max_m.x + 0.04, "the drone left the fence: x = {x}");
            assert_eq!(out.clamps[1], 0);
        },
    );
    // The plan points are moved onto the fence first, so the reference itself leaves it
    // only by a hair while it stops there: few position clamps.
    assert!(position_clamps >= 1, "{position_clamps} position clamps");
    assert_eq!(b.clamp_count(0), clamped_ticks);
    assert_eq!(b.clamp_count(1), 0);
    assert!(b.status_message().contains(&format!("clamps {clamped_ticks}")), "{}", b.status_message());
}

#[test]
fn bad_plans_are_counted_and_ignored() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.5, 0.0, 0.0), Vector3::zeros()];
    let good = plan_from_truth(&b, 1, 100 * MS, &v);
    assert_eq!(b.on_plan(&good, 100 * MS), 2);
    let end_before = b.reference(0).expect("agent").end_m();
    // older or duplicate: ignored silently
    assert_eq!(b.on_plan(&good, 110 * MS), 0);
    assert_eq!(b.errors(), 0);
    // NaN point for agent 0, unknown status for agent 1
    let mut bad = plan_from_truth(&b, 2, 200 * MS, &v);
    bad.trajectories[0].points[4][2] = f64::NAN;
    bad.status[1] = 9;
    assert_eq!(b.on_plan(&bad, 200 * MS), 0);
    assert_eq!(b.errors(), 2);
    assert_eq!(b.reference(0).expect("agent").end_m(), end_before, "the old reference is kept");
    assert!(b.last_error().is_some_and(|e| e.contains("unknown status 9")), "{:?}", b.last_error());
    // fewer agents than the bridge: the ones present are used, the mismatch counted
    let mut short = plan_from_truth(&b, 3, 300 * MS, &v);
    short.n_agents = 1;
    assert_eq!(b.on_plan(&short, 300 * MS), 1);
    assert_eq!(b.errors(), 3);
    // absurd sizes do not index out of bounds
    let huge = Plan { n_agents: u32::MAX, horizon: u32::MAX, snapshot_mono_ns: 400 * MS, ..short };
    assert_eq!(b.on_plan(&huge, 400 * MS), 2);
    // an unknown command is counted
    let odd = Control { command: 77, ..Control::ZERO };
    b.on_control(&odd, 400 * MS).expect("not fatal");
    assert_eq!(b.errors(), 5);
}

#[test]
fn the_agent_count_must_match_the_backend() {
    let c = config(3);
    let backend = SimBackend::from_config(&config(2)).expect("sim");
    let err = Bridge::new(backend, BridgeParams::from_config(&c), 0).unwrap_err();
    assert!(err.to_string().contains("3 agents") && err.to_string().contains("2 drones"), "{err}");
}

/// A `mocap/state` with every drone of `b` at its true position; `fresh(i)` false makes
/// drone i untracked.
pub(super) fn mocap_of<B: Backend>(b: &Bridge<B>, fresh: impl Fn(usize) -> bool) -> MocapState {
    let mut m = MocapState { n_agents: b.agent_count() as u32, ..MocapState::ZERO };
    for i in 0..b.agent_count() {
        let truth = b.backend().true_state(i).expect("drone");
        m.position_m[i] = truth.position_m.into();
        m.velocity_m_s[i] = truth.velocity_m_s.into();
        m.valid[i] = fresh(i);
        m.stale[i] = !fresh(i);
    }
    m
}

/// Like [`fly`], with a `mocap/state` every 10 ms from `make_mocap` while it returns one.
pub(super) fn fly_with_mocap<B: Backend>(
    b: &mut Bridge<B>,
    from_ns: u64,
    to_ns: u64,
    mut make_plan: impl FnMut(&Bridge<B>, u64, u64) -> Option<Plan>,
    mut make_mocap: impl FnMut(&Bridge<B>, u64) -> Option<MocapState>,
    mut each_tick: impl FnMut(&Bridge<B>, u64),
) {
    let mut out = BridgeSetpoints::ZERO;
    let mut t = from_ns;
    while t < to_ns {
        t += 2 * MS;
        if t.is_multiple_of(10 * MS)
            && let Some(m) = make_mocap(b, t)
        {
            b.on_mocap(&m, t);
        }
        if t.is_multiple_of(100 * MS)
            && let Some(plan) = make_plan(b, t / (100 * MS), t)
        {
            b.on_plan(&plan, t + 5 * MS);
        }
        b.poll(t).expect("poll");
        if t.is_multiple_of(20 * MS) {
            b.tick(t, &mut out).expect("tick");
            each_tick(b, t);
        }
    }
}

/// When (ns) `agent` first entered `state` in a run, recorded by `each_tick`.
pub(super) struct FirstSeen(pub(super) Vec<(SafetyState, Option<u64>)>);

impl FirstSeen {
    /// Nothing seen yet.
    pub(super) fn new() -> Self {
        Self([SafetyState::Hold, SafetyState::Landing, SafetyState::Landed].iter().map(|s| (*s, None)).collect())
    }
    /// Notes the states `agent` is in at `t` (ns) for the first time.
    pub(super) fn see<B: Backend>(&mut self, b: &Bridge<B>, agent: usize, t: u64) {
        for (s, at) in &mut self.0 {
            if at.is_none() && b.safety().state(agent) == Ok(*s) {
                *at = Some(t);
            }
        }
    }
    /// When `s` was first seen, s (panics if never).
    pub(super) fn at(&self, s: SafetyState) -> f64 {
        self.0.iter().find(|(x, _)| *x == s).and_then(|(_, t)| *t).unwrap_or_else(|| panic!("never {s}")) as f64 * 1e-9
    }
}

#[test]
fn a_drone_losing_its_pose_holds_then_lands_while_the_others_fly_on() {
    let c = config(3);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.4, 0.0, 0.0), Vector3::new(0.0, 0.4, 0.0), Vector3::zeros()];
    let mut seen = FirstSeen::new();
    fly_with_mocap(
        &mut b,
        0,
        4000 * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        // drone 1 untracked from 1.0 s on
        |b, t| Some(mocap_of(b, |i| i != 1 || t < 1000 * MS)),
        |b, t| seen.see(b, 1, t),
    );
    // last fresh pose at 0.99 s: hold once older than 0.3 s, land once older than 1.5 s
    assert!((seen.at(SafetyState::Hold) - 1.3).abs() < 0.03, "held at {}", seen.at(SafetyState::Hold));
    assert!((seen.at(SafetyState::Landing) - 2.5).abs() < 0.03, "landing at {}", seen.at(SafetyState::Landing));
    assert_eq!(b.safety().state(1), Ok(SafetyState::Landed));
    assert_eq!(b.safety().reason(1), Ok(SafetyReason::MocapStale));
    assert!(b.backend().true_state(1).expect("drone").position_m.z <= 0.05);
    // the hold did not fly the plan on: the drone stopped near where it was at 1.3 s
    for i in [0, 2] {
        assert_eq!(b.safety().state(i), Ok(SafetyState::Flying), "agent {i} flies on");
        assert_eq!(b.mode(i), Some(AgentMode::Tracking));
    }
    assert!(b.safety().landed_mono_ns[1] > 0 && b.safety().landed_mono_ns[0] == 0);
}

#[test]
fn a_silent_mocap_source_holds_every_drone_then_lands_them_all() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.4, 0.0, 0.0), Vector3::new(-0.4, 0.0, 0.0)];
    let mut seen = FirstSeen::new();
    fly_with_mocap(
        &mut b,
        0,
        4500 * MS,
        // the coordinator goes on planning from the last positions (as it did)
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |b, t| (t < 1000 * MS).then(|| mocap_of(b, |_| true)),
        |b, t| seen.see(b, 0, t),
    );
    assert!((seen.at(SafetyState::Hold) - 1.3).abs() < 0.03);
    assert!((seen.at(SafetyState::Landing) - 2.5).abs() < 0.03);
    for i in 0..2 {
        assert_eq!(b.safety().state(i), Ok(SafetyState::Landed));
        assert_eq!(b.safety().reason(i), Ok(SafetyReason::MocapSilent));
        assert!(b.backend().true_state(i).expect("drone").position_m.z <= 0.05);
    }
    assert!(b.safety().all_down());
}

#[test]
fn a_silent_coordinator_holds_then_lands_and_a_short_gap_resumes() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.4, 0.0, 0.0), Vector3::zeros()];
    // a 0.6 s gap: hold, then resume
    fly_with_mocap(
        &mut b,
        0,
        2000 * MS,
        |b, cycle, t| (!(1000 * MS..1600 * MS).contains(&t)).then(|| plan_from_truth(b, cycle, t, &v)),
        |b, _| Some(mocap_of(b, |_| true)),
        |_, _| {},
    );
    assert_eq!(b.safety().state(0), Ok(SafetyState::Flying));
    assert!(b.safety().transitions >= 4, "hold and resume of both: {:?}", b.safety());
    // then silence for good
    let mut seen = FirstSeen::new();
    fly_with_mocap(
        &mut b,
        2000 * MS,
        5000 * MS,
        |_, _, _| None,
        |b, _| Some(mocap_of(b, |_| true)),
        |b, t| seen.see(b, 0, t),
    );
    // the last plan came at 2.005 s: hold after 0.3 s, land after 1.5 s
    assert!((seen.at(SafetyState::Hold) - 2.32).abs() < 0.03, "hold at {}", seen.at(SafetyState::Hold));
    assert!((seen.at(SafetyState::Landing) - 3.52).abs() < 0.03, "land at {}", seen.at(SafetyState::Landing));
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::PlanStale));
    assert!(b.safety().all_down());
}

#[test]
fn plans_from_an_invalid_state_are_not_flown() {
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
    assert!((seen.at(SafetyState::Hold) - 1.22).abs() < 0.05, "hold at {}", seen.at(SafetyState::Hold));
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::StateInvalid));
    assert_eq!(b.safety().state(0), Ok(SafetyState::Landed));
    assert_eq!(b.safety().state(1), Ok(SafetyState::Flying));
}

#[test]
fn emergency_cuts_every_motor_and_nothing_revives_them() {
    let c = config(2);
    let mut b = bridge_of(&c);
    let v = [Vector3::new(0.4, 0.0, 0.0), Vector3::zeros()];
    fly(&mut b, 0, 500 * MS, |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)), |_, _| {});
    let e = Control::new(Header::ZERO, 1, Command::Emergency);
    b.on_control(&e, 500 * MS).expect("emergency");
    for i in 0..2 {
        assert_eq!(b.mode(i), Some(AgentMode::Emergency));
        assert_eq!(b.safety().state(i), Ok(SafetyState::Emergency));
        assert_eq!(b.safety().reason(i), Ok(SafetyReason::Emergency));
        assert_eq!(b.backend().phase(i), DronePhase::Landed);
    }
    fly(
        &mut b,
        500 * MS,
        1500 * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |_, out| assert!(!out.sent[0] && !out.sent[1]),
    );
    assert_eq!(b.state(), BridgeState::Landed);
    assert!(b.safety().all_down());
    assert_eq!(b.take_safety().changed, 0b11);
    assert_eq!(b.take_safety().changed, 0);
}
