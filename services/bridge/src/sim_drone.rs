//! One simulated Crazyflie: a position controller with feed-forward, a lagged and
//! limited acceleration, a speed limit, ground contact and landing.

use brswarm_config::RunConfig;
use nalgebra::Vector3;

use crate::{DronePhase, Setpoint};

/// Physical speed limit of a simulated drone, m/s (a Crazyflie 2.x flies ≈ 3 m/s).
pub const SIM_MAX_SPEED_MPS: f64 = 3.0;
/// Vertical speed of landing and take-off, m/s (the limit the bridge promises).
pub const LAND_SPEED_MPS: f64 = 0.5;
/// Height above the floor at which a landing drone counts as touched down, m.
pub const TOUCHDOWN_M: f64 = 0.01;
/// Highest natural frequency of the position loop, rad/s.
pub const MAX_NATURAL_FREQUENCY_RAD_S: f64 = 5.0;
/// Damping ratio of the position loop.
pub const DAMPING_RATIO: f64 = 0.9;
/// ω_n·τ of the position loop: ω_n = min(5 rad/s, 0.5 / τ) keeps the loop
/// τ·s³ + s² + k_d·s + k_p stable with the same margin (k_d / (τ·k_p) = 3.6) for any lag τ.
pub const LAG_FREQUENCY_PRODUCT: f64 = 0.5;

/// Parameters of the simulated drones' dynamics.
///
/// The model, per drone, integrated at `rate_hz` (semi-implicit Euler, step dt):
///
/// 1. controller: a_cmd = a_ref + k_p·(p_ref − p) + k_d·(v_ref − v), k_p = ω_n²,
///    k_d = 2ζω_n, with (p_ref, v_ref, a_ref) the last setpoint (held between setpoints,
///    as the Crazyflie firmware does); |a_cmd| limited to `max_accel_mps2`;
/// 2. first-order lag of the achieved acceleration: a += (a_cmd − a)·(1 − e^(−dt/τ)),
///    τ = `lag_s` (τ = 0: a = a_cmd);
/// 3. v += a·dt, |v| limited to `max_speed_mps` (and |v_z| to `land_speed_mps` while
///    landing or taking off); p += v·dt + w, w ~ N(0, `noise_m`²) per axis (a position
///    disturbance per step, e.g. air flow);
/// 4. ground contact: p_z ≥ `floor_z_m`; a landing drone below `floor_z_m` +
///    [`TOUCHDOWN_M`] whose descent reference reached the floor is landed (motors off).
///
/// # Example
/// ```
/// use brswarm_bridge::SimDroneParams;
/// let p = SimDroneParams::from_config(&brswarm_config::RunConfig::default());
/// assert_eq!((p.lag_s, p.max_accel_mps2, p.noise_m, p.rate_hz), (0.1, 4.0, 0.0005, 250.0));
/// assert_eq!(p.natural_frequency_rad_s, 5.0);
/// assert_eq!((p.kp(), p.kd()), (25.0, 9.0));
/// assert_eq!(p.max_speed_mps, 3.0);
/// assert_eq!(p.land_speed_mps, 0.5);
/// assert_eq!(p.floor_z_m, 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimDroneParams {
    /// Time constant of the acceleration lag τ, s (`bridge.sim_lag_s`, default 0.1).
    pub lag_s: f64,
    /// Acceleration limit, m/s² (`bridge.sim_max_accel_mps2`, default 4.0).
    pub max_accel_mps2: f64,
    /// Speed limit, m/s (default [`SIM_MAX_SPEED_MPS`] = 3.0).
    pub max_speed_mps: f64,
    /// Standard deviation of the position disturbance per step and axis, m
    /// (`bridge.sim_noise_m`, default 0.0005).
    pub noise_m: f64,
    /// Integration rate, Hz (`bridge.sim_rate_hz`, default 250).
    pub rate_hz: f64,
    /// Natural frequency ω_n of the position loop, rad/s (default
    /// min([`MAX_NATURAL_FREQUENCY_RAD_S`], [`LAG_FREQUENCY_PRODUCT`] / τ) = 5.0).
    pub natural_frequency_rad_s: f64,
    /// Damping ratio ζ of the position loop (default [`DAMPING_RATIO`] = 0.9).
    pub damping: f64,
    /// Vertical speed limit of landing and take-off, m/s (default [`LAND_SPEED_MPS`] = 0.5).
    pub land_speed_mps: f64,
    /// The floor the drones land on, m: `workspace.floor_z_m`, else the workspace's
    /// minimum z, else 0 (default 0.0).
    pub floor_z_m: f64,
}

impl SimDroneParams {
    /// The parameters for lag `lag_s`, acceleration limit, noise, rate and floor, with the
    /// default speed limits and the gains derived from the lag.
    pub fn new(lag_s: f64, max_accel_mps2: f64, noise_m: f64, rate_hz: f64, floor_z_m: f64) -> Self {
        let natural_frequency_rad_s = if lag_s > 0.0 {
            MAX_NATURAL_FREQUENCY_RAD_S.min(LAG_FREQUENCY_PRODUCT / lag_s)
        } else {
            MAX_NATURAL_FREQUENCY_RAD_S
        };
        Self {
            lag_s,
            max_accel_mps2,
            max_speed_mps: SIM_MAX_SPEED_MPS,
            noise_m,
            rate_hz,
            natural_frequency_rad_s,
            damping: DAMPING_RATIO,
            land_speed_mps: LAND_SPEED_MPS,
            floor_z_m,
        }
    }

    /// The parameters of a run config (`[bridge]` sim keys and the floor).
    pub fn from_config(config: &RunConfig) -> Self {
        let b = &config.bridge;
        let w = &config.workspace;
        let floor = w.floor().or(w.bounds().map(|b| b.min.z)).unwrap_or(0.0);
        Self::new(b.sim_lag_s, b.sim_max_accel_mps2, b.sim_noise_m, b.sim_rate_hz, floor)
    }

    /// Integration step, s.
    pub fn dt_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Position gain k_p = ω_n², 1/s².
    pub fn kp(&self) -> f64 {
        self.natural_frequency_rad_s * self.natural_frequency_rad_s
    }

    /// Velocity gain k_d = 2ζω_n, 1/s.
    pub fn kd(&self) -> f64 {
        2.0 * self.damping * self.natural_frequency_rad_s
    }
}

/// One simulated drone (see [`SimDroneParams`] for the model).
///
/// # Example
/// ```
/// use brswarm_bridge::{DronePhase, Setpoint, SimDrone, SimDroneParams};
/// use nalgebra::Vector3;
/// let params = SimDroneParams::new(0.1, 4.0, 0.0, 250.0, 0.0);
/// let mut drone = SimDrone::hovering(Vector3::new(0.0, 0.0, 0.3));
/// drone.set_setpoint(Setpoint::hover(Vector3::new(0.5, 0.0, 0.3)));
/// for _ in 0..750 {
///     drone.step(&params, Vector3::zeros()); // 3 s
/// }
/// assert!((drone.position_m().x - 0.5).abs() < 0.01);
/// drone.land();
/// for _ in 0..500 {
///     drone.step(&params, Vector3::zeros());
/// }
/// assert_eq!(drone.phase(), DronePhase::Landed);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SimDrone {
    position_m: Vector3<f64>,
    velocity_m_s: Vector3<f64>,
    acceleration_m_s2: Vector3<f64>,
    phase: DronePhase,
    /// What the controller tracks while flying; x, y of landing and take-off.
    target: Setpoint,
    /// z reference of landing and take-off, m.
    vertical_m: f64,
    /// Where a take-off ends, m.
    takeoff_height_m: f64,
}

impl SimDrone {
    /// Airborne, at rest at `position_m`, holding it.
    pub fn hovering(position_m: Vector3<f64>) -> Self {
        Self {
            position_m,
            velocity_m_s: Vector3::zeros(),
            acceleration_m_s2: Vector3::zeros(),
            phase: DronePhase::Flying,
            target: Setpoint::hover(position_m),
            vertical_m: position_m.z,
            takeoff_height_m: position_m.z,
        }
    }

    /// Motors off where it is: it drops to `floor_z_m` and is `Landed` (emergency stop).
    pub fn cut_motors(&mut self, floor_z_m: f64) {
        self.position_m.z = floor_z_m;
        self.velocity_m_s = Vector3::zeros();
        self.acceleration_m_s2 = Vector3::zeros();
        self.phase = DronePhase::Landed;
        self.target = Setpoint::hover(self.position_m);
        self.vertical_m = floor_z_m;
    }

    /// On the floor at `position_m`, motors off.
    pub fn landed(position_m: Vector3<f64>) -> Self {
        Self { phase: DronePhase::Landed, ..Self::hovering(position_m) }
    }

    /// Position, m.
    pub fn position_m(&self) -> Vector3<f64> {
        self.position_m
    }

    /// Velocity, m/s.
    pub fn velocity_m_s(&self) -> Vector3<f64> {
        self.velocity_m_s
    }

    /// Achieved (lagged) acceleration, m/s².
    pub fn acceleration_m_s2(&self) -> Vector3<f64> {
        self.acceleration_m_s2
    }

    /// Flight phase.
    pub fn phase(&self) -> DronePhase {
        self.phase
    }

    /// The setpoint the controller tracks while flying.
    pub fn target(&self) -> Setpoint {
        self.target
    }

    /// Tracks `setpoint` from now on; ignored (returns false) unless the drone is
    /// flying or the setpoint is not finite.
    pub fn set_setpoint(&mut self, setpoint: Setpoint) -> bool {
        if self.phase != DronePhase::Flying || !setpoint.is_finite() {
            return false;
        }
        self.target = setpoint;
        true
    }

    /// Hovers at `position_m` (same rules as [`SimDrone::set_setpoint`]).
    pub fn hold(&mut self, position_m: Vector3<f64>) -> bool {
        self.set_setpoint(Setpoint::hover(position_m))
    }

    /// Starts landing where the drone is (no effect when landing or landed).
    pub fn land(&mut self) {
        if matches!(self.phase, DronePhase::Flying | DronePhase::TakingOff) {
            self.phase = DronePhase::Landing;
            self.target = Setpoint::hover(self.position_m);
            self.vertical_m = self.position_m.z;
        }
    }

    /// Takes off to `height_m` from a landed state (no effect in the air; a
    /// non-finite height is ignored).
    pub fn takeoff(&mut self, height_m: f64) {
        if self.phase == DronePhase::Landed && height_m.is_finite() {
            self.phase = DronePhase::TakingOff;
            self.target = Setpoint::hover(self.position_m);
            self.vertical_m = self.position_m.z;
            self.takeoff_height_m = height_m;
        }
    }

    /// Integrates one step of `params.dt_s()`, adding `disturbance_m` (m) to the
    /// position (the caller draws it, so the drone itself is deterministic).
    pub fn step(&mut self, params: &SimDroneParams, disturbance_m: Vector3<f64>) {
        if self.phase == DronePhase::Landed {
            self.velocity_m_s = Vector3::zeros();
            self.acceleration_m_s2 = Vector3::zeros();
            return;
        }
        let dt = params.dt_s();
        let floor = params.floor_z_m;
        let reference = match self.phase {
            DronePhase::Landing => {
                self.vertical_m = (self.vertical_m - params.land_speed_mps * dt).max(floor);
                let vz = if self.vertical_m > floor { -params.land_speed_mps } else { 0.0 };
                self.vertical_reference(vz)
            }
            DronePhase::TakingOff => {
                self.vertical_m = (self.vertical_m + params.land_speed_mps * dt).min(self.takeoff_height_m);
                let vz = if self.vertical_m < self.takeoff_height_m { params.land_speed_mps } else { 0.0 };
                self.vertical_reference(vz)
            }
            DronePhase::Flying | DronePhase::Landed => self.target,
        };

        let a_cmd = reference.acceleration_m_s2
            + (reference.position_m - self.position_m) * params.kp()
            + (reference.velocity_m_s - self.velocity_m_s) * params.kd();
        let a_cmd = limit_norm(a_cmd, params.max_accel_mps2);
        let blend = if params.lag_s > 0.0 { 1.0 - (-dt / params.lag_s).exp() } else { 1.0 };
        self.acceleration_m_s2 += (a_cmd - self.acceleration_m_s2) * blend;

        let mut v = limit_norm(self.velocity_m_s + self.acceleration_m_s2 * dt, params.max_speed_mps);
        match self.phase {
            DronePhase::Landing | DronePhase::TakingOff => {
                v.z = v.z.clamp(-params.land_speed_mps, params.land_speed_mps);
            }
            DronePhase::Flying | DronePhase::Landed => {}
        }
        let disturbance = if disturbance_m.iter().all(|x| x.is_finite()) { disturbance_m } else { Vector3::zeros() };
        self.velocity_m_s = v;
        self.position_m += v * dt + disturbance;

        if self.position_m.z < floor {
            self.position_m.z = floor;
            self.velocity_m_s.z = self.velocity_m_s.z.max(0.0);
            self.acceleration_m_s2.z = self.acceleration_m_s2.z.max(0.0);
        }
        match self.phase {
            DronePhase::Landing if self.vertical_m <= floor && self.position_m.z - floor <= TOUCHDOWN_M => {
                self.phase = DronePhase::Landed;
                self.position_m.z = floor;
                self.velocity_m_s = Vector3::zeros();
                self.acceleration_m_s2 = Vector3::zeros();
            }
            DronePhase::TakingOff
                if self.vertical_m >= self.takeoff_height_m
                    && (self.position_m.z - self.takeoff_height_m).abs() < 0.02
                    && self.velocity_m_s.z.abs() < 0.1 =>
            {
                self.phase = DronePhase::Flying;
                self.target = Setpoint::hover(Vector3::new(
                    self.target.position_m.x,
                    self.target.position_m.y,
                    self.takeoff_height_m,
                ));
            }
            _ => {}
        }
    }

    fn vertical_reference(&self, vz: f64) -> Setpoint {
        let p = self.target.position_m;
        Setpoint {
            position_m: Vector3::new(p.x, p.y, self.vertical_m),
            velocity_m_s: Vector3::new(0.0, 0.0, vz),
            acceleration_m_s2: Vector3::zeros(),
        }
    }
}

/// `v` scaled down to norm `limit` if longer (a non-finite `v` becomes zero).
fn limit_norm(v: Vector3<f64>, limit: f64) -> Vector3<f64> {
    let n = v.norm();
    if !n.is_finite() {
        Vector3::zeros()
    } else if n > limit {
        v * (limit / n)
    } else {
        v
    }
}

#[cfg(test)]
mod tests;
