//! The coordinator's control cycle, in its phases (docs/architecture.md, "One control
//! cycle"): [`CycleLoop::begin_cycle`] (clock slot, mocap snapshot, heartbeats, rejoins,
//! run end, the cycle's IBR state), [`CycleLoop::play_rounds`] (publish the rounds, sleep
//! to their deadlines, take the replies), [`CycleLoop::close_cycle`] (late and failed
//! planners, the committed `plan`, the heartbeat) and [`CycleLoop::idle`] (look after the
//! planners' nodes until the next slot). [`CycleLoop::run`] is these four in a loop.

use std::time::Duration;

use brswarm_config::CoordinatorConfig;
use brswarm_game::{Game, Profile, UncontrolledBodies, dynamics};
use brswarm_msgs::{
    AgentStatus, Bus, Health, IbrRound, IbrStrategy, MocapState, NodeLiveness, Plan, ProcessKind, Publisher,
    StopReason, Subscriber, monotonic_ns,
};
use brswarm_service::ServiceContext;
use brswarm_wire::strategy_wire::strategy_actions;
use iceoryx2::prelude::{CallbackProgression, WaitSet, ipc};
use nalgebra::Vector3;

use crate::initial_profile::{hold, initial_profile};
use crate::messages::{PlanReport, plan_message, round_message};
use crate::run_end::run_end;
use crate::{
    AgentBook, CoordinatorError, CoordinatorReport, CycleBudget, CycleClock, CycleStats, FailReason, IbrCycle,
    ReplyOutcome, RoundTiming, RunEnd, Snapshot, cycle_budget::ms_to_ns,
};

/// Longest sleep in the WaitSet before the coordinator checks signals and heartbeats.
pub(crate) const MAX_SLEEP: Duration = Duration::from_millis(50);

/// The coordinator's ports on the bus.
pub(crate) struct Ports {
    pub mocap: Subscriber<MocapState>,
    pub strategies: Subscriber<IbrStrategy>,
    pub health: Subscriber<Health>,
    pub rounds: Publisher<IbrRound>,
    pub plans: Publisher<Plan>,
}

/// What lasts from cycle to cycle.
pub(crate) struct RunState {
    pub book: AgentBook,
    pub timing: RoundTiming,
    pub clock: CycleClock,
    pub snapshot: Snapshot,
    pub stop: bool,
    pub failed: Vec<(usize, FailReason)>,
    pub rejoined: Vec<(usize, u64)>,
    pub strategies: Vec<IbrStrategy>,
    /// The next cycle's index.
    pub k: u64,
    /// The first cycle's start, `CLOCK_MONOTONIC` ns.
    pub t0: Option<u64>,
    /// The last committed profile and its cycle's start (ns).
    pub previous: Option<(Profile, u64)>,
    /// Rounds missed so far, summed over agents and cycles.
    pub misses: u64,
    /// Per agent: the β its latest accepted strategy played and the KL (bits) it reached.
    pub rationality: Vec<[f64; 2]>,
    /// Every cycle played.
    pub stats: Vec<CycleStats>,
    /// The uncontrolled bodies' predictors (their posteriors live across cycles), made
    /// at the first cycle.
    pub bodies: Option<UncontrolledBodies>,
    /// This cycle's predicted trajectories of the uncontrolled bodies (m; `None`: ignored
    /// or not seen), sent with every round.
    pub predicted: Vec<Option<Vec<Vector3<f64>>>>,
}

impl RunState {
    /// The state of a run of `n` agents whose planners fail after `dead_after` silent
    /// cycles, at a cycle period of `period_ns`.
    pub fn new(n: usize, dead_after: u32, period_ns: u64) -> Self {
        Self {
            book: AgentBook::new(n, dead_after),
            timing: RoundTiming::default(),
            clock: CycleClock::new(period_ns),
            snapshot: Snapshot::new(n),
            stop: false,
            failed: Vec::new(),
            rejoined: Vec::new(),
            strategies: Vec::with_capacity(64),
            k: 0,
            t0: None,
            previous: None,
            misses: 0,
            rationality: vec![[0.0; 2]; n],
            stats: Vec::new(),
            bodies: None,
            predicted: Vec::new(),
        }
    }

    /// The report of the run, ended by `end`.
    pub fn report(&mut self, end: RunEnd) -> CoordinatorReport {
        CoordinatorReport {
            end,
            cycles: std::mem::take(&mut self.stats),
            overruns: self.clock.overruns(),
            failed: self.failed.clone(),
            rejoined: self.rejoined.clone(),
        }
    }
}

/// What [`CycleLoop::begin_cycle`] found.
pub(crate) enum Begun {
    /// The run is over (its final plan is published).
    Ended(RunEnd),
    /// A cycle to play, and when it started on the clock's grid (ns).
    Cycle { cycle: Box<IbrCycle>, start_ns: u64 },
}

/// The coordinator's cycles over its ports.
pub(crate) struct CycleLoop<'a> {
    pub ctx: &'a mut ServiceContext,
    pub game: &'a Game,
    pub ports: &'a Ports,
    pub waitset: &'a WaitSet<ipc::Service>,
    cfg: CoordinatorConfig,
    goals: Vec<Vector3<f64>>,
    seed: u64,
    stale_ns: u64,
}

impl<'a> CycleLoop<'a> {
    /// The loop of `game`'s run over `ports`, sleeping in `waitset` (attached to the
    /// strategies).
    pub fn new(
        ctx: &'a mut ServiceContext,
        game: &'a Game,
        ports: &'a Ports,
        waitset: &'a WaitSet<ipc::Service>,
    ) -> Self {
        let cfg = ctx.config.coordinator.clone();
        let goals = game.scenario.agents.iter().map(|a| a.goal).collect();
        let seed = ctx.config.seed();
        let stale_ns = ms_to_ns(ctx.config.mocap.stale_after_ms);
        Self { ctx, game, ports, waitset, cfg, goals, seed, stale_ns }
    }

    /// Cycles until the run ends: begin, play the rounds, close, idle.
    pub fn run(mut self, state: &mut RunState) -> Result<CoordinatorReport, CoordinatorError> {
        loop {
            let (mut cycle, start_ns) = match self.begin_cycle(state)? {
                Begun::Ended(end) => return Ok(state.report(end)),
                Begun::Cycle { cycle, start_ns } => (cycle, start_ns),
            };
            self.play_rounds(state, &mut cycle)?;
            self.close_cycle(state, *cycle, start_ns)?;
            self.idle(state)?;
        }
    }

    /// Begins cycle `state.k` on the clock's grid: takes the latest mocap snapshot
    /// (expiring stale bodies), the planners' heartbeats and rejoins; then either ends the
    /// run (a stop, every active agent at its goal, the flight time over: the final plan
    /// is published) or sets up the cycle's IBR from the advanced previous plan.
    pub fn begin_cycle(&mut self, state: &mut RunState) -> Result<Begun, CoordinatorError> {
        let k = state.k;
        let start = state.clock.begin(monotonic_ns());
        let t0 = *state.t0.get_or_insert(start);
        if let Some(m) = self.ports.mocap.latest()? {
            state.snapshot.update(&m);
        }
        state.snapshot.expire(monotonic_ns(), self.stale_ns);
        self.ports.health.drain_with(|h| note_heartbeat(&mut state.book, h))?;
        let back = rejoin_planners(&self.ctx.bus, state, k)?;
        if !back.is_empty() {
            let text = format!("cycle {k}: planner {back:?} rejoined");
            self.ctx.health_mut().set_message(&text);
            self.ctx.beat_now()?;
        }
        let active = state.book.active();
        let params = &self.game.params;
        let elapsed_s = start.saturating_sub(t0) as f64 * 1e-9;
        let end = if stop_requested(self.ctx, state)? {
            Some(RunEnd::Stopped)
        } else {
            let flight_time_s = params.steps as f64 * params.dt_s;
            run_end(&state.snapshot.positions, &self.goals, &active, params.goal_tolerance_m, elapsed_s, flight_time_s)
        };
        if let Some(end) = end {
            publish_final(self.ctx, self.game, self.ports, state, k)?;
            return Ok(Begun::Ended(end));
        }
        state.book.begin_cycle();
        let prev = state.previous.as_ref().map(|(p, s)| (p, start.saturating_sub(*s) as f64 * 1e-9));
        let positions = state.snapshot.positions.clone();
        let (h, dt, vmax) = (params.horizon, params.dt_s, params.speed_max_mps);
        let initial = initial_profile(prev, &positions, &self.goals, &active, h, dt, vmax);
        let bodies = state.bodies.get_or_insert_with(|| UncontrolledBodies::new(self.game));
        state.predicted = bodies.cycle(self.game, k, self.seed, &state.snapshot.bodies, &initial);
        let budget = CycleBudget::from_config(start, &self.cfg);
        let cycle = IbrCycle::new(self.game, k, self.seed, budget, positions, initial, active);
        Ok(Begun::Cycle { cycle: Box::new(cycle), start_ns: start })
    }

    /// Plays `cycle`'s rounds: publishes each round to the planners it asks, sleeps until
    /// its deadline or a reply, takes the replies (late ones discarded), fails agents
    /// whose node died, until IBR stops (converged, iterations, budget) or a stop.
    pub fn play_rounds(&mut self, state: &mut RunState, cycle: &mut IbrCycle) -> Result<(), CoordinatorError> {
        let k = cycle.cycle();
        loop {
            let now = monotonic_ns();
            if let Some(req) = cycle.next_round(now, |mask| state.timing.predict_ns(mask)) {
                let msg =
                    round_message(self.ctx.bus.header(k), &req, &state.snapshot, cycle.profile(), &state.predicted);
                // wake only the planners asked (the others keep sleeping)
                self.ports.rounds.publish_to(&msg, req.mask)?;
                state.book.asked(req.mask);
            }
            if cycle.is_done() || state.stop {
                return Ok(());
            }
            let Some(deadline) = cycle.open_deadline_ns() else { continue };
            sleep_until(self.waitset, deadline)?;
            stop_requested(self.ctx, state)?;
            state.strategies.clear();
            self.ports.strategies.drain_into(&mut state.strategies)?;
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
                if outcome == ReplyOutcome::Accepted
                    && let Some(r) = state.rationality.get_mut(s.agent as usize)
                {
                    *r = [s.beta, s.kl_bits];
                }
            }
            if self.ports.strategies.take_dead_publisher_events() > 0 {
                for i in check_nodes(&self.ctx.bus, state)? {
                    cycle.fail_agent(i);
                }
            }
            cycle.expire(monotonic_ns());
        }
    }

    /// Closes `cycle` (started at `start_ns`): learns the rounds' durations, counts late
    /// rounds, fails silent planners, holds failed agents, publishes the committed `plan`
    /// and the heartbeat, and records the cycle's [`CycleStats`].
    pub fn close_cycle(
        &mut self,
        state: &mut RunState,
        cycle: IbrCycle,
        start_ns: u64,
    ) -> Result<(), CoordinatorError> {
        let (k, n, dt) = (state.k, self.game.scenario.len(), self.game.params.dt_s);
        let budget_ns = cycle.budget().budget_ns();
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
        let elapsed_us = u32::try_from(monotonic_ns().saturating_sub(start_ns) / 1000).unwrap_or(u32::MAX);
        let report = PlanReport {
            stop: outcome.stop,
            iterations: outcome.iterations,
            rounds: outcome.rounds,
            max_move_m: outcome.max_move_m,
            status,
            compute_us: outcome.compute_us.clone(),
            late_rounds: outcome.late_rounds.clone(),
            rationality: state.rationality.clone(),
            cycle_start_mono_ns: start_ns,
            cycle_elapsed_us: elapsed_us,
            budget_us: u32::try_from(budget_ns / 1000).unwrap_or(u32::MAX),
            finished: false,
        };
        let plan = plan_message(self.ctx.bus.header(k), &state.snapshot, &outcome.profile, &report);
        self.ports.plans.publish(&plan)?;
        state.stats.push(CycleStats {
            cycle: k,
            iterations: outcome.iterations,
            rounds: outcome.rounds,
            stop: outcome.stop,
            elapsed_us,
            late_rounds: late,
            min_separation_m: min_separation(&state.snapshot.positions),
        });
        state.misses += u64::from(late);
        let overruns = state.clock.overruns();
        let failed = state.book.failed_count();
        let rejoined = match state.book.rejoins() {
            0 => String::new(),
            r => format!(", {r} rejoined"),
        };
        let health = self.ctx.health_mut();
        health.header.cycle = k;
        health.deadline_misses = state.misses + overruns;
        health.set_message(&format!(
            "cycle {k}: {} it, {}, {late} late, {failed} failed{rejoined}",
            outcome.iterations, outcome.stop
        ));
        state.previous = Some((outcome.profile, start_ns));
        self.ctx.heartbeat()?;
        Ok(())
    }

    /// Between cycles: looks after the planners' nodes, then sleeps until the next slot
    /// of the clock, hearing late replies and heartbeats (a stop ends the sleep).
    pub fn idle(&mut self, state: &mut RunState) -> Result<(), CoordinatorError> {
        check_nodes(&self.ctx.bus, state)?;
        let next = state.clock.next_start_ns().unwrap_or(0);
        while !state.stop && monotonic_ns() < next {
            sleep_until(self.waitset, next)?;
            stop_requested(self.ctx, state)?;
            self.ports.strategies.drain_with(|s| state.book.heard(s.agent as usize))?;
            self.ports.health.drain_with(|h| note_heartbeat(&mut state.book, h))?;
            self.ctx.heartbeat()?;
        }
        state.k += 1;
        Ok(())
    }
}

/// Sleeps in `waitset` until `until_ns` (or an event, or [`MAX_SLEEP`]).
pub(crate) fn sleep_until(waitset: &WaitSet<ipc::Service>, until_ns: u64) -> Result<(), CoordinatorError> {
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
pub(crate) fn check_nodes(bus: &Bus, state: &mut RunState) -> Result<Vec<usize>, CoordinatorError> {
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
pub(crate) fn rejoin_planners(bus: &Bus, state: &mut RunState, k: u64) -> Result<Vec<usize>, CoordinatorError> {
    let waiting: Vec<(usize, u32)> =
        (0..state.book.len()).filter_map(|i| state.book.replacement(i).map(|pid| (i, pid))).collect();
    if waiting.is_empty() {
        return Ok(Vec::new());
    }
    let nodes = bus.nodes()?;
    let mut back = Vec::new();
    for (i, pid) in waiting {
        let name = format!("planner-{i}");
        let alive =
            nodes.iter().any(|n| n.name == name && n.liveness == NodeLiveness::Alive && n.pid.is_none_or(|p| p == pid));
        if alive && state.book.rejoin(i) {
            state.rejoined.push((i, k));
            back.push(i);
        }
    }
    Ok(back)
}

/// Feeds a planner's heartbeat (kind Planner, with an agent) to `book`; others are ignored.
pub(crate) fn note_heartbeat(book: &mut AgentBook, h: &Health) {
    if h.kind() == Ok(ProcessKind::Planner) && h.agent != Health::NO_AGENT {
        book.on_heartbeat(h.agent as usize, h.pid, h.heartbeat);
    }
}

/// True once `control` said stop or a signal arrived. `control` is read through the
/// service context (one subscriber per process: the service allows MAX_AGENTS + 4); the
/// coordinator wakes at least every [`MAX_SLEEP`] to look.
pub(crate) fn stop_requested(ctx: &mut ServiceContext, state: &mut RunState) -> Result<bool, CoordinatorError> {
    if ctx.should_stop()? {
        state.stop = true;
    }
    Ok(state.stop)
}

/// Publishes the last plan of the run: every agent holds at its latest position,
/// `finished` set, stop reason `Aborted` (no IBR is played for it).
pub(crate) fn publish_final(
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
        rationality: state.rationality.clone(),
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

#[cfg(test)]
mod tests;
