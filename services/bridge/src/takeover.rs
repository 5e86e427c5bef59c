//! The standby lander's decision: when to take the drones over from the bridge. No IPC.

use brswarm_msgs::{MAX_AGENTS, SafetyReport, SafetyState};
use nalgebra::Vector3;

use crate::{LAND_TIMEOUT_S, Touchdown};

/// The bridge is lost when its `bridge/setpoints` stream has been silent this long, s
/// (0.15 s: 7.5 periods at the default 50 Hz; the lander acts within this plus its own
/// 10 ms poll, inside the firmware's 500 ms level-out of a drone without setpoints).
pub const TAKEOVER_SILENCE_S: f64 = 0.15;
/// After SIGTERM/SIGHUP or `control` Stop the lander waits at most this long for the
/// bridge to land everything and exit, s ([`LAND_TIMEOUT_S`] + 5 s).
pub const FINISH_WAIT_S: f64 = LAND_TIMEOUT_S + 5.0;

/// Why the lander is asked to finish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FinishCause {
    /// SIGTERM or SIGHUP (the launcher died or is told to stop).
    Signal,
    /// `control` Stop (the run's normal end).
    Stop,
}

/// How the standby ends without taking over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StandbyEnd {
    /// The bridge reported every drone down and exited: nothing to do (exit 0).
    BridgeLanded,
    /// The bridge exited before it streamed anything: nothing flew (exit 0).
    NothingFlew,
    /// Asked to finish, the bridge had not landed everything and exited within
    /// [`FINISH_WAIT_S`] while it kept streaming (exit non-zero).
    GaveUp,
}

/// What the lander does now.
#[derive(Debug, Clone, PartialEq)]
pub enum StandbyAction {
    /// Keep standing by.
    StandBy,
    /// Take over: SIGKILL the bridge (`fence_pid`, from its heartbeat, when it is still
    /// there), then land exactly `land` (the agents not down), once.
    TakeOver {
        /// The bridge's pid to SIGKILL (`None`: unknown or already gone).
        fence_pid: Option<u32>,
        /// The agents to land, ascending.
        land: Vec<usize>,
        /// How long the setpoints had been silent, s.
        silent_s: f64,
    },
    /// Exit, for this reason.
    Exit(StandbyEnd),
}

/// The take-over decision: events in (a `bridge/setpoints` seen, the bridge's safety
/// report, its heartbeat's pid, its exit, poses, a finish request), an action out.
///
/// Rules (`docs/safety.md`, "The standby lander"):
/// - armed by the bridge's first `bridge/setpoints`; before it, the bridge never streamed,
///   and its exit means nothing flew;
/// - **take over** when the setpoints have been silent for [`TAKEOVER_SILENCE_S`] and the
///   bridge's last safety report has a drone not down (not `landed` / `emergency`; no
///   report at all counts as every drone up). A killed and a hung (SIGSTOP) bridge alike:
///   the stream tells, not a heartbeat;
/// - it lands the drones not down, except a drone reported `flying` whose pose shows it
///   on the floor and still ([`Touchdown`]: a drone that never took off). A drone
///   `landing` is landed again;
/// - the bridge exited after reporting every drone down → [`StandbyEnd::BridgeLanded`];
/// - asked to finish ([`FinishCause`]) it keeps standing by (the take-over rule still
///   applies) until then, at most [`FINISH_WAIT_S`] → [`StandbyEnd::GaveUp`].
///
/// # Example
/// ```
/// use brswarm_bridge::{StandbyAction, Takeover};
/// use brswarm_msgs::SafetyReport;
/// let mut t = Takeover::new(2, 0.0);
/// t.on_bridge_health(4242);
/// t.on_safety(&SafetyReport { n_agents: 2, ..SafetyReport::ZERO }); // both flying
/// t.on_setpoints(10.00);
/// assert_eq!(t.decide(10.10), StandbyAction::StandBy);
/// match t.decide(10.16) {
///     StandbyAction::TakeOver { fence_pid, land, .. } => assert_eq!((fence_pid, land), (Some(4242), vec![0, 1])),
///     other => panic!("{other:?}"),
/// }
/// ```
#[derive(Debug, Clone)]
pub struct Takeover {
    n_agents: usize,
    floor_z_m: f64,
    last_setpoints_s: Option<f64>,
    report: Option<SafetyReport>,
    bridge_pid: Option<u32>,
    bridge_exited: bool,
    finish: Option<(FinishCause, f64)>,
    poses: Vec<Touchdown>,
    done: bool,
}

impl Takeover {
    /// The decision for `n_agents` drones (≤ [`MAX_AGENTS`]) over a floor at `floor_z_m` (m).
    pub fn new(n_agents: usize, floor_z_m: f64) -> Self {
        let n_agents = n_agents.min(MAX_AGENTS);
        Self {
            n_agents,
            floor_z_m,
            last_setpoints_s: None,
            report: None,
            bridge_pid: None,
            bridge_exited: false,
            finish: None,
            poses: vec![Touchdown::default(); n_agents],
            done: false,
        }
    }

    /// The bridge published `bridge/setpoints`, seen at `t_s` (s).
    pub fn on_setpoints(&mut self, t_s: f64) {
        if self.last_setpoints_s.is_none_or(|t| t_s > t) {
            self.last_setpoints_s = Some(t_s);
        }
    }

    /// The bridge's `bridge/safety` report.
    pub fn on_safety(&mut self, report: &SafetyReport) {
        self.report = Some(*report);
    }

    /// The bridge's heartbeat names its pid.
    pub fn on_bridge_health(&mut self, pid: u32) {
        if pid != 0 {
            self.bridge_pid = Some(pid);
        }
    }

    /// The bridge's process is gone (its pid no longer runs).
    pub fn on_bridge_exited(&mut self) {
        self.bridge_exited = true;
    }

    /// `agent`'s pose `position_m` (m) seen at `t_s` (s) (mocap, else sim truth).
    pub fn on_pose(&mut self, agent: usize, position_m: Vector3<f64>, t_s: f64) {
        if let Some(td) = self.poses.get_mut(agent) {
            td.on_pose(position_m, self.floor_z_m, t_s);
        }
    }

    /// Asked to finish for `cause` at `t_s` (s); the first request counts.
    pub fn on_finish(&mut self, cause: FinishCause, t_s: f64) {
        self.finish.get_or_insert((cause, t_s));
    }

    /// The bridge's pid, once a heartbeat named it.
    pub fn bridge_pid(&self) -> Option<u32> {
        self.bridge_pid
    }

    /// The bridge's last safety report.
    pub fn report(&self) -> Option<&SafetyReport> {
        self.report.as_ref()
    }

    /// Why the lander was asked to finish, if it was.
    pub fn finish(&self) -> Option<FinishCause> {
        self.finish.map(|(c, _)| c)
    }

    /// True once the bridge's last report has every drone down.
    pub fn all_down(&self) -> bool {
        self.report.is_some_and(|r| r.agent_count() >= self.n_agents && r.all_down())
    }

    fn down(&self, agent: usize) -> bool {
        let Some(r) = &self.report else { return false };
        match r.state(agent) {
            Ok(s) if s.is_final() => true,
            // reported flying, yet on the floor and still: it never took off
            Ok(SafetyState::Flying) => self.poses[agent].confirmed_s().is_some(),
            _ => false,
        }
    }

    /// What to do at `t_s` (s). A take-over is decided once; after it, always
    /// [`StandbyAction::StandBy`] (the landing is the lander's bridge's from then on).
    pub fn decide(&mut self, t_s: f64) -> StandbyAction {
        if self.done {
            return StandbyAction::StandBy;
        }
        if self.all_down() && self.bridge_exited {
            self.done = true;
            return StandbyAction::Exit(StandbyEnd::BridgeLanded);
        }
        let Some(last) = self.last_setpoints_s else {
            if self.bridge_exited {
                self.done = true;
                return StandbyAction::Exit(StandbyEnd::NothingFlew);
            }
            return self.finish_wait(t_s);
        };
        let silent_s = t_s - last;
        if silent_s >= TAKEOVER_SILENCE_S - 1e-9 && !self.all_down() {
            self.done = true;
            let land = (0..self.n_agents).filter(|a| !self.down(*a)).collect();
            let fence_pid = if self.bridge_exited { None } else { self.bridge_pid };
            return StandbyAction::TakeOver { fence_pid, land, silent_s };
        }
        self.finish_wait(t_s)
    }

    fn finish_wait(&mut self, t_s: f64) -> StandbyAction {
        match self.finish {
            Some((_, since)) if t_s - since > FINISH_WAIT_S => {
                self.done = true;
                StandbyAction::Exit(StandbyEnd::GaveUp)
            }
            _ => StandbyAction::StandBy,
        }
    }
}

#[cfg(test)]
mod tests;
