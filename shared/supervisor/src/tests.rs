//! One test per row of the launcher's part of the fault table (`docs/safety.md`, "The
//! launcher"), on the test's own clock.

use brswarm_config::RestartPolicy;
use brswarm_msgs::{SafetyReason, SafetyReport, SafetyState};

use crate::{Action, EmergencyState, Event, Exit, FlightEnd, Phase, Signal, Supervisor, SupervisorParams};

const NAMES: [&str; 8] =
    ["recorder", "mocap", "bridge", "bridge-lander", "planner-0", "planner-1", "planner-2", "coordinator"];

/// The defaults, with the watchdog out of the way (tests of other rules jump in time
/// without heartbeats).
fn params() -> SupervisorParams {
    SupervisorParams { watchdog_s: 1e9, ..watched() }
}

/// The defaults, watchdog 2 s.
fn watched() -> SupervisorParams {
    SupervisorParams::from_launch(&brswarm_config::LaunchConfig::default())
}

/// A supervisor with every process of a 3-agent run started at t = 0 (pid = 100 + index),
/// each heard twice (so watched), and the drones reported flying at t = 0.5.
fn flying(params: SupervisorParams) -> Supervisor {
    let mut s = Supervisor::new(params);
    for (i, n) in NAMES.iter().enumerate() {
        assert!(s.handle(Event::Started { name: n.to_string(), pid: 100 + i as u32, at_s: 0.0 }).is_empty());
    }
    beat_all(&mut s, 0.2);
    beat_all(&mut s, 0.4);
    assert!(s.handle(safety(&[SafetyState::Flying; 3], 0.5)).is_empty());
    s
}

fn beat_all(s: &mut Supervisor, at_s: f64) {
    for i in 0..NAMES.len() {
        s.handle(Event::Heartbeat { pid: 100 + i as u32, at_s });
    }
}

/// Heartbeats of everyone but `except` every 0.2 s from `from_s` to `to_s`, ticking; returns
/// every action.
fn run(s: &mut Supervisor, from_s: f64, to_s: f64, except: &[&str]) -> Vec<Action> {
    let mut out = Vec::new();
    let mut t = from_s;
    while t <= to_s + 1e-9 {
        for (i, n) in NAMES.iter().enumerate() {
            if !except.contains(n) {
                out.extend(s.handle(Event::Heartbeat { pid: 100 + i as u32, at_s: t }));
            }
        }
        out.extend(s.handle(Event::Tick { at_s: t }));
        t += 0.2;
    }
    out
}

fn safety(states: &[SafetyState], at_s: f64) -> Event {
    let mut r = SafetyReport::ZERO;
    r.n_agents = states.len() as u32;
    for (i, st) in states.iter().enumerate() {
        r.set(i, *st, SafetyReason::None, 1);
    }
    Event::Safety { report: Box::new(r), started: true, at_s }
}

fn exited(name: &str, exit: Exit, at_s: f64) -> Event {
    Event::Exited { name: name.into(), exit, at_s }
}

fn lands(out: &[Action], reason: SafetyReason) -> bool {
    out.contains(&Action::Land(reason))
}

fn says(out: &[Action], part: &str) -> bool {
    out.iter().any(|a| matches!(a, Action::Say(t) if t.contains(part)))
}

/// Lands every drone (reported), then every process exits: the run finishes.
fn finish(s: &mut Supervisor, at_s: f64) -> Vec<Action> {
    let mut out = s.handle(safety(&[SafetyState::Landed; 3], at_s));
    assert!(out.contains(&Action::Stop), "every drone down: stop ({out:?})");
    for n in s.running() {
        out.extend(s.handle(exited(&n, Exit::Code(0), at_s + 0.1)));
    }
    out.extend(s.handle(Event::Tick { at_s: at_s + 0.2 }));
    assert!(out.contains(&Action::Finish), "{out:?}");
    assert_eq!(s.phase(), Phase::Done);
    out
}

#[test]
fn the_coordinator_finishing_lands_for_run_end_and_is_no_fault() {
    let mut s = flying(params());
    let out = s.handle(exited("coordinator", Exit::Code(0), 20.0));
    assert!(lands(&out, SafetyReason::RunEnd));
    assert_eq!(s.end(), Some(FlightEnd::Finished));
    finish(&mut s, 25.0);
    assert!(s.faults().is_empty(), "{:?}", s.faults());
}

#[test]
fn a_dead_vital_process_lands_every_drone_for_process_fault_naming_it() {
    for name in ["coordinator", "mocap", "recorder"] {
        let mut s = flying(params());
        let out = s.handle(exited(name, Exit::Signal(9), 3.0));
        assert!(lands(&out, SafetyReason::ProcessFault), "{name}: {out:?}");
        assert_eq!(s.faults(), [format!("{name} died (killed by signal 9)")]);
        assert_eq!(s.end(), Some(FlightEnd::Fault));
        assert!(!out.contains(&Action::StartLander));
        finish(&mut s, 5.0);
    }
}

#[test]
fn the_coordinator_failing_with_a_code_is_a_fault_too() {
    let mut s = flying(params());
    let out = s.handle(exited("coordinator", Exit::Code(1), 3.0));
    assert!(lands(&out, SafetyReason::ProcessFault));
    assert_eq!(s.faults(), ["coordinator died (exit code 1)"]);
}

#[test]
fn a_hung_process_is_killed_after_the_watchdog_and_treated_as_dead() {
    let mut s = flying(watched());
    // everyone beats until 3.0 s, then mocap stops: hung once silent > 2 s
    let out = run(&mut s, 0.6, 3.0, &[]);
    assert!(out.is_empty(), "{out:?}");
    let out = run(&mut s, 3.2, 3.0 + 2.0, &["mocap"]);
    let kill = out.iter().position(|a| *a == Action::Kill("mocap".into())).expect("mocap killed");
    assert!(lands(&out[kill..], SafetyReason::ProcessFault));
    assert_eq!(s.faults().len(), 1);
    let f = &s.faults()[0];
    assert!(f.starts_with("mocap hung: no heartbeat for 2.") && f.ends_with("s (watchdog 2.0 s); killed"), "{f}");
    // its exit after the kill is no second fault
    s.handle(exited("mocap", Exit::Signal(9), 5.3));
    assert_eq!(s.faults().len(), 1);
}

#[test]
fn the_watchdog_watches_a_process_from_its_second_heartbeat() {
    let mut s = Supervisor::new(watched());
    s.handle(Event::Started { name: "bridge".into(), pid: 7, at_s: 0.0 });
    s.handle(Event::Heartbeat { pid: 7, at_s: 0.1 });
    // one beat (at start-up, before a backend connects): not watched, however long
    assert!(s.handle(Event::Tick { at_s: 60.0 }).is_empty());
    s.handle(Event::Heartbeat { pid: 7, at_s: 60.1 });
    assert!(s.handle(Event::Tick { at_s: 62.0 }).is_empty(), "1.9 s silent: not hung yet");
    let out = s.handle(Event::Tick { at_s: 62.2 });
    assert!(out.contains(&Action::Kill("bridge".into())), "2.1 s silent: hung ({out:?})");
}

#[test]
fn a_dead_bridge_is_covered_by_the_standby_lander_without_a_new_one() {
    let mut s = flying(params());
    let out = s.handle(exited("bridge", Exit::Signal(9), 3.0));
    assert!(lands(&out, SafetyReason::ProcessFault));
    assert!(says(&out, "the standby lander takes the drones over"));
    assert!(!out.contains(&Action::StartLander));
    assert_eq!(s.faults(), ["bridge died (killed by signal 9)"]);
    // the lander lands them and exits: the run stops on the report
    let out = s.handle(safety(&[SafetyState::Landed; 3], 6.0));
    assert!(out.contains(&Action::Stop));
}

#[test]
fn a_dead_bridge_without_a_lander_standing_by_gets_one_started_once() {
    let mut s = flying(params());
    s.handle(exited("bridge-lander", Exit::Signal(9), 2.0));
    assert_eq!(s.faults(), ["bridge-lander died (killed by signal 9)"]);
    let out = s.handle(exited("bridge", Exit::Signal(9), 2.5));
    assert_eq!(out.iter().filter(|a| **a == Action::StartLander).count(), 1, "{out:?}");
    s.handle(Event::Started { name: "bridge-lander".into(), pid: 300, at_s: 2.6 });
    let out = s.handle(exited("bridge-lander", Exit::Code(1), 3.0));
    assert!(!out.contains(&Action::StartLander), "at most one lander is started");
}

#[test]
fn a_bridge_lost_before_it_flew_needs_no_lander() {
    let mut s = Supervisor::new(params());
    s.handle(Event::Started { name: "bridge".into(), pid: 1, at_s: 0.0 });
    let out = s.handle(exited("bridge", Exit::Code(1), 9.0));
    assert!(says(&out, "before it flew anything"));
    assert!(!out.contains(&Action::StartLander));
    assert!(lands(&out, SafetyReason::ProcessFault));
    // nothing can land a drone any more and none flew: stop at once
    assert!(out.contains(&Action::Stop), "{out:?}");
}

#[test]
fn a_hung_bridge_is_killed_and_the_lander_takes_over() {
    let mut s = flying(watched());
    let out = run(&mut s, 0.6, 5.0, &["bridge"]);
    assert!(out.contains(&Action::Kill("bridge".into())));
    assert!(says(&out, "standby lander"));
    assert!(lands(&out, SafetyReason::ProcessFault));
    assert!(s.faults()[0].starts_with("bridge hung"));
}

#[test]
fn planners_are_not_restarted_by_default_and_the_others_fly_on() {
    let mut s = flying(params());
    let out = s.handle(exited("planner-1", Exit::Signal(9), 3.0));
    assert!(says(&out, "planner-1: not restarted (launch.restart = \"never\"); its drone holds, then lands"));
    assert!(!out.iter().any(|a| matches!(a, Action::Land(_) | Action::Restart(_))), "the flight goes on: {out:?}");
    assert_eq!(s.phase(), Phase::Flight);
    assert_eq!(s.faults(), ["planner-1 died (killed by signal 9)"]);
    assert!(run(&mut s, 3.2, 30.0, &["planner-1"]).iter().all(|a| !matches!(a, Action::Land(_))));
}

#[test]
fn a_planner_restarts_after_a_backoff_that_doubles_resets_and_stops_at_the_limit() {
    let p = SupervisorParams { restart: RestartPolicy::Planners, ..params() };
    let mut s = flying(p);
    let restart_at = |s: &mut Supervisor, from: f64| -> f64 {
        let mut t = from;
        loop {
            t += 0.05;
            if s.handle(Event::Tick { at_s: t }).contains(&Action::Restart("planner-0".into())) {
                return t;
            }
            assert!(t < from + 10.0, "no restart");
        }
    };
    // 1st failure at 1 s: 0.5 s
    assert!(says(&s.handle(exited("planner-0", Exit::Signal(9), 1.0)), "restarting in 0.5 s (restart 1 of 3)"));
    let t = restart_at(&mut s, 1.0);
    assert!((t - 1.5).abs() < 0.051, "{t}");
    s.handle(Event::Started { name: "planner-0".into(), pid: 200, at_s: t });
    // a quick 2nd failure: doubled
    assert!(says(&s.handle(exited("planner-0", Exit::Signal(9), t + 1.0)), "restarting in 1.0 s (restart 2 of 3)"));
    let t2 = restart_at(&mut s, t + 1.0);
    assert!((t2 - (t + 2.0)).abs() < 0.051);
    s.handle(Event::Started { name: "planner-0".into(), pid: 201, at_s: t2 });
    // it ran 31 s: back to the base
    assert!(says(&s.handle(exited("planner-0", Exit::Signal(9), t2 + 31.0)), "restarting in 0.5 s (restart 3 of 3)"));
    let t3 = restart_at(&mut s, t2 + 31.0);
    s.handle(Event::Started { name: "planner-0".into(), pid: 202, at_s: t3 });
    // the limit (3 per run, all planners together)
    let out = s.handle(exited("planner-2", Exit::Signal(9), t3 + 1.0));
    assert!(says(&out, "planner-2: not restarted (launch.restart_limit = 3 reached)"), "{out:?}");
    assert_eq!(s.restarts(), 3);
    assert_eq!(s.phase(), Phase::Flight);
}

#[test]
fn a_hung_planner_is_killed_and_restarted() {
    let p = SupervisorParams { restart: RestartPolicy::Planners, ..watched() };
    let mut s = flying(p);
    let out = run(&mut s, 0.6, 4.0, &["planner-2"]);
    assert!(out.contains(&Action::Kill("planner-2".into())));
    assert!(out.contains(&Action::Restart("planner-2".into())), "{out:?}");
    assert!(s.faults()[0].starts_with("planner-2 hung"));
    assert_eq!(s.phase(), Phase::Flight);
}

#[test]
fn one_ctrl_c_lands_for_operator_and_the_second_is_the_emergency() {
    let mut s = flying(params());
    let out = s.handle(Event::Signal { signal: Signal::Interrupt, at_s: 4.0 });
    assert!(lands(&out, SafetyReason::Operator));
    assert!(says(&out, "ctrl-c again: emergency stop"));
    assert_eq!(s.end(), Some(FlightEnd::Signal(Signal::Interrupt)));
    let out = s.handle(Event::Signal { signal: Signal::Interrupt, at_s: 4.5 });
    assert!(out.contains(&Action::Emergency));
    assert_eq!(s.emergency(), &EmergencyState::Sent(4.5));
    assert!(s.handle(Event::Signal { signal: Signal::Interrupt, at_s: 4.6 }).is_empty(), "sent once");
    s.handle(Event::EmergencyResult { result: Ok(2), at_s: 4.7 });
    assert_eq!(s.emergency(), &EmergencyState::Answered(2));
}

#[test]
fn sigterm_and_sighup_land_and_finish_however_many_arrive() {
    for first in [Signal::Terminate, Signal::Hangup] {
        let mut s = flying(params());
        let out = s.handle(Event::Signal { signal: first, at_s: 4.0 });
        assert!(lands(&out, SafetyReason::Operator));
        let mut later = Vec::new();
        for k in 0..10 {
            for sig in [Signal::Terminate, Signal::Hangup] {
                later.extend(s.handle(Event::Signal { signal: sig, at_s: 4.1 + f64::from(k) * 0.01 }));
            }
        }
        assert!(!later.contains(&Action::Emergency), "never an emergency: {later:?}");
        assert!(later.iter().all(|a| matches!(a, Action::Say(_))), "{later:?}");
        assert_eq!(s.emergency(), &EmergencyState::NotSent);
        finish(&mut s, 10.0);
        assert!(s.faults().is_empty());
    }
    // a SIGTERM then one SIGINT are not two ctrl-c
    let mut s = flying(params());
    s.handle(Event::Signal { signal: Signal::Terminate, at_s: 4.0 });
    assert!(!s.handle(Event::Signal { signal: Signal::Interrupt, at_s: 4.1 }).contains(&Action::Emergency));
}

#[test]
fn every_drone_down_on_its_own_ends_the_flight_as_a_fault() {
    let mut s = flying(params());
    let out = s.handle(safety(&[SafetyState::Landed, SafetyState::Landed, SafetyState::Landed], 8.0));
    assert_eq!(s.end(), Some(FlightEnd::AllDown));
    assert!(lands(&out, SafetyReason::ProcessFault));
    // already down: nothing to wait for
    assert!(out.contains(&Action::Stop), "{out:?}");
}

#[test]
fn drones_down_before_the_run_started_do_not_end_it() {
    let mut s = Supervisor::new(params());
    let mut r = SafetyReport::ZERO;
    r.n_agents = 2;
    r.set(0, SafetyState::Landed, SafetyReason::None, 1);
    r.set(1, SafetyState::Landed, SafetyReason::None, 1);
    let out = s.handle(Event::Safety { report: Box::new(r), started: false, at_s: 1.0 });
    assert!(out.is_empty());
    assert_eq!(s.phase(), Phase::Flight);
}

#[test]
fn the_landing_waits_for_every_drone_then_escalates_to_the_emergency() {
    let mut s = flying(params());
    s.handle(Event::Signal { signal: Signal::Interrupt, at_s: 1.0 });
    // still landing 34.9 s later: nothing yet
    let out = run(&mut s, 1.2, 35.8, &[]);
    assert!(!out.contains(&Action::Emergency), "{out:?}");
    let out = run(&mut s, 36.2, 36.4, &[]);
    assert!(out.contains(&Action::Emergency), "35 s after land: escalate ({out:?})");
    assert!(out.contains(&Action::Stop));
    assert_eq!(s.emergency_why(), Some("landing overdue"));
    assert!(s.faults().iter().any(|f| f.starts_with("bridge did not report every drone down within 35 s")));
}

#[test]
fn the_bridge_dying_while_landing_is_a_fault_and_the_lander_covers_it() {
    let mut s = flying(params());
    s.handle(exited("coordinator", Exit::Code(0), 20.0));
    let out = s.handle(exited("bridge", Exit::Signal(9), 21.0));
    assert!(s.faults().iter().any(|f| f == "bridge died while landing (killed by signal 9)"), "{:?}", s.faults());
    assert!(says(&out, "standby lander"));
    // planners and the coordinator ending while landing are no fault
    s.handle(exited("planner-0", Exit::Code(0), 21.5));
    assert_eq!(s.faults().len(), 1);
}

#[test]
fn the_stop_escalates_to_sigterm_then_sigkill_for_processes_that_stay() {
    let mut s = flying(params());
    s.handle(exited("coordinator", Exit::Code(0), 10.0));
    s.handle(safety(&[SafetyState::Landed; 3], 12.0));
    for n in ["planner-0", "planner-1", "planner-2", "bridge", "bridge-lander", "mocap"] {
        s.handle(exited(n, Exit::Code(0), 12.5));
    }
    assert!(s.handle(Event::Tick { at_s: 21.9 }).is_empty(), "recorder still finishing its file");
    assert_eq!(s.handle(Event::Tick { at_s: 22.1 }), [Action::Terminate(vec!["recorder".into()])]);
    assert!(s.handle(Event::Tick { at_s: 24.9 }).is_empty());
    assert_eq!(s.handle(Event::Tick { at_s: 25.1 }), [Action::KillRemaining(vec!["recorder".into()])]);
    let out = s.handle(exited("recorder", Exit::Signal(9), 25.2));
    assert_eq!(out, [Action::Finish]);
    assert!(s.faults().is_empty(), "an exit after stop is expected: {:?}", s.faults());
}

#[test]
fn a_launcher_error_lands_the_drones_before_anything_stops() {
    let mut s = flying(params());
    let out = s.handle(Event::LauncherError { what: "reading plan: the bus failed".into(), at_s: 5.0 });
    assert_eq!(out.iter().filter(|a| matches!(a, Action::Land(SafetyReason::ProcessFault))).count(), 1);
    assert!(!out.iter().any(|a| matches!(a, Action::Stop | Action::Kill(_) | Action::KillRemaining(_))), "{out:?}");
    assert_eq!(s.faults(), ["launcher failed: reading plan: the bus failed"]);
    finish(&mut s, 9.0);
}

#[test]
fn a_failed_emergency_is_reported_as_failed() {
    let mut s = flying(params());
    s.handle(Event::Signal { signal: Signal::Interrupt, at_s: 1.0 });
    s.handle(Event::Signal { signal: Signal::Interrupt, at_s: 1.1 });
    let out =
        s.handle(Event::EmergencyResult { result: Err("no answer from /all/emergency in 2 s".into()), at_s: 3.1 });
    assert!(matches!(&out[..], [Action::Fault { process, what }] if process == "emergency" && what.contains("FAILED")));
    assert!(matches!(s.emergency(), EmergencyState::Failed(_)));
}

#[test]
fn a_lander_leaving_cleanly_while_landing_is_no_fault_but_in_flight_it_is() {
    let mut s = flying(params());
    s.handle(exited("coordinator", Exit::Code(0), 10.0));
    s.handle(exited("bridge-lander", Exit::Code(0), 12.0));
    assert!(s.faults().is_empty(), "{:?}", s.faults());
    let mut s = flying(params());
    let out = s.handle(exited("bridge-lander", Exit::Code(0), 5.0));
    assert!(lands(&out, SafetyReason::ProcessFault), "the standby lander gone in flight: {out:?}");
    assert_eq!(s.faults(), ["bridge-lander died (exit code 0)"]);
}

#[test]
fn exactly_the_watchdog_is_not_hung_and_a_restarted_process_needs_two_beats_again() {
    let p = SupervisorParams { restart: RestartPolicy::Planners, ..watched() };
    let mut s = Supervisor::new(p);
    s.handle(Event::Started { name: "planner-0".into(), pid: 7, at_s: 0.0 });
    s.handle(Event::Heartbeat { pid: 7, at_s: 0.0 });
    s.handle(Event::Heartbeat { pid: 7, at_s: 0.2 });
    assert!(s.handle(Event::Tick { at_s: 2.2 }).is_empty(), "2.0 s silent: not hung yet");
    let out = s.handle(Event::Tick { at_s: 2.21 });
    assert!(out.contains(&Action::Kill("planner-0".into())), "{out:?}");
    let out = s.handle(Event::Tick { at_s: 2.8 });
    assert!(out.contains(&Action::Restart("planner-0".into())), "{out:?}");
    s.handle(Event::Started { name: "planner-0".into(), pid: 8, at_s: 2.8 });
    s.handle(Event::Heartbeat { pid: 8, at_s: 2.9 });
    assert!(s.handle(Event::Tick { at_s: 60.0 }).is_empty(), "one beat after the restart: not watched yet");
    // the old pid's beats are not the new process's
    s.handle(Event::Heartbeat { pid: 7, at_s: 60.1 });
    assert!(s.handle(Event::Tick { at_s: 120.0 }).is_empty());
}

#[test]
fn the_landing_wait_is_the_bridges_own_limit_plus_5_s() {
    assert_eq!(watched().land_wait_s, 35.0);
}
