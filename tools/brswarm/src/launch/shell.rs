//! The launcher's process side: reads the bus, the children and the signals into
//! [`Event`]s for the [`Supervisor`] and carries out its [`Action`]s.
//!
//! Nothing here decides: the rules are the supervisor's (`brswarm-supervisor`, every rule
//! a unit test). An error or a panic of this code is itself an event
//! ([`Event::LauncherError`]): the drones land first, then the run stops — the launcher
//! never kills a flying drone's bridge.

use std::panic::AssertUnwindSafe;
use std::time::{Duration, Instant};

use brswarm_msgs::{
    Command, Control, Health, MocapState, Plan, Publisher, SafetyReason, SafetyReport, SimTruth, Subscriber,
};
use brswarm_service::Shutdown;
use brswarm_supervisor::{Action, EmergencyState, Event, Exit, Phase, Signal, Supervisor};

use super::emergency::{EmergencyLine, LineReport};
use super::{ChildSpec, Children, Console, PlanLog};
use crate::top::TopState;

/// Lines of a failed process's log printed with its fault.
const LOG_TAIL_LINES: usize = 6;

/// How often the loop looks: 50 Hz, well inside the watchdog's resolution and the
/// status line's 5 Hz (the bus is read, not waited on).
const LOOK: Duration = Duration::from_millis(20);

/// The ports the launcher reads and writes.
pub struct Ports {
    /// `control`: land, emergency, stop.
    pub control: Publisher<Control>,
    /// `plan`: the committed plans (the summary, the status line).
    pub plans: Subscriber<Plan>,
    /// `health`: heartbeats.
    pub health: Subscriber<Health>,
    /// `bridge/safety`: every drone's safety state.
    pub safety: Subscriber<SafetyReport>,
    /// `sim/truth`: the simulated drones' true positions (a lander's start).
    pub truth: Subscriber<SimTruth>,
    /// `mocap/state`: the drones' measured positions (a lander's start without truth).
    pub mocap: Subscriber<MocapState>,
}

/// The launcher's side of the run.
pub struct Shell {
    pub(super) children: Children,
    pub(super) ports: Ports,
    pub(super) sup: Supervisor,
    pub(super) log: PlanLog,
    pub(super) console: Console,
    pub(super) status: TopState,
    /// Faults with their processes' log tails, in order.
    pub(super) faults: Vec<String>,
    /// Last known position of every drone (sim truth, else mocap), m.
    positions: Vec<[f64; 3]>,
    from_truth: bool,
    lander: ChildSpec,
    line: Option<EmergencyLine>,
    seq: u64,
    header: Box<dyn Fn() -> brswarm_msgs::Header>,
    t0: Instant,
    /// Incarnations whose exit was already told: (name, restarts).
    exits_seen: Vec<(String, u32)>,
    signals_seen: (u32, u32, u32),
    launcher_errors: Vec<String>,
    n: usize,
}

impl Shell {
    /// The shell of a run whose children are started (each told to the supervisor).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        children: Children,
        ports: Ports,
        sup: Supervisor,
        console: Console,
        status: TopState,
        starts: Vec<[f64; 3]>,
        lander: ChildSpec,
        line: Option<EmergencyLine>,
        header: Box<dyn Fn() -> brswarm_msgs::Header>,
    ) -> Self {
        let n = starts.len();
        let mut me = Self {
            children,
            ports,
            sup,
            log: PlanLog::default(),
            console,
            status,
            faults: Vec::new(),
            positions: starts,
            from_truth: false,
            lander,
            line,
            seq: 0,
            header,
            t0: Instant::now(),
            exits_seen: Vec::new(),
            signals_seen: (0, 0, 0),
            launcher_errors: Vec::new(),
            n,
        };
        let started: Vec<(String, u32)> = me.children.iter().map(|c| (c.spec.name.clone(), c.pid())).collect();
        for (name, pid) in started {
            me.feed(Event::Started { name, pid, at_s: 0.0 });
        }
        me
    }

    fn now_s(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    /// Supervises the run to its end: flight, landing, stop. Never fails: an error or a
    /// panic here lands the drones first (and is a fault of the run).
    pub fn supervise(&mut self, shutdown: &Shutdown) {
        let mut panics = 0;
        loop {
            let step = std::panic::catch_unwind(AssertUnwindSafe(|| self.step(shutdown)));
            match step {
                Ok(true) => return,
                Ok(false) => {}
                Err(panic) => {
                    panics += 1;
                    let what = panic
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| panic.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "a panic".into());
                    self.launcher_error(format!("panicked: {what}"));
                    if panics > 100 {
                        // the loop itself cannot run: the last resort, without the core
                        self.last_resort();
                        return;
                    }
                }
            }
        }
    }

    /// One look: wait, read, decide, act. True once the supervision is over.
    fn step(&mut self, shutdown: &Shutdown) -> bool {
        std::thread::sleep(LOOK);
        let mut events = Vec::new();
        if let Err(e) = self.read_bus(&mut events) {
            self.launcher_error(format!("reading the bus: {e:#}"));
        }
        self.read_signals(shutdown, &mut events);
        self.read_children(&mut events);
        self.read_line(&mut events);
        events.push(Event::Tick { at_s: self.now_s() });
        for e in events {
            if self.feed(e) {
                return true;
            }
        }
        match self.sup.phase() {
            Phase::Flight => {
                if let Some(line) = self.status.status_line() {
                    self.console.status(&line);
                }
            }
            Phase::Landing { since_s } | Phase::Stopping { since_s, .. } => {
                let down = self
                    .log
                    .safety
                    .map_or(0, |s| (0..s.agent_count()).filter(|&i| s.state(i).is_ok_and(|x| x.is_final())).count());
                let what = if matches!(self.sup.phase(), Phase::Landing { .. }) { "landing" } else { "stopping" };
                self.console.status(&format!("{what}: {down}/{} down, {:.1} s", self.n, self.now_s() - since_s));
            }
            Phase::Done => return true,
        }
        false
    }

    /// An error of the launcher's own code: once per distinct message.
    fn launcher_error(&mut self, what: String) {
        if self.launcher_errors.contains(&what) {
            return;
        }
        self.launcher_errors.push(what.clone());
        let at_s = self.now_s();
        self.feed(Event::LauncherError { what, at_s });
    }

    fn read_bus(&mut self, events: &mut Vec<Event>) -> anyhow::Result<()> {
        let (log, status) = (&mut self.log, &mut self.status);
        self.ports.plans.drain_with(|p: &Plan| {
            log.push(p);
            status.on_plan(p);
        })?;
        let mut last = None;
        self.ports.safety.drain_with(|r: &SafetyReport| {
            log.push_safety(r);
            status.on_safety(r);
            last = Some(*r);
        })?;
        let at_s = self.t0.elapsed().as_secs_f64();
        if let Some(r) = last {
            events.push(Event::Safety { report: Box::new(r), started: self.log.started(), at_s });
        }
        self.ports.health.drain_with(|h: &Health| events.push(Event::Heartbeat { pid: h.pid, at_s }))?;
        let (pos, from_truth, log) = (&mut self.positions, &mut self.from_truth, &mut self.log);
        self.ports.truth.drain_with(|t: &SimTruth| {
            *from_truth = true;
            log.push_truth(t);
            for (i, p) in pos.iter_mut().enumerate().take(t.agent_count()) {
                *p = t.position_m[i];
            }
        })?;
        self.ports.mocap.drain_with(|m: &MocapState| {
            if !*from_truth {
                for (i, p) in pos.iter_mut().enumerate().take(m.agent_count()) {
                    if m.valid[i] {
                        *p = m.position_m[i];
                    }
                }
            }
        })?;
        Ok(())
    }

    fn read_signals(&mut self, shutdown: &Shutdown, events: &mut Vec<Event>) {
        let at_s = self.now_s();
        let (ints, terms, hups) = (shutdown.interrupts(), shutdown.terminations(), shutdown.hangups());
        let (seen_i, seen_t, seen_h) = self.signals_seen;
        for _ in seen_h..hups {
            events.push(Event::Signal { signal: Signal::Hangup, at_s });
        }
        for _ in (seen_t + (hups - seen_h))..terms {
            events.push(Event::Signal { signal: Signal::Terminate, at_s });
        }
        for _ in seen_i..ints {
            events.push(Event::Signal { signal: Signal::Interrupt, at_s });
        }
        self.signals_seen = (ints, terms, hups);
    }

    fn read_children(&mut self, events: &mut Vec<Event>) {
        self.children.poll();
        let at_s = self.now_s();
        for c in self.children.iter() {
            if let Some(status) = c.exit_status() {
                let key = (c.spec.name.clone(), c.restarts);
                if !self.exits_seen.contains(&key) {
                    self.exits_seen.push(key);
                    events.push(Event::Exited { name: c.spec.name.clone(), exit: exit_of(status), at_s });
                }
            }
        }
    }

    fn read_line(&mut self, events: &mut Vec<Event>) {
        let Some(line) = &self.line else { return };
        while let Some(r) = line.try_report() {
            match r {
                LineReport::Ready => {}
                LineReport::NotReady(why) => self.console.err(&format!(
                    "warning: the launcher's own emergency line is not connected yet ({why}); it retries when needed"
                )),
                LineReport::Fired(result) => events.push(Event::EmergencyResult { result, at_s: self.now_s() }),
            }
        }
    }

    /// Hands `event` to the supervisor and carries out its actions. True on `Finish`.
    fn feed(&mut self, event: Event) -> bool {
        let actions = self.sup.handle(event);
        let mut finished = false;
        for a in actions {
            finished |= self.act(a);
        }
        finished
    }

    fn publish(&mut self, cmd: Command, reason: SafetyReason) {
        self.seq += 1;
        let msg = Control::new((self.header)(), self.seq, cmd).because(reason);
        if let Err(e) = self.ports.control.publish(&msg) {
            // a launcher that cannot reach the bridge: say so (the lander and the
            // children's own rules still land the drones)
            self.console.err(&format!("fault: could not publish {cmd:?} on control: {e}"));
            self.faults.push(format!("launcher could not publish {cmd:?} on control: {e}"));
        }
    }

    fn act(&mut self, action: Action) -> bool {
        match action {
            Action::Kill(name) => {
                if let Some(c) = self.children.get(&name) {
                    c.signal(libc::SIGKILL);
                }
            }
            Action::Restart(name) => {
                self.children.poll();
                match self.children.respawn(&name) {
                    Ok(()) => {
                        self.console.err(&format!("{name}: restarted"));
                        let pid = self.children.get(&name).map_or(0, |c| c.pid());
                        let at_s = self.now_s();
                        return self.feed(Event::Started { name, pid, at_s });
                    }
                    Err(e) => self.fault_line(&name, &format!("could not be restarted: {e:#}")),
                }
            }
            Action::StartLander => {
                let positions: Vec<String> =
                    self.positions.iter().map(|p| format!("{},{},{}", p[0], p[1], p[2])).collect();
                // `=`: a negative first coordinate is not an option
                let spec = self.lander.clone().arg(format!("--land-from={}", positions.join(";")));
                match self.children.replace(spec) {
                    Ok(()) => {
                        let pid = self.children.get("bridge-lander").map_or(0, |c| c.pid());
                        let at_s = self.now_s();
                        return self.feed(Event::Started { name: "bridge-lander".into(), pid, at_s });
                    }
                    Err(e) => self.fault_line("bridge-lander", &format!("could not be started: {e:#}")),
                }
            }
            Action::Land(reason) => self.publish(Command::Land, reason),
            Action::Emergency => {
                self.publish(Command::Emergency, SafetyReason::Emergency);
                if let Some(line) = &self.line {
                    line.fire();
                }
            }
            Action::Stop => {
                let reason = self.sup.end().map_or(SafetyReason::RunEnd, |e| e.land_reason());
                self.publish(Command::Stop, reason);
                self.children.mark_stopping();
            }
            Action::Terminate(names) => {
                for n in names {
                    if let Some(c) = self.children.get(&n) {
                        c.signal(libc::SIGTERM);
                    }
                }
            }
            Action::KillRemaining(names) => {
                for n in names {
                    if let Some(c) = self.children.get(&n) {
                        c.signal(libc::SIGKILL);
                    }
                }
            }
            Action::Fault { process, what } => self.fault_line(&process, &what),
            Action::Say(text) => self.console.err(&text),
            Action::Finish => return true,
        }
        false
    }

    /// A fault line, with the last lines of the process's log.
    fn fault_line(&mut self, name: &str, what: &str) {
        let mut text = format!("{name} {what}");
        if let Some(c) = self.children.get(name) {
            let tail = c.log_tail(LOG_TAIL_LINES);
            if !tail.is_empty() {
                text.push_str(&format!(
                    "; last lines of {}:\n    {}",
                    c.spec.log.as_ref().map_or_else(String::new, |p| p.display().to_string()),
                    tail.join("\n    ")
                ));
            }
        }
        self.console.err(&format!("fault: {text}"));
        self.faults.push(text);
    }

    /// The supervision loop itself keeps failing: land, wait for every drone down (or the
    /// landing wait), stop — on plain reads, without the core.
    fn last_resort(&mut self) {
        self.console.err("the launcher's supervision keeps failing: landing every drone, then stopping");
        self.publish(Command::Land, SafetyReason::ProcessFault);
        let until = Instant::now() + Duration::from_secs_f64(self.sup.params().land_wait_s);
        while Instant::now() < until {
            let mut down = false;
            let _ = self.ports.safety.drain_with(|r: &SafetyReport| down = r.all_down());
            if down {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        self.publish(Command::Stop, SafetyReason::ProcessFault);
        self.children.wait_all(Duration::from_secs(10));
    }

    /// True when an emergency stop was sent.
    pub fn emergency_sent(&self) -> bool {
        *self.sup.emergency() != EmergencyState::NotSent
    }
}

fn exit_of(status: std::process::ExitStatus) -> Exit {
    use std::os::unix::process::ExitStatusExt as _;
    match (status.code(), status.signal()) {
        (Some(c), _) => Exit::Code(c),
        (None, Some(s)) => Exit::Signal(s),
        _ => Exit::Code(-1),
    }
}
