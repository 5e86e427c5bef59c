//! The `sim` backend: N simulated Crazyflies on a fixed-step clock with seeded noise.

use brswarm_config::RunConfig;
use brswarm_msgs::MAX_AGENTS;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::{Backend, BackendError, DronePhase, Setpoint, SimDrone, SimDroneParams, TrueState};

/// ChaCha stream of the bridge's simulation noise (the run seed picks the key).
pub const SIM_NOISE_STREAM: u64 = 0xB21D_0001;
/// Most simulated time one [`Backend::poll`] integrates, s; a longer gap (a stalled
/// process) is skipped: the drones freeze for it instead of the loop running for minutes.
pub const MAX_CATCH_UP_S: f64 = 5.0;

const NAME: &str = "sim";

/// Simulated Crazyflies ([`SimDrone`]) integrated at `rate_hz` in fixed steps on the
/// bridge clock: step k ends at k / `rate_hz` seconds.
///
/// The drones start **airborne, hovering at the scenario's start positions** (the
/// simulated take-off already happened), so a plan can be flown at once; `takeoff`
/// only matters after a landing. Noise comes from a ChaCha8 stream seeded by the run
/// seed (`game.seed`) on stream [`SIM_NOISE_STREAM`]: the same seed and the same
/// sequence of calls give the same flight.
///
/// # Example
/// ```
/// use brswarm_bridge::{Backend, SimBackend, SimDroneParams, Setpoint};
/// use nalgebra::Vector3;
/// let params = SimDroneParams::new(0.1, 4.0, 0.0, 250.0, 0.0);
/// let mut sim = SimBackend::new(params, &[Vector3::new(0.0, 0.0, 0.3)], 1).unwrap();
/// sim.send_setpoints(&[Some(Setpoint::hover(Vector3::new(0.2, 0.0, 0.3)))]).unwrap();
/// sim.poll(2.0).unwrap();
/// assert_eq!(sim.sim_step(), Some(500));
/// assert!((sim.true_state(0).unwrap().position_m.x - 0.2).abs() < 0.01);
/// ```
#[derive(Debug)]
pub struct SimBackend {
    params: SimDroneParams,
    drones: Vec<SimDrone>,
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    step: u64,
    skipped_steps: u64,
    ignored_setpoints: u64,
}

impl SimBackend {
    /// Drones hovering at `starts` (m), with dynamics `params` and noise seeded by `seed`.
    pub fn new(params: SimDroneParams, starts: &[Vector3<f64>], seed: u64) -> Result<Self, BackendError> {
        if starts.len() > MAX_AGENTS {
            return Err(BackendError::TooManyAgents { backend: NAME, agents: starts.len(), max: MAX_AGENTS });
        }
        let bad =
            |key, value: f64, why| BackendError::BadParameter { backend: NAME, key, value: value.to_string(), why };
        if !(params.rate_hz.is_finite() && params.rate_hz > 0.0) {
            return Err(bad("bridge.sim_rate_hz", params.rate_hz, "must be finite and > 0"));
        }
        if !(params.lag_s.is_finite() && params.lag_s >= 0.0) {
            return Err(bad("bridge.sim_lag_s", params.lag_s, "must be finite and >= 0"));
        }
        if !(params.max_accel_mps2.is_finite() && params.max_accel_mps2 > 0.0) {
            return Err(bad("bridge.sim_max_accel_mps2", params.max_accel_mps2, "must be finite and > 0"));
        }
        if !params.floor_z_m.is_finite() {
            return Err(bad("workspace.floor_z_m", params.floor_z_m, "must be finite"));
        }
        let s = params.noise_m;
        let noise = if s == 0.0 {
            None
        } else if s.is_finite() && s > 0.0 {
            Some(Normal::new(0.0, s).map_err(|_| bad("bridge.sim_noise_m", s, "must be finite and >= 0"))?)
        } else {
            return Err(bad("bridge.sim_noise_m", s, "must be finite and >= 0"));
        };
        if let Some((agent, _)) = starts.iter().enumerate().find(|(_, p)| !p.iter().all(|x| x.is_finite())) {
            return Err(BackendError::NonFinite { backend: NAME, agent, what: "start position" });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(SIM_NOISE_STREAM);
        let drones = starts.iter().map(|p| SimDrone::hovering(*p)).collect();
        Ok(Self { params, drones, rng, noise, step: 0, skipped_steps: 0, ignored_setpoints: 0 })
    }

    /// The backend of a run config: one drone per scenario agent at its start, the
    /// `[bridge]` sim parameters, seeded by `game.seed`.
    pub fn from_config(config: &RunConfig) -> Result<Self, BackendError> {
        let starts: Vec<_> = config.scenario().agents.iter().map(|a| a.start).collect();
        Self::new(SimDroneParams::from_config(config), &starts, config.seed())
    }

    /// The dynamics parameters.
    pub fn params(&self) -> &SimDroneParams {
        &self.params
    }

    /// Drone `agent`, if it exists.
    pub fn drone(&self, agent: usize) -> Option<&SimDrone> {
        self.drones.get(agent)
    }

    /// Steps skipped because a poll came more than [`MAX_CATCH_UP_S`] late.
    pub fn skipped_steps(&self) -> u64 {
        self.skipped_steps
    }

    /// Setpoints that arrived for drones that were not flying (and were ignored).
    pub fn ignored_setpoints(&self) -> u64 {
        self.ignored_setpoints
    }

    /// Puts drone `agent` on the floor below where it is, motors off, without
    /// simulating a descent: the standby lander's view of a drone the bridge reported down.
    pub fn put_down(&mut self, agent: usize) -> Result<(), BackendError> {
        let floor = self.params.floor_z_m;
        let drone = self.drone_mut(agent)?;
        let p = drone.position_m();
        *drone = SimDrone::landed(Vector3::new(p.x, p.y, floor));
        Ok(())
    }

    /// Integrates exactly one step.
    pub fn step_once(&mut self) {
        for drone in &mut self.drones {
            let disturbance = match (&self.noise, drone.phase()) {
                (Some(n), DronePhase::Flying | DronePhase::TakingOff | DronePhase::Landing) => {
                    Vector3::new(n.sample(&mut self.rng), n.sample(&mut self.rng), n.sample(&mut self.rng))
                }
                _ => Vector3::zeros(),
            };
            drone.step(&self.params, disturbance);
        }
        self.step += 1;
    }

    fn drone_mut(&mut self, agent: usize) -> Result<&mut SimDrone, BackendError> {
        let agents = self.drones.len();
        self.drones.get_mut(agent).ok_or(BackendError::UnknownAgent { backend: NAME, agent, agents })
    }
}

impl Backend for SimBackend {
    fn name(&self) -> &'static str {
        NAME
    }

    fn agent_count(&self) -> usize {
        self.drones.len()
    }

    fn poll(&mut self, now_s: f64) -> Result<(), BackendError> {
        if !now_s.is_finite() {
            return Err(BackendError::BadParameter {
                backend: NAME,
                key: "now_s",
                value: now_s.to_string(),
                why: "the clock must be finite",
            });
        }
        let rate = self.params.rate_hz;
        // Steps whose end time is not after now_s (a hair of slack for rounding).
        let target = ((now_s * rate) + 1e-9).floor().max(0.0) as u64;
        let max_steps = (MAX_CATCH_UP_S * rate).ceil() as u64;
        if target > self.step.saturating_add(max_steps) {
            let skip = target - self.step - max_steps;
            self.skipped_steps += skip;
            self.step += skip;
        }
        while self.step < target {
            self.step_once();
        }
        Ok(())
    }

    fn send_setpoints(&mut self, setpoints: &[Option<Setpoint>]) -> Result<(), BackendError> {
        if setpoints.len() != self.drones.len() {
            return Err(BackendError::SetpointCount {
                backend: NAME,
                got: setpoints.len(),
                expected: self.drones.len(),
            });
        }
        if let Some(agent) = setpoints.iter().position(|s| s.is_some_and(|s| !s.is_finite())) {
            return Err(BackendError::NonFinite { backend: NAME, agent, what: "setpoint" });
        }
        for (drone, setpoint) in self.drones.iter_mut().zip(setpoints) {
            if let Some(s) = setpoint
                && !drone.set_setpoint(*s)
            {
                self.ignored_setpoints += 1;
            }
        }
        Ok(())
    }

    fn hold(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        if !position_m.iter().all(|x| x.is_finite()) {
            return Err(BackendError::NonFinite { backend: NAME, agent, what: "hold position" });
        }
        let drone = self.drone_mut(agent)?;
        drone.hold(position_m);
        Ok(())
    }

    fn land(&mut self, agent: usize) -> Result<(), BackendError> {
        self.drone_mut(agent)?.land();
        Ok(())
    }

    fn takeoff(&mut self, agent: usize, height_m: f64) -> Result<(), BackendError> {
        if !height_m.is_finite() {
            return Err(BackendError::NonFinite { backend: NAME, agent, what: "take-off height" });
        }
        self.drone_mut(agent)?.takeoff(height_m);
        Ok(())
    }

    fn emergency(&mut self) -> Result<(), BackendError> {
        let floor = self.params.floor_z_m;
        self.drones.iter_mut().for_each(|d| d.cut_motors(floor));
        Ok(())
    }

    fn emergency_one(&mut self, agent: usize) -> Result<(), BackendError> {
        let floor = self.params.floor_z_m;
        self.drone_mut(agent)?.cut_motors(floor);
        Ok(())
    }

    fn phase(&self, agent: usize) -> DronePhase {
        self.drones.get(agent).map_or(DronePhase::Landed, SimDrone::phase)
    }

    fn true_state(&self, agent: usize) -> Option<TrueState> {
        self.drones.get(agent).map(|d| TrueState { position_m: d.position_m(), velocity_m_s: d.velocity_m_s() })
    }

    fn sim_step(&self) -> Option<u64> {
        Some(self.step)
    }
}
