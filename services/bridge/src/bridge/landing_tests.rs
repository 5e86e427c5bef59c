//! Landed means on the ground: touch-down confirmed by mocap, landings retried and
//! escalated, the lander's bridge (`docs/safety.md`), on the simulated clock.

use super::*;
use crate::{BackendError, SimBackend, TOUCHDOWN_STILL_S, TrueState, standby::lander_bridge};
use brswarm_config::RunConfig;
use brswarm_msgs::{Command, Header, SafetyState};

const MS: u64 = 1_000_000;

/// The sim backend with every command logged (`"land 0"`, `"takeoff 1"`, ...) at the
/// bridge time of the last poll, `unanswered_lands` lands that go unanswered
/// ([`Backend::land_failed`]) before one gets through, and a refused own emergency.
struct Probe {
    sim: SimBackend,
    now_s: f64,
    calls: Vec<(f64, String)>,
    unanswered_lands: u32,
    land_failed: Vec<bool>,
    refuse_emergency: bool,
}

impl Probe {
    fn new(sim: SimBackend) -> Self {
        let n = sim.agent_count();
        Self {
            sim,
            now_s: 0.0,
            calls: Vec::new(),
            unanswered_lands: 0,
            land_failed: vec![false; n],
            refuse_emergency: false,
        }
    }
    fn log(&mut self, what: String) {
        self.calls.push((self.now_s, what));
    }
    fn names(&self) -> Vec<&str> {
        self.calls.iter().map(|(_, c)| c.as_str()).collect()
    }
}

impl Backend for Probe {
    fn name(&self) -> &'static str {
        "probe"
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
        self.log(format!("hold {agent}"));
        self.sim.hold(agent, position_m)
    }
    fn land(&mut self, agent: usize) -> Result<(), BackendError> {
        self.log(format!("land {agent}"));
        if self.unanswered_lands > 0 {
            self.unanswered_lands -= 1;
            self.land_failed[agent] = true;
            return Ok(());
        }
        self.land_failed[agent] = false;
        self.sim.land(agent)
    }
    fn takeoff(&mut self, agent: usize, height_m: f64) -> Result<(), BackendError> {
        self.log(format!("takeoff {agent}"));
        self.sim.takeoff(agent, height_m)
    }
    fn emergency(&mut self) -> Result<(), BackendError> {
        self.log("emergency".into());
        self.sim.emergency()
    }
    fn emergency_one(&mut self, agent: usize) -> Result<(), BackendError> {
        self.log(format!("emergency_one {agent}"));
        if self.refuse_emergency {
            return Err(BackendError::BadParameter {
                backend: "probe",
                key: "emergency",
                value: agent.to_string(),
                why: "refused by the test",
            });
        }
        self.sim.emergency_one(agent)
    }
    fn land_failed(&self, agent: usize) -> bool {
        self.land_failed[agent]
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
    fn assume_airborne(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        self.log(format!("assume_airborne {agent}"));
        self.sim.assume_airborne(agent, position_m)
    }
}

fn config(agents: usize) -> RunConfig {
    let mut c = RunConfig::default();
    c.scenario.agents = agents;
    c.scenario.diameter_m = 2.0;
    c.bridge.sim_noise_m = 0.0;
    c
}

fn bridge_of(c: &RunConfig) -> Bridge<Probe> {
    let sim = SimBackend::from_config(c).expect("sim backend");
    Bridge::new(Probe::new(sim), BridgeParams::from_config(c), 0).expect("bridge")
}

/// Every safety transition of one agent seen by a run: (since s, state, reason).
type Transitions = Vec<(f64, SafetyState, SafetyReason)>;

/// Runs `b` from `from_ns` to `to_ns` as the service does (poll every 2 ms, setpoints
/// every 20 ms), with a `mocap/state` every 10 ms of each agent's pose from `pose`
/// (`None`: not tracked; no `mocap/state` at all when every agent is `None`). Returns
/// the transitions of every agent.
fn run(
    b: &mut Bridge<Probe>,
    from_ns: u64,
    to_ns: u64,
    mut pose: impl FnMut(&Bridge<Probe>, usize, u64) -> Option<Vector3<f64>>,
) -> Vec<Transitions> {
    let n = b.agent_count();
    let mut seen: Vec<Transitions> = vec![Vec::new(); n];
    let mut out = BridgeSetpoints::ZERO;
    let mut t = from_ns;
    while t < to_ns {
        t += 2 * MS;
        if t.is_multiple_of(10 * MS) {
            let mut m = MocapState { n_agents: n as u32, ..MocapState::ZERO };
            let mut any = false;
            for i in 0..n {
                if let Some(p) = pose(b, i, t) {
                    m.position_m[i] = p.into();
                    m.valid[i] = true;
                    any = true;
                } else {
                    m.stale[i] = true;
                }
            }
            if any {
                b.on_mocap(&m, t);
            }
        }
        b.poll(t).expect("poll");
        if t.is_multiple_of(20 * MS) {
            b.tick(t, &mut out).expect("tick");
        }
        for (i, s) in seen.iter_mut().enumerate() {
            let r = b.safety();
            let since_s = r.since_mono_ns[i] as f64 * 1e-9;
            let now = (since_s, r.state(i).expect("state"), r.reason(i).expect("reason"));
            if s.last() != Some(&now) {
                s.push(now);
            }
        }
    }
    seen
}

fn truth(b: &Bridge<Probe>, i: usize) -> Vector3<f64> {
    b.backend().true_state(i).expect("drone").position_m
}

fn first(seen: &Transitions, state: SafetyState) -> f64 {
    seen.iter().find(|(_, s, _)| *s == state).unwrap_or_else(|| panic!("never {state}: {seen:?}")).0
}

fn land(b: &mut Bridge<Probe>, agent: usize, at_ns: u64) {
    let mut c = Control::new(Header::ZERO, 1, Command::Land);
    c.agents_mask = 1 << agent;
    b.on_control(&c, at_ns).expect("land");
}

#[test]
fn a_landing_is_landed_only_once_mocap_confirms_the_touchdown() {
    let c = config(2);
    let mut b = bridge_of(&c);
    run(&mut b, 0, 500 * MS, |b, i, _| Some(truth(b, i)));
    land(&mut b, 0, 500 * MS);
    // when the simulation put the drone on the floor (the backend's word)
    let mut sim_down_s = None;
    let mut t = 500 * MS;
    while t < 3000 * MS {
        run(&mut b, t, t + 2 * MS, |b, i, _| Some(truth(b, i)));
        t += 2 * MS;
        if sim_down_s.is_none() && b.backend().phase(0) == DronePhase::Landed {
            sim_down_s = Some(t as f64 * 1e-9);
            assert_eq!(b.safety().state(0), Ok(SafetyState::Landing), "not landed on the backend's word");
            assert_eq!(b.airborne_count(), 2);
        }
    }
    let sim_down_s = sim_down_s.expect("the sim landed it");
    assert_eq!(b.safety().state(0), Ok(SafetyState::Landed));
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::Operator), "the landing's own reason");
    let landed_s = b.safety().landed_mono_ns[0] as f64 * 1e-9;
    // on the floor and still for 0.3 s, seen in 10 ms mocap frames
    let after = landed_s - sim_down_s;
    assert!((TOUCHDOWN_STILL_S - 0.011..=TOUCHDOWN_STILL_S + 0.03).contains(&after), "confirmed {after} s after");
    assert_eq!(b.mode(1), Some(AgentMode::Waiting), "the other one flies on");
    assert_eq!(b.state(), BridgeState::Flying);
    assert_eq!(b.backend().names(), ["land 0"]);
}

#[test]
fn without_mocap_the_backends_word_lands_it() {
    let c = config(1);
    let mut b = bridge_of(&c);
    land(&mut b, 0, 0);
    let mut t = 0;
    while b.backend().phase(0) != DronePhase::Landed {
        run(&mut b, t, t + 2 * MS, |_, _, _| None);
        t += 2 * MS;
        assert!(t < 3000 * MS, "the sim lands it");
    }
    assert_eq!(b.safety().state(0), Ok(SafetyState::Landed), "in the same poll");
    assert_eq!(b.safety().landed_mono_ns[0], t);
    assert_eq!(b.state(), BridgeState::Landed);
}

#[test]
fn a_touchdown_mocap_does_not_see_is_landed_again_then_the_drone_is_stopped() {
    let c = config(2);
    let mut b = bridge_of(&c);
    run(&mut b, 0, 500 * MS, |b, i, _| Some(truth(b, i)));
    let z0 = truth(&b, 0).z;
    land(&mut b, 0, 500 * MS);
    // mocap sees drone 0 stuck at 0.3 m (the landing did not happen), drone 1 where it is
    let seen = run(&mut b, 500 * MS, 6000 * MS, |b, i, _| {
        Some(if i == 0 { Vector3::new(1.0, 0.0, 0.3) } else { truth(b, i) })
    });
    let s = &seen[0];
    let relands: Vec<f64> = s
        .iter()
        .filter(|(_, st, r)| *st == SafetyState::Landing && *r == SafetyReason::TouchdownUnconfirmed)
        .map(|x| x.0)
        .collect();
    assert_eq!(relands.len(), MAX_RELANDS as usize, "{s:?}");
    // the sim is down at 0.5 s + z0 / 0.5 m/s (and a settling); mocap gets 1 s each time
    let sim_down_s = 0.5 + z0 / crate::LAND_SPEED_MPS;
    assert!((relands[0] - sim_down_s - TOUCHDOWN_CONFIRM_S).abs() < 0.15, "{relands:?} z0 {z0}");
    assert!((relands[1] - relands[0] - TOUCHDOWN_CONFIRM_S).abs() < 0.01, "{relands:?}");
    let (t_e, _, reason) = *s.last().expect("transitions");
    assert_eq!((s.last().expect("last").1, reason), (SafetyState::Emergency, SafetyReason::TouchdownUnconfirmed));
    assert!((t_e - relands[1] - TOUCHDOWN_CONFIRM_S).abs() < 0.01, "{s:?}");
    let calls = b.backend().names();
    assert_eq!(
        calls,
        ["land 0", "assume_airborne 0", "land 0", "assume_airborne 0", "land 0", "emergency_one 0"],
        "nothing else, and nothing to drone 1"
    );
    let mut events = Vec::new();
    b.take_events(&mut events);
    assert!(events.last().is_some_and(|e| e.contains("drone 0") && e.contains("its emergency stop")), "{events:?}");
    assert!(b.status_message().contains("escalated 1"), "{}", b.status_message());
    assert_eq!(seen[1].len(), 1, "drone 1 never changed: {:?}", seen[1]);
}

#[test]
fn a_land_that_goes_unanswered_is_sent_again_every_retry_period() {
    let c = config(1);
    let mut b = bridge_of(&c);
    b.backend_mut().unanswered_lands = 2;
    run(&mut b, 0, 500 * MS, |_, _, _| None);
    land(&mut b, 0, 500 * MS);
    let seen = run(&mut b, 500 * MS, 4000 * MS, |_, _, _| None);
    let lands: Vec<f64> = b.backend().calls.iter().filter(|(_, c)| c == "land 0").map(|(t, _)| *t).collect();
    assert_eq!(lands.len(), 3, "{:?}", b.backend().calls);
    for w in lands.windows(2) {
        assert!((w[1] - w[0] - LAND_RETRY_S).abs() < 0.005, "{lands:?}");
    }
    let unanswered = seen[0].iter().filter(|(_, _, r)| *r == SafetyReason::LandUnanswered).count();
    assert_eq!(unanswered, 2, "each failure is a transition: {:?}", seen[0]);
    assert_eq!(b.safety().state(0), Ok(SafetyState::Landed));
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::Operator));
}

#[test]
fn a_drone_not_down_within_the_limit_gets_its_own_emergency_and_a_refusal_is_reported() {
    let c = config(2);
    let mut b = bridge_of(&c);
    b.backend_mut().unanswered_lands = u32::MAX;
    b.backend_mut().refuse_emergency = true;
    land(&mut b, 0, 500 * MS);
    let seen = run(&mut b, 500 * MS, 22_000 * MS, |_, _, _| None);
    let t_e = first(&seen[0], SafetyState::Emergency);
    assert!((t_e - 0.5 - TOUCHDOWN_LIMIT_S).abs() < 0.01, "emergency at {t_e}");
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::TouchdownUnconfirmed));
    assert!(b.status_message().contains("emergency FAILED 1"), "{}", b.status_message());
    assert!(b.last_error().is_some_and(|e| e.contains("emergency of drone 0 failed")));
    let lands = b.backend().names().iter().filter(|c| **c == "land 0").count();
    assert!(lands >= (TOUCHDOWN_LIMIT_S / LAND_RETRY_S) as usize - 1, "retried all along: {lands}");
    assert!(!b.backend().names().contains(&"emergency"), "only that drone's");
    assert_eq!(b.mode(1), Some(AgentMode::Waiting));
}

#[test]
fn the_landers_bridge_lands_exactly_the_drones_not_down_and_takes_nothing_off() {
    let c = config(3);
    let sim = SimBackend::from_config(&c).expect("sim");
    let mut report = SafetyReport { n_agents: 3, ..SafetyReport::ZERO };
    report.set(0, SafetyState::Landed, SafetyReason::RunEnd, 5 * MS);
    report.set(1, SafetyState::Landing, SafetyReason::PlanStale, 6 * MS);
    let mut b =
        lander_bridge(Probe::new(sim), BridgeParams::from_config(&c), Some(&report), &[1, 2], 0).expect("bridge");
    assert_eq!(b.backend().names(), ["land 1", "land 2"]);
    assert_eq!(b.mode(0), Some(AgentMode::Landed));
    assert_eq!((b.safety().reason(0), b.safety().landed_mono_ns[0]), (Ok(SafetyReason::RunEnd), 5 * MS));
    for i in [1, 2] {
        assert_eq!(
            (b.safety().state(i), b.safety().reason(i)),
            (Ok(SafetyState::Landing), Ok(SafetyReason::BridgeLost))
        );
    }
    run(&mut b, 0, 3000 * MS, |_, _, _| None);
    assert_eq!(b.state(), BridgeState::Landed);
    assert_eq!(b.backend().names(), ["land 1", "land 2"], "no take-off, no hold, nothing to drone 0");
}
