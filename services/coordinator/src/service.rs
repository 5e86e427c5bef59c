//! The coordinator process: start-up gate, cycle clock, IBR rounds over the planners, plans.

use std::time::{Duration, Instant};

use brswarm_config::CoordinatorConfig;
use brswarm_game::{Game, Profile, dynamics};
use brswarm_msgs::{
    AgentStatus, Bus, Health, IbrRound, IbrStrategy, MocapState, NodeLiveness, Plan, ProcessKind, Publisher,
    StopReason, Subscriber, monotonic_ns, topic,
};
use brswarm_planner::strategy_wire::strategy_actions;
use brswarm_service::ServiceContext;
use iceoryx2::prelude::{CallbackProgression, WaitSet, ipc};
use nalgebra::Vector3;

use crate::initial_profile::{hold, initial_profile};
use crate::messages::{PlanReport, plan_message, round_message};
use crate::run_end::run_end;
use crate::{
    AgentBook, CoordinatorArgs, CoordinatorError, CycleBudget, CycleClock, FailReason, IbrCycle, ReplyOutcome,
    RoundTiming, RunEnd, Snapshot, StartupGate, StartupNeeds, cycle_budget::ms_to_ns,
};

/// How long start-up may take before the coordinator gives up (s).
pub const STARTUP_TIMEOUT: Duration = Duration::from_secs(30);

/// Longest sleep in the WaitSet before the coordinator checks signals and heartbeats.
const MAX_SLEEP: Duration = Duration::from_millis(50);

/// What the coordinator waits for at start-up, and for how long.
///
/// # Example
/// ```
/// let o = brswarm_coordinator::CoordinatorOptions::default();
/// assert_eq!(o.needs, None); // the whole stack: every planner, bridge, mocap, recorder
/// assert_eq!(o.startup_timeout, std::time::Duration::from_secs(30));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CoordinatorOptions {
    /// Who must be up before the first cycle; `None` (default): the full stack of the
    /// config's agents ([`StartupNeeds::full_stack`]). Tests without a bridge or recorder
    /// relax it.
    pub needs: Option<StartupNeeds>,
    /// Start-up timeout. Default [`STARTUP_TIMEOUT`] (30 s).
    pub startup_timeout: Duration,
}

impl Default for CoordinatorOptions {
    fn default() -> Self {
        Self { needs: None, startup_timeout: STARTUP_TIMEOUT }
    }
}

/// One cycle as it went (for reports and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleStats {
    /// Cycle index.
    pub cycle: u64,
    /// IBR iterations played.
    pub iterations: u32,
    /// Rounds published.
    pub rounds: u32,
    /// Why IBR stopped.
    pub stop: StopReason,
    /// Cycle start to plan publication (µs).
    pub elapsed_us: u32,
    /// Rounds missed, summed over agents.
    pub late_rounds: u32,
    /// Smallest distance between two agents of the snapshot (m; infinite below 2 agents).
    pub min_separation_m: f64,
}

/// What a coordinator run did.
#[derive(Debug, Clone, PartialEq)]
pub struct CoordinatorReport {
    /// Why the run ended.
    pub end: RunEnd,
    /// Every planned cycle, in order (the final `finished` plan is not a cycle).
    pub cycles: Vec<CycleStats>,
    /// Cycles that began a period or more late.
    pub overruns: u64,
    /// Planners that failed, with why, in the order they failed (a planner that failed,
    /// rejoined and failed again is listed twice).
    pub failed: Vec<(usize, FailReason)>,
    /// Planners that rejoined after a failure: (agent, first cycle it was asked again),
    /// in order.
    pub rejoined: Vec<(usize, u64)>,
}

/// The ports of the coordinator.
struct Ports {
    mocap: Subscriber<MocapState>,
    strategies: Subscriber<IbrStrategy>,
    health: Subscriber<Health>,
    rounds: Publisher<IbrRound>,
    plans: Publisher<Plan>,
}

/// The coordinator: owns the cycle clock and plays IBR over the planners.
///
/// Planners fail when silent for `coordinator.dead_after` cycles, when their process
/// dies or when their node leaves the bus ([`FailReason`]); a failed agent holds at its
/// position and is not asked. It **rejoins** when a new planner process for it shows up,
/// whoever started it (`brswarm launch` with `launch.restart = "planners"`, or a person):
/// a `health` heartbeat of kind Planner for that agent from another pid than the one that
/// failed (or from the same pid with its heartbeat counter started again), with a live
/// node `planner-<i>` of that pid. The check runs at the start of every cycle, so the
/// agent is asked again from that cycle on, starting from its held plan; the plan shows
/// it `ok` (or `late`) again, the heartbeat message says `cycle K: planner [i] rejoined`
/// once and then counts `N failed, M rejoined`, and [`CoordinatorReport::rejoined`]
/// lists it. The process that failed is never taken back (a planner that went silent
/// and keeps beating stays failed).
pub struct Coordinator {
    ctx: ServiceContext,
    game: Game,
    options: CoordinatorOptions,
}

/// Mutable state across cycles.
struct RunState {
    book: AgentBook,
    timing: RoundTiming,
    clock: CycleClock,
    snapshot: Snapshot,
    stop: bool,
    failed: Vec<(usize, FailReason)>,
    rejoined: Vec<(usize, u64)>,
    strategies: Vec<IbrStrategy>,
}

impl Coordinator {
    /// Starts the process: signal handler, config, bus (node `coordinator`), first heartbeat.
    pub fn start(args: &CoordinatorArgs, options: CoordinatorOptions) -> Result<Self, CoordinatorError> {
        let ctx = ServiceContext::start(ProcessKind::Coordinator, "coordinator", None, &args.service)?;
        Self::new(ctx, options)
    }

    /// A coordinator from its service context (tests build it themselves).
    pub fn new(ctx: ServiceContext, options: CoordinatorOptions) -> Result<Self, CoordinatorError> {
        let game = ctx.config.game()?;
        Ok(Self { ctx, game, options })
    }

    /// Runs start-up and cycles until the run ends, then publishes the final plan
    /// (`finished`) and returns. A stop (`control` or signal) also ends the run normally.
    pub fn run(mut self) -> Result<CoordinatorReport, CoordinatorError> {
        let bus = &self.ctx.bus;
        let ports = Ports {
            mocap: bus.subscriber(topic::MOCAP_STATE)?,
            strategies: bus.subscriber(topic::IBR_STRATEGY)?,
            health: bus.subscriber(topic::HEALTH)?,
            rounds: bus.addressed_publisher(topic::IBR_ROUND, self.game.scenario.len())?,
            plans: bus.publisher(topic::PLAN)?,
        };
        let n = self.game.scenario.len();
        let dead_after = u32::try_from(self.ctx.config.coordinator.dead_after).unwrap_or(u32::MAX);
        let period_ns = ms_to_ns(1000.0 / self.ctx.config.coordinator.cycle_hz);
        let mut state = RunState {
            book: AgentBook::new(n, dead_after),
            timing: RoundTiming::default(),
            clock: CycleClock::new(period_ns),
            snapshot: Snapshot::new(n),
            stop: false,
            failed: Vec::new(),
            rejoined: Vec::new(),
            strategies: Vec::with_capacity(64),
        };
        self.ctx.health_mut().set_message("start-up: waiting for the stack");
        self.ctx.beat_now()?;
        if !self.startup(&ports, &mut state)? {
            publish_final(&mut self.ctx, &self.game, &ports, &mut state, 0)?;
            return Ok(CoordinatorReport {
                end: RunEnd::Stopped,
                cycles: Vec::new(),
                overruns: 0,
                failed: Vec::new(),
                rejoined: Vec::new(),
            });
        }
        let waitset = self.ctx.bus.waitset()?;
        let _strategy_guard = ports.strategies.attach(&waitset)?;
        self.cycles(&ports, &waitset, &mut state)
    }

    /// Waits for the stack; false if stopped meanwhile.
    fn startup(&mut self, ports: &Ports, state: &mut RunState) -> Result<bool, CoordinatorError> {
        let n = self.game.scenario.len();
        let needs = self.options.needs.unwrap_or_else(|| StartupNeeds::full_stack(n));
        let mut gate = StartupGate::new(needs);
        let waitset = self.ctx.bus.waitset()?;
        let _health_guard = ports.health.attach(&waitset)?;
        let began = Instant::now();
        let mut beats = Vec::with_capacity(64);
        loop {
            beats.clear();
            ports.health.drain_into(&mut beats)?;
            for h in &beats {
                gate.on_health(h);
                note_heartbeat(&mut state.book, h);
            }
            if let Some(m) = ports.mocap.latest()? {
                state.snapshot.update(&m);
                gate.on_mocap(&m);
            }
            gate.set_subscribers(ports.rounds.subscriber_count(), ports.plans.subscriber_count());
            if gate.ready() {
                return Ok(true);
            }
            if stop_requested(&mut self.ctx, state)? {
                return Ok(false);
            }
            let waited = began.elapsed();
            if waited >= self.options.startup_timeout {
                return Err(CoordinatorError::StartupTimeout {
                    waited_s: waited.as_secs_f64(),
                    missing: gate.missing(),
                });
            }
            self.ctx.heartbeat()?;
            let timeout = (self.options.startup_timeout - waited).min(MAX_SLEEP);
            waitset
                .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout)
                .map_err(CoordinatorError::Wait)?;
        }
    }

    /// Sleeps in `waitset` until `until_ns` (or an event, or [`MAX_SLEEP`]).
    fn sleep_until(waitset: &WaitSet<ipc::Service>, until_ns: u64) -> Result<(), CoordinatorError> {
        let left = Duration::from_nanos(until_ns.saturating_sub(monotonic_ns()));
        if left.is_zero() {
            return Ok(());
        }
        waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, left.min(MAX_SLEEP))
            .map_err(CoordinatorError::Wait)?;
        Ok(())
    }

    /// Checks the planners' nodes: a dead one or one gone from the bus fails its agent.
    /// Returns the agents that failed now.
    fn check_nodes(bus: &Bus, state: &mut RunState) -> Result<Vec<usize>, CoordinatorError> {
        let nodes = bus.nodes()?;
        let mut newly = Vec::new();
        let mut dead_seen = false;
        for i in 0..state.book.len() {
            if state.book.record(i).failed.is_some() {
                continue;
            }
            let name = format!("planner-{i}");
            let mine: Vec<_> = nodes.iter().filter(|n| n.name == name).collect();
            let reason = if mine.is_empty() {
                Some(FailReason::NodeGone)
            } else if mine.iter().all(|n| n.liveness == NodeLiveness::Dead) {
                Some(FailReason::NodeDied)
            } else {
                None
            };
            dead_seen |= mine.iter().any(|n| n.liveness == NodeLiveness::Dead);
            if let Some(reason) = reason
                && state.book.fail(i, reason)
            {
                state.failed.push((i, reason));
                newly.push(i);
            }
        }
        if dead_seen {
            bus.cleanup_dead_nodes()?;
        }
        Ok(newly)
    }

    /// At the start of cycle `k`: failed agents whose new planner process beat on
    /// `health` ([`AgentBook::replacement`]) and whose node `planner-<i>` of that pid is
    /// alive rejoin (asked again from this cycle on, from their held plan). Returns them.
    fn rejoin_planners(bus: &Bus, state: &mut RunState, k: u64) -> Result<Vec<usize>, CoordinatorError> {
        let waiting: Vec<(usize, u32)> =
            (0..state.book.len()).filter_map(|i| state.book.replacement(i).map(|pid| (i, pid))).collect();
        if waiting.is_empty() {
            return Ok(Vec::new());
        }
        let nodes = bus.nodes()?;
        let mut back = Vec::new();
        for (i, pid) in waiting {
            let name = format!("planner-{i}");
            let alive = nodes
                .iter()
                .any(|n| n.name == name && n.liveness == NodeLiveness::Alive && n.pid.is_none_or(|p| p == pid));
            if alive && state.book.rejoin(i) {
                state.rejoined.push((i, k));
                back.push(i);
            }
        }
        Ok(back)
    }

    fn cycles(
        &mut self,
        ports: &Ports,
        waitset: &WaitSet<ipc::Service>,
        state: &mut RunState,
    ) -> Result<CoordinatorReport, CoordinatorError> {
        let game = &self.game;
        let cfg: CoordinatorConfig = self.ctx.config.coordinator.clone();
        let n = game.scenario.len();
        let h = game.params.horizon;
        let dt = game.params.dt_s;
        let goals: Vec<Vector3<f64>> = game.scenario.agents.iter().map(|a| a.goal).collect();
        let seed = self.ctx.config.seed();
        let flight_time_s = game.params.steps as f64 * dt;
        let stale_ns = ms_to_ns(self.ctx.config.mocap.stale_after_ms);
        let mut stats: Vec<CycleStats> = Vec::new();
        let mut previous: Option<(Profile, u64)> = None;
        let mut t0 = None;
        let mut misses = 0u64;
        let mut k = 0u64;
        loop {
            let start = state.clock.begin(monotonic_ns());
            let t0 = *t0.get_or_insert(start);
            if let Some(m) = ports.mocap.latest()? {
                state.snapshot.update(&m);
            }
            state.snapshot.expire(monotonic_ns(), stale_ns);
            ports.health.drain_with(|h| note_heartbeat(&mut state.book, h))?;
            let back = Self::rejoin_planners(&self.ctx.bus, state, k)?;
            if !back.is_empty() {
                let text = format!("cycle {k}: planner {back:?} rejoined");
                self.ctx.health_mut().set_message(&text);
                self.ctx.beat_now()?;
            }
            let active = state.book.active();
            let elapsed_s = start.saturating_sub(t0) as f64 * 1e-9;
            let end = if stop_requested(&mut self.ctx, state)? {
                Some(RunEnd::Stopped)
            } else {
                let (p, tol) = (&state.snapshot.positions, game.params.goal_tolerance_m);
                run_end(p, &goals, &active, tol, elapsed_s, flight_time_s)
            };
            if let Some(end) = end {
                publish_final(&mut self.ctx, game, ports, state, k)?;
                let overruns = state.clock.overruns();
                return Ok(CoordinatorReport {
                    end,
                    cycles: stats,
                    overruns,
                    failed: state.failed.clone(),
                    rejoined: state.rejoined.clone(),
                });
            }

            state.book.begin_cycle();
            let prev = previous.as_ref().map(|(p, s)| (p, start.saturating_sub(*s) as f64 * 1e-9));
            let positions = state.snapshot.positions.clone();
            let initial = initial_profile(prev, &positions, &goals, &active, h, dt, game.params.speed_max_mps);
            let budget = CycleBudget::from_config(start, &cfg);
            let mut cycle = IbrCycle::new(game, k, seed, budget, positions, initial, active);
            loop {
                let now = monotonic_ns();
                if let Some(req) = cycle.next_round(now, |mask| state.timing.predict_ns(mask)) {
                    let msg = round_message(self.ctx.bus.header(k), &req, &state.snapshot, cycle.profile());
                    // wake only the planners asked (the others keep sleeping)
                    ports.rounds.publish_to(&msg, req.mask)?;
                    state.book.asked(req.mask);
                }
                if cycle.is_done() || state.stop {
                    break;
                }
                let Some(deadline) = cycle.open_deadline_ns() else { continue };
                Self::sleep_until(waitset, deadline)?;
                stop_requested(&mut self.ctx, state)?;
                state.strategies.clear();
                ports.strategies.drain_into(&mut state.strategies)?;
                for s in &state.strategies {
                    state.book.heard(s.agent as usize);
                    let outcome = cycle.on_reply(
                        s.agent as usize,
                        s.header.cycle,
                        s.iteration,
                        &strategy_actions(s),
                        s.compute_us,
                        s.header.mono_ns,
                    );
                    if outcome == ReplyOutcome::Invalid {
                        self.ctx.health_mut().errors += 1;
                    }
                }
                if ports.strategies.take_dead_publisher_events() > 0 {
                    for i in Self::check_nodes(&self.ctx.bus, state)? {
                        cycle.fail_agent(i);
                    }
                }
                cycle.expire(monotonic_ns());
            }
            let mut outcome = cycle.finish(monotonic_ns());
            for &(mask, ns) in &outcome.round_durations {
                state.timing.record(mask, ns);
            }
            for (i, &late) in outcome.late_rounds.iter().enumerate() {
                state.book.add_late(i, late);
            }
            for i in state.book.end_cycle() {
                state.failed.push((i, FailReason::Silent { cycles: state.book.record(i).silent_cycles }));
            }
            for i in 0..n {
                if state.book.record(i).failed.is_some() {
                    hold(&mut outcome.profile, i, state.snapshot.positions[i], dt);
                }
            }
            let status: Vec<AgentStatus> = (0..n).map(|i| state.book.status(i, outcome.late_rounds[i])).collect();
            let late: u32 = outcome.late_rounds.iter().sum();
            let elapsed_us = u32::try_from(monotonic_ns().saturating_sub(start) / 1000).unwrap_or(u32::MAX);
            let report = PlanReport {
                stop: outcome.stop,
                iterations: outcome.iterations,
                rounds: outcome.rounds,
                max_move_m: outcome.max_move_m,
                status,
                compute_us: outcome.compute_us.clone(),
                late_rounds: outcome.late_rounds.clone(),
                cycle_start_mono_ns: start,
                cycle_elapsed_us: elapsed_us,
                budget_us: u32::try_from(budget.budget_ns() / 1000).unwrap_or(u32::MAX),
                finished: false,
            };
            ports.plans.publish(&plan_message(self.ctx.bus.header(k), &state.snapshot, &outcome.profile, &report))?;
            stats.push(CycleStats {
                cycle: k,
                iterations: outcome.iterations,
                rounds: outcome.rounds,
                stop: outcome.stop,
                elapsed_us,
                late_rounds: late,
                min_separation_m: min_separation(&state.snapshot.positions),
            });
            misses += u64::from(late);
            let overruns = state.clock.overruns();
            let health = self.ctx.health_mut();
            health.header.cycle = k;
            health.deadline_misses = misses + overruns;
            let failed = state.book.failed_count();
            let rejoined = match state.book.rejoins() {
                0 => String::new(),
                r => format!(", {r} rejoined"),
            };
            health.set_message(&format!(
                "cycle {k}: {} it, {}, {late} late, {failed} failed{rejoined}",
                outcome.iterations, outcome.stop
            ));
            previous = Some((outcome.profile, start));
            self.ctx.heartbeat()?;

            // Between cycles: look after the planners' nodes, then sleep until the next cycle.
            Self::check_nodes(&self.ctx.bus, state)?;
            let next = state.clock.next_start_ns().unwrap_or(0);
            while !state.stop && monotonic_ns() < next {
                Self::sleep_until(waitset, next)?;
                stop_requested(&mut self.ctx, state)?;
                ports.strategies.drain_with(|s| state.book.heard(s.agent as usize))?;
                ports.health.drain_with(|h| note_heartbeat(&mut state.book, h))?;
                self.ctx.heartbeat()?;
            }
            k += 1;
        }
    }
}

/// Feeds a planner's heartbeat (kind Planner, with an agent) to `book`; others are ignored.
fn note_heartbeat(book: &mut AgentBook, h: &Health) {
    if h.kind() == Ok(ProcessKind::Planner) && h.agent != Health::NO_AGENT {
        book.on_heartbeat(h.agent as usize, h.pid, h.heartbeat);
    }
}

/// True once `control` said stop or a signal arrived. `control` is read through the
/// service context (one subscriber per process: the service allows MAX_AGENTS + 4); the
/// coordinator wakes at least every [`MAX_SLEEP`] to look.
fn stop_requested(ctx: &mut ServiceContext, state: &mut RunState) -> Result<bool, CoordinatorError> {
    if ctx.should_stop()? {
        state.stop = true;
    }
    Ok(state.stop)
}

/// Publishes the last plan of the run: every agent holds at its latest position,
/// `finished` set, stop reason `Aborted` (no IBR is played for it).
fn publish_final(
    ctx: &mut ServiceContext,
    game: &Game,
    ports: &Ports,
    state: &mut RunState,
    k: u64,
) -> Result<(), CoordinatorError> {
    if let Some(m) = ports.mocap.latest()? {
        state.snapshot.update(&m);
    }
    let n = game.scenario.len();
    let h = game.params.horizon;
    let dt = game.params.dt_s;
    let positions = &state.snapshot.positions;
    let actions = vec![vec![Vector3::zeros(); h]; n];
    let trajectories = positions.iter().zip(&actions).map(|(p, a)| dynamics::rollout(*p, a, dt)).collect();
    let profile = Profile { actions, trajectories };
    let report = PlanReport {
        stop: StopReason::Aborted,
        iterations: 0,
        rounds: 0,
        max_move_m: 0.0,
        status: (0..n).map(|i| state.book.status(i, 0)).collect(),
        compute_us: vec![0; n],
        late_rounds: vec![0; n],
        cycle_start_mono_ns: monotonic_ns(),
        cycle_elapsed_us: 0,
        budget_us: 0,
        finished: true,
    };
    ports.plans.publish(&plan_message(ctx.bus.header(k), &state.snapshot, &profile, &report))?;
    ctx.health_mut().set_message("finished");
    ctx.beat_now()?;
    Ok(())
}

/// Smallest distance between two of `positions` (m; infinite for fewer than 2).
fn min_separation(positions: &[Vector3<f64>]) -> f64 {
    let mut best = f64::INFINITY;
    for (i, p) in positions.iter().enumerate() {
        for q in &positions[i + 1..] {
            best = best.min((p - q).norm());
        }
    }
    best
}

/// Starts the coordinator of `args` with the full-stack start-up and runs it to the end.
pub fn run(args: &CoordinatorArgs) -> Result<CoordinatorReport, CoordinatorError> {
    Coordinator::start(args, CoordinatorOptions::default())?.run()
}
