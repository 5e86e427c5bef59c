//! Each phase of the cycle on a real bus (iceoryx2), with no planner answering.

use super::*;
use brswarm_msgs::{Command, Control, ProcessKind, SafetyReason, StopReason, topic};
use brswarm_service::ServiceContext;
use brswarm_test_kit::TestRun;

/// A coordinator's context in `run`, with a 2-agent config.
fn context(run: &TestRun) -> ServiceContext {
    let config = run.write_config("[scenario]\nagents = 2\n[game]\nsamples = 200\n");
    ServiceContext::start(ProcessKind::Coordinator, "coordinator", None, &run.args(&config, &[])).expect("context")
}

fn ports(bus: &Bus, n: usize) -> Ports {
    Ports {
        mocap: bus.subscriber(topic::MOCAP_STATE).expect("mocap"),
        strategies: bus.subscriber(topic::IBR_STRATEGY).expect("strategies"),
        health: bus.subscriber(topic::HEALTH).expect("health"),
        rounds: bus.addressed_publisher(topic::IBR_ROUND, n).expect("rounds"),
        plans: bus.publisher(topic::PLAN).expect("plans"),
    }
}

/// Runs `f` on a coordinator's cycle loop over a fresh run, with a `plan` and an
/// `ibr/round` reader on the same bus.
fn with_loop(test: &str, f: impl FnOnce(&mut CycleLoop<'_>, &mut RunState, &Subscriber<Plan>, &Subscriber<IbrRound>)) {
    let run = TestRun::new(&format!("coord-cycle-{test}"));
    let mut ctx = context(&run);
    let game = ctx.config.game().expect("game");
    let ports = ports(&ctx.bus, 2);
    let plans = ctx.bus.subscriber(topic::PLAN).expect("plan reader");
    let rounds = ctx.bus.subscriber(topic::IBR_ROUND).expect("round reader");
    let waitset = ctx.bus.waitset().expect("waitset");
    let _guard = ports.strategies.attach(&waitset).expect("attach");
    let mut state = RunState::new(2, 3, 100_000_000);
    state.snapshot.positions = game.scenario.agents.iter().map(|a| a.start).collect();
    let mut cycles = CycleLoop::new(&mut ctx, &game, &ports, &waitset);
    f(&mut cycles, &mut state, &plans, &rounds);
}

#[test]
fn begin_cycle_ends_the_run_with_a_finished_plan_once_every_agent_is_at_its_goal() {
    with_loop("goals", |cycles, state, plans, _| {
        state.snapshot.positions = cycles.game.scenario.agents.iter().map(|a| a.goal).collect();
        match cycles.begin_cycle(state).expect("begin") {
            Begun::Ended(end) => assert_eq!(end, RunEnd::GoalsReached),
            Begun::Cycle { .. } => panic!("every agent is at its goal: the run ends"),
        }
        let last = plans.drain().expect("plans").pop().expect("the final plan is published");
        assert!(last.finished);
        assert_eq!(last.stop_reason(), Ok(StopReason::Aborted));
        assert_eq!(state.report(RunEnd::GoalsReached).cycles.len(), 0);
    });
}

#[test]
fn a_cycle_without_planners_counts_every_round_late_stops_at_the_budget_and_idles_to_the_next_slot() {
    with_loop("budget", |cycles, state, plans, rounds| {
        let (mut cycle, start) = match cycles.begin_cycle(state).expect("begin") {
            Begun::Cycle { cycle, start_ns } => (cycle, start_ns),
            Begun::Ended(end) => panic!("the run ended at once: {end}"),
        };
        assert_eq!(cycle.cycle(), 0);
        cycles.play_rounds(state, &mut cycle).expect("rounds");
        let budget_end = cycle.budget().end_ns();
        assert!(monotonic_ns() >= budget_end, "nobody answers: the rounds wait out the budget");
        let published = rounds.drain().expect("rounds");
        assert!(published.len() >= 2, "rounds went out: {}", published.len());
        for r in &published {
            assert!(r.deadline_mono_ns <= budget_end, "round {} due after the budget", r.iteration);
        }
        cycles.close_cycle(state, *cycle, start).expect("close");
        let stats = state.stats.last().copied().expect("the cycle is recorded");
        assert_eq!(stats.stop, StopReason::BudgetExhausted);
        assert_eq!(stats.late_rounds as usize, published.len(), "every asked agent missed its round");
        let plan = plans.drain().expect("plans").pop().expect("the committed plan is published");
        assert!(!plan.finished);
        assert_eq!(plan.budget_us, 90_000);
        assert_eq!(plan.cycle_start_mono_ns, start);
        assert_eq!(plan.late_rounds[..2].iter().sum::<u32>(), stats.late_rounds);
        let next = state.clock.next_start_ns().expect("the clock runs");
        cycles.idle(state).expect("idle");
        assert!(monotonic_ns() >= next, "idle returns at the next slot");
        assert_eq!(state.k, 1);
    });
}

#[test]
fn a_stop_ends_the_run_at_the_next_cycle_start() {
    with_loop("stop", |cycles, state, plans, _| {
        let control = cycles.ctx.bus.publisher(topic::CONTROL).expect("control");
        let stop = Control::new(cycles.ctx.bus.header(0), 1, Command::Stop).because(SafetyReason::RunEnd);
        control.publish(&stop).expect("stop");
        assert!(matches!(cycles.begin_cycle(state).expect("begin"), Begun::Ended(RunEnd::Stopped)));
        assert!(plans.drain().expect("plans").pop().expect("final plan").finished);
    });
}
