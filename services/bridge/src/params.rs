//! The bridge's parameters, from the run config.

use brswarm_config::RunConfig;
use brswarm_game::Aabb;
use nalgebra::Vector3;

use crate::{Geofence, REPLAN_BLEND_S, SetpointLimits};

/// A plan older than this many cycle periods (`coordinator.cycle_hz`) is stale: its
/// drones hold position.
pub const STALE_PLAN_CYCLES: f64 = 3.0;
/// Longest a shutdown waits for the drones to land, s (from 2 m at the sim's and
/// Crazyswarm2's 0.25–0.5 m/s descent: ≤ 8 s, plus margin for retried service calls).
pub const LAND_TIMEOUT_S: f64 = 30.0;
/// A failed `land` (refused, or unanswered after all the backend's attempts) is tried
/// again after this long while the drone is not down, s.
pub const LAND_RETRY_S: f64 = 0.5;
/// After the backend reports a landing done, mocap has this long to confirm the
/// touch-down ([`Touchdown`](crate::Touchdown)) before `land` is sent again, s (1.0 s).
pub const TOUCHDOWN_CONFIRM_S: f64 = 1.0;
/// Lands sent again for a touch-down mocap does not confirm; one more unconfirmed
/// landing and the drone's own emergency stop follows (2).
pub const MAX_RELANDS: u32 = 2;
/// A drone held for its pose (outside the fence, `pose-outside-fence`; off its reference,
/// `tracking-error`) lands this long after the hold began, s (1.0 s: braking from the
/// speed limit, 1.5 m/s at 3 m/s², takes 0.5 s, so the landing starts from rest; shorter
/// than the mocap rule's 1.5 s, as the pose is known to be wrong or the drone off).
pub const FAULT_LAND_S: f64 = 1.0;
/// A drone not down this long after its landing began gets its own emergency stop, s
/// (20 s: a descent from 2 m at 0.25 m/s is 8 s, a notify and a land with all their
/// attempts 5 s; below [`LAND_TIMEOUT_S`], so it comes before the bridge gives up).
pub const TOUCHDOWN_LIMIT_S: f64 = 20.0;

/// Everything the bridge core needs to know about the run.
///
/// # Example
/// ```
/// use brswarm_bridge::BridgeParams;
/// let p = BridgeParams::from_config(&brswarm_config::RunConfig::default());
/// assert_eq!(p.setpoint_hz, 50.0);
/// assert_eq!(p.dt_s, 0.2);
/// assert!((p.stale_after_s - 0.3).abs() < 1e-12); // 3 cycles at 10 Hz
/// assert_eq!(p.planner_land_s, 3.0);
/// assert_eq!((p.mocap_hold_s, p.mocap_land_s, p.plan_land_s), (0.3, 1.5, 1.5));
/// assert_eq!((p.battery_land_v, p.link_lost_s), (3.2, 3.0));
/// assert_eq!(p.blend_s, 0.3);
/// assert_eq!(p.takeoff_height_m, 0.3);
/// assert_eq!((p.limits.max_speed_mps, p.limits.max_accel_mps2), (1.5, 3.0));
/// assert_eq!(p.limits.geofence.min_m.z, 0.0625); // floor + half the 0.125 m agent
/// assert_eq!(p.starts.len(), 6);
/// assert!(p.obstacles.is_empty());
/// assert_eq!(p.floor_z_m, 0.0);
/// assert_eq!((p.tracking_error_m, p.tracking_error_s), (0.3, 1.0));
/// assert_eq!((p.fence_margin_m, p.plan_start_m), (0.1, 0.5));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeParams {
    /// Setpoints per second per drone, Hz (`bridge.setpoint_hz`, default 50).
    pub setpoint_hz: f64,
    /// Time between a plan's points, s (`game.dt_s`, default 0.2).
    pub dt_s: f64,
    /// Age of the last plan after which a drone holds, s ([`STALE_PLAN_CYCLES`] /
    /// `coordinator.cycle_hz`, default 0.3).
    pub stale_after_s: f64,
    /// Hold time of a failed agent's drone before it lands, s (`safety.planner_land_s`,
    /// default 3.0).
    pub planner_land_s: f64,
    /// A drone without a fresh mocap pose this long holds, s (`safety.mocap_hold_s`,
    /// default 0.3).
    pub mocap_hold_s: f64,
    /// ... and lands this long after its last fresh pose, s (`safety.mocap_land_s`,
    /// default 1.5).
    pub mocap_land_s: f64,
    /// A drone without a usable plan this long lands, s (`safety.plan_land_s`, default 1.5).
    pub plan_land_s: f64,
    /// A drone whose reported battery is below this lands at once, V
    /// (`safety.battery_land_v`, default 3.2).
    pub battery_land_v: f64,
    /// A drone whose status, once seen, stops this long lands, s (`safety.link_lost_s`,
    /// default 3.0).
    pub link_lost_s: f64,
    /// Time to blend into a new plan, s (default [`REPLAN_BLEND_S`] = 0.3).
    pub blend_s: f64,
    /// Take-off height, m (`bridge.takeoff_height_m`, default 0.3).
    pub takeoff_height_m: f64,
    /// Geofence and setpoint limits (`[workspace]`, `scenario.agent_size_m`,
    /// `bridge.max_speed_mps`, `bridge.max_accel_mps2`).
    pub limits: SetpointLimits,
    /// Start position of every agent, m (the scenario's; the initial hover points).
    pub starts: Vec<Vector3<f64>>,
    /// The `[[obstacles]]` boxes inflated by half `scenario.agent_size_m`, m: where no
    /// drone's centre is streamed to ([`Envelope`](crate::Envelope)).
    pub obstacles: Vec<Aabb>,
    /// Smallest distance between two drones' centres, m (`game.safety_distance_m`,
    /// default 0.25): hold points are kept this far (+5 cm) apart.
    pub separation_m: f64,
    /// The floor's height, m (`workspace.floor_z_m`, default 0; without a floor the
    /// workspace's lowest z, else 0, as the simulated drones land): where a touch-down is
    /// confirmed ([`Touchdown`](crate::Touchdown)).
    pub floor_z_m: f64,
    /// The [separation filter](crate::SeparationFilter) is on (default `true`; no config
    /// key turns it off: only the tests of the rules behind it do).
    pub separation_filter: bool,
    /// A flying drone's fresh pose farther than this from its reference (the last
    /// streamed setpoint; holding: the hold point) for [`BridgeParams::tracking_error_s`]
    /// holds, then lands (`tracking-error`); a re-acquired pose farther than this plus
    /// the braking reach is rejected (`pose-jump`), m (`safety.tracking_error_m`, default
    /// 0.3).
    pub tracking_error_m: f64,
    /// See [`BridgeParams::tracking_error_m`], s (`safety.tracking_error_s`, default 1.0).
    pub tracking_error_s: f64,
    /// A flying drone's fresh pose outside the geofence by more than this holds at once,
    /// then lands (`pose-outside-fence`), m (`safety.fence_margin_m`, default 0.1).
    pub fence_margin_m: f64,
    /// A plan starting farther than this from the drone's reference is refused for it
    /// (`plan-far`), m (`safety.plan_start_m`, default 0.5).
    pub plan_start_m: f64,
}

impl BridgeParams {
    /// The parameters of a (validated) run config.
    pub fn from_config(config: &RunConfig) -> Self {
        let scenario = config.scenario();
        let b = &config.bridge;
        Self {
            setpoint_hz: b.setpoint_hz,
            dt_s: config.game.dt_s,
            stale_after_s: STALE_PLAN_CYCLES / config.coordinator.cycle_hz,
            planner_land_s: config.safety.planner_land_s,
            mocap_hold_s: config.safety.mocap_hold_s,
            mocap_land_s: config.safety.mocap_land_s,
            plan_land_s: config.safety.plan_land_s,
            battery_land_v: config.safety.battery_land_v,
            link_lost_s: config.safety.link_lost_s,
            blend_s: REPLAN_BLEND_S,
            takeoff_height_m: b.takeoff_height_m,
            limits: SetpointLimits {
                geofence: Geofence::new(scenario.bounds, scenario.floor_z_m, scenario.agent_size_m),
                max_speed_mps: b.max_speed_mps,
                max_accel_mps2: b.max_accel_mps2,
            },
            starts: scenario.agents.iter().map(|a| a.start).collect(),
            obstacles: scenario.obstacles.iter().map(|o| o.inflated(scenario.agent_size_m / 2.0)).collect(),
            separation_m: config.game.safety_distance_m,
            // as the simulated drones land (`SimDroneParams::from_config`)
            floor_z_m: scenario.floor_z_m.or(scenario.bounds.map(|b| b.min.z)).unwrap_or(0.0),
            separation_filter: true,
            tracking_error_m: config.safety.tracking_error_m,
            tracking_error_s: config.safety.tracking_error_s,
            fence_margin_m: config.safety.fence_margin_m,
            plan_start_m: config.safety.plan_start_m,
        }
    }

    /// Setpoint period, s.
    pub fn setpoint_period_s(&self) -> f64 {
        1.0 / self.setpoint_hz
    }
}
