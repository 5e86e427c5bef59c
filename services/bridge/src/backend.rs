//! What the bridge needs from the drones: the backend trait.

use nalgebra::Vector3;

use brswarm_msgs::MocapState;

use crate::{BackendError, Setpoint};

/// Where a drone is in its flight, as its backend knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DronePhase {
    /// On the floor, motors off.
    Landed,
    /// Climbing to the take-off height.
    TakingOff,
    /// Airborne: following streamed setpoints or holding a position.
    Flying,
    /// Descending to the floor.
    Landing,
}

impl DronePhase {
    /// Lower-case name, as in logs.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Landed => "landed",
            Self::TakingOff => "taking-off",
            Self::Flying => "flying",
            Self::Landing => "landing",
        }
    }

    /// True while the drone is off the floor or about to be (not `Landed`).
    pub const fn is_airborne(self) -> bool {
        !matches!(self, Self::Landed)
    }
}

/// The true state of a drone, for backends that know it (simulation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueState {
    /// Position, m, world frame.
    pub position_m: Vector3<f64>,
    /// Velocity, m/s, world frame.
    pub velocity_m_s: Vector3<f64>,
}

/// The health of a backend's link to its drones ([`Backend::link`]), for the bridge to
/// report and act on. A backend without a link (simulation) reports the default: nothing
/// pending, nothing failed, not lost.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BackendLink {
    /// High-level commands (service calls) queued or awaiting their answer, all drones
    /// together, now.
    pub pending_calls: usize,
    /// Service calls answered since the backend started.
    pub answered_calls: u64,
    /// Service calls that stayed unanswered after all their attempts
    /// (`bridge.service_attempts` × `bridge.service_timeout_s`), or failed to be sent,
    /// since the backend started.
    pub failed_calls: u64,
    /// The last failure, as text (e.g. `land of cf2: service /cf2/land: no response
    /// after 5 attempts of 500 ms each`).
    pub last_error: Option<String>,
    /// Set, for good, once the backend lost its server, naming why (Crazyswarm2: the
    /// server's `cmd_full_state` subscriptions are gone, or service calls in a row get
    /// no answer). The bridge must then land what it can and exit with an error.
    pub lost: Option<String>,
}

/// The last status a drone reported about itself ([`Backend::robot_status`];
/// Crazyswarm2: `/<name>/status`, `crazyflie_interfaces/Status`, 1 Hz by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotStatus {
    /// Battery voltage, V (under load while the motors run).
    pub battery_v: f64,
    /// The firmware's power state (0 on battery, 3 low power, 4 shutdown).
    pub pm_state: u8,
    /// The radio link's RSSI as the server reports it.
    pub rssi: u8,
    /// The firmware supervisor's bits (16: flying, 64: locked).
    pub supervisor_info: u16,
    /// Round-trip latency of unicast packets, ms.
    pub latency_ms: u16,
    /// When it was received, bridge clock s (the backend's last poll that took it).
    pub received_s: f64,
    /// Statuses received from this drone since the backend started.
    pub count: u64,
}

/// The drones behind the bridge: simulated ([`SimBackend`](crate::SimBackend)) or real
/// ([`Crazyswarm2Backend`](crate::Crazyswarm2Backend): Crazyswarm2 over ROS 2 DDS).
///
/// The bridge drives a backend from one thread: it calls [`Backend::poll`] often (at
/// least at the setpoint rate), streams full-state setpoints at `bridge.setpoint_hz` to
/// the drones it is tracking with, and uses the high-level commands for the rest.
/// Agents are indices `0..agent_count()` in the scenario's order (`cfN` names).
///
/// Contract (checked by [`conformance`](crate::conformance) for the sim backend, in
/// `services/bridge/tests/bridge/conformance.rs`; the Crazyswarm2 backend is checked against the
/// Crazyswarm2 stand-in instead, `services/bridge/tests/bridge/crazyswarm2_faults.rs`):
/// - `send_setpoints` takes one entry per drone; `None` sends nothing to that drone. A
///   drone that is not [`DronePhase::Flying`] ignores setpoints: a setpoint never makes a
///   landed drone take off.
/// - `hold(agent, p)` makes the drone hover at `p` *without further setpoints* until the
///   next setpoint or command (Crazyswarm2: the backend streams `p` itself, or `go_to`
///   for a drone under the high-level commander). Crazyflie firmware 2025.02 (`src/modules/src/supervisor.c`): a flying drone
///   without a new low-level setpoint for 500 ms levels out (roll and pitch 0: it slides
///   on with its velocity, no position hold), after 2000 ms its motors stop (free fall,
///   locked until rebooted); the high-level commander (`go_to`, `land`, ...) is not
///   subject to that watchdog. After `notify_setpoints_stop` the high-level commander is
///   in charge, its `remain_valid_millisecs` ignored, and until its next command it
///   gives the null setpoint: motors off (`crtp_commander_high_level.c`). So a streaming
///   drone is handed over `land` first, then the notify (docs/safety.md, "The hand-over
///   to the high-level commander").
/// - `land(agent)` descends to the floor at ≤ 0.5 m/s and stops the motors; the drone
///   reports `Landing`, then `Landed`, and stays down until `takeoff`. `Landed` is the
///   backend's word (a simulation's touch-down, Crazyswarm2's `land` duration): the
///   bridge confirms it with mocap where it has poses (`docs/safety.md`).
/// - `takeoff(agent, height)` lifts a landed drone to `height_m`, then it is `Flying`
///   and holds there; a flying drone is not affected.
/// - Bad arguments (unknown agent, wrong slice length, NaN) are errors, never panics.
///
/// Implementations may batch the commands of one poll period into broadcasts (the
/// `/all/` services of Crazyswarm2).
pub trait Backend {
    /// The backend's config spelling: `"sim"`, `"crazyswarm2"`.
    fn name(&self) -> &'static str;

    /// Number of drones.
    fn agent_count(&self) -> usize;

    /// Advances the backend to `now_s` (bridge clock, s): the simulation integrates up
    /// to it; a real backend exchanges messages with its drones.
    fn poll(&mut self, now_s: f64) -> Result<(), BackendError>;

    /// Streams one setpoint per drone (`setpoints.len() == agent_count()`).
    fn send_setpoints(&mut self, setpoints: &[Option<Setpoint>]) -> Result<(), BackendError>;

    /// Hovers drone `agent` at `position_m` (m) without further setpoints.
    fn hold(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError>;

    /// Lands drone `agent`: down to the floor at ≤ 0.5 m/s, motors off.
    fn land(&mut self, agent: usize) -> Result<(), BackendError>;

    /// Takes a landed drone `agent` off to `height_m` (m, world z); no effect on a drone
    /// in the air.
    fn takeoff(&mut self, agent: usize, height_m: f64) -> Result<(), BackendError>;

    /// Emergency stop of every drone: motors off at once, wherever they are (they fall).
    /// Crazyswarm2: `/all/emergency`. The last resort of a second ctrl-c.
    fn emergency(&mut self) -> Result<(), BackendError>;

    /// Emergency stop of drone `agent` alone (motors off, it falls): the escalation of a
    /// landing whose touch-down is not confirmed. Crazyswarm2: `/<name>/emergency`, ahead
    /// of (and dropping) the drone's other calls, without blocking; its failure shows in
    /// [`Backend::emergency_failed`]. Sim: the drone drops to the floor.
    fn emergency_one(&mut self, agent: usize) -> Result<(), BackendError>;

    /// Why the last [`Backend::emergency_one`] of `agent` failed (unanswered after all
    /// its attempts), if it did. Default: never (no link).
    fn emergency_failed(&self, agent: usize) -> Option<String> {
        let _ = agent;
        None
    }

    /// True while the last `land` of `agent` went unanswered after all its attempts and
    /// nothing is pending for the drone (it may still be up): a new [`Backend::land`]
    /// sends it again. Default: never (no link).
    fn land_failed(&self, agent: usize) -> bool {
        let _ = agent;
        false
    }

    /// The flight phase of drone `agent` (`Landed` for an unknown agent).
    fn phase(&self, agent: usize) -> DronePhase;

    /// The true state of drone `agent`, if the backend knows it (simulation only).
    fn true_state(&self, agent: usize) -> Option<TrueState>;

    /// The simulation step counter, if the backend is a simulation (it publishes
    /// `sim/truth` when it advances).
    fn sim_step(&self) -> Option<u64>;

    /// The link's health: pending and failed commands, the last error, and whether the
    /// server is lost ([`BackendLink::lost`]). Cheap; the bridge may read it every
    /// period. Default: a backend without a link ([`BackendLink::default`]).
    fn link(&self) -> BackendLink {
        BackendLink::default()
    }

    /// The last status drone `agent` reported about itself (battery, link), if any was
    /// received: the bridge lands a drone whose battery is below `safety.battery_land_v`
    /// and one whose status, once seen, stops for `safety.link_lost_s`
    /// (`docs/safety.md`). Default: `None` (no such report: the sim backend, whose
    /// simulated drones have no battery).
    fn robot_status(&self, agent: usize) -> Option<RobotStatus> {
        let _ = agent;
        None
    }

    /// Gives the drones a mocap frame's poses for their own estimators, when this backend
    /// does ([`Crazyswarm2Backend`](crate::Crazyswarm2Backend) with
    /// `bridge.publish_poses` and `mocap.source = "natnet"`: every tracked, fresh pose on
    /// `/poses`, as `motion_capture_tracking` publishes them). The bridge calls it with
    /// every `mocap/state`. Default: nothing (the sim's drones know where they are; a dry
    /// run's mocap is simulated and must never reach a real drone).
    fn mocap_poses(&mut self, state: &MocapState) -> Result<(), BackendError> {
        let _ = state;
        Ok(())
    }

    /// Moves the backend's new reports (one line each: a command that failed, was
    /// retried or ended, the loss of the server) into `out`, oldest first; each report
    /// is handed out once. Default: none.
    fn take_reports(&mut self, out: &mut Vec<String>) {
        let _ = out;
    }

    /// Takes drone `agent` as airborne at `position_m` (m) although this backend did not
    /// fly it up: the lander (`brswarm-bridge --land-from`) takes over drones a dead
    /// bridge left in the air, so that `land` reaches them. Default: nothing to do (the
    /// sim's drones are created where they are).
    fn assume_airborne(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        let _ = (agent, position_m);
        Ok(())
    }
}

impl<B: Backend + ?Sized> Backend for Box<B> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn agent_count(&self) -> usize {
        (**self).agent_count()
    }
    fn poll(&mut self, now_s: f64) -> Result<(), BackendError> {
        (**self).poll(now_s)
    }
    fn send_setpoints(&mut self, setpoints: &[Option<Setpoint>]) -> Result<(), BackendError> {
        (**self).send_setpoints(setpoints)
    }
    fn hold(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        (**self).hold(agent, position_m)
    }
    fn land(&mut self, agent: usize) -> Result<(), BackendError> {
        (**self).land(agent)
    }
    fn takeoff(&mut self, agent: usize, height_m: f64) -> Result<(), BackendError> {
        (**self).takeoff(agent, height_m)
    }
    fn emergency(&mut self) -> Result<(), BackendError> {
        (**self).emergency()
    }
    fn emergency_one(&mut self, agent: usize) -> Result<(), BackendError> {
        (**self).emergency_one(agent)
    }
    fn emergency_failed(&self, agent: usize) -> Option<String> {
        (**self).emergency_failed(agent)
    }
    fn land_failed(&self, agent: usize) -> bool {
        (**self).land_failed(agent)
    }
    fn phase(&self, agent: usize) -> DronePhase {
        (**self).phase(agent)
    }
    fn true_state(&self, agent: usize) -> Option<TrueState> {
        (**self).true_state(agent)
    }
    fn sim_step(&self) -> Option<u64> {
        (**self).sim_step()
    }
    fn link(&self) -> BackendLink {
        (**self).link()
    }
    fn take_reports(&mut self, out: &mut Vec<String>) {
        (**self).take_reports(out)
    }
    fn mocap_poses(&mut self, state: &MocapState) -> Result<(), BackendError> {
        (**self).mocap_poses(state)
    }
    fn robot_status(&self, agent: usize) -> Option<RobotStatus> {
        (**self).robot_status(agent)
    }
    fn assume_airborne(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        (**self).assume_airborne(agent, position_m)
    }
}
