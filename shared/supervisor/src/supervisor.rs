//! The supervisor: the launcher's decisions, with no process in it.

use brswarm_config::RestartPolicy;
use brswarm_msgs::SafetyReason;

use crate::{Action, Event, Exit, Role, Signal, SupervisorParams, restart_backoff_s};

/// Why the flight phase ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightEnd {
    /// The coordinator finished the scenario (exit 0).
    Finished,
    /// A signal: SIGINT (ctrl-c), SIGTERM or SIGHUP.
    Signal(Signal),
    /// A vital process died or hung, or the launcher itself failed.
    Fault,
    /// Every drone came down on its own (the bridge's safety state machine).
    AllDown,
}

impl FlightEnd {
    /// The reason the drones are told to land for.
    pub const fn land_reason(self) -> SafetyReason {
        match self {
            Self::Finished => SafetyReason::RunEnd,
            Self::Signal(_) => SafetyReason::Operator,
            Self::Fault | Self::AllDown => SafetyReason::ProcessFault,
        }
    }
}

/// Where the run is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// Flying the scenario.
    Flight,
    /// `land` sent at `since_s`; waiting for every drone down.
    Landing {
        /// When `land` was sent, s.
        since_s: f64,
    },
    /// `stop` sent at `since_s`; waiting for every process to end.
    Stopping {
        /// When `stop` was sent, s.
        since_s: f64,
        /// SIGTERM sent to the processes still running.
        terminated: bool,
        /// SIGKILL sent to the processes still running.
        killed: bool,
    },
    /// Every process ended.
    Done,
}

/// One supervised process.
#[derive(Debug, Clone)]
struct Proc {
    name: String,
    role: Role,
    pid: u32,
    running: bool,
    /// An exit from now on is expected (stop sent, or killed as hung).
    expected_exit: bool,
    beats: u32,
    last_beat_s: f64,
    started_s: f64,
    /// Times this process was restarted.
    restarts: u32,
    /// A restart is due at this time.
    restart_at_s: Option<f64>,
}

/// The emergency stop's progress.
#[derive(Debug, Clone, PartialEq)]
pub enum EmergencyState {
    /// Not sent.
    NotSent,
    /// Sent at this time, no answer yet.
    Sent(f64),
    /// Answered after this many attempts.
    Answered(u32),
    /// Failed: why.
    Failed(String),
}

/// The launcher's supervision as a decision core (`docs/safety.md`, "The launcher"):
/// [`Event`]s in, [`Action`]s out, no process, no bus, no clock of its own. The launcher
/// feeds it what it reads (heartbeats, child exits, signals, `bridge/safety`, time) and
/// does what it answers. Every rule is a unit test (`tests.rs`, one per row of the fault
/// table).
///
/// # Example
/// ```
/// use brswarm_msgs::SafetyReason;
/// use brswarm_supervisor::{Action, Event, Exit, Supervisor, SupervisorParams};
/// let mut s = Supervisor::new(SupervisorParams::from_launch(&Default::default()));
/// s.handle(Event::Started { name: "mocap".into(), pid: 11, at_s: 0.0 });
/// let out = s.handle(Event::Exited { name: "mocap".into(), exit: Exit::Signal(9), at_s: 3.0 });
/// assert!(out.contains(&Action::Land(SafetyReason::ProcessFault)));
/// assert!(s.faults().iter().any(|f| f == "mocap died (killed by signal 9)"));
/// ```
#[derive(Debug, Clone)]
pub struct Supervisor {
    params: SupervisorParams,
    phase: Phase,
    procs: Vec<Proc>,
    restarts_total: usize,
    faults: Vec<String>,
    end: Option<FlightEnd>,
    /// The last safety report said every drone is down; `None`: no report yet.
    all_down: Option<bool>,
    interrupts: u32,
    terminations: u32,
    emergency: EmergencyState,
    /// Why the emergency was sent (for the failure line).
    emergency_why: Option<String>,
    lander_started: bool,
    landing_overdue: bool,
}

impl Supervisor {
    /// A supervisor in the flight phase, with no process yet.
    pub fn new(params: SupervisorParams) -> Self {
        Self {
            params,
            phase: Phase::Flight,
            procs: Vec::new(),
            restarts_total: 0,
            faults: Vec::new(),
            end: None,
            all_down: None,
            interrupts: 0,
            terminations: 0,
            emergency: EmergencyState::NotSent,
            emergency_why: None,
            lander_started: false,
            landing_overdue: false,
        }
    }

    /// Its rules in numbers.
    pub fn params(&self) -> &SupervisorParams {
        &self.params
    }

    /// Where the run is.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Why the flight ended, once it did.
    pub fn end(&self) -> Option<FlightEnd> {
        self.end
    }

    /// Every fault so far, as `<process> <what>`, in order.
    pub fn faults(&self) -> &[String] {
        &self.faults
    }

    /// The emergency stop's progress.
    pub fn emergency(&self) -> &EmergencyState {
        &self.emergency
    }

    /// Why the emergency stop was sent, if it was.
    pub fn emergency_why(&self) -> Option<&str> {
        self.emergency_why.as_deref()
    }

    /// Planner restarts so far.
    pub fn restarts(&self) -> usize {
        self.restarts_total
    }

    /// True when the last safety report said every drone is down.
    pub fn all_down(&self) -> bool {
        self.all_down == Some(true)
    }

    /// True once a bridge reported a drone state (it got to flying).
    pub fn flew(&self) -> bool {
        self.all_down.is_some()
    }

    /// The names of the processes still running.
    pub fn running(&self) -> Vec<String> {
        self.procs.iter().filter(|p| p.running).map(|p| p.name.clone()).collect()
    }

    /// True while `name` runs.
    pub fn is_running(&self, name: &str) -> bool {
        self.procs.iter().any(|p| p.name == name && p.running)
    }

    fn proc_mut(&mut self, name: &str) -> Option<&mut Proc> {
        self.procs.iter_mut().find(|p| p.name == name)
    }

    fn fault(&mut self, out: &mut Vec<Action>, process: &str, what: String) {
        self.faults.push(format!("{process} {what}"));
        out.push(Action::Fault { process: process.to_string(), what });
    }

    /// Handles one event; returns what to do, in order.
    pub fn handle(&mut self, event: Event) -> Vec<Action> {
        let mut out = Vec::new();
        let now = event.at_s();
        match event {
            Event::Started { name, pid, at_s } => self.on_started(name, pid, at_s),
            Event::Heartbeat { pid, at_s } => {
                if let Some(p) = self.procs.iter_mut().find(|p| p.pid == pid && p.running) {
                    p.beats += 1;
                    p.last_beat_s = at_s;
                }
            }
            Event::Exited { name, exit, .. } => self.on_exit(&mut out, &name, exit, now),
            Event::Signal { signal, .. } => self.on_signal(&mut out, signal, now),
            Event::Safety { report, started, .. } => {
                let down = report.all_down();
                self.all_down = Some(down);
                if down && started && self.phase == Phase::Flight {
                    self.end_flight(&mut out, FlightEnd::AllDown, now);
                } else if down && matches!(self.phase, Phase::Landing { .. }) {
                    self.stop(&mut out, now);
                }
            }
            Event::EmergencyResult { result, .. } => match result {
                Ok(attempts) => {
                    self.emergency = EmergencyState::Answered(attempts);
                    out.push(Action::Say(format!(
                        "emergency stop answered by the drones' server (attempt {attempts})"
                    )));
                }
                Err(why) => {
                    self.emergency = EmergencyState::Failed(why.clone());
                    self.fault(&mut out, "emergency", format!("stop FAILED: {why}"));
                }
            },
            Event::LauncherError { what, .. } => {
                self.fault(&mut out, "launcher", format!("failed: {what}"));
                if self.phase == Phase::Flight {
                    self.end_flight(&mut out, FlightEnd::Fault, now);
                }
            }
            Event::Tick { .. } => {}
        }
        self.on_time(&mut out, now);
        out
    }

    fn on_started(&mut self, name: String, pid: u32, at_s: f64) {
        let role = Role::of(&name);
        if let Some(p) = self.procs.iter_mut().find(|p| p.name == name) {
            p.pid = pid;
            p.running = true;
            p.expected_exit = matches!(self.phase, Phase::Stopping { .. });
            p.beats = 0;
            p.started_s = at_s;
            p.restart_at_s = None;
            return;
        }
        self.procs.push(Proc {
            name,
            role,
            pid,
            running: true,
            expected_exit: false,
            beats: 0,
            last_beat_s: at_s,
            started_s: at_s,
            restarts: 0,
            restart_at_s: None,
        });
    }

    fn on_exit(&mut self, out: &mut Vec<Action>, name: &str, exit: Exit, now: f64) {
        let Some(p) = self.proc_mut(name) else { return };
        if !p.running {
            return;
        }
        p.running = false;
        let (role, expected) = (p.role, p.expected_exit);
        if expected {
            // asked to stop, or killed as hung (its fault is already told)
            return;
        }
        if role == Role::Coordinator && exit.success() {
            if self.phase == Phase::Flight {
                self.end_flight(out, FlightEnd::Finished, now);
            }
            return;
        }
        let landing = !matches!(self.phase, Phase::Flight);
        if landing && role.flies() && exit.success() {
            // a bridge or lander that leaves cleanly while landing finished its landing
            return;
        }
        if landing {
            if !matches!(role, Role::Planner(_) | Role::Coordinator) {
                self.fault(out, name, format!("died while landing ({})", exit.describe()));
            }
        } else {
            self.fault(out, name, format!("died ({})", exit.describe()));
        }
        self.lost(out, name, role, now);
    }

    /// A process is gone (died, or killed as hung): what follows for its role.
    fn lost(&mut self, out: &mut Vec<Action>, name: &str, role: Role, now: f64) {
        match role {
            Role::Planner(_) if self.phase == Phase::Flight => self.schedule_restart(out, name, now),
            Role::Planner(_) | Role::Coordinator | Role::Other => {
                if role == Role::Coordinator && self.phase == Phase::Flight {
                    self.end_flight(out, FlightEnd::Fault, now);
                }
            }
            Role::Bridge | Role::Lander => {
                self.cover_bridge(out, name);
                if self.phase == Phase::Flight {
                    self.end_flight(out, FlightEnd::Fault, now);
                }
            }
            Role::Mocap | Role::Recorder => {
                if self.phase == Phase::Flight {
                    self.end_flight(out, FlightEnd::Fault, now);
                }
            }
        }
    }

    /// The bridge (or the lander) is gone: the standby lander takes over by itself when it
    /// runs; else a lander is started from the last known positions (once), unless no
    /// bridge ever reported a drone (nothing ever flew).
    fn cover_bridge(&mut self, out: &mut Vec<Action>, name: &str) {
        let other = if name == "bridge" { "bridge-lander" } else { "bridge" };
        if self.is_running(other) {
            if name == "bridge" {
                out.push(Action::Say("bridge lost: the standby lander takes the drones over".into()));
            }
            return;
        }
        if self.lander_started {
            return;
        }
        self.lander_started = true;
        if !self.flew() {
            out.push(Action::Say("bridge lost before it flew anything: no lander needed".into()));
        } else if self.all_down() {
            out.push(Action::Say(format!("{name} lost with every drone down: no lander needed")));
        } else {
            out.push(Action::Say(
                "bridge lost and no lander standing by: starting a lander for the drones at their last known positions"
                    .into(),
            ));
            out.push(Action::StartLander);
        }
    }

    fn schedule_restart(&mut self, out: &mut Vec<Action>, name: &str, now: f64) {
        let params = self.params.clone();
        if params.restart == RestartPolicy::Planners && self.restarts_total < params.restart_limit {
            let Some(p) = self.proc_mut(name) else { return };
            let backoff =
                restart_backoff_s(params.restart_backoff_s, p.restarts, now - p.started_s, params.restart_reset_s);
            p.restart_at_s = Some(now + backoff);
            self.restarts_total += 1;
            out.push(Action::Say(format!(
                "{name}: restarting in {backoff:.1} s (restart {} of {})",
                self.restarts_total, params.restart_limit
            )));
        } else if params.restart == RestartPolicy::Planners {
            out.push(Action::Say(format!(
                "{name}: not restarted (launch.restart_limit = {} reached); its drone holds, then lands",
                params.restart_limit
            )));
        } else {
            out.push(Action::Say(format!(
                "{name}: not restarted (launch.restart = {:?}); its drone holds, then lands",
                params.restart.as_str()
            )));
        }
    }

    fn on_signal(&mut self, out: &mut Vec<Action>, signal: Signal, now: f64) {
        match signal {
            Signal::Interrupt => self.interrupts += 1,
            Signal::Terminate | Signal::Hangup => self.terminations += 1,
        }
        if signal == Signal::Interrupt && self.interrupts >= 2 {
            if self.emergency == EmergencyState::NotSent {
                out.push(Action::Say("second ctrl-c: emergency stop, motors off".into()));
                self.send_emergency(out, "second ctrl-c", now);
            }
            return;
        }
        if self.phase == Phase::Flight {
            let text = match signal {
                Signal::Interrupt => {
                    "ctrl-c: landing every drone, finalizing the recording (ctrl-c again: emergency stop, motors off)"
                        .to_string()
                }
                Signal::Hangup => {
                    "SIGHUP (the terminal closed): landing every drone, then finishing the recording and the summary"
                        .to_string()
                }
                Signal::Terminate => {
                    "SIGTERM: landing every drone, then finishing the recording and the summary".to_string()
                }
            };
            out.push(Action::Say(text));
            self.end_flight(out, FlightEnd::Signal(signal), now);
        } else if signal != Signal::Interrupt && self.terminations == 1 {
            out.push(Action::Say(format!("{}: already landing; finishing as planned", signal.name())));
        }
    }

    fn send_emergency(&mut self, out: &mut Vec<Action>, why: &str, now: f64) {
        self.emergency = EmergencyState::Sent(now);
        self.emergency_why = Some(why.to_string());
        out.push(Action::Emergency);
    }

    fn end_flight(&mut self, out: &mut Vec<Action>, end: FlightEnd, now: f64) {
        if self.phase != Phase::Flight {
            return;
        }
        self.end = Some(end);
        for p in &mut self.procs {
            p.restart_at_s = None;
        }
        out.push(Action::Land(end.land_reason()));
        self.phase = Phase::Landing { since_s: now };
    }

    fn stop(&mut self, out: &mut Vec<Action>, now: f64) {
        if matches!(self.phase, Phase::Stopping { .. } | Phase::Done) {
            return;
        }
        for p in &mut self.procs {
            p.expected_exit = true;
            p.restart_at_s = None;
        }
        out.push(Action::Stop);
        self.phase = Phase::Stopping { since_s: now, terminated: false, killed: false };
    }

    /// Timeouts: the watchdog, due restarts, the landing wait, the stop.
    fn on_time(&mut self, out: &mut Vec<Action>, now: f64) {
        // the watchdog: watched from the second heartbeat
        if !matches!(self.phase, Phase::Stopping { .. } | Phase::Done) {
            let watchdog = self.params.watchdog_s;
            let hung: Vec<(String, Role, f64)> = self
                .procs
                .iter()
                .filter(|p| p.running && !p.expected_exit && p.beats >= 2 && now - p.last_beat_s > watchdog)
                .map(|p| (p.name.clone(), p.role, now - p.last_beat_s))
                .collect();
            for (name, role, silent) in hung {
                if let Some(p) = self.proc_mut(&name) {
                    p.expected_exit = true;
                    p.running = false;
                }
                out.push(Action::Kill(name.clone()));
                self.fault(
                    out,
                    &name,
                    format!("hung: no heartbeat for {silent:.1} s (watchdog {watchdog:.1} s); killed"),
                );
                self.lost(out, &name, role, now);
            }
        }
        // due restarts
        let due: Vec<String> = self
            .procs
            .iter()
            .filter(|p| !p.running && p.restart_at_s.is_some_and(|t| t <= now))
            .map(|p| p.name.clone())
            .collect();
        for name in due {
            if let Some(p) = self.proc_mut(&name) {
                p.restart_at_s = None;
                p.restarts += 1;
                p.expected_exit = false;
            }
            out.push(Action::Restart(name));
        }
        match self.phase {
            Phase::Flight | Phase::Done => {}
            Phase::Landing { since_s } => {
                if self.all_down() {
                    self.stop(out, now);
                } else if !self.procs.iter().any(|p| p.role.flies() && p.running) {
                    // nothing is left that could land a drone
                    self.stop(out, now);
                } else if now - since_s > self.params.land_wait_s && !self.landing_overdue {
                    self.landing_overdue = true;
                    let what = format!(
                        "did not report every drone down within {:.0} s of `land`: emergency stop",
                        self.params.land_wait_s
                    );
                    self.fault(out, "bridge", what);
                    if self.emergency == EmergencyState::NotSent {
                        self.send_emergency(out, "landing overdue", now);
                    }
                    self.stop(out, now);
                }
            }
            Phase::Stopping { since_s, terminated, killed } => {
                let running = self.running();
                if running.is_empty() {
                    self.phase = Phase::Done;
                    out.push(Action::Finish);
                } else if !terminated && now - since_s > self.params.stop_wait_s {
                    self.phase = Phase::Stopping { since_s, terminated: true, killed };
                    out.push(Action::Terminate(running));
                } else if terminated && !killed && now - since_s > self.params.stop_wait_s + self.params.kill_wait_s {
                    self.phase = Phase::Stopping { since_s, terminated, killed: true };
                    out.push(Action::KillRemaining(running));
                }
            }
        }
    }
}
