//! The coordinator process: start-up gate, then the control cycles ([`crate::cycle_loop`]).

use std::time::{Duration, Instant};

use brswarm_game::Game;
use brswarm_msgs::{ProcessKind, StopReason, topic};
use brswarm_service::ServiceContext;
use iceoryx2::prelude::CallbackProgression;

use crate::cycle_loop::{CycleLoop, MAX_SLEEP, Ports, RunState, note_heartbeat, publish_final, stop_requested};
use crate::{CoordinatorArgs, CoordinatorError, FailReason, RunEnd, StartupGate, StartupNeeds, cycle_budget::ms_to_ns};

/// How long start-up may take before the coordinator gives up (s).
pub const STARTUP_TIMEOUT: Duration = Duration::from_secs(30);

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
        let mut state = RunState::new(n, dead_after, period_ns);
        self.ctx.health_mut().set_message("start-up: waiting for the stack");
        self.ctx.beat_now()?;
        if !self.startup(&ports, &mut state)? {
            publish_final(&mut self.ctx, &self.game, &ports, &mut state, 0)?;
            return Ok(state.report(RunEnd::Stopped));
        }
        let waitset = self.ctx.bus.waitset()?;
        let _strategy_guard = ports.strategies.attach(&waitset)?;
        CycleLoop::new(&mut self.ctx, &self.game, &ports, &waitset).run(&mut state)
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
}

/// Starts the coordinator of `args` with the full-stack start-up and runs it to the end.
pub fn run(args: &CoordinatorArgs) -> Result<CoordinatorReport, CoordinatorError> {
    Coordinator::start(args, CoordinatorOptions::default())?.run()
}
