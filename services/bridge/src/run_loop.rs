//! The bridge process's run loop, in its phases (docs/architecture.md, "The bridge"):
//! every pass [`RunLoop::take_inputs`] (mocap, plans, control; a stop starts the
//! landing), [`RunLoop::watch_link`] (the backend's link: a lost server lands every
//! drone), [`RunLoop::stream`] (safety report, `sim/truth`, setpoints on their period),
//! [`RunLoop::report`] (the heartbeat) and [`RunLoop::finish`] (landed: done; a second
//! signal: emergency stop; the landing limit passed: an error), then
//! [`RunLoop::sleep`] until the next deadline or message.

use std::time::Duration;

use brswarm_msgs::{
    BridgeSetpoints, Bus, Control, MocapState, Plan, SafetyReason, SafetyReport, SimTruth, monotonic_ns, topic,
};
use brswarm_msgs::{Publisher, Subscriber};
use brswarm_service::{EXIT_LINGER, HEARTBEAT_PERIOD, ServiceContext, Ticker};
use iceoryx2::prelude::{CallbackProgression, WaitSet, WaitSetGuard, ipc};

use crate::{Backend, Bridge, BridgeError, BridgeState, LAND_TIMEOUT_S, fill_truth, truth_every_steps};

/// The bridge's ports on the bus.
pub(crate) struct BridgePorts {
    pub plans: Subscriber<Plan>,
    pub mocap: Subscriber<MocapState>,
    pub controls: Subscriber<Control>,
    pub safety: Publisher<SafetyReport>,
    pub truth: Publisher<SimTruth>,
    pub setpoints: Publisher<BridgeSetpoints>,
}

impl BridgePorts {
    /// Opens the ports on `bus`.
    pub fn open(bus: &Bus) -> Result<Self, BridgeError> {
        Ok(Self {
            plans: bus.subscriber(topic::PLAN)?,
            mocap: bus.subscriber(topic::MOCAP_STATE)?,
            controls: bus.subscriber(topic::CONTROL)?,
            safety: bus.publisher(topic::BRIDGE_SAFETY)?,
            truth: bus.publisher(topic::SIM_TRUTH)?,
            setpoints: bus.publisher(topic::BRIDGE_SETPOINTS)?,
        })
    }

    /// Attaches what wakes the loop (plans, control, mocap) to `waitset`; the loop sleeps
    /// on it while the guards live.
    pub fn attach<'w>(
        &'w self,
        waitset: &'w WaitSet<ipc::Service>,
    ) -> Result<[WaitSetGuard<'w, 'w, ipc::Service>; 3], BridgeError> {
        Ok([self.plans.attach(waitset)?, self.controls.attach(waitset)?, self.mocap.attach(waitset)?])
    }
}

/// The bridge and its timers and counters across passes.
pub(crate) struct RunLoop<B: Backend> {
    pub bridge: Bridge<B>,
    epoch_ns: u64,
    period_ns: u64,
    truth_every: u64,
    step_ns: f64,
    next_truth_step: u64,
    next_setpoint_ns: u64,
    truth: SimTruth,
    setpoints: BridgeSetpoints,
    commands: Vec<Control>,
    reports: Vec<String>,
    /// When the landing of every drone began (ns), once it has.
    pub landing_since_ns: Option<u64>,
    safety_ticker: Ticker,
    status_ticker: Ticker,
    publish_errors: u64,
    deadline_misses: u64,
    events: Vec<String>,
    /// Put before the bridge's status in the heartbeat (the lander: `took over: `).
    pub status_prefix: &'static str,
    /// Names itself in the log lines (`bridge`, `bridge-lander`).
    pub log_name: &'static str,
}

impl<B: Backend> RunLoop<B> {
    /// The loop of `bridge` (started at `epoch_ns`), streaming at `setpoint_hz` with a
    /// simulation at `sim_rate_hz`; landing every drone at once for `land_now` if given.
    pub fn new(
        mut bridge: Bridge<B>,
        setpoint_hz: f64,
        sim_rate_hz: f64,
        epoch_ns: u64,
        land_now: Option<SafetyReason>,
    ) -> Self {
        let landing_since_ns = land_now.map(|reason| {
            bridge.land_all(reason, 0.0);
            epoch_ns
        });
        Self {
            bridge,
            epoch_ns,
            period_ns: ((1e9 / setpoint_hz).round() as u64).max(1),
            truth_every: truth_every_steps(sim_rate_hz),
            step_ns: 1e9 / sim_rate_hz,
            next_truth_step: 0,
            next_setpoint_ns: epoch_ns,
            truth: SimTruth::ZERO,
            setpoints: BridgeSetpoints::ZERO,
            commands: Vec::new(),
            reports: Vec::new(),
            landing_since_ns,
            safety_ticker: Ticker::heartbeat(),
            status_ticker: Ticker::heartbeat(),
            publish_errors: 0,
            deadline_misses: 0,
            events: Vec::new(),
            status_prefix: "",
            log_name: "bridge",
        }
    }

    /// Runs passes until the drones are down (or a second SIGINT, or the landing limit).
    pub fn run(
        mut self,
        ctx: &mut ServiceContext,
        ports: &BridgePorts,
        waitset: &WaitSet<ipc::Service>,
    ) -> Result<(), BridgeError> {
        loop {
            let now = monotonic_ns();
            self.take_inputs(ctx, ports, now)?;
            self.watch_link(ctx, now)?;
            self.stream(ctx, ports, now)?;
            let done = self.landing_since_ns.is_some() && self.bridge.state() == BridgeState::Landed;
            self.report(ctx, ports, done)?;
            if let Some(end) = self.finish(ctx, ports, now, done) {
                return end;
            }
            self.sleep(waitset, now)?;
        }
    }

    /// Phase 1: the latest mocap, new plans and control commands; a stop (`control` Stop
    /// or a signal) lands every drone, reason `operator` (signal) or `run-end`.
    pub fn take_inputs(&mut self, ctx: &mut ServiceContext, ports: &BridgePorts, now: u64) -> Result<(), BridgeError> {
        let bridge = &mut self.bridge;
        ports.mocap.drain_with(|m: &MocapState| bridge.on_mocap(m, now))?;
        ports.plans.drain_with(|plan: &Plan| {
            bridge.on_plan(plan, now);
        })?;
        self.commands.clear();
        ports.controls.drain_into(&mut self.commands)?;
        for c in &self.commands {
            if let Err(e) = self.bridge.on_control(c, now) {
                // The modes changed already (a refused emergency still stops streaming).
                self.publish_errors += 1;
                eprintln!("bridge: command {:?}: {e}", c.command());
            }
        }
        if self.landing_since_ns.is_none() && ctx.should_stop()? {
            let reason = if ctx.shutdown.is_requested() { SafetyReason::Operator } else { SafetyReason::RunEnd };
            self.bridge.land_all(reason, self.bridge.time_s(now));
            self.landing_since_ns = Some(now);
        }
        Ok(())
    }

    /// Phase 2: the backend's own work and its link. Reports go to the log; a lost
    /// server lands every drone (the sim side of a dry run really lands; real drones land
    /// if the link comes back, else their firmware's setpoint watchdog takes over) and
    /// ends the run.
    pub fn watch_link(&mut self, ctx: &mut ServiceContext, now: u64) -> Result<(), BridgeError> {
        self.bridge.poll(now)?;
        self.reports.clear();
        self.bridge.backend_mut().take_reports(&mut self.reports);
        for r in &self.reports {
            eprintln!("{}: {r}", self.log_name);
        }
        self.events.clear();
        self.bridge.take_events(&mut self.events);
        for e in &self.events {
            eprintln!("{}: {e}", self.log_name);
        }
        if let Some(why) = self.bridge.watch_link(now) {
            eprintln!("{}: link lost: {why}; landing every drone", self.log_name);
            ctx.report_error(&format!("link lost: {why}"))?;
        }
        Ok(())
    }

    /// Phase 3: the safety report (on a change, else every heartbeat period),
    /// `sim/truth` every `truth_every` simulation steps, and the setpoints when due (a
    /// whole period late counts a deadline miss and re-anchors the period).
    pub fn stream(&mut self, ctx: &mut ServiceContext, ports: &BridgePorts, now: u64) -> Result<(), BridgeError> {
        if self.safety_ticker.due_or(self.bridge.safety().changed != 0) {
            self.publish_safety(ctx, ports);
        }
        if let Some(step) = self.bridge.backend().sim_step()
            && step >= self.next_truth_step
        {
            self.truth.header = ctx.bus.header(self.bridge.cycle());
            fill_truth(self.bridge.backend(), &mut self.truth);
            if ports.truth.publish(&self.truth).is_err() {
                self.publish_errors += 1;
            }
            self.next_truth_step = (step / self.truth_every + 1) * self.truth_every;
        }
        if now >= self.next_setpoint_ns {
            self.setpoints.header = ctx.bus.header(self.bridge.cycle());
            self.bridge.tick(now, &mut self.setpoints)?;
            if ports.setpoints.publish(&self.setpoints).is_err() {
                self.publish_errors += 1;
            }
            self.next_setpoint_ns += self.period_ns;
            if now >= self.next_setpoint_ns {
                self.deadline_misses += 1;
                self.next_setpoint_ns = now + self.period_ns;
            }
        }
        Ok(())
    }

    /// Phase 4: the heartbeat (every period, and at once when `done`: the drones are
    /// down), after the touchdown truth when `done`.
    pub fn report(&mut self, ctx: &mut ServiceContext, ports: &BridgePorts, done: bool) -> Result<(), BridgeError> {
        if done {
            // The touchdown state, even if it fell between two truth periods.
            self.truth.header = ctx.bus.header(self.bridge.cycle());
            if fill_truth(self.bridge.backend(), &mut self.truth) && ports.truth.publish(&self.truth).is_err() {
                self.publish_errors += 1;
            }
        }
        if self.status_ticker.due_or(done) {
            let status = format!("{}{}", self.status_prefix, self.bridge.status_message());
            let health = ctx.health_mut();
            health.header.cycle = self.bridge.cycle();
            health.errors = self.bridge.errors() + self.publish_errors;
            health.deadline_misses = self.deadline_misses;
            health.set_message(&status);
            ctx.beat_now()?;
        }
        Ok(())
    }

    /// Phase 5, while landing: `Some(Ok)` once every drone is down (`done`, after
    /// [`EXIT_LINGER`]); on a second SIGINT (never SIGTERM/SIGHUP) the backend's emergency stop (motors off) and
    /// [`BridgeError::Interrupted`]; past [`LAND_TIMEOUT_S`] [`BridgeError::LandTimeout`].
    /// `None`: go on.
    pub fn finish(
        &mut self,
        ctx: &mut ServiceContext,
        ports: &BridgePorts,
        now: u64,
        done: bool,
    ) -> Option<Result<(), BridgeError>> {
        let since = self.landing_since_ns?;
        if done {
            // the last transitions (touch-downs) even if they came after this pass's report
            if self.bridge.safety().changed != 0 {
                self.publish_safety(ctx, ports);
            }
            std::thread::sleep(EXIT_LINGER);
            return Some(Ok(()));
        }
        let still_flying = self.bridge.airborne_count();
        if ctx.shutdown.emergency_requested() {
            // Second ctrl-c: motors off.
            let emergency = self.bridge.emergency(self.bridge.time_s(now));
            self.publish_safety(ctx, ports);
            std::thread::sleep(EXIT_LINGER);
            let emergency = match emergency {
                Err(BridgeError::Backend(e)) => Some(e),
                _ => None,
            };
            return Some(Err(BridgeError::Interrupted { still_flying, emergency }));
        }
        if now.saturating_sub(since) as f64 * 1e-9 > LAND_TIMEOUT_S {
            return Some(Err(BridgeError::LandTimeout { timeout_s: LAND_TIMEOUT_S, still_flying }));
        }
        None
    }

    /// Sleeps in `waitset` until the next setpoint, truth step or heartbeat is due, or a
    /// plan, mocap frame or command arrives.
    pub fn sleep(&self, waitset: &WaitSet<ipc::Service>, now: u64) -> Result<(), BridgeError> {
        let mut wake_ns = self.next_setpoint_ns.min(now + HEARTBEAT_PERIOD.as_nanos() as u64);
        if self.bridge.backend().sim_step().is_some() {
            wake_ns = wake_ns.min(self.epoch_ns + (self.next_truth_step as f64 * self.step_ns) as u64);
        }
        let timeout = Duration::from_nanos(wake_ns.saturating_sub(monotonic_ns()));
        if !timeout.is_zero() {
            waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout)?;
        }
        Ok(())
    }

    /// Publishes the safety report (a failed publication counts as an error).
    fn publish_safety(&mut self, ctx: &mut ServiceContext, ports: &BridgePorts) {
        let mut report = self.bridge.take_safety();
        report.header = ctx.bus.header(self.bridge.cycle());
        if ports.safety.publish(&report).is_err() {
            self.publish_errors += 1;
        }
    }
}

#[cfg(test)]
mod tests;
