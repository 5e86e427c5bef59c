//! The fold of `brswarm top` from messages, and what the view draws of it (on ratatui's
//! `TestBackend`).

use brswarm_msgs::{
    AgentStatus, BridgeSetpoints, Health, IbrStrategy, MocapState, NodeInfo, NodeLiveness, Plan, ProcessKind,
    SafetyReason, SafetyReport, SafetyState, StopReason,
};

use super::*;

const S: u64 = 1_000_000_000;

fn info() -> RunInfo {
    RunInfo {
        run_id: "20261218-100000-swap3-abcd".into(),
        names: vec!["cf1".into(), "cf2".into(), "cf3".into()],
        goals_m: vec![[1.0, 0.0, 0.3], [-1.0, 0.0, 0.3], [0.0, 1.0, 0.3]],
        goal_tolerance_m: 0.1,
        cycle_hz: 10.0,
        budget_ms: 90.0,
        setpoint_hz: 50.0,
        mocap_source: "sim".into(),
        backend: "sim".into(),
    }
}

fn beat(kind: ProcessKind, pid: u32, agent: Option<u32>, at_ns: u64, message: &str) -> Health {
    let mut h =
        Health { pid, heartbeat: at_ns / (S / 5), agent: agent.unwrap_or(Health::NO_AGENT), ..Health::new(kind) };
    h.header.mono_ns = at_ns;
    h.set_message(message);
    h
}

fn plan(cycle: u64, elapsed_ms: u32, iterations: u32, stop: StopReason, positions: &[[f64; 3]]) -> Plan {
    let mut p = Plan {
        n_agents: positions.len() as u32,
        iterations,
        cycle_elapsed_us: elapsed_ms * 1000,
        budget_us: 90_000,
        cycle_start_mono_ns: 10 * S + cycle * S / 10,
        ..Plan::ZERO
    };
    p.header.cycle = cycle;
    p.set_stop_reason(stop);
    p.position_m[..positions.len()].copy_from_slice(positions);
    p
}

fn strategy(agent: u32, cycle: u64, iteration: u32, ess: f64) -> IbrStrategy {
    let mut s = IbrStrategy {
        agent,
        iteration,
        beta: 0.05,
        ess,
        kl_bits: 3.25,
        samples: 20_000,
        compute_us: 4_200,
        ..IbrStrategy::ZERO
    };
    s.header.cycle = cycle;
    s.header.mono_ns = 10 * S + cycle * S / 10 + u64::from(iteration);
    s
}

/// A stack seen for 2 s: 3 planners, coordinator, mocap at 100 Hz, setpoints at 50 Hz,
/// 20 cycles (one of them cut by the budget, one late reply of cf2), cf3 holding.
fn busy() -> TopState {
    let mut t = TopState::new(info());
    for k in 0..=10 {
        let at = 10 * S + k * S / 5;
        t.on_health(&beat(ProcessKind::Coordinator, 100, None, at, &format!("cycle {k}: 3 it")));
        for a in 0..3 {
            t.on_health(&beat(ProcessKind::Planner, 200 + a, Some(a), at, "agent β=0.05"));
        }
        t.on_health(&beat(ProcessKind::Mocap, 300, None, at, "sim: tracked 3/3"));
    }
    t.on_nodes(&[
        NodeInfo { name: "launcher".into(), pid: Some(50), liveness: NodeLiveness::Alive, is_self: false },
        NodeInfo { name: "launcher-clock".into(), pid: Some(50), liveness: NodeLiveness::Alive, is_self: false },
        NodeInfo { name: "planner-1".into(), pid: Some(201), liveness: NodeLiveness::Alive, is_self: false },
        NodeInfo { name: "top-9".into(), pid: Some(9), liveness: NodeLiveness::Alive, is_self: true },
    ]);
    t.on_proc(201, Some(ProcStat { state: 'R', cpu_pct: Some(97.0), core: Some(1), cpus: "0-1".into() }));
    t.on_proc(300, Some(ProcStat { state: 'T', cpu_pct: Some(0.0), core: Some(0), cpus: "0-1".into() }));
    for c in 0..20u64 {
        let stop = if c == 7 { StopReason::BudgetExhausted } else { StopReason::Converged };
        let mut p = plan(c, 5 + c as u32, 3, stop, &[[1.0, 0.05, 0.3], [0.0, 0.0, 0.3], [0.0, 0.4, 0.3]]);
        if c == 12 {
            p.late_rounds[1] = 1;
            p.set_status(1, AgentStatus::Late);
        }
        t.on_plan(&p);
        for a in 0..3 {
            t.on_strategy(&strategy(a, c, 2, 900.0 + f64::from(a)));
        }
    }
    t.on_strategy(&strategy(0, 5, 0, 1.0)); // an old one: ignored
    for k in 0..=200u64 {
        let mut m = MocapState { n_agents: 3, ..MocapState::ZERO };
        m.header.mono_ns = 10 * S + k * S / 100;
        for a in 0..3 {
            m.stamp_mono_ns[a] = m.header.mono_ns - 3_000_000;
            m.valid[a] = true;
        }
        m.stale[2] = k > 150;
        t.on_mocap(&m);
        if k % 2 == 0 {
            let mut s = BridgeSetpoints { n_agents: 3, ..BridgeSetpoints::ZERO };
            s.header.mono_ns = m.header.mono_ns;
            s.sent = [true; brswarm_msgs::MAX_AGENTS];
            s.sent[2] = false;
            t.on_setpoints(&s);
        }
    }
    let mut r = SafetyReport { n_agents: 3, seq: 40, ..SafetyReport::ZERO };
    r.set(2, SafetyState::Hold, SafetyReason::MocapStale, 11 * S);
    r.separation_brakes[1] = 2;
    r.battery_v[1] = 3.95;
    t.on_safety(&r);
    t.on_safety(&SafetyReport { n_agents: 3, seq: 3, ..SafetyReport::ZERO }); // older: ignored
    t
}

#[test]
fn processes_are_named_ordered_and_judged() {
    let t = busy();
    let now = 12 * S + S / 10;
    let rows = t.processes();
    let names: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["coordinator", "planner-0", "planner-1", "planner-2", "mocap", "launcher"]);
    let by = |n: &str| rows.iter().find(|r| r.name == n).expect(n);
    assert_eq!(by("coordinator").state(now), "ok");
    assert_eq!(by("coordinator").message, "cycle 10: 3 it");
    assert_eq!(by("coordinator").beat_age_ns(now), Some(S / 10));
    assert_eq!(by("mocap").state(now), "stopped", "SIGSTOP shows in /proc");
    assert_eq!(by("launcher").state(now), "up", "the launcher has nodes but no heartbeat");
    assert_eq!(by("planner-1").proc.as_ref().and_then(|p| p.cpu_pct), Some(97.0));
    assert_eq!(by("planner-0").state(now + 2 * S), "silent");
    let mut t = t;
    t.on_proc(200, None);
    assert_eq!(t.processes().iter().find(|r| r.name == "planner-0").unwrap().state(now), "exited");
    assert!(!t.live_pids().contains(&200));
    t.on_nodes(&[NodeInfo { name: "planner-1".into(), pid: Some(201), liveness: NodeLiveness::Dead, is_self: false }]);
    assert_eq!(t.processes().iter().find(|r| r.name == "planner-1").unwrap().state(now), "dead");
}

#[test]
fn cycles_agents_rates_and_safety_fold() {
    let t = busy();
    let s = t.cycle_stats().expect("cycles");
    assert_eq!(s.cycles, 20);
    // elapsed 5..=24 ms: nearest rank of 19 × 0.5 = 9.5 → 10 → 15 ms; 0.99 → 19 → 24 ms
    assert_eq!((s.p50_ms, s.p99_ms, s.budget_ms), (15.0, 24.0, 90.0));
    assert_eq!(s.iterations_mean, 3.0);
    assert!((s.converged - 0.95).abs() < 1e-12 && (s.cut - 0.05).abs() < 1e-12);
    assert_eq!(t.last_cycle().map(|c| c.cycle), Some(19));
    assert!((t.flight_time_s().unwrap() - 1.9).abs() < 1e-9);
    assert_eq!(t.late_replies(), 1);
    assert_eq!(t.agents()[1].late_replies, 1);
    assert_eq!(t.agents()[1].status, Some(AgentStatus::Ok), "the latest plan's status");
    let cf1 = t.agents()[0].strategy.expect("cf1's strategy");
    assert_eq!((cf1.header.cycle, cf1.iteration, cf1.ess), (19, 2, 900.0), "the newest, not the last to arrive");
    assert_eq!(t.agents_at_goal(), 1, "cf1 is 5 cm from its goal");
    assert!((t.goal_distance_m(2).unwrap() - 0.6).abs() < 1e-9);
    assert!((t.min_separation_m().unwrap() - 0.4).abs() < 1e-9);
    let now = 12 * S;
    assert!((t.mocap_hz(now) - 100.0).abs() < 0.5, "{}", t.mocap_hz(now));
    assert!((t.setpoint_hz(now) - 50.0).abs() < 0.5, "{}", t.setpoint_hz(now));
    assert_eq!(t.mocap_hz(now + 3 * S), 0.0, "no message for longer than the window");
    assert_eq!(t.stale_poses(), Some(1));
    assert_eq!(t.pose_age(0, now), Some((3_000_000, false)));
    assert_eq!(t.pose_age(2, now).map(|p| p.1), Some(true));
    assert_eq!(t.setpoints_sent(), Some(2));
    assert_eq!(t.safety_counts(), vec![(SafetyState::Flying, 2), (SafetyState::Hold, 1)]);
    assert_eq!(t.coordinator_misses(), Some(0));
    assert_eq!(
        t.status_line().as_deref(),
        Some("cycle 19 · t 1.9 s · at goal 1/3 · min sep 0.400 m · budget p99 27 % (24.0 of 90 ms)")
    );
}

#[test]
fn a_finished_plan_counts_once_and_marks_the_line() {
    let mut t = TopState::new(info());
    assert_eq!(t.status_line(), None);
    assert_eq!(t.cycle_stats(), None);
    let p = plan(4, 10, 2, StopReason::IterationLimit, &[[1.0, 0.0, 0.3], [-1.0, 0.0, 0.3], [0.0, 1.0, 0.3]]);
    t.on_plan(&p);
    t.on_plan(&p); // the same plan twice (two subscribers' copies): once
    assert_eq!(t.cycle_stats().map(|s| s.cycles), Some(1));
    t.on_plan(&Plan { finished: true, ..p });
    assert_eq!(t.cycle_stats().map(|s| s.cycles), Some(1), "the final plan is no cycle");
    assert_eq!(t.agents_at_goal(), 3);
    assert!(t.status_line().unwrap().ends_with(" · finished"), "{:?}", t.status_line());
    // attached at cycle 4: the flight time counts from cycle 0 of the 10 Hz grid
    assert!((t.flight_time_s().unwrap() - 0.4).abs() < 1e-9, "{:?}", t.flight_time_s());
    // more plans than the window: the oldest go
    for c in 5..5 + CYCLE_WINDOW as u64 + 10 {
        t.on_plan(&plan(c, 1, 1, StopReason::Converged, &[[0.0; 3]; 3]));
    }
    assert_eq!(t.cycle_stats().map(|s| s.cycles), Some(CYCLE_WINDOW));
}

#[test]
fn the_view_shows_processes_cycle_figures_and_agents() {
    let t = busy();
    let now = 12 * S;
    let text = view::frame_text(&t, now, 170, 30, &[], "q quits");
    let has = |s: &str| assert!(text.contains(s), "{s:?} not in\n{text}");
    has("run 20261218-100000-swap3-abcd · 3 agents · 10 Hz · backend sim · mocap sim · q quits");
    has("cycle 19 · t 1.9 s · at goal 1/3 · min sep 0.400 m");
    has("cycle time p50 15.0 ms  p99 24.0 ms  budget 90 ms (27 %, last 20 cycles)");
    has("IBR 3.0 it/cycle, converged 95 %, cut 5 %");
    has("late replies 1");
    has("mocap 100 Hz, stale 1/3, oldest pose 3 ms");
    has("setpoints 50 Hz of 50, 2 sent");
    has("safety flying 2, hold 1");
    // the tables: one row each (found by their first two words), with its figures
    let words = |l: &str| l.replace('│', " ").split_whitespace().map(String::from).collect::<Vec<_>>();
    let row = |a: &str, b: &str| {
        text.lines()
            .map(words)
            .find(|w| w.len() > 2 && w[0] == a && w[1] == b)
            .unwrap_or_else(|| panic!("no row {a} {b} in\n{text}"))
    };
    let p1 = row("planner-1", "201");
    assert_eq!(&p1[..10], ["planner-1", "201", "ok", "0.0", "s", "97", "1", "0-1", "0", "0"], "{p1:?}");
    let mocap = row("mocap", "300").join(" ");
    assert!(mocap.contains("stopped") && mocap.contains("sim: tracked 3/3"), "{mocap}");
    assert_eq!(row("launcher", "50")[2], "up");
    // the agents: β, N, ESS, KL bits, compute, late, planner, safety, reason, separation
    // filter brakes, battery (its last status; none for cf3), goal distance
    let cf2 = row("1", "cf2");
    assert_eq!(
        &cf2[..14],
        ["1", "cf2", "0.050", "20000", "901", "3.25", "4.2", "1", "ok", "flying", "none", "2", "3.95", "1.00"],
        "{cf2:?}"
    );
    let cf3 = row("2", "cf3").join(" ");
    assert!(cf3.contains("hold mocap-stale 0 - 0.60") && cf3.ends_with("stale"), "{cf3}");
}

#[test]
fn the_view_before_any_message_and_with_the_launcher_log() {
    let t = TopState::new(info());
    let text = view::frame_text(&t, 5 * S, 120, 24, &[], "q quits");
    assert!(text.contains("no message from the run yet"), "{text}");
    assert!(text.contains("cycle time - (budget 90 ms)"), "{text}");
    // the three agents are listed by name with nothing known
    for name in ["cf1", "cf2", "cf3"] {
        assert!(text.lines().any(|l| l.contains(name) && l.contains(" - ")), "{name} in\n{text}");
    }
    let log: Vec<String> = (0..30).map(|i| format!("message {i}")).collect();
    let text = view::frame_text(&busy(), 12 * S, 170, 40, &log, "q");
    assert!(text.contains(" launcher ") && text.contains("message 29"), "newest shown:\n{text}");
    assert!(!text.contains("message 0\n") && !text.contains("message 0 "), "oldest cut:\n{text}");
}
