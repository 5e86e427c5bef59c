//! The planner process: sleeps on `ibr/round`, answers on `ibr/strategy`, beats `health`.

use std::time::Duration;

use brswarm_msgs::{IbrRound, IbrStrategy, ProcessKind, Publisher, monotonic_ns, topic};
use brswarm_service::ServiceContext;
use iceoryx2::prelude::CallbackProgression;

use crate::{Planner, PlannerArgs, PlannerError};

/// Longest sleep in the WaitSet before the planner checks signals and its heartbeat
/// (heartbeats go out every [`brswarm_service::HEARTBEAT_PERIOD`]).
pub const IDLE_WAKE: Duration = Duration::from_millis(100);

/// What a planner did over its life (returned when it stops).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlannerReport {
    /// Rounds answered.
    pub answered: u64,
    /// Answers published after the round's deadline (the coordinator discards them).
    pub answered_late: u64,
    /// Rounds not answered because their deadline had passed on arrival.
    pub skipped_expired: u64,
    /// Rounds not answered because a newer round for this agent was already waiting.
    pub superseded: u64,
    /// Rounds refused as malformed (see [`crate::RoundError`]).
    pub refused: u64,
}

/// A running planner process: its service context and its best-response engine.
pub struct PlannerService {
    ctx: ServiceContext,
    planner: Planner,
}

impl PlannerService {
    /// Starts the process: signal handler, config, bus (node `planner-<agent>`), first
    /// heartbeat (kind Planner, agent I), core pinning and thread pool.
    pub fn start(args: &PlannerArgs) -> Result<Self, PlannerError> {
        let name = format!("planner-{}", args.agent);
        let ctx = ServiceContext::start(ProcessKind::Planner, &name, Some(args.agent), &args.service)?;
        let planner = Planner::new(&ctx.config, args.agent, args.options())?;
        Ok(Self::new(ctx, planner))
    }

    /// A planner service from parts (tests build the context themselves).
    pub fn new(mut ctx: ServiceContext, planner: Planner) -> Self {
        let o = planner.options();
        let cores = if o.cores.is_empty() {
            "-".to_string()
        } else {
            o.cores.iter().map(ToString::to_string).collect::<Vec<_>>().join(",")
        };
        let rationality = match planner.kl_bits() {
            Some(k) => format!("K={k} bits"),
            None => format!("β={}", planner.beta()),
        };
        let text = format!(
            "agent {} {rationality} N={} threads={} cores={cores}",
            planner.agent(),
            planner.samples(),
            o.threads
        );
        ctx.health_mut().set_message(&text);
        Self { ctx, planner }
    }

    /// Serves rounds until `control` says stop or SIGINT/SIGTERM arrives.
    ///
    /// Sleeps in a WaitSet on `ibr/round` (never busy-polls), waking at least every
    /// [`IDLE_WAKE`] to beat and to read `control` and the signal flag. Of several
    /// waiting rounds that ask this agent only the newest is answered; a round whose
    /// deadline passed before it was read is skipped (both count as deadline misses in
    /// `health`). A malformed round is counted as an error and not answered.
    pub fn run(mut self) -> Result<PlannerReport, PlannerError> {
        // woken only by rounds that ask this agent (the coordinator's `publish_to`)
        let rounds = self.ctx.bus.addressed_subscriber(topic::IBR_ROUND, self.planner.agent())?;
        let strategies = self.ctx.bus.publisher(topic::IBR_STRATEGY)?;
        let waitset = self.ctx.bus.waitset()?;
        let _round_guard = rounds.attach(&waitset)?;
        let mut report = PlannerReport::default();
        let mut pending: Vec<IbrRound> = Vec::with_capacity(8);
        loop {
            // `control` is read through the service context (one subscriber per process:
            // the service allows MAX_AGENTS + 4), at least every IDLE_WAKE.
            if self.ctx.should_stop()? {
                return Ok(report);
            }
            self.ctx.heartbeat()?;
            pending.clear();
            rounds.drain_into(&mut pending)?;
            if pending.is_empty() {
                waitset
                    .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, IDLE_WAKE)
                    .map_err(PlannerError::Wait)?;
                continue;
            }
            self.serve(&pending, &strategies, &mut report)?;
        }
    }

    /// Answers the newest of `rounds` that asks this agent.
    fn serve(
        &mut self,
        rounds: &[IbrRound],
        strategies: &Publisher<IbrStrategy>,
        report: &mut PlannerReport,
    ) -> Result<(), PlannerError> {
        let agent = self.planner.agent();
        let mut mine = rounds.iter().filter(|r| r.should_respond(agent));
        let Some(round) = mine.next_back() else { return Ok(()) };
        let superseded = mine.count() as u64;
        report.superseded += superseded;
        self.ctx.health_mut().deadline_misses += superseded;
        self.ctx.health_mut().header.cycle = round.header.cycle;
        let expired = |r: &IbrRound| r.deadline_mono_ns != 0 && monotonic_ns() > r.deadline_mono_ns;
        if expired(round) {
            report.skipped_expired += 1;
            self.ctx.health_mut().deadline_misses += 1;
            return Ok(());
        }
        let mut reply = match self.planner.respond(round) {
            Ok(reply) => reply,
            Err(e) => {
                report.refused += 1;
                let health = self.ctx.health_mut();
                health.errors += 1;
                health.set_message(&e.to_string());
                return Ok(());
            }
        };
        let delay = self.planner.options().inject_delay;
        if !delay.is_zero() {
            std::thread::sleep(delay);
        }
        reply.header.stamp();
        strategies.publish(&reply)?;
        report.answered += 1;
        if expired(round) {
            report.answered_late += 1;
            self.ctx.health_mut().deadline_misses += 1;
        }
        Ok(())
    }
}

/// Starts the planner of `args` and serves until stopped.
pub fn run(args: &PlannerArgs) -> Result<PlannerReport, PlannerError> {
    PlannerService::start(args)?.run()
}
