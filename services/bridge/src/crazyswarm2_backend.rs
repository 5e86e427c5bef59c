//! The `crazyswarm2` backend: real Crazyflies through Crazyswarm2's own ROS 2 interfaces.

use std::path::Path;
use std::time::Duration;

use brswarm_config::{RunConfig, ServiceMappingKind};
use brswarm_ros2::{
    CallPolicy, DdsOptions, EmptyRequest, EmptyResponse, FullState, GoToRequest, Header, LandRequest,
    NotifySetpointsStopRequest, Point, Pose, Quaternion, Ros2Error, Ros2Node, ServiceCaller, ServiceMapping,
    TakeoffRequest, Twist, Vector3 as RosVector3, qos, type_names,
};
use nalgebra::Vector3;

use crate::{Backend, BackendError, CrazyfliesYaml, DronePhase, Setpoint, TrueState};

const NAME: &str = "crazyswarm2";

/// Climb rate of a take-off, m/s (its duration is the climb over this, at least 1 s).
pub const TAKEOFF_SPEED_MPS: f64 = 0.25;
/// Descent rate of a landing, m/s (the backend contract allows ≤ 0.5 m/s).
pub const CS2_LAND_SPEED_MPS: f64 = 0.25;
/// Speed of `go_to` moves (to the start after take-off, to a hold point), m/s.
pub const GO_TO_SPEED_MPS: f64 = 0.5;
/// Target height of `land` above the floor, m (Crazyswarm2's examples land at 0.04 m;
/// the firmware then stops the motors).
pub const LAND_HEIGHT_M: f64 = 0.04;
/// How long the last streamed setpoint stays valid after `notify_setpoints_stop`, ms.
pub const REMAIN_VALID_MS: u32 = 100;
/// Group mask of every high-level command in a dry run: group 8, which no drone in the
/// lab may be assigned to; the firmware executes a high-level command only for mask 0
/// (all) or a group the drone is in (README, "Dry run").
pub const DRY_RUN_GROUP_MASK: u8 = 0x80;
/// Extra time after a high-level manoeuvre's duration before the next phase, s.
const SETTLE_S: f64 = 0.2;

/// Everything the backend needs from the run config.
#[derive(Debug, Clone, PartialEq)]
pub struct Crazyswarm2Params {
    /// Robot names = agent names, in agent order.
    pub names: Vec<String>,
    /// Where each drone sits before take-off, m (`crazyflies.yaml` `initial_position`,
    /// else under the agent's start on the floor).
    pub initial_m: Vec<Vector3<f64>>,
    /// The scenario's starts, m: after take-off each drone flies there (`go_to`).
    pub starts_m: Vec<Vector3<f64>>,
    /// Floor height, m.
    pub floor_z_m: f64,
    /// Group mask of the high-level commands (0 = the addressed drone; a dry run uses
    /// [`DRY_RUN_GROUP_MASK`]).
    pub group_mask: u8,
    /// How the services are called (`bridge.service_timeout_s`, `bridge.service_attempts`).
    pub policy: CallPolicy,
    /// How long to wait for the server (`bridge.server_timeout_s`).
    pub server_timeout: Duration,
    /// DDS domain (`ROS_DOMAIN_ID`), interfaces (`bridge.dds_interface`,
    /// `ROS_LOCALHOST_ONLY`) and service mapping (`bridge.service_mapping`).
    pub dds: DdsOptions,
}

impl Crazyswarm2Params {
    /// The parameters of a (validated) run config; reads `bridge.crazyflies_yaml`.
    pub fn from_config(config: &RunConfig) -> Result<Self, BackendError> {
        let scenario = config.scenario();
        let b = &config.bridge;
        let names: Vec<String> = scenario.agents.iter().map(|a| a.name.clone()).collect();
        let floor_z_m = scenario.floor_z_m.unwrap_or(0.0);
        let starts_m: Vec<Vector3<f64>> = scenario.agents.iter().map(|a| a.start).collect();
        let initial_m = if b.crazyflies_yaml.is_empty() {
            starts_m.iter().map(|s| Vector3::new(s.x, s.y, floor_z_m)).collect()
        } else {
            CrazyfliesYaml::load(Path::new(&b.crazyflies_yaml))?.for_agents(&names, &b.crazyflies_yaml)?
        };
        let ros = |source| BackendError::Ros2 { what: "reading the ROS 2 environment".into(), source };
        let mut dds = DdsOptions::from_env().map_err(ros)?;
        if !b.dds_interface.is_empty() {
            dds.only_networks =
                vec![brswarm_ros2::parse_interface("bridge.dds_interface", &b.dds_interface).map_err(ros)?];
        }
        dds.service_mapping = match b.service_mapping {
            ServiceMappingKind::Cyclone => ServiceMapping::Cyclone,
            ServiceMappingKind::Enhanced => ServiceMapping::Enhanced,
            ServiceMappingKind::Basic => ServiceMapping::Basic,
        };
        Ok(Self {
            names,
            initial_m,
            starts_m,
            floor_z_m,
            group_mask: if b.dry_run { DRY_RUN_GROUP_MASK } else { 0 },
            policy: CallPolicy {
                attempts: b.service_attempts.clamp(1, u32::MAX as u64) as u32,
                attempt_timeout: Duration::from_secs_f64(b.service_timeout_s),
            },
            server_timeout: Duration::from_secs_f64(b.server_timeout_s),
            dds,
        })
    }
}

/// Where a drone is in a high-level manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// On the floor.
    Down,
    /// Climbing (take-off) until `until_s`.
    Climbing { until_s: f64 },
    /// Flying to its start after the take-off, until `until_s`.
    ToStart { until_s: f64 },
    /// Airborne under streamed setpoints or holding.
    Flying,
    /// Descending until `until_s`.
    Landing { until_s: f64 },
}

struct Robot {
    name: String,
    full_state: brswarm_ros2::ros2_client::Publisher<FullState>,
    takeoff: ServiceCaller<TakeoffRequest, EmptyResponse>,
    land: ServiceCaller<LandRequest, EmptyResponse>,
    go_to: ServiceCaller<GoToRequest, EmptyResponse>,
    notify: ServiceCaller<NotifySetpointsStopRequest, EmptyResponse>,
    stage: Stage,
    /// Setpoints were streamed since the last high-level command.
    streaming: bool,
    /// Where the drone was last told to be, m.
    last_m: Vector3<f64>,
}

/// Counters of what went on the wire.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WireStats {
    /// `cmd_full_state` messages published.
    pub full_states: u64,
    /// Service calls answered.
    pub service_calls: u64,
}

/// Crazyflies behind a Crazyswarm2 server (`crazyflie_server`), over ROS 2 DDS from pure
/// Rust (`ros2-client`; no ROS 2 installation).
///
/// Flight sequence: [`Crazyswarm2Backend::connect`] waits for the server
/// (`/all/emergency`, which the server announces last), then for every robot's
/// services and `cmd_full_state` subscription; the drones start `Landed` at their
/// `crazyflies.yaml` positions. `takeoff` calls `/<name>/takeoff` (climb at
/// [`TAKEOFF_SPEED_MPS`]) and then `/<name>/go_to` to the scenario start; setpoints go
/// to `/<name>/cmd_full_state` (FullState, frame `world`, yaw 0); `hold` and `land`
/// first call `/<name>/notify_setpoints_stop` when the drone was streaming, then
/// `go_to` / `land` (descent at [`CS2_LAND_SPEED_MPS`] to [`LAND_HEIGHT_M`]); `emergency`
/// calls `/all/emergency`. Phases follow the manoeuvres' durations (the bridge does not
/// read mocap). Every service call retries ([`CallPolicy`]); a call that stays
/// unanswered is an error naming the service. Dropping the backend lands every drone
/// still in the air.
///
/// Service calls block the bridge loop while they run (≈ 1 ms each on one host, one
/// radio round trip on a lab; Crazyswarm2 answers once the command is sent).
pub struct Crazyswarm2Backend {
    node: Ros2Node,
    robots: Vec<Robot>,
    emergency: ServiceCaller<EmptyRequest, EmptyResponse>,
    params: Crazyswarm2Params,
    now_s: f64,
    stats: WireStats,
}

impl std::fmt::Debug for Crazyswarm2Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Crazyswarm2Backend").field("params", &self.params).field("stats", &self.stats).finish()
    }
}

fn ros(what: impl Into<String>) -> impl FnOnce(Ros2Error) -> BackendError {
    let what = what.into();
    move |source| BackendError::Ros2 { what, source }
}

fn ros_duration(s: f64) -> brswarm_ros2::Duration {
    brswarm_ros2::Duration::from_secs_f64(s)
}

impl Crazyswarm2Backend {
    /// Joins the ROS 2 graph and waits for the Crazyswarm2 server and every robot.
    pub fn connect(params: Crazyswarm2Params) -> Result<Self, BackendError> {
        let n = params.names.len();
        if n > brswarm_msgs::MAX_AGENTS {
            return Err(BackendError::TooManyAgents { backend: NAME, agents: n, max: brswarm_msgs::MAX_AGENTS });
        }
        let mut node = Ros2Node::open("/brswarm", "bridge", &params.dds).map_err(ros("joining ROS 2"))?;
        let emergency = node.client("/all/emergency", &type_names::empty()).map_err(ros("/all/emergency"))?;
        let mut robots = Vec::with_capacity(n);
        for (name, initial) in params.names.iter().zip(&params.initial_m) {
            let srv = |s: &str| format!("/{name}/{s}");
            robots.push(Robot {
                name: name.clone(),
                full_state: node
                    .publisher(&srv("cmd_full_state"), type_names::full_state(), qos::reliable())
                    .map_err(ros(srv("cmd_full_state")))?,
                takeoff: node.client(&srv("takeoff"), &type_names::takeoff()).map_err(ros(srv("takeoff")))?,
                land: node.client(&srv("land"), &type_names::land()).map_err(ros(srv("land")))?,
                go_to: node.client(&srv("go_to"), &type_names::go_to()).map_err(ros(srv("go_to")))?,
                notify: node
                    .client(&srv("notify_setpoints_stop"), &type_names::notify_setpoints_stop())
                    .map_err(ros(srv("notify_setpoints_stop")))?,
                stage: Stage::Down,
                streaming: false,
                last_m: *initial,
            });
        }
        emergency.wait_for_service(&node, params.server_timeout).map_err(ros("waiting for the Crazyswarm2 server"))?;
        for r in &robots {
            let what = format!("waiting for robot {} (is it enabled in the server's crazyflies.yaml?)", r.name);
            let timeout = params.server_timeout;
            r.takeoff.wait_for_service(&node, timeout).map_err(ros(what.clone()))?;
            r.land.wait_for_service(&node, timeout).map_err(ros(what.clone()))?;
            r.notify.wait_for_service(&node, timeout).map_err(ros(what.clone()))?;
            r.go_to.wait_for_service(&node, timeout).map_err(ros(what.clone()))?;
            let t = std::time::Instant::now();
            while r.full_state.get_subscription_count(node.node()) == 0 {
                if t.elapsed() > params.server_timeout {
                    return Err(BackendError::Ros2 {
                        what,
                        source: Ros2Error::ServiceNotFound {
                            service: format!("a subscriber of /{}/cmd_full_state", r.name),
                            waited_s: params.server_timeout.as_secs_f64(),
                            domain_id: params.dds.domain_id,
                        },
                    });
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        Ok(Self { node, robots, emergency, params, now_s: 0.0, stats: WireStats::default() })
    }

    /// The backend for a run config ([`Crazyswarm2Params::from_config`] + [`Self::connect`]).
    pub fn from_config(config: &RunConfig) -> Result<Self, BackendError> {
        Self::connect(Crazyswarm2Params::from_config(config)?)
    }

    /// What went on the wire so far.
    pub fn stats(&self) -> WireStats {
        self.stats
    }

    /// The parameters.
    pub fn params(&self) -> &Crazyswarm2Params {
        &self.params
    }

    fn robot(&self, agent: usize) -> Result<&Robot, BackendError> {
        self.robots.get(agent).ok_or(BackendError::UnknownAgent { backend: NAME, agent, agents: self.robots.len() })
    }

    fn notify_if_streaming(&mut self, agent: usize) -> Result<(), BackendError> {
        let policy = self.params.policy;
        let r = &self.robots[agent];
        if r.streaming {
            let req = NotifySetpointsStopRequest {
                group_mask: self.params.group_mask,
                remain_valid_millisecs: REMAIN_VALID_MS,
            };
            r.notify.call(&req, policy).map_err(ros(format!("notify_setpoints_stop of {}", r.name)))?;
            self.stats.service_calls += 1;
            self.robots[agent].streaming = false;
        }
        Ok(())
    }

    fn go_to(&mut self, agent: usize, goal_m: Vector3<f64>) -> Result<f64, BackendError> {
        let r = &self.robots[agent];
        let duration_s = ((goal_m - r.last_m).norm() / GO_TO_SPEED_MPS).max(1.0);
        let req = GoToRequest {
            group_mask: self.params.group_mask,
            relative: false,
            goal: Point { x: goal_m.x, y: goal_m.y, z: goal_m.z },
            yaw: 0.0,
            duration: ros_duration(duration_s),
        };
        r.go_to.call(&req, self.params.policy).map_err(ros(format!("go_to of {}", r.name)))?;
        self.stats.service_calls += 1;
        self.robots[agent].last_m = goal_m;
        Ok(duration_s)
    }
}

impl Backend for Crazyswarm2Backend {
    fn name(&self) -> &'static str {
        NAME
    }

    fn agent_count(&self) -> usize {
        self.robots.len()
    }

    fn poll(&mut self, now_s: f64) -> Result<(), BackendError> {
        self.now_s = now_s;
        for agent in 0..self.robots.len() {
            match self.robots[agent].stage {
                Stage::Climbing { until_s } if now_s >= until_s => {
                    let start = self.params.starts_m[agent];
                    if (start - self.robots[agent].last_m).norm() > 0.02 {
                        let d = self.go_to(agent, start)?;
                        self.robots[agent].stage = Stage::ToStart { until_s: now_s + d + SETTLE_S };
                    } else {
                        self.robots[agent].stage = Stage::Flying;
                    }
                }
                Stage::ToStart { until_s } if now_s >= until_s => self.robots[agent].stage = Stage::Flying,
                Stage::Landing { until_s } if now_s >= until_s => self.robots[agent].stage = Stage::Down,
                _ => {}
            }
        }
        Ok(())
    }

    fn send_setpoints(&mut self, setpoints: &[Option<Setpoint>]) -> Result<(), BackendError> {
        if setpoints.len() != self.robots.len() {
            return Err(BackendError::SetpointCount {
                backend: NAME,
                got: setpoints.len(),
                expected: self.robots.len(),
            });
        }
        for (agent, sp) in setpoints.iter().enumerate() {
            let Some(sp) = sp else { continue };
            if !sp.is_finite() {
                return Err(BackendError::NonFinite { backend: NAME, agent, what: "setpoint" });
            }
            let r = &mut self.robots[agent];
            if r.stage != Stage::Flying {
                continue; // a setpoint never lifts a drone that is not flying
            }
            let (p, v, a) = (sp.position_m, sp.velocity_m_s, sp.acceleration_m_s2);
            let msg = FullState {
                header: Header::now("world"),
                pose: Pose { position: Point { x: p.x, y: p.y, z: p.z }, orientation: Quaternion::IDENTITY },
                twist: Twist { linear: RosVector3 { x: v.x, y: v.y, z: v.z }, angular: RosVector3::default() },
                acc: RosVector3 { x: a.x, y: a.y, z: a.z },
            };
            r.full_state.publish(msg).map_err(|e| BackendError::Ros2 {
                what: format!("streaming to {}", r.name),
                source: Ros2Error::Write { topic: format!("/{}/cmd_full_state", r.name), why: e.to_string() },
            })?;
            r.streaming = true;
            r.last_m = p;
            self.stats.full_states += 1;
        }
        Ok(())
    }

    fn hold(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        self.robot(agent)?;
        if !position_m.iter().all(|x| x.is_finite()) {
            return Err(BackendError::NonFinite { backend: NAME, agent, what: "hold position" });
        }
        if self.robots[agent].stage != Stage::Flying {
            return Ok(());
        }
        self.notify_if_streaming(agent)?;
        self.go_to(agent, position_m)?;
        Ok(())
    }

    fn land(&mut self, agent: usize) -> Result<(), BackendError> {
        self.robot(agent)?;
        if matches!(self.robots[agent].stage, Stage::Down | Stage::Landing { .. }) {
            return Ok(());
        }
        self.notify_if_streaming(agent)?;
        let r = &self.robots[agent];
        let drop_m = (r.last_m.z - self.params.floor_z_m - LAND_HEIGHT_M).max(0.0);
        let duration_s = (drop_m / CS2_LAND_SPEED_MPS).max(1.0);
        let req = LandRequest {
            group_mask: self.params.group_mask,
            height: (self.params.floor_z_m + LAND_HEIGHT_M) as f32,
            duration: ros_duration(duration_s),
        };
        r.land.call(&req, self.params.policy).map_err(ros(format!("land of {}", r.name)))?;
        self.stats.service_calls += 1;
        let now = self.now_s;
        let r = &mut self.robots[agent];
        r.stage = Stage::Landing { until_s: now + duration_s + SETTLE_S };
        r.last_m.z = self.params.floor_z_m;
        Ok(())
    }

    fn takeoff(&mut self, agent: usize, height_m: f64) -> Result<(), BackendError> {
        self.robot(agent)?;
        if !height_m.is_finite() {
            return Err(BackendError::NonFinite { backend: NAME, agent, what: "take-off height" });
        }
        if self.robots[agent].stage != Stage::Down {
            return Ok(());
        }
        let r = &self.robots[agent];
        let duration_s = ((height_m - r.last_m.z).max(0.0) / TAKEOFF_SPEED_MPS).max(1.0);
        let req = TakeoffRequest {
            group_mask: self.params.group_mask,
            height: height_m as f32,
            duration: ros_duration(duration_s),
        };
        r.takeoff.call(&req, self.params.policy).map_err(ros(format!("takeoff of {}", r.name)))?;
        self.stats.service_calls += 1;
        let now = self.now_s;
        let r = &mut self.robots[agent];
        r.stage = Stage::Climbing { until_s: now + duration_s + SETTLE_S };
        r.last_m.z = height_m;
        r.streaming = false;
        Ok(())
    }

    fn emergency(&mut self) -> Result<(), BackendError> {
        for r in &mut self.robots {
            r.stage = Stage::Down;
            r.streaming = false;
        }
        self.emergency.call(&EmptyRequest::default(), self.params.policy).map_err(ros("/all/emergency"))?;
        self.stats.service_calls += 1;
        Ok(())
    }

    fn phase(&self, agent: usize) -> DronePhase {
        match self.robots.get(agent).map(|r| r.stage) {
            None | Some(Stage::Down) => DronePhase::Landed,
            Some(Stage::Climbing { .. } | Stage::ToStart { .. }) => DronePhase::TakingOff,
            Some(Stage::Flying) => DronePhase::Flying,
            Some(Stage::Landing { .. }) => DronePhase::Landing,
        }
    }

    fn true_state(&self, _agent: usize) -> Option<TrueState> {
        None
    }

    fn sim_step(&self) -> Option<u64> {
        None
    }
}

impl Drop for Crazyswarm2Backend {
    /// The last exit path: lands every drone still up (errors are only printed).
    fn drop(&mut self) {
        for agent in 0..self.robots.len() {
            if matches!(self.robots[agent].stage, Stage::Climbing { .. } | Stage::ToStart { .. } | Stage::Flying)
                && let Err(e) = self.land(agent)
            {
                eprintln!("crazyswarm2 backend: landing {} on exit failed: {e}", self.robots[agent].name);
            }
        }
        let _ = &self.node;
    }
}
