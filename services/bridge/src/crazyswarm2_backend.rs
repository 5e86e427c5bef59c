//! The `crazyswarm2` backend: real Crazyflies through Crazyswarm2's own ROS 2 interfaces.

use std::collections::VecDeque;
use std::path::Path;
use std::time::{Duration, Instant};

use brswarm_config::{MocapSource, RunConfig, ServiceMappingKind};
use brswarm_msgs::MocapState;
use brswarm_ros2::{
    CallPolicy, CallStatus, DdsOptions, EmptyRequest, EmptyResponse, FullState, GoToRequest, Header, LandRequest,
    NamedPose, NamedPoseArray, NotifySetpointsStopRequest, PendingCall, Point, Pose, Quaternion, Ros2Error, Ros2Node,
    ServiceCaller, ServiceMapping, Status, TakeoffRequest, Twist, Vector3 as RosVector3, qos, type_names,
};
use nalgebra::Vector3;

use crate::{Backend, BackendError, BackendLink, CrazyfliesYaml, DronePhase, RobotStatus, Setpoint, TrueState};

pub mod fallback;

use fallback::{Fallback, HANDOVER_S};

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
/// `remain_valid_millisecs` of `notify_setpoints_stop`, ms. Crazyflie firmware 2025.02
/// ignores it (`crtp_commander.c`): the high-level commander takes over at once.
pub const REMAIN_VALID_MS: u32 = 100;
/// Group mask of every high-level command in a dry run: group 8, which no drone in the
/// lab may be assigned to; the firmware executes a high-level command only for mask 0
/// (all) or a group the drone is in (README, "Dry run").
pub const DRY_RUN_GROUP_MASK: u8 = 0x80;
/// Extra time after a high-level manoeuvre's duration before the next phase, s.
const SETTLE_S: f64 = 0.2;
/// How long the server's `cmd_full_state` subscription of any robot may be missing
/// before the backend counts the server as lost ([`BackendLink::lost`]), s. A server
/// that exits is seen within this plus DDS's disposal latency (≈ ms on one host); a
/// server that crashes without disposing its endpoints only when its DDS lease expires
/// (Cyclone DDS default 10 s), or by [`SERVER_LOST_AFTER_FAILED_CALLS`].
pub const SERVER_LOST_AFTER_S: f64 = 1.0;
/// Service calls in a row (across all robots, no call answered in between) that stay
/// unanswered after all their attempts before the server counts as lost.
pub const SERVER_LOST_AFTER_FAILED_CALLS: u32 = 2;
/// Reports kept for [`Backend::take_reports`] when nobody takes them; older ones go.
const MAX_REPORTS: usize = 256;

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
    /// DDS domain (the config's domain in force: `ros2.domain_id`, else `ROS_DOMAIN_ID`),
    /// interfaces (`bridge.dds_interface`, `ROS_LOCALHOST_ONLY`) and service mapping
    /// (`bridge.service_mapping`).
    pub dds: DdsOptions,
    /// Publish the mocap's poses on `/poses` for the drones' estimators
    /// ([`Backend::mocap_poses`]): `bridge.publish_poses` with `mocap.source = "natnet"`,
    /// never in a dry run.
    pub publish_poses: bool,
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
        let dds = Self::dds_from_config(config)?;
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
            publish_poses: b.publish_poses && !b.dry_run && config.mocap.source == MocapSource::Natnet,
        })
    }

    /// How to join the server's ROS 2 graph: the config's ROS 2 domain
    /// ([`RunConfig::ros_domain`]: `ros2.domain_id`, else `ROS_DOMAIN_ID`, else 0),
    /// `ROS_LOCALHOST_ONLY` from the environment, `bridge.dds_interface`,
    /// `bridge.service_mapping`.
    pub fn dds_from_config(config: &RunConfig) -> Result<DdsOptions, BackendError> {
        let b = &config.bridge;
        let ros = |source| BackendError::Ros2 { what: "reading the ROS 2 environment".into(), source };
        let local = std::env::var("ROS_LOCALHOST_ONLY").ok();
        let mut dds = DdsOptions::from_values(None, local.as_deref()).map_err(ros)?;
        dds.domain_id = config.ros_domain().id;
        if !b.dds_interface.is_empty() {
            dds.only_networks =
                vec![brswarm_ros2::parse_interface("bridge.dds_interface", &b.dds_interface).map_err(ros)?];
        }
        dds.service_mapping = match b.service_mapping {
            ServiceMappingKind::Cyclone => ServiceMapping::Cyclone,
            ServiceMappingKind::Enhanced => ServiceMapping::Enhanced,
            ServiceMappingKind::Basic => ServiceMapping::Basic,
        };
        Ok(dds)
    }
}

/// Where a drone is in a high-level manoeuvre. `None` deadlines: the command that starts
/// the manoeuvre is queued or not answered yet.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// On the floor.
    Down,
    /// Climbing (take-off) until `until_s`.
    Climbing { until_s: Option<f64> },
    /// Flying to its start after the take-off, until `until_s`.
    ToStart { until_s: Option<f64> },
    /// Airborne under streamed setpoints or holding.
    Flying,
    /// Descending until `until_s`; `None` with `land_failed` = `land` went unanswered
    /// after all its attempts (the drone may still be up: a new `land` retries).
    Landing { until_s: Option<f64> },
}

/// Why a `go_to` is sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum GoToPurpose {
    /// To the scenario start after the take-off.
    Start,
    /// A hold point.
    Hold,
}

/// One high-level command of a robot, in its queue.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Cmd {
    Notify,
    Takeoff {
        height_m: f64,
        duration_s: f64,
    },
    GoTo {
        goal_m: Vector3<f64>,
        duration_s: f64,
        purpose: GoToPurpose,
    },
    Land {
        height_m: f64,
        duration_s: f64,
    },
    /// This robot's own `emergency` (the escalation of an unconfirmed landing).
    Emergency,
}

impl Cmd {
    fn service(&self) -> &'static str {
        match self {
            Self::Notify => "notify_setpoints_stop",
            Self::Takeoff { .. } => "takeoff",
            Self::GoTo { .. } => "go_to",
            Self::Land { .. } => "land",
            Self::Emergency => "emergency",
        }
    }

    /// Obsolete once the drone streams again (a hold's go_to not yet sent).
    fn is_hold(&self) -> bool {
        matches!(self, Self::GoTo { purpose: GoToPurpose::Hold, .. })
    }
}

/// The call in flight for a command.
enum InFlight {
    Notify(PendingCall<NotifySetpointsStopRequest>),
    Takeoff(PendingCall<TakeoffRequest>),
    GoTo(PendingCall<GoToRequest>),
    Land(PendingCall<LandRequest>),
    Emergency(PendingCall<EmptyRequest>),
}

/// One robot's endpoints on the node and its flight state.
pub(crate) struct Robot {
    name: String,
    full_state: brswarm_ros2::ros2_client::Publisher<FullState>,
    takeoff: ServiceCaller<TakeoffRequest, EmptyResponse>,
    land: ServiceCaller<LandRequest, EmptyResponse>,
    go_to: ServiceCaller<GoToRequest, EmptyResponse>,
    notify: ServiceCaller<NotifySetpointsStopRequest, EmptyResponse>,
    emergency: ServiceCaller<EmptyRequest, EmptyResponse>,
    /// Its `/<name>/status` (Crazyswarm2's `crazyflie_server` publishes it reliable, keep
    /// last 10, at its `status.frequency`, 1 Hz by default).
    status: brswarm_ros2::ros2_client::Subscription<Status>,
    /// The last status taken, and how many were.
    last_status: Option<RobotStatus>,
    stage: Stage,
    /// The last `land` went unanswered after all its attempts.
    land_failed: bool,
    /// Why this robot's own `emergency` failed, if it did.
    emergency_failed: Option<String>,
    /// The drone is under the low-level commander (setpoints were streamed since the
    /// last high-level command, by the bridge or by [`Robot::fallback`]).
    streaming: bool,
    /// What the backend streams itself for this drone, if anything.
    fallback: Option<Fallback>,
    /// A streaming drone's hand-over to the high-level commander under way (`land`,
    /// then `notify_setpoints_stop`): its deadline on the bridge clock, s, and where the
    /// drone was told to be, m (a streamed landing starts there if the deadline passes).
    handover: Option<(f64, Vector3<f64>)>,
    /// Where the drone was last told to be, m.
    last_m: Vector3<f64>,
    /// Commands not sent yet, in order.
    queue: VecDeque<Cmd>,
    /// The command being called, and its call.
    in_flight: Option<(Cmd, InFlight)>,
}

/// Where the mocap's poses go for the drones' estimators (`motion_capture_tracking`'s
/// topic, which the Crazyswarm2 server reads).
pub const POSES_TOPIC: &str = "/poses";

/// The server "is up" service: `/all/emergency`, which Crazyswarm2 announces last.
pub const SERVER_UP_SERVICE: &str = "/all/emergency";

/// The emergency client (`/all/emergency`) on `node`.
pub(crate) fn emergency_client(
    node: &mut Ros2Node,
) -> Result<ServiceCaller<EmptyRequest, EmptyResponse>, BackendError> {
    node.client(SERVER_UP_SERVICE, &type_names::empty()).map_err(ros(SERVER_UP_SERVICE))
}

impl Robot {
    /// Robot `name`'s endpoints on `node` (its `cmd_full_state` publisher and the clients
    /// of its services), the drone on the floor at `initial_m`.
    pub(crate) fn open(node: &mut Ros2Node, name: &str, initial_m: Vector3<f64>) -> Result<Self, BackendError> {
        let srv = |s: &str| format!("/{name}/{s}");
        Ok(Self {
            name: name.to_string(),
            full_state: node
                .publisher(&srv("cmd_full_state"), type_names::full_state(), qos::reliable())
                .map_err(ros(srv("cmd_full_state")))?,
            takeoff: node.client(&srv("takeoff"), &type_names::takeoff()).map_err(ros(srv("takeoff")))?,
            land: node.client(&srv("land"), &type_names::land()).map_err(ros(srv("land")))?,
            go_to: node.client(&srv("go_to"), &type_names::go_to()).map_err(ros(srv("go_to")))?,
            notify: node
                .client(&srv("notify_setpoints_stop"), &type_names::notify_setpoints_stop())
                .map_err(ros(srv("notify_setpoints_stop")))?,
            emergency: node.client(&srv("emergency"), &type_names::empty()).map_err(ros(srv("emergency")))?,
            status: node
                .subscription(&srv("status"), type_names::status(), qos::reliable())
                .map_err(ros(srv("status")))?,
            last_status: None,
            stage: Stage::Down,
            land_failed: false,
            emergency_failed: None,
            streaming: false,
            fallback: None,
            handover: None,
            last_m: initial_m,
            queue: VecDeque::new(),
            in_flight: None,
        })
    }

    /// What a flight needs of the server for this robot and is not there by `deadline`:
    /// its `takeoff`, `land`, `notify_setpoints_stop` and `go_to` services and a
    /// subscriber of its `cmd_full_state`, in that order, each waited for until
    /// `deadline` (at least 10 ms each, for a match already there). Empty: all present.
    pub(crate) fn missing_endpoints(&self, node: &Ros2Node, deadline: Instant) -> Vec<String> {
        let left = || deadline.saturating_duration_since(Instant::now()).max(Duration::from_millis(10));
        let services: [(&str, &dyn Fn(Duration) -> bool); 4] = [
            (self.takeoff.name(), &|t| self.takeoff.wait_for_service(node, t).is_ok()),
            (self.land.name(), &|t| self.land.wait_for_service(node, t).is_ok()),
            (self.notify.name(), &|t| self.notify.wait_for_service(node, t).is_ok()),
            (self.go_to.name(), &|t| self.go_to.wait_for_service(node, t).is_ok()),
        ];
        let mut missing: Vec<String> =
            services.iter().filter(|(_, present)| !present(left())).map(|(name, _)| name.to_string()).collect();
        let end = Instant::now() + left();
        while self.full_state.get_subscription_count(node.node()) == 0 {
            if Instant::now() > end {
                missing.push(format!("a subscriber of /{}/cmd_full_state", self.name));
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        missing
    }

    /// Takes every `/<name>/status` sample received since the last call, keeping the
    /// newest as [`RobotStatus`] received at `now_s` (bridge clock). An undecodable sample
    /// is skipped. Returns how many were taken.
    pub(crate) fn take_status(&mut self, now_s: f64) -> usize {
        let mut taken = 0;
        // (bounded: a reader's history is 10 deep, and a decoding error is not retried)
        for _ in 0..64 {
            match self.status.take() {
                Ok(Some((msg, _info))) => {
                    taken += 1;
                    let count = self.last_status.map_or(0, |s| s.count) + 1;
                    self.last_status = Some(RobotStatus {
                        battery_v: f64::from(msg.battery_voltage),
                        pm_state: msg.pm_state,
                        rssi: msg.rssi,
                        supervisor_info: msg.supervisor_info,
                        latency_ms: msg.latency_unicast,
                        received_s: now_s,
                        count,
                    });
                }
                Ok(None) => break,
                Err(_) => continue,
            }
        }
        taken
    }

    /// The last status taken ([`Robot::take_status`]).
    pub(crate) fn last_status(&self) -> Option<RobotStatus> {
        self.last_status
    }

    fn pending(&self) -> usize {
        self.queue.len() + usize::from(self.in_flight.is_some())
    }

    fn idle(&self) -> bool {
        self.pending() == 0
    }

    fn start(&self, cmd: Cmd, group_mask: u8, policy: CallPolicy) -> Result<InFlight, Ros2Error> {
        Ok(match cmd {
            Cmd::Notify => InFlight::Notify(self.notify.start_call(
                NotifySetpointsStopRequest { group_mask, remain_valid_millisecs: REMAIN_VALID_MS },
                policy,
            )?),
            Cmd::Takeoff { height_m, duration_s } => InFlight::Takeoff(self.takeoff.start_call(
                TakeoffRequest { group_mask, height: height_m as f32, duration: ros_duration(duration_s) },
                policy,
            )?),
            Cmd::GoTo { goal_m, duration_s, .. } => InFlight::GoTo(self.go_to.start_call(
                GoToRequest {
                    group_mask,
                    relative: false,
                    goal: Point { x: goal_m.x, y: goal_m.y, z: goal_m.z },
                    yaw: 0.0,
                    duration: ros_duration(duration_s),
                },
                policy,
            )?),
            Cmd::Land { height_m, duration_s } => InFlight::Land(self.land.start_call(
                LandRequest { group_mask, height: height_m as f32, duration: ros_duration(duration_s) },
                policy,
            )?),
            Cmd::Emergency => InFlight::Emergency(self.emergency.start_call(EmptyRequest::default(), policy)?),
        })
    }

    fn poll(&self, call: &mut InFlight) -> CallStatus<EmptyResponse> {
        match call {
            InFlight::Notify(c) => self.notify.poll_call(c),
            InFlight::Takeoff(c) => self.takeoff.poll_call(c),
            InFlight::GoTo(c) => self.go_to.poll_call(c),
            InFlight::Land(c) => self.land.poll_call(c),
            InFlight::Emergency(c) => self.emergency.poll_call(c),
        }
    }
}

/// Counters of what went on the wire.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WireStats {
    /// `cmd_full_state` messages published.
    pub full_states: u64,
    /// Service calls answered.
    pub service_calls: u64,
    /// `/poses` messages published (the mocap's poses for the drones' estimators).
    pub poses: u64,
}

/// Crazyflies behind a Crazyswarm2 server (`crazyflie_server`), over ROS 2 DDS from pure
/// Rust (`ros2-client`; no ROS 2 installation).
///
/// Flight sequence: [`Crazyswarm2Backend::connect`] waits for the server
/// (`/all/emergency`, which the server announces last), then for every robot's
/// services and `cmd_full_state` subscription; the drones start `Landed` at their
/// `crazyflies.yaml` positions. `takeoff` calls `/<name>/takeoff` (climb at
/// [`TAKEOFF_SPEED_MPS`]) and then `/<name>/go_to` to the scenario start; setpoints go
/// to `/<name>/cmd_full_state` (FullState, frame `world`, yaw 0); `emergency` calls
/// `/all/emergency`.
///
/// **A streaming drone is never without setpoints for the firmware's 0.5 s.** `hold` of
/// a streaming drone streams the hold point itself ([`fallback::Fallback::Hold`], no
/// service call); `hold` of a drone under the high-level commander (before the stream
/// started) calls `go_to`. `land` of a streaming drone pauses its stream and hands it
/// over: `/<name>/land` first (descent at [`CS2_LAND_SPEED_MPS`] to [`LAND_HEIGHT_M`];
/// the firmware plans it and keeps the last setpoint meanwhile), then
/// `/<name>/notify_setpoints_stop` once `land` is answered (the drone flies the plan
/// with no gap). Both must be answered within [`fallback::HANDOVER_S`] of the pause (one
/// attempt each); otherwise the backend lands the drone by streamed setpoints
/// ([`fallback::Fallback::Descend`]: straight down at
/// [`fallback::STREAMED_LAND_SPEED_MPS`], the floor for [`fallback::FLOOR_HOLD_S`], then
/// `notify_setpoints_stop`: motors off), which needs no service answer at all. `land`
/// of a drone under the high-level commander calls `land` alone.
///
/// **Service calls never block the setpoint stream.** `takeoff`, `hold` and `land` only
/// queue their calls; each robot has one queue, called in order, one call in flight at
/// a time, and [`Backend::poll`] (and each command) drives the calls without waiting: a
/// response is taken when it is there, a request is resent after
/// `bridge.service_timeout_s` and given up after `bridge.service_attempts` attempts (a
/// late answer to an earlier attempt counts). Phases are honest about it: a drone whose
/// take-off is queued or unanswered is `TakingOff`; its climb time starts when the
/// server answered. A drone told to land is `Landing` at once and `Landed` only once
/// `land` was answered and its duration (plus 0.2 s) passed, or its streamed landing is
/// over. A take-off or a go_to to the start that stays unanswered is reported and the
/// drone is landed; a `land` (not a hand-over's) that stays unanswered is reported and
/// the drone stays `Landing` (it may be up, hovering under its last high-level plan):
/// the next `land` (or the drop) retries it.
/// `emergency` drops every queued and pending call and calls `/all/emergency` at once
/// (it waits for the answer, at most attempts × timeout). `emergency_one` (the escalation
/// of one drone's unconfirmed landing) drops that robot's calls and calls
/// `/<name>/emergency` through its queue without waiting; a failure is reported and kept
/// for [`Backend::emergency_failed`]. `land_failed` is true while a `land` went
/// unanswered after all its attempts and nothing else is pending for the robot.
///
/// Outcomes are reported through [`Backend::link`] (pending and failed calls, the last
/// error, `lost` when the server is gone: see [`SERVER_LOST_AFTER_S`],
/// [`SERVER_LOST_AFTER_FAILED_CALLS`]) and [`Backend::take_reports`] (one line per
/// failure or event). [`Crazyswarm2Backend::shutdown`] lands every drone still up and
/// waits for the answers; dropping the backend does the same (and prints the failures,
/// the only thing a drop can do with them).
pub struct Crazyswarm2Backend {
    node: Ros2Node,
    robots: Vec<Robot>,
    emergency: ServiceCaller<EmptyRequest, EmptyResponse>,
    params: Crazyswarm2Params,
    /// The bridge clock at the last poll, s, and when that was.
    now_s: f64,
    polled_at: Instant,
    stats: WireStats,
    link: BackendLink,
    reports: VecDeque<String>,
    /// Calls in a row that stayed unanswered.
    failures_in_a_row: u32,
    /// Since when (and why) the server looks absent.
    absent_since: Option<(Instant, String)>,
    /// `shutdown` ran and nothing took off since (the drop does not land again).
    shut_down: bool,
    /// The `/poses` writer when it publishes the mocap's poses
    /// ([`Crazyswarm2Params::publish_poses`]).
    poses: Option<brswarm_ros2::ros2_client::Publisher<NamedPoseArray>>,
}

impl std::fmt::Debug for Crazyswarm2Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Crazyswarm2Backend")
            .field("params", &self.params)
            .field("stats", &self.stats)
            .field("link", &self.link)
            .finish()
    }
}

fn ros(what: impl Into<String>) -> impl FnOnce(Ros2Error) -> BackendError {
    let what = what.into();
    move |source| BackendError::Ros2 { what, source }
}

/// One attempt of a hand-over call: 2 × [`HANDOVER_S`], so that the hand-over's
/// deadline, not the call's own timeout, decides (one failure, always the same).
fn handover_timeout() -> Duration {
    Duration::from_secs_f64(2.0 * HANDOVER_S)
}

fn ros_duration(s: f64) -> brswarm_ros2::Duration {
    brswarm_ros2::Duration::from_secs_f64(s)
}

impl Crazyswarm2Backend {
    /// Joins the ROS 2 graph (node `/brswarm/bridge`) and waits for the Crazyswarm2
    /// server and every robot.
    pub fn connect(params: Crazyswarm2Params) -> Result<Self, BackendError> {
        Self::connect_as(params, "bridge")
    }

    /// [`Self::connect`] as ROS 2 node `/brswarm/<node_name>` (the standby lander joins
    /// beside the bridge as `bridge_lander`).
    pub fn connect_as(params: Crazyswarm2Params, node_name: &str) -> Result<Self, BackendError> {
        let n = params.names.len();
        if n > brswarm_msgs::MAX_AGENTS {
            return Err(BackendError::TooManyAgents { backend: NAME, agents: n, max: brswarm_msgs::MAX_AGENTS });
        }
        if params.initial_m.len() != n || params.starts_m.len() != n {
            return Err(BackendError::SetpointCount {
                backend: NAME,
                got: params.initial_m.len().min(params.starts_m.len()),
                expected: n,
            });
        }
        let mut node = Ros2Node::open("/brswarm", node_name, &params.dds).map_err(ros("joining ROS 2"))?;
        let emergency = emergency_client(&mut node)?;
        let mut robots = Vec::with_capacity(n);
        for (name, initial) in params.names.iter().zip(&params.initial_m) {
            robots.push(Robot::open(&mut node, name, *initial)?);
        }
        let poses = if params.publish_poses {
            Some(
                node.publisher(POSES_TOPIC, type_names::named_pose_array(), qos::sensor_writer())
                    .map_err(ros(POSES_TOPIC))?,
            )
        } else {
            None
        };
        emergency.wait_for_service(&node, params.server_timeout).map_err(ros("waiting for the Crazyswarm2 server"))?;
        for r in &robots {
            let timeout = params.server_timeout;
            if let Some(first) = r.missing_endpoints(&node, Instant::now() + timeout).into_iter().next() {
                return Err(BackendError::Ros2 {
                    what: format!("waiting for robot {} (is it enabled in the server's crazyflies.yaml?)", r.name),
                    source: Ros2Error::ServiceNotFound {
                        service: first,
                        waited_s: timeout.as_secs_f64(),
                        domain_id: params.dds.domain_id,
                    },
                });
            }
        }
        Ok(Self {
            node,
            robots,
            emergency,
            params,
            now_s: 0.0,
            polled_at: Instant::now(),
            stats: WireStats::default(),
            link: BackendLink::default(),
            reports: VecDeque::new(),
            failures_in_a_row: 0,
            absent_since: None,
            shut_down: false,
            poses,
        })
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

    /// Lands every drone that is (or may be) up — including one whose `land` went
    /// unanswered — and waits until every robot's calls are answered or given up and
    /// every streamed landing ([`fallback::Fallback::Descend`]) is over, at most long
    /// enough for a notify and a land with all their attempts (2 × `service_attempts` ×
    /// `service_timeout_s` + 0.5 s) plus the longest streamed descent. Does not wait for
    /// a high-level descent itself. Errors with [`BackendError::LandUnconfirmed`] naming
    /// the drones whose landing was not answered (or not streamed to its end). Dropping
    /// the backend calls it (when not called before).
    pub fn shutdown(&mut self) -> Result<(), BackendError> {
        self.shut_down = true;
        let floor_z_m = self.params.floor_z_m;
        // the longest streamed landing any drone may need (its descent and floor hold)
        let descent_s = self
            .robots
            .iter()
            .filter_map(|r| Fallback::Descend { from_m: r.last_m, start_s: 0.0, floor_z_m }.ends_s())
            .fold(0.0, f64::max)
            + HANDOVER_S;
        for agent in 0..self.robots.len() {
            let up = match self.robots[agent].stage {
                Stage::Down => false,
                Stage::Landing { .. } => self.robots[agent].land_failed,
                _ => true,
            };
            if up {
                self.land(agent)?;
            }
        }
        let policy = self.params.policy;
        let wait = policy.attempt_timeout.mul_f64(2.0 * f64::from(policy.attempts.max(1)))
            + Duration::from_millis(500)
            + Duration::from_secs_f64(descent_s);
        let deadline = Instant::now() + wait;
        let period = Duration::from_millis(20);
        let mut next_stream = Instant::now();
        let none = vec![false; self.robots.len()];
        let busy = |r: &Robot| !r.idle() || r.fallback.is_some() || r.handover.is_some();
        while Instant::now() < deadline && self.robots.iter().any(busy) {
            self.pump_all();
            if Instant::now() >= next_stream {
                next_stream += period;
                if let Err(e) = self.drive_fallbacks(&none) {
                    self.report(format!("crazyswarm2 backend: {e}"));
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let unconfirmed: Vec<String> = self
            .robots
            .iter()
            .filter(|r| {
                r.land_failed
                    || r.fallback.is_some()
                    || r.handover.is_some()
                    || (!r.idle() && matches!(r.stage, Stage::Landing { until_s: None }))
            })
            .map(|r| r.name.clone())
            .collect();
        if unconfirmed.is_empty() {
            return Ok(());
        }
        let last_error =
            self.link.last_error.clone().unwrap_or_else(|| format!("no answer within {:.1} s", wait.as_secs_f64()));
        let e = BackendError::LandUnconfirmed { backend: NAME, drones: unconfirmed, last_error };
        self.report(e.to_string());
        Err(e)
    }

    fn robot(&self, agent: usize) -> Result<&Robot, BackendError> {
        self.robots.get(agent).ok_or(BackendError::UnknownAgent { backend: NAME, agent, agents: self.robots.len() })
    }

    /// The bridge clock now, s: the last poll's time plus the time since.
    fn clock_s(&self) -> f64 {
        self.now_s + self.polled_at.elapsed().as_secs_f64()
    }

    fn report(&mut self, text: String) {
        if self.reports.len() >= MAX_REPORTS {
            self.reports.pop_front();
        }
        self.reports.push_back(text);
    }

    fn fail(&mut self, text: String, counts_as_silence: bool) {
        self.link.failed_calls += 1;
        self.link.last_error = Some(text.clone());
        self.report(text.clone());
        if counts_as_silence {
            self.failures_in_a_row += 1;
            if self.failures_in_a_row >= SERVER_LOST_AFTER_FAILED_CALLS && self.link.lost.is_none() {
                self.lose(format!(
                    "the Crazyswarm2 server does not answer: {} service calls in a row unanswered (last: {text})",
                    self.failures_in_a_row
                ));
            }
        }
    }

    fn lose(&mut self, why: String) {
        self.report(format!("crazyswarm2 backend: link lost: {why}"));
        self.link.lost = Some(why);
    }

    /// Queues `cmd` for `agent` and starts it if the robot is idle.
    fn enqueue(&mut self, agent: usize, cmd: Cmd) {
        self.robots[agent].queue.push_back(cmd);
        self.pump(agent);
    }

    fn pump_all(&mut self) {
        for agent in 0..self.robots.len() {
            self.pump(agent);
        }
        self.link.pending_calls = self.robots.iter().map(Robot::pending).sum();
    }

    /// Drives `agent`'s calls without blocking: takes answers, resends, gives up, and
    /// starts the next queued command.
    fn pump(&mut self, agent: usize) {
        let (mask, policy) = (self.params.group_mask, self.params.policy);
        loop {
            let r = &mut self.robots[agent];
            if let Some((cmd, mut call)) = r.in_flight.take() {
                match r.poll(&mut call) {
                    CallStatus::Pending => {
                        r.in_flight = Some((cmd, call));
                        break;
                    }
                    CallStatus::Answered(_) => self.answered(agent, cmd),
                    CallStatus::Failed(e) => {
                        let silence = matches!(e, Ros2Error::ServiceTimeout { .. });
                        self.failed(agent, cmd, e, silence);
                    }
                }
                continue;
            }
            let Some(cmd) = r.queue.pop_front() else { break };
            // A hand-over's calls get one attempt each: its deadline is what counts.
            let handing_over = r.handover.is_some() && matches!(cmd, Cmd::Land { .. } | Cmd::Notify);
            let policy =
                if handing_over { CallPolicy { attempts: 1, attempt_timeout: handover_timeout() } } else { policy };
            match r.start(cmd, mask, policy) {
                Ok(call) => r.in_flight = Some((cmd, call)),
                Err(e) => self.failed(agent, cmd, e, false),
            }
        }
        self.link.pending_calls = self.robots.iter().map(Robot::pending).sum();
    }

    fn answered(&mut self, agent: usize, cmd: Cmd) {
        self.stats.service_calls += 1;
        self.link.answered_calls += 1;
        self.failures_in_a_row = 0;
        let now = self.clock_s();
        let r = &mut self.robots[agent];
        match (cmd, r.stage) {
            (Cmd::Takeoff { duration_s, .. }, Stage::Climbing { until_s: None }) => {
                r.stage = Stage::Climbing { until_s: Some(now + duration_s + SETTLE_S) };
            }
            (Cmd::GoTo { duration_s, purpose: GoToPurpose::Start, .. }, Stage::ToStart { until_s: None }) => {
                r.stage = Stage::ToStart { until_s: Some(now + duration_s + SETTLE_S) };
            }
            (Cmd::Land { duration_s, .. }, _) => {
                r.stage = Stage::Landing { until_s: Some(now + duration_s + SETTLE_S) };
                r.land_failed = false;
            }
            (Cmd::Emergency, _) => {
                let text = format!("crazyswarm2 backend: /{}/emergency answered", r.name);
                self.report(text);
            }
            (Cmd::Notify, Stage::Landing { .. }) if r.handover.is_some() => {
                r.handover = None; // handed over: the high-level commander flies the landing
            }
            _ => {}
        }
    }

    fn failed(&mut self, agent: usize, cmd: Cmd, e: Ros2Error, silence: bool) {
        let name = self.robots[agent].name.clone();
        let what = format!("{} of {name}", cmd.service());
        if self.robots[agent].handover.is_some() && matches!(cmd, Cmd::Land { .. } | Cmd::Notify) {
            let text = BackendError::Ros2 { what: what.clone(), source: e }.to_string();
            self.fail(format!("{text}; the hand-over to the high-level commander failed"), silence);
            self.stream_landing(agent, &format!("{what} failed"));
            return;
        }
        let consequence = match (cmd, self.robots[agent].stage) {
            (Cmd::Notify, _) => "; continuing with the next command",
            (Cmd::Takeoff { .. }, Stage::Climbing { .. }) | (Cmd::GoTo { .. }, Stage::ToStart { .. }) => {
                let r = &mut self.robots[agent];
                r.queue.clear();
                r.stage = Stage::Landing { until_s: None };
                let height_m = self.params.floor_z_m + LAND_HEIGHT_M;
                let duration_s = self.land_duration(agent);
                self.robots[agent].queue.push_back(Cmd::Land { height_m, duration_s });
                "; landing the drone"
            }
            (Cmd::Land { .. }, _) => {
                self.robots[agent].land_failed = true;
                "; the drone may still be airborne (land again to retry)"
            }
            (Cmd::Emergency, _) => "; its motors may still run",
            _ => "",
        };
        let text = BackendError::Ros2 { what, source: e }.to_string() + consequence;
        if cmd == Cmd::Emergency {
            self.robots[agent].emergency_failed = Some(text.clone());
        }
        self.fail(text, silence);
    }

    fn land_duration(&self, agent: usize) -> f64 {
        let r = &self.robots[agent];
        let drop_m = (r.last_m.z - self.params.floor_z_m - LAND_HEIGHT_M).max(0.0);
        (drop_m / CS2_LAND_SPEED_MPS).max(1.0)
    }

    fn go_to_cmd(&mut self, agent: usize, goal_m: Vector3<f64>, purpose: GoToPurpose) -> Cmd {
        let r = &mut self.robots[agent];
        let duration_s = ((goal_m - r.last_m).norm() / GO_TO_SPEED_MPS).max(1.0);
        r.last_m = goal_m;
        Cmd::GoTo { goal_m, duration_s, purpose }
    }

    /// Lands `agent` by streamed setpoints ([`Fallback::Descend`]) from where its
    /// hand-over started (or where it was told to be): its calls are dropped (a late
    /// answer is discarded; the stream stops a plan the firmware may have taken).
    fn stream_landing(&mut self, agent: usize, why: &str) {
        let now = self.clock_s();
        let floor_z_m = self.params.floor_z_m;
        let r = &mut self.robots[agent];
        let from_m = r.handover.take().map_or(r.last_m, |(_, m)| m);
        r.in_flight = None;
        r.queue.clear();
        r.streaming = true;
        r.land_failed = false;
        let f = Fallback::Descend { from_m, start_s: now, floor_z_m };
        r.stage = Stage::Landing { until_s: f.ends_s().map(|end| end + SETTLE_S) };
        r.fallback = Some(f);
        r.last_m = Vector3::new(from_m.x, from_m.y, floor_z_m);
        let text = format!(
            "crazyswarm2 backend: {}: {why}; landing it by streamed setpoints from z = {:.2} m at {} m/s",
            r.name,
            from_m.z,
            fallback::STREAMED_LAND_SPEED_MPS
        );
        self.report(text);
        self.link.pending_calls = self.robots.iter().map(Robot::pending).sum();
    }

    /// Every hand-over past its deadline falls back to a streamed landing.
    fn check_handovers(&mut self) {
        let now = self.clock_s();
        for agent in 0..self.robots.len() {
            let r = &self.robots[agent];
            let Some((by_s, _)) = r.handover else { continue };
            if now < by_s {
                continue;
            }
            let waiting = r.in_flight.as_ref().map_or("nothing", |(c, _)| c.service());
            let why =
                format!("hand-over to the high-level commander not done within {HANDOVER_S} s ({waiting} unanswered)");
            let text = format!("{waiting} of {} unanswered within the hand-over's {HANDOVER_S} s", r.name);
            self.fail(text, true);
            self.stream_landing(agent, &why);
        }
    }

    /// Streams each fallback of a drone not in `streamed` (its setpoint of this tick);
    /// a streamed landing over gets its `notify_setpoints_stop` (motors off on the floor).
    fn drive_fallbacks(&mut self, streamed: &[bool]) -> Result<(), BackendError> {
        self.check_handovers();
        let now = self.clock_s();
        for agent in 0..self.robots.len() {
            if streamed.get(agent).copied().unwrap_or(false) {
                continue;
            }
            let Some(f) = self.robots[agent].fallback else { continue };
            if f.ends_s().is_some_and(|end| now >= end) {
                let r = &mut self.robots[agent];
                r.fallback = None;
                r.streaming = false;
                // (only a descent ends)
                if r.full_state.get_subscription_count(self.node.node()) == 0 {
                    // nobody took the stream: the drone may still be up (land again to retry)
                    r.land_failed = true;
                    r.stage = Stage::Landing { until_s: None };
                    let text = format!(
                        "crazyswarm2 backend: {}: streamed landing unheard (no subscriber of its cmd_full_state)",
                        r.name
                    );
                    self.fail(text, false);
                }
                self.enqueue(agent, Cmd::Notify);
                continue;
            }
            self.publish(agent, &f.setpoint(now))?;
        }
        Ok(())
    }

    /// Publishes `sp` to `agent`'s `cmd_full_state`.
    fn publish(&mut self, agent: usize, sp: &Setpoint) -> Result<(), BackendError> {
        let r = &mut self.robots[agent];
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
        self.stats.full_states += 1;
        Ok(())
    }

    /// Counts the server as lost when a robot's `cmd_full_state` has had no subscriber
    /// for [`SERVER_LOST_AFTER_S`].
    fn watch_server(&mut self) {
        if self.link.lost.is_some() {
            return;
        }
        let absent = self
            .robots
            .iter()
            .find(|r| r.full_state.get_subscription_count(self.node.node()) == 0)
            .map(|r| format!("/{}/cmd_full_state has no subscriber", r.name));
        match absent {
            None => self.absent_since = None,
            Some(why) => {
                let (since, why) = self.absent_since.get_or_insert((Instant::now(), why)).clone();
                let for_s = since.elapsed().as_secs_f64();
                if for_s >= SERVER_LOST_AFTER_S {
                    self.lose(format!("the Crazyswarm2 server is gone: {why} for {for_s:.1} s"));
                }
            }
        }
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
        self.polled_at = Instant::now();
        self.pump_all();
        self.check_handovers();
        for r in &mut self.robots {
            r.take_status(now_s);
        }
        for agent in 0..self.robots.len() {
            match self.robots[agent].stage {
                Stage::Climbing { until_s: Some(until_s) } if now_s >= until_s => {
                    let start = self.params.starts_m[agent];
                    if (start - self.robots[agent].last_m).norm() > 0.02 {
                        let cmd = self.go_to_cmd(agent, start, GoToPurpose::Start);
                        self.robots[agent].stage = Stage::ToStart { until_s: None };
                        self.enqueue(agent, cmd);
                    } else {
                        self.robots[agent].stage = Stage::Flying;
                    }
                }
                Stage::ToStart { until_s: Some(until_s) } if now_s >= until_s => {
                    self.robots[agent].stage = Stage::Flying;
                }
                Stage::Landing { until_s: Some(until_s) } if now_s >= until_s => {
                    self.robots[agent].stage = Stage::Down;
                }
                _ => {}
            }
        }
        self.watch_server();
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
        if let Some(agent) = setpoints.iter().position(|sp| sp.is_some_and(|sp| !sp.is_finite())) {
            return Err(BackendError::NonFinite { backend: NAME, agent, what: "setpoint" });
        }
        let mut streamed = [false; brswarm_msgs::MAX_AGENTS];
        for (agent, sp) in setpoints.iter().enumerate() {
            let Some(sp) = sp else { continue };
            let r = &mut self.robots[agent];
            if r.stage != Stage::Flying {
                continue; // a setpoint never lifts a drone that is not flying
            }
            // Streaming again: a hold (streamed, or a go_to not sent yet) is over.
            r.queue.retain(|c| !c.is_hold());
            r.fallback = None;
            r.streaming = true;
            r.last_m = sp.position_m;
            self.publish(agent, sp)?;
            streamed[agent] = true;
        }
        self.drive_fallbacks(&streamed[..self.robots.len()])?;
        self.link.pending_calls = self.robots.iter().map(Robot::pending).sum();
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
        let r = &mut self.robots[agent];
        // A newer hold point supersedes a queued one.
        r.queue.retain(|c| !matches!(c, Cmd::GoTo { purpose: GoToPurpose::Hold, .. }));
        if r.streaming {
            // Streamed by the backend itself: no hand-over, nothing a lost call can drop.
            r.fallback = Some(Fallback::Hold { at_m: position_m });
            r.last_m = position_m;
            return Ok(());
        }
        let cmd = self.go_to_cmd(agent, position_m, GoToPurpose::Hold);
        self.enqueue(agent, cmd);
        Ok(())
    }

    fn land(&mut self, agent: usize) -> Result<(), BackendError> {
        self.robot(agent)?;
        let r = &mut self.robots[agent];
        match r.stage {
            Stage::Down => return Ok(()),
            Stage::Landing { .. } if !(r.land_failed && r.idle()) => return Ok(()),
            _ => {}
        }
        // Whatever was queued (not sent) is obsolete; what is in flight finishes first,
        // unless the drone streams: its hand-over has a deadline.
        r.queue.clear();
        r.land_failed = false;
        r.stage = Stage::Landing { until_s: None };
        let streamed = std::mem::take(&mut r.streaming);
        r.fallback = None;
        let by_s = self.clock_s() + HANDOVER_S;
        let height_m = self.params.floor_z_m + LAND_HEIGHT_M;
        let duration_s = self.land_duration(agent);
        let r = &mut self.robots[agent];
        if streamed {
            // `land` first (the firmware plans it and keeps the last setpoint meanwhile),
            // then `notify_setpoints_stop` hands the drone to that plan with no gap.
            r.in_flight = None;
            r.handover = Some((by_s, r.last_m));
            r.queue.push_back(Cmd::Land { height_m, duration_s });
            r.last_m.z = self.params.floor_z_m;
            self.enqueue(agent, Cmd::Notify);
        } else {
            r.last_m.z = self.params.floor_z_m;
            self.enqueue(agent, Cmd::Land { height_m, duration_s });
        }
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
        self.shut_down = false; // flying again: the drop must land it
        let r = &mut self.robots[agent];
        let duration_s = ((height_m - r.last_m.z).max(0.0) / TAKEOFF_SPEED_MPS).max(1.0);
        r.stage = Stage::Climbing { until_s: None };
        r.last_m.z = height_m;
        r.streaming = false;
        r.fallback = None;
        r.handover = None;
        self.enqueue(agent, Cmd::Takeoff { height_m, duration_s });
        Ok(())
    }

    fn emergency(&mut self) -> Result<(), BackendError> {
        for r in &mut self.robots {
            r.queue.clear();
            r.in_flight = None; // abandoned: a late answer is discarded
            r.stage = Stage::Down;
            r.land_failed = false;
            r.streaming = false;
            r.fallback = None;
            r.handover = None;
        }
        self.link.pending_calls = 0;
        let result = self.emergency.start_call(EmptyRequest::default(), self.params.policy).and_then(|mut call| {
            loop {
                match self.emergency.poll_call(&mut call) {
                    CallStatus::Pending => std::thread::sleep(Duration::from_millis(1)),
                    CallStatus::Answered(_) => return Ok(call.attempts_sent()),
                    CallStatus::Failed(e) => return Err(e),
                }
            }
        });
        match result {
            Ok(attempts) => {
                self.stats.service_calls += 1;
                self.link.answered_calls += 1;
                self.failures_in_a_row = 0;
                self.report(format!("crazyswarm2 backend: /all/emergency answered (attempt {attempts})"));
                Ok(())
            }
            Err(e) => {
                let silence = matches!(e, Ros2Error::ServiceTimeout { .. });
                let err = BackendError::Ros2 { what: "/all/emergency".into(), source: e };
                self.fail(err.to_string(), silence);
                Err(err)
            }
        }
    }

    fn emergency_one(&mut self, agent: usize) -> Result<(), BackendError> {
        self.robot(agent)?;
        let r = &mut self.robots[agent];
        r.queue.clear();
        r.in_flight = None; // abandoned: a late answer is discarded
        r.stage = Stage::Down;
        r.land_failed = false;
        r.streaming = false;
        r.fallback = None;
        r.handover = None;
        r.emergency_failed = None;
        self.enqueue(agent, Cmd::Emergency);
        Ok(())
    }

    fn emergency_failed(&self, agent: usize) -> Option<String> {
        self.robots.get(agent).and_then(|r| r.emergency_failed.clone())
    }

    fn land_failed(&self, agent: usize) -> bool {
        self.robots.get(agent).is_some_and(|r| r.land_failed && r.idle())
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

    fn link(&self) -> BackendLink {
        self.link.clone()
    }

    /// The lander's take-over: the drone counts as `Flying` at `position_m` (m) and as
    /// streaming (the dead bridge may have been), so `land` hands it over (`land`, then
    /// `notify_setpoints_stop`, or a streamed landing) from that height. Commands queued
    /// and not sent yet are dropped.
    fn robot_status(&self, agent: usize) -> Option<RobotStatus> {
        self.robots.get(agent).and_then(Robot::last_status)
    }

    fn mocap_poses(&mut self, state: &MocapState) -> Result<(), BackendError> {
        let Some(writer) = &self.poses else { return Ok(()) };
        let poses: Vec<NamedPose> = (0..state.agent_count().min(self.robots.len()))
            .filter(|&i| state.valid[i] && !state.stale[i])
            .map(|i| {
                let [x, y, z] = state.position_m[i];
                // a NaN orientation: the position only (the mocap service tracks no attitude)
                let nan = f64::NAN;
                let orientation = Quaternion { x: nan, y: nan, z: nan, w: nan };
                NamedPose { name: self.robots[i].name.clone(), pose: Pose { position: Point { x, y, z }, orientation } }
            })
            .collect();
        if poses.is_empty() {
            return Ok(());
        }
        writer.publish(NamedPoseArray { header: Header::now("world"), poses }).map_err(|e| BackendError::Ros2 {
            what: "publishing the mocap's poses".to_string(),
            source: Ros2Error::Write { topic: POSES_TOPIC.to_string(), why: e.to_string() },
        })?;
        self.stats.poses += 1;
        Ok(())
    }

    fn assume_airborne(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        self.robot(agent)?;
        if !position_m.iter().all(|x| x.is_finite()) {
            return Err(BackendError::NonFinite { backend: NAME, agent, what: "airborne position" });
        }
        self.shut_down = false;
        let r = &mut self.robots[agent];
        r.queue.clear();
        r.stage = Stage::Flying;
        r.land_failed = false;
        r.streaming = true;
        r.fallback = None;
        r.handover = None;
        r.last_m = position_m;
        self.link.pending_calls = self.robots.iter().map(Robot::pending).sum();
        Ok(())
    }

    fn take_reports(&mut self, out: &mut Vec<String>) {
        out.extend(self.reports.drain(..));
    }
}

impl Drop for Crazyswarm2Backend {
    /// The last exit path: [`Crazyswarm2Backend::shutdown`] (lands every drone still
    /// up and waits, bounded, for the answers) unless it ran; prints what failed.
    fn drop(&mut self) {
        if !self.shut_down
            && let Err(e) = self.shutdown()
        {
            eprintln!("crazyswarm2 backend: on exit: {e}");
        }
        let _ = &self.node;
    }
}

#[cfg(test)]
mod dds_tests {
    use super::*;

    #[test]
    fn the_dds_domain_is_the_configs_domain_in_force() {
        let c = RunConfig::from_toml_str("[ros2]\ndomain_id = 9\n", "t").expect("config");
        assert_eq!(Crazyswarm2Params::dds_from_config(&c).expect("dds").domain_id, 9);
        let c = RunConfig::from_toml_str("[mocap]\nros_domain_id = 4\n", "t").expect("config");
        assert_eq!(Crazyswarm2Params::dds_from_config(&c).expect("dds").domain_id, 4, "one domain for all");
    }
}
