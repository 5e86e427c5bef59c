//! One test suite for every [`Backend`]: what the bridge relies on.
//!
//! A backend's tests implement [`BackendHarness`] (how to advance its clock and where
//! its drones really are) and call [`run_all`].
//!
//! Who runs it: the `sim` backend, through [`SimHarness`], in
//! `services/bridge/tests/bridge/conformance.rs` (the default drone and a slow, laggy one on a
//! raised floor). The `crazyswarm2` backend does not (its clock is the wall clock and
//! its drones are the server's): its calls and stream are tested against the
//! Crazyswarm2 stand-in (`tests/peers/crazyswarm2_server.py`) in
//! `services/bridge/tests/bridge/crazyswarm2_faults.rs` and, with the dry-run backend, in
//! `tests/tests/e2e/crazyswarm2_dry_run.rs`.
//!
//! Test code: built with the crate's `conformance` feature only (off by default; the
//! crate's own tests turn it on through a dev-dependency on the crate itself).
//!
//! Every check panics with a message naming what failed (this is test code).
//!
//! # Example
//! ```
//! use brswarm_bridge::conformance::{self, SimHarness};
//! conformance::run_all(|| SimHarness::default_pair(7));
//! ```

use nalgebra::Vector3;

use crate::{Backend, BackendError, DronePhase, LAND_SPEED_MPS, Setpoint, SimBackend, SimDroneParams};

/// A backend under test and its world.
pub trait BackendHarness {
    /// The backend type.
    type Backend: Backend;

    /// The backend.
    fn backend(&mut self) -> &mut Self::Backend;

    /// Advances the clock by `dt_s` (s) and polls the backend (a simulation integrates;
    /// a hardware-in-the-loop harness waits in real time).
    fn advance(&mut self, dt_s: f64) -> Result<(), BackendError>;

    /// Where the drones really are, m (the simulation's truth, or what a test peer observes).
    fn positions(&mut self) -> Vec<Vector3<f64>>;

    /// The floor the drones land on, m.
    fn floor_z_m(&self) -> f64;
}

/// Runs every check, each on a fresh harness from `make` (at least 2 drones, the
/// drones airborne or on the floor, ≥ 0.3 m apart).
pub fn run_all<H: BackendHarness>(mut make: impl FnMut() -> H) {
    tracks_streamed_setpoints(&mut make());
    holds_without_setpoints(&mut make());
    lands_slowly_and_stays_down(&mut make());
    takes_off_again_after_landing(&mut make());
    rejects_bad_input(&mut make());
}

/// Setpoint period of the checks, s (50 Hz).
const PERIOD_S: f64 = 0.02;
/// Position tolerance of the checks, m (noise and controller error).
const TOLERANCE_M: f64 = 0.05;

fn flying<H: BackendHarness>(h: &mut H, agent: usize) {
    let b = h.backend();
    if b.phase(agent) == DronePhase::Landed {
        b.takeoff(agent, 0.5).expect("takeoff");
    }
    for _ in 0..500 {
        if h.backend().phase(agent) == DronePhase::Flying {
            return;
        }
        h.advance(PERIOD_S).expect("advance");
    }
    panic!("drone {agent} did not reach Flying within 10 s of a takeoff");
}

fn stream<H: BackendHarness>(h: &mut H, setpoints: &[Option<Setpoint>], seconds: f64) {
    let steps = (seconds / PERIOD_S).round() as usize;
    for _ in 0..steps {
        h.backend().send_setpoints(setpoints).expect("send_setpoints");
        h.advance(PERIOD_S).expect("advance");
    }
}

/// A streamed setpoint 0.3 m away is reached and held; drones given `None` stay put.
pub fn tracks_streamed_setpoints<H: BackendHarness>(h: &mut H) {
    let n = h.backend().agent_count();
    assert!(n >= 2, "the suite needs two drones, got {n}");
    flying(h, 0);
    flying(h, 1);
    let before = h.positions();
    let target = before[0] + Vector3::new(0.3, 0.0, 0.0);
    let mut setpoints = vec![None; n];
    setpoints[0] = Some(Setpoint::hover(target));
    stream(h, &setpoints, 4.0);
    let after = h.positions();
    let err = (after[0] - target).norm();
    assert!(err < TOLERANCE_M, "drone 0 is {err} m from its streamed setpoint");
    let drift = (after[1] - before[1]).norm();
    assert!(drift < TOLERANCE_M, "drone 1 moved {drift} m without a setpoint");
    assert_eq!(h.backend().phase(0), DronePhase::Flying);
}

/// After `hold`, a drone goes to the hold point and stays there without setpoints.
pub fn holds_without_setpoints<H: BackendHarness>(h: &mut H) {
    flying(h, 0);
    let target = h.positions()[0] + Vector3::new(0.0, 0.2, 0.0);
    h.backend().hold(0, target).expect("hold");
    for _ in 0..150 {
        h.advance(PERIOD_S).expect("advance");
    }
    let err = (h.positions()[0] - target).norm();
    assert!(err < TOLERANCE_M, "drone 0 is {err} m from its hold point after 3 s");
    assert_eq!(h.backend().phase(0), DronePhase::Flying, "holding is flying");
}

/// `land` descends at ≤ 0.5 m/s to the floor, ends `Landed`, and a landed drone ignores
/// setpoints (they never make it take off).
pub fn lands_slowly_and_stays_down<H: BackendHarness>(h: &mut H) {
    let n = h.backend().agent_count();
    for agent in 0..n {
        flying(h, agent);
    }
    let floor = h.floor_z_m();
    let start = h.positions();
    let highest = start.iter().map(|p| p.z).fold(floor, f64::max);
    for agent in 0..n {
        h.backend().land(agent).expect("land");
        let phase = h.backend().phase(agent);
        assert!(matches!(phase, DronePhase::Landing | DronePhase::Landed), "drone {agent} is {phase:?} after land");
    }
    let budget_s = (highest - floor) / LAND_SPEED_MPS + 3.0;
    // Descent speeds measured over 0.5 s windows, with 6 cm of slack for position noise
    // (a hovering Crazyflie jitters by ≈ 1 cm).
    const WINDOW: usize = 25;
    let mut history = vec![start];
    let mut t = 0.0;
    while (0..n).any(|a| h.backend().phase(a) != DronePhase::Landed) {
        assert!(t < budget_s, "not every drone landed within {budget_s} s");
        h.advance(PERIOD_S).expect("advance");
        t += PERIOD_S;
        history.push(h.positions());
        let k = history.len() - 1;
        let from = k.saturating_sub(WINDOW);
        let span_s = (k - from) as f64 * PERIOD_S;
        for (agent, (then, now)) in history[from].iter().zip(&history[k]).enumerate() {
            let descent = (then.z - now.z) / span_s;
            assert!(
                descent <= LAND_SPEED_MPS + 0.06 / span_s,
                "drone {agent} descended at {descent} m/s over {span_s} s (limit {LAND_SPEED_MPS})"
            );
        }
    }
    for (agent, p) in h.positions().iter().enumerate() {
        assert!((p.z - floor).abs() < 0.02, "drone {agent} landed at z = {} m, floor {floor}", p.z);
    }
    let down = h.positions();
    let up: Vec<_> = down.iter().map(|p| Some(Setpoint::hover(p + Vector3::new(0.0, 0.0, 1.0)))).collect();
    stream(h, &up, 1.0);
    for (agent, p) in h.positions().iter().enumerate() {
        assert_eq!(h.backend().phase(agent), DronePhase::Landed, "a setpoint woke landed drone {agent}");
        assert!((p - down[agent]).norm() < 1e-6, "landed drone {agent} moved");
    }
}

/// A landed drone takes off to the asked height and flies again; `takeoff` does not
/// disturb a flying drone.
pub fn takes_off_again_after_landing<H: BackendHarness>(h: &mut H) {
    flying(h, 0);
    flying(h, 1);
    h.backend().land(0).expect("land");
    for _ in 0..500 {
        if h.backend().phase(0) == DronePhase::Landed {
            break;
        }
        h.advance(PERIOD_S).expect("advance");
    }
    assert_eq!(h.backend().phase(0), DronePhase::Landed, "drone 0 did not land within 10 s");
    let height = h.floor_z_m() + 0.5;
    h.backend().takeoff(0, height).expect("takeoff");
    let p1 = h.positions()[1];
    h.backend().takeoff(1, height + 0.5).expect("takeoff of a flying drone");
    assert_eq!(h.backend().phase(1), DronePhase::Flying, "takeoff changed a flying drone's phase");
    for _ in 0..500 {
        if h.backend().phase(0) == DronePhase::Flying {
            break;
        }
        h.advance(PERIOD_S).expect("advance");
    }
    assert_eq!(h.backend().phase(0), DronePhase::Flying, "drone 0 did not fly again within 10 s");
    let z = h.positions()[0].z;
    assert!((z - height).abs() < TOLERANCE_M, "drone 0 took off to {z} m, asked {height}");
    let moved = (h.positions()[1] - p1).norm();
    assert!(moved < TOLERANCE_M, "drone 1 moved {moved} m on a takeoff while flying");
}

/// Unknown agents, wrong slice lengths and NaN are errors, not panics.
pub fn rejects_bad_input<H: BackendHarness>(h: &mut H) {
    let n = h.backend().agent_count();
    let b = h.backend();
    assert!(b.send_setpoints(&vec![None; n + 1]).is_err(), "too many setpoints accepted");
    let mut nan = vec![None; n];
    nan[0] = Some(Setpoint::hover(Vector3::new(f64::NAN, 0.0, 0.3)));
    assert!(b.send_setpoints(&nan).is_err(), "a NaN setpoint was accepted");
    assert!(b.hold(n, Vector3::zeros()).is_err(), "hold of an unknown drone accepted");
    assert!(b.hold(0, Vector3::new(0.0, f64::INFINITY, 0.0)).is_err(), "an infinite hold point was accepted");
    assert!(b.land(n).is_err(), "land of an unknown drone accepted");
    assert!(b.takeoff(n, 0.5).is_err(), "takeoff of an unknown drone accepted");
    assert!(b.takeoff(0, f64::NAN).is_err(), "a NaN takeoff height was accepted");
    assert_eq!(b.phase(n), DronePhase::Landed, "an unknown drone must read as landed");
    assert!(b.true_state(n).is_none(), "an unknown drone has no state");
    h.advance(PERIOD_S).expect("the backend still runs after bad input");
}

/// The `sim` backend in simulated time.
#[derive(Debug)]
pub struct SimHarness {
    /// The backend.
    pub sim: SimBackend,
    /// Its clock, s.
    pub now_s: f64,
}

impl SimHarness {
    /// Drones hovering at `starts` (m) with `params`, seeded by `seed`.
    pub fn new(params: SimDroneParams, starts: &[Vector3<f64>], seed: u64) -> Self {
        Self { sim: SimBackend::new(params, starts, seed).expect("valid sim parameters"), now_s: 0.0 }
    }

    /// Two drones 1 m apart at 0.3 m with the default dynamics (lag 0.1 s, 4 m/s²,
    /// noise 0.002 m per step, 250 Hz), seeded by `seed`.
    pub fn default_pair(seed: u64) -> Self {
        let params = SimDroneParams::new(0.1, 4.0, 0.002, 250.0, 0.0);
        Self::new(params, &[Vector3::new(0.0, 0.0, 0.3), Vector3::new(1.0, 0.0, 0.3)], seed)
    }
}

impl BackendHarness for SimHarness {
    type Backend = SimBackend;

    fn backend(&mut self) -> &mut SimBackend {
        &mut self.sim
    }

    fn advance(&mut self, dt_s: f64) -> Result<(), BackendError> {
        self.now_s += dt_s;
        self.sim.poll(self.now_s)
    }

    fn positions(&mut self) -> Vec<Vector3<f64>> {
        (0..self.sim.agent_count()).filter_map(|i| self.sim.true_state(i)).map(|s| s.position_m).collect()
    }

    fn floor_z_m(&self) -> f64 {
        self.sim.params().floor_z_m
    }
}
