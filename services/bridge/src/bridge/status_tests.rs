//! The drones' own status (docs/safety.md, `battery-low`, `status-lost`), on the
//! simulated clock: a backend double reporting a status the way the Crazyswarm2 backend
//! does (`Backend::robot_status`, stamped with the poll that received it).

use brswarm_config::RunConfig;
use brswarm_msgs::SafetyState;

use super::tests::{MS, config, fly, plan_from_truth};
use super::*;
use crate::{BackendError, BackendLink, RobotStatus, SimBackend, TrueState};

/// The sim backend whose drones report a status every `period_s` from `first_s[i]` on
/// (never when infinite) until `stop_s[i]` (the last one is the last sent before it),
/// with the battery `volts(i, t)` at the status sent at `t`.
struct StatusSim {
    sim: SimBackend,
    period_s: f64,
    first_s: Vec<f64>,
    stop_s: Vec<f64>,
    volts: fn(usize, f64) -> f64,
    now_s: f64,
}

impl StatusSim {
    fn new(c: &RunConfig, volts: fn(usize, f64) -> f64) -> Self {
        let sim = SimBackend::from_config(c).expect("sim");
        let n = sim.agent_count();
        Self { sim, period_s: 1.0, first_s: vec![0.0; n], stop_s: vec![f64::INFINITY; n], volts, now_s: 0.0 }
    }
}

impl Backend for StatusSim {
    fn name(&self) -> &'static str {
        "status-sim"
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
        self.sim.link()
    }
    fn robot_status(&self, agent: usize) -> Option<RobotStatus> {
        let first = self.first_s[agent];
        let last = self.now_s.min(self.stop_s[agent] - 1e-9);
        if last < first {
            return None;
        }
        let k = ((last - first) / self.period_s + 1e-9).floor();
        let sent_s = first + k * self.period_s;
        Some(RobotStatus {
            battery_v: (self.volts)(agent, sent_s),
            pm_state: 0,
            rssi: 40,
            supervisor_info: 16,
            latency_ms: 5,
            received_s: sent_s,
            count: k as u64 + 1,
        })
    }
}

/// Flies `b` with every drone on a slow plan from `from_ms` to `to_ms`, returning when
/// each drone began landing (its safety report's `since`, ns).
fn fly_plans(b: &mut Bridge<StatusSim>, from_ms: u64, to_ms: u64) -> Vec<Option<u64>> {
    let v = [Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.1, 0.0), Vector3::new(-0.1, 0.0, 0.0)];
    let mut landing = vec![None; b.agent_count()];
    fly(
        b,
        from_ms * MS,
        to_ms * MS,
        |b, cycle, t| Some(plan_from_truth(b, cycle, t, &v)),
        |b, _| {
            for (i, at) in landing.iter_mut().enumerate() {
                if at.is_none() && b.safety().state(i) == Ok(SafetyState::Landing) {
                    *at = Some(b.safety().since_mono_ns[i]);
                }
            }
        },
    );
    landing
}

/// `battery-low`: drone 1's status reads 3.1 V (below `safety.battery_land_v` = 3.2 V)
/// from the one sent at 2 s on: it lands at the first poll that has it (2.0 s on the
/// simulated clock, no hold first); the others, at 3.9 V, fly on; the report carries
/// every drone's volts and its status' age.
#[test]
fn a_battery_below_battery_land_v_lands_its_drone_at_once_while_the_others_fly_on() {
    let c = config(3);
    assert_eq!(c.safety.battery_land_v, 3.2);
    let backend = StatusSim::new(&c, |agent, t| if agent == 1 && t >= 2.0 { 3.1 } else { 3.9 });
    let mut b = Bridge::new(backend, BridgeParams::from_config(&c), 0).expect("bridge");
    let landing = fly_plans(&mut b, 0, 1500);
    assert_eq!(landing, [None, None, None], "3.9 V: nobody lands");
    let r = b.safety();
    assert_eq!(r.battery_v[..3], [3.9, 3.9, 3.9]);
    assert_eq!(r.rssi[..3], [40, 40, 40]);
    assert_eq!(r.status_age_ms[..3], [500, 500, 500], "the status of 1.0 s, at 1.5 s");
    let landing = fly_plans(&mut b, 1500, 8000);
    assert_eq!(landing[1], Some(2000 * MS), "drone 1 lands at the poll that sees 3.1 V");
    assert_eq!(b.safety().reason(1), Ok(SafetyReason::BatteryLow));
    assert_eq!(b.safety().state(1), Ok(SafetyState::Landed));
    assert!((b.safety().battery_v[1] - 3.1).abs() < 1e-6);
    for i in [0, 2] {
        assert_eq!(landing[i], None, "drone {i} flies on");
        assert_eq!(b.mode(i), Some(AgentMode::Tracking), "drone {i}");
        assert_eq!(b.safety().reason(i), Ok(SafetyReason::None), "drone {i}");
    }
}

/// `status-lost`: drone 2's status stops after the one sent at 1 s: it lands at the
/// first poll more than `safety.link_lost_s` = 3 s after that one (4.004 s, polls every
/// 4 ms); drone 0, which never reported a status (a backend or robot without one), is
/// never landed for it, and drone 1, reporting on, flies on.
#[test]
fn a_status_silent_for_link_lost_s_lands_its_drone_while_the_others_fly_on() {
    let c = config(3);
    assert_eq!(c.safety.link_lost_s, 3.0);
    let mut backend = StatusSim::new(&c, |_, _| 4.0);
    backend.first_s[0] = f64::INFINITY;
    backend.stop_s[2] = 1.5;
    let mut b = Bridge::new(backend, BridgeParams::from_config(&c), 0).expect("bridge");
    let landing = fly_plans(&mut b, 0, 8000);
    assert_eq!(landing[2], Some(4004 * MS), "drone 2 lands at the first poll past 1.0 s + 3.0 s");
    assert_eq!(b.safety().reason(2), Ok(SafetyReason::StatusLost));
    assert_eq!(b.safety().state(2), Ok(SafetyState::Landed));
    for i in [0, 1] {
        assert_eq!(landing[i], None, "drone {i} flies on");
        assert_eq!(b.mode(i), Some(AgentMode::Tracking), "drone {i}");
    }
    assert_eq!(b.safety().battery_v[0], 0.0, "no status: no volts");
}

/// A drone waiting on the floor whose battery is low is not taken off: it is `landed`
/// for `battery-low` at once, and `Start` takes off only the others.
#[test]
fn a_drone_on_the_floor_with_a_low_battery_does_not_take_off() {
    let c = config(2);
    let backend = StatusSim::new(&c, |agent, _| if agent == 0 { 3.0 } else { 4.1 });
    let mut b = Bridge::new(backend, BridgeParams::from_config(&c), 0).expect("bridge");
    for i in 0..2 {
        b.backend_mut().sim.land(i).expect("land");
    }
    let mut t = 0;
    while b.backend().phase(0).is_airborne() || b.backend().phase(1).is_airborne() {
        t += 4 * MS;
        let now_s = b.time_s(t);
        b.backend_mut().poll(now_s).expect("poll");
        assert!(t < 20_000 * MS, "the sim drones never landed");
    }
    b.poll(t + 4 * MS).expect("poll");
    assert_eq!(b.safety().state(0), Ok(SafetyState::Landed));
    assert_eq!(b.safety().reason(0), Ok(SafetyReason::BatteryLow));
    assert_eq!(b.safety().since_mono_ns[0], t + 4 * MS);
    assert_eq!(b.mode(1), Some(AgentMode::Waiting));
    b.take_off_waiting().expect("take off");
    b.poll(t + 8 * MS).expect("poll");
    assert_eq!(b.backend().phase(0), DronePhase::Landed, "drone 0 stays down");
    assert!(b.backend().phase(1).is_airborne(), "drone 1 takes off");
}
