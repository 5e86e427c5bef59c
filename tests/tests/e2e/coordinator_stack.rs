//! The coordinator against planner threads and a simulated world on a real iceoryx2 bus
//! ([`CoordinatorStack`]): IBR orders, faulty planners, stop, start-up, rejoin.

use std::time::Duration;

use brswarm_coordinator::{CoordinatorError, CoordinatorOptions, FailReason, RunEnd, StartupNeeds};
use brswarm_e2e::coordinator_stack::{CoordinatorStack, Ending, StackEnd, spawn_planner, spawn_scripted_planner};
use brswarm_e2e::realtime_lock;
use brswarm_msgs::{AgentStatus, StopReason};
use brswarm_planner::PlannerOptions;

const THREE_AGENTS: &str = "
[scenario]
agents = 3
diameter_m = 2.0
[game]
samples = 2000
steps = 20
ibr_order = \"ORDER\"
[coordinator]
iteration_deadline_ms = 30
[mocap]
# the world publishes every 10 ms; how stale a state gets at a cycle start is this
# machine's load, so the staleness rule (unit-tested in the coordinator) is kept out
stale_after_ms = 5000.0
";

fn config(order: &str) -> String {
    THREE_AGENTS.replace("ORDER", order)
}

#[test]
fn a_gauss_seidel_run_flies_to_the_end_and_finishes() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    let mut stack =
        CoordinatorStack::new("coord-gs", &config("gauss-seidel")).planners(0..3, PlannerOptions::default());
    let report = stack.run_coordinator(CoordinatorOptions::default()).expect("coordinator runs");
    let end = stack.finish();
    let (log, answered) = (end.world, end.answered.values().sum::<u64>());

    assert!(matches!(report.end, RunEnd::GoalsReached | RunEnd::FlightTimeOver), "{:?}", report.end);
    assert!(report.failed.is_empty(), "{:?}", report.failed);
    // 20 steps × 0.2 s at 10 Hz: at most 40 cycles, then the final plan
    assert!(report.cycles.len() >= 10 && report.cycles.len() <= 41, "{}", report.cycles.len());
    let last = log.plans.last().expect("plans");
    assert!(last.finished);
    assert_eq!(log.plans.iter().filter(|p| p.finished).count(), 1);
    assert_eq!(log.plans.len(), report.cycles.len() + 1, "every plan arrived");
    for (k, p) in log.plans.iter().enumerate() {
        assert_eq!(p.header.cycle, k as u64, "consecutive cycles");
        assert_eq!(p.n_agents, 3);
        assert!(p.position_m[0][2] > 0.0, "snapshot positions are in the plan");
    }
    // Every cycle starts from a valid state of every agent (the world never stops).
    let valid = log.plans.iter().filter(|p| p.state_valid[..3].iter().all(|v| *v)).count();
    assert_eq!(valid, log.plans.len(), "{valid} of {} plans had valid states", log.plans.len());
    for p in &log.plans[..log.plans.len() - 1] {
        assert!(p.iterations >= 1, "{p:?}");
        let full = p.stop_reason() != Ok(StopReason::BudgetExhausted);
        assert!(p.rounds <= 3 * p.iterations && p.rounds + 3 > 3 * p.iterations, "{p:?}");
        assert!(!full || p.rounds == 3 * p.iterations, "{p:?}");
        assert!((0..3).all(|i| p.status(i) != Ok(AgentStatus::Failed)));
    }
    // The budget, from the messages' own timestamps (how long a cycle took on this
    // machine is `brswarm bench --stack`'s figure): every round of a cycle is published,
    // and due, before the cycle's start + budget.
    let budgets: std::collections::BTreeMap<u64, (u64, u32)> = log
        .plans
        .iter()
        .filter(|p| p.budget_us > 0)
        .map(|p| (p.header.cycle, (p.cycle_start_mono_ns, p.budget_us)))
        .collect();
    let mut checked = 0;
    for &(cycle, published_ns, deadline_ns) in &log.round_times {
        let Some(&(start, budget_us)) = budgets.get(&cycle) else { continue };
        let end = start + u64::from(budget_us) * 1000;
        assert!(published_ns < end && deadline_ns <= end, "cycle {cycle}: a round past the budget");
        checked += 1;
    }
    assert_eq!(checked, log.rounds, "every round belongs to a planned cycle");
    let rounds: u32 = log.plans.iter().map(|p| p.rounds).sum();
    assert_eq!(log.rounds as u32, rounds, "the recorder saw every round");
    // (late rounds are this machine's load, not a rule: counted, not bounded)
    let late: u32 = report.cycles.iter().map(|c| c.late_rounds).sum();
    assert!(late <= rounds, "{late} late of {rounds} rounds");
    assert!(u64::from(rounds - late) <= answered, "every accepted strategy was sent");
    let min_sep = report.cycles.iter().map(|c| c.min_separation_m).fold(f64::INFINITY, f64::min);
    assert!(min_sep > 0.25, "{min_sep}");
}

#[test]
fn jacobi_asks_everyone_in_one_round_per_iteration() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    let toml = config("jacobi").replace("steps = 20", "steps = 5");
    let mut stack = CoordinatorStack::new("coord-jacobi", &toml).planners(0..3, PlannerOptions::default());
    let report = stack.run_coordinator(CoordinatorOptions::default()).expect("coordinator runs");
    let log = stack.finish().world;
    assert_eq!(report.end, RunEnd::FlightTimeOver);
    for p in &log.plans[..log.plans.len() - 1] {
        assert_eq!(p.rounds, p.iterations, "{p:?}");
    }
}

#[test]
fn a_slow_planner_is_late_a_silent_one_fails_a_leaving_one_fails() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    let toml = "
[scenario]
agents = 4
diameter_m = 3.0
[game]
samples = 1000
steps = 10
ibr_order = \"jacobi\"
[coordinator]
iteration_deadline_ms = 15
dead_after = 3
";
    let slow_options = PlannerOptions { inject_delay: Duration::from_millis(25), ..PlannerOptions::default() };
    let mut stack = CoordinatorStack::new("coord-faults", toml)
        .planners([0], PlannerOptions::default())
        .planners([1], slow_options)
        .scripted(2, None, Ending::Linger)
        .scripted(3, Some(4), Ending::Leave);
    let report = stack.run_coordinator(CoordinatorOptions::default()).expect("coordinator runs");
    let StackEnd { world: log, answered } = stack.finish();
    assert_eq!(answered[&2], 0);
    assert!(answered[&3] >= 5);

    let failed: Vec<usize> = report.failed.iter().map(|(i, _)| *i).collect();
    assert!(failed.contains(&2) && failed.contains(&3) && !failed.contains(&0) && !failed.contains(&1), "{report:?}");
    let reason = |i: usize| report.failed.iter().find(|(j, _)| *j == i).map(|(_, r)| *r);
    assert_eq!(reason(2), Some(FailReason::Silent { cycles: 3 }));
    assert!(matches!(reason(3), Some(FailReason::NodeGone | FailReason::Silent { .. })), "{:?}", reason(3));
    // the silent planner fails after exactly dead_after cycles and is held from then on
    let first_failed = log.plans.iter().position(|p| p.status(2) == Ok(AgentStatus::Failed)).expect("failed");
    assert_eq!(first_failed, 2, "cycles 0, 1, 2 silent: failed in the plan of cycle 2");
    let after = &log.plans[first_failed];
    assert!(after.actions[2].actions[..10].iter().all(|a| *a == [0.0; 3]), "held");
    assert!(log.plans[first_failed..].iter().all(|p| p.status(2) == Ok(AgentStatus::Failed)));
    // the slow planner answers, but late: Late, never Failed
    assert!(answered[&1] > 0);
    let late_plans = log.plans.iter().filter(|p| p.status(1) == Ok(AgentStatus::Late)).count();
    assert!(late_plans >= log.plans.len() / 2, "{late_plans} of {}", log.plans.len());
    assert!(log.plans.iter().all(|p| p.status(1) != Ok(AgentStatus::Failed)));
    assert!(log.plans.iter().all(|p| p.status(0) != Ok(AgentStatus::Failed)));
    // once failed, planners are no longer asked: late counts only for planner 1 then
    let tail = &log.plans[log.plans.len() - 3..log.plans.len() - 1];
    assert!(tail.iter().all(|p| p.late_rounds[2] == 0 && p.late_rounds[3] == 0), "{tail:?}");
}

#[test]
fn a_stop_ends_the_run_with_a_finished_plan() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    let toml = config("gauss-seidel").replace("steps = 20", "steps = 200");
    let mut stack = CoordinatorStack::new("coord-stop", &toml).planners(0..3, PlannerOptions::default());
    let coordinator = stack.spawn_coordinator(CoordinatorOptions::default());
    std::thread::sleep(Duration::from_millis(1500));
    stack.send_stop();
    let report = coordinator.join().expect("coordinator thread").expect("coordinator runs");
    let log = stack.finish().world;
    assert_eq!(report.end, RunEnd::Stopped);
    assert!(!report.cycles.is_empty());
    assert!(log.plans.last().expect("plans").finished);
}

#[test]
fn start_up_times_out_naming_who_is_missing() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    let mut stack =
        CoordinatorStack::new("coord-startup", &config("gauss-seidel")).planners([1], PlannerOptions::default());
    let options = CoordinatorOptions { startup_timeout: Duration::from_secs(2), ..CoordinatorOptions::default() };
    let err = stack.run_coordinator(options).unwrap_err();
    stack.finish();
    let CoordinatorError::StartupTimeout { missing, .. } = &err else { panic!("{err}") };
    assert_eq!(missing[0], "heartbeat of planner-0, planner-2", "{err}");
    assert!(err.to_string().contains("ibr/round subscribers (2 of 4)"), "{err}");
}

#[test]
fn start_up_needs_can_be_relaxed_for_partial_stacks() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    let needs = StartupNeeds { planners: 2, bridge: false, mocap: true, recorder: false };
    assert_eq!((needs.round_subscribers(), needs.plan_subscribers()), (2, 0));
}

const CHILD_ENV: &str = "BRSWARM_COORDINATOR_DYING_PLANNER";

/// The service arguments a child test process gets through `env` (`<run id>|<config>`),
/// or `None` when it is not run as a child.
fn child_args(env: &str) -> Option<brswarm_service::ServiceArgs> {
    let spec = std::env::var(env).ok()?;
    let (run_id, config) = spec.split_once('|')?;
    Some(brswarm_service::ServiceArgs { run_id: run_id.into(), config: config.into(), set: Vec::new() })
}

/// This test binary running only `test` (an ignored child-side test), with `env` naming
/// the stack's run and config.
fn child(stack: &CoordinatorStack, env: &str, test: &str) -> std::process::Child {
    // the test's full name in this binary: its module path without the crate's name
    let module = module_path!().split_once("::").map_or("", |(_, m)| m);
    let exact = if module.is_empty() { test.to_string() } else { format!("{module}::{test}") };
    std::process::Command::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", &exact, "--ignored", "--nocapture"])
        .env(env, format!("{}|{}", stack.run_id(), stack.config().display()))
        .spawn()
        .expect("child runs")
}

/// Child side of `a_killed_planner_is_found_dead`: answer cycles 0..=3, then SIGKILL.
#[test]
#[ignore = "helper: run in a child process by a_killed_planner_is_found_dead"]
fn child_planner_that_dies() {
    let Some(args) = child_args(CHILD_ENV) else { return };
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    spawn_scripted_planner(args, 1, Some(3), Ending::Die, stop).join().expect("planner");
    unreachable!("the planner SIGKILLs the process");
}

#[test]
fn a_killed_planner_is_found_dead() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    let toml = config("gauss-seidel").replace("agents = 3", "agents = 2");
    let mut stack = CoordinatorStack::new("coord-killed", &toml).planners([0], PlannerOptions::default());
    let mut dying = child(&stack, CHILD_ENV, "child_planner_that_dies");
    let report = stack.run_coordinator(CoordinatorOptions::default()).expect("coordinator runs");
    assert!(!dying.wait().expect("child").success(), "the child kills itself");
    let log = stack.finish().world;
    assert_eq!(report.failed, vec![(1, FailReason::NodeDied)], "{report:?}");
    let failed_at = log.plans.iter().position(|p| p.status(1) == Ok(AgentStatus::Failed)).expect("failed");
    assert!((4..=6).contains(&failed_at), "found dead in the cycle after its death: {failed_at}");
    assert!(log.plans.last().expect("plans").finished);
}

#[test]
fn sixteen_planners_fit_the_bus_limits() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    // a 2.5 Hz cycle (budget 360 ms, deadline 120 ms; the fastest whose 3 periods stay
    // under safety.plan_land_s): the bus limits are under test, not how fast 32 rounds go
    // round on a loaded machine (benches/coordinator measures that)
    let toml = "[scenario]\nagents = 16\n[game]\nsamples = 200\nsteps = 15\nibr_iterations = 2\n\
                [coordinator]\ncycle_hz = 2.5\n";
    let mut stack = CoordinatorStack::new("coord-sixteen", toml).planners(0..16, PlannerOptions::default());
    let report = stack.run_coordinator(CoordinatorOptions::default()).expect("coordinator runs");
    let log = stack.finish().world;
    assert_eq!(report.end, RunEnd::FlightTimeOver);
    assert!(report.failed.is_empty(), "{:?}", report.failed);
    assert_eq!(log.plans[0].n_agents, 16);
    assert!(log.plans[..log.plans.len() - 1].iter().all(|p| p.rounds >= 16), "every agent had a turn");
}

const NEW_PLANNER_ENV: &str = "BRSWARM_COORDINATOR_NEW_PLANNER";

/// Child side of `a_killed_planner_rejoins_when_a_new_one_starts`: a real planner service
/// for agent 1 in a new process (another pid), until `control` Stop.
#[test]
#[ignore = "helper: run in a child process by a_killed_planner_rejoins_when_a_new_one_starts"]
fn child_planner_that_replaces() {
    let Some(args) = child_args(NEW_PLANNER_ENV) else { return };
    let answered = spawn_planner(args, 1, PlannerOptions::default()).join().expect("planner");
    assert!(answered > 0, "the new planner was asked: {answered} answers");
}

#[test]
fn a_killed_planner_rejoins_when_a_new_one_starts() {
    let _rt = realtime_lock(); // in-process planners: CPU-heavy, never beside a stack test
    use brswarm_msgs::{Bus, ProcessKind, topic};
    let toml =
        config("gauss-seidel").replace("agents = 3", "agents = 2").replace("diameter_m = 2.0", "diameter_m = 3.0");
    let mut stack = CoordinatorStack::new("coord-rejoin", &toml.replace("steps = 20", "steps = 60"))
        .planners([0], PlannerOptions::default());
    let goal_1 = stack.starts()[0]; // a two-agent swap
    let watcher = Bus::open(stack.run_id(), "watcher").expect("bus");
    let plans = watcher.subscriber(topic::PLAN).expect("sub");
    let health = watcher.subscriber(topic::HEALTH).expect("sub");
    let mut dying = child(&stack, CHILD_ENV, "child_planner_that_dies");
    let coordinator = stack.spawn_coordinator(CoordinatorOptions::default());
    // once the coordinator reports agent 1 failed, a new planner process starts for it
    let began = std::time::Instant::now();
    let mut messages: Vec<String> = Vec::new();
    let mut coordinator_messages = |h: &brswarm_msgs::Health| {
        if h.kind() == Ok(ProcessKind::Coordinator) && messages.last().is_none_or(|m| m != h.message()) {
            messages.push(h.message().to_string());
        }
    };
    while !plans.drain().expect("plans").iter().any(|p| p.status(1) == Ok(AgentStatus::Failed)) {
        health.drain_with(&mut coordinator_messages).expect("health");
        assert!(began.elapsed() < Duration::from_secs(10), "agent 1 never failed");
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(!dying.wait().expect("child").success(), "the child kills itself");
    let mut replacing = child(&stack, NEW_PLANNER_ENV, "child_planner_that_replaces");
    while !coordinator.is_finished() {
        health.drain_with(&mut coordinator_messages).expect("health");
        plans.drain().expect("plans");
        std::thread::sleep(Duration::from_millis(10));
    }
    let report = coordinator.join().expect("coordinator thread").expect("coordinator runs");
    health.drain_with(&mut coordinator_messages).expect("health");
    let log = stack.finish().world;
    assert!(replacing.wait().expect("child").success(), "the new planner answered and stopped");
    drop((plans, health, watcher));

    assert_eq!(report.failed, vec![(1, FailReason::NodeDied)], "{report:?}");
    assert_eq!(report.rejoined.len(), 1, "{report:?}");
    let (agent, back_at) = report.rejoined[0];
    assert_eq!(agent, 1);
    let failed_at = log.plans.iter().position(|p| p.status(1) == Ok(AgentStatus::Failed)).expect("failed");
    let back = usize::try_from(back_at).expect("cycle");
    assert!(back > failed_at, "{failed_at} {back}");
    assert!(log.plans[failed_at..back].iter().all(|p| p.status(1) == Ok(AgentStatus::Failed)));
    let flying = &log.plans[back..log.plans.len() - 1];
    assert!(flying.len() >= 5, "flown after the rejoin: {} cycles", flying.len());
    assert_eq!(flying[0].header.cycle, back_at);
    assert!(flying.iter().all(|p| p.status(1) != Ok(AgentStatus::Failed)), "asked again from the rejoin on");
    // answered again (how many rounds were on time is the machine's load, not the rule's)
    assert!(flying.iter().any(|p| p.status(1) == Ok(AgentStatus::Ok)), "answered after the rejoin");
    assert!(
        flying
            .iter()
            .any(|p| p.status(1) == Ok(AgentStatus::Ok) && p.actions[1].actions.iter().any(|a| *a != [0.0; 3])),
        "its plan moves again"
    );
    // the drone resumes: it held while failed, then flew towards its goal
    let distance = |p: &brswarm_msgs::Plan| (nalgebra::Vector3::from(p.position_m[1]) - goal_1).norm();
    let held = distance(&log.plans[back]);
    let last = distance(log.plans.last().expect("plans"));
    assert!(held - last > 1.0, "agent 1 flew on: {held:.2} m → {last:.2} m from its goal");
    assert!(matches!(report.end, RunEnd::GoalsReached | RunEnd::FlightTimeOver), "{:?}", report.end);
    // the coordinator's health says so
    let rejoined = format!("cycle {back_at}: planner [1] rejoined");
    assert!(messages.contains(&rejoined), "{messages:?}");
    assert!(messages.iter().any(|m| m.ends_with(" 0 failed, 1 rejoined")), "{messages:?}");
}
