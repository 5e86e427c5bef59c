//! The chaos verdict ([`judge`]) on made-up rows: what must pass passes, and each way a
//! case can go wrong fails it with its reason.

use super::*;

const S: u64 = 1_000_000_000;
const MS: u64 = 1_000_000;

fn case(name: &str) -> Case {
    cases().into_iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no case {name}"))
}

fn limits() -> Limits {
    Limits::of(&RunConfig::default())
}

/// A run of `case` on 4 drones that did everything right: the fault at 10 s, the last
/// plan and mocap state at 9.95 s, every concerned drone held at 10.3 s and began landing
/// `landing_after_cause_s` after its rule's cause for the rule's reason, the others landed at the end
/// for `run-end`, all down 2 s after the fault, 0.8 m apart, exit 1 naming the fault.
fn good(case: &Case, landing_after_cause_s: f64) -> Observed {
    let mut seen = Observed::new(4);
    let cause = 10 * S - 50 * MS;
    seen.fault_ns = Some(10 * S);
    seen.down_ns = Some(12 * S);
    seen.all_down_at_end = true;
    seen.min_separation_m = 0.8;
    seen.exit_code = Some(if case.absorbed { 0 } else { 1 });
    seen.output = format!("launch: ... {} ...", case.expect);
    seen.mcap = Ok("python mcap: 1000 messages".to_string());
    seen.last_plan_ns = Some(cause);
    seen.last_mocap_ns = Some(cause);
    seen.last_fresh_pose_ns = Some(cause);
    seen.failed_plan_ns = Some(cause);
    let rule = case.rule.expect("a case with a rule");
    let cause = seen.since_ns(rule.after).expect("the cause");
    let landing = cause + (landing_after_cause_s * 1e9) as u64;
    for (i, d) in seen.drones.iter_mut().enumerate() {
        if case.agent.is_none_or(|a| a == i) {
            if rule.holds_first {
                d.hold = Some((10 * S + 300 * MS, rule.reason.to_string()));
            }
            d.landing = Some((landing, rule.reason.to_string()));
        } else {
            d.landing = Some((20 * S, "run-end".to_string()));
        }
    }
    seen
}

fn verdict(case: &Case, seen: &Observed) -> Row {
    judge(case, case.bound_s, &limits(), seen)
}

/// `row` failed, and one of its reasons contains `text`.
fn fails_for(row: &Row, text: &str) {
    assert!(!row.pass, "{} passed: {row:#?}", row.case);
    assert!(row.why.iter().chain(&row.late).any(|w| w.contains(text)), "{}: no {text:?} in {:?}", row.case, row.why);
}

#[test]
fn a_case_that_did_everything_right_passes() {
    for (name, wait) in [
        ("coordinator-sigstop", 1.5),
        ("mocap-sigstop", 1.5),
        ("planner-sigkill", 3.0),
        ("planner-sigstop", 3.0),
        ("natnet-untracked", 1.5),
        ("natnet-frozen", 1.5),
        ("coordinator-sigkill", 0.1),
        ("recorder-sigstop", 2.1),
        ("crazyswarm2-server-exits", 0.9),
    ] {
        let c = case(name);
        let row = verdict(&c, &good(&c, wait + 0.02));
        assert!(row.pass, "{name}: {:?}", row.why);
        assert!(row.named && row.all_down_at_end);
        assert_eq!(row.down_after_s, Some(2.0));
        assert!(row.rule_wait_s.is_some_and(|w| (w - wait - 0.02).abs() < 1e-6), "{name}: {row:#?}");
        assert_eq!(row.reasons.len(), 4);
    }
}

#[test]
fn a_hung_coordinator_landed_by_the_launcher_instead_of_the_bridge_fails() {
    let c = case("coordinator-sigstop");
    let mut seen = good(&c, 2.05);
    for d in &mut seen.drones {
        d.landing.as_mut().expect("landing").1 = "process-fault".to_string();
    }
    let row = verdict(&c, &seen);
    fails_for(&row, "landed for process-fault, expected plan-stale");
    assert_eq!(row.reasons[0].as_deref(), Some("process-fault"));
}

#[test]
fn a_landing_before_the_rules_wait_fails() {
    let c = case("coordinator-sigstop");
    fails_for(&verdict(&c, &good(&c, 1.2)), "before the rule's 1.5 s");
    // one lost message of slack (50 ms), not more
    assert!(verdict(&c, &good(&c, 1.46)).pass);
    fails_for(&verdict(&c, &good(&c, 1.44)), "before the rule's 1.5 s");
    let p = case("planner-sigkill");
    fails_for(&verdict(&p, &good(&p, 2.5)), "before the rule's 3 s");
}

#[test]
fn a_landing_without_the_hold_first_fails() {
    let c = case("mocap-sigstop");
    let mut seen = good(&c, 1.5);
    seen.drones[2].hold = None;
    fails_for(&verdict(&c, &seen), "drone 2 landed without holding first");
    seen.drones[2].hold = Some((10 * S, "plan-stale".to_string()));
    fails_for(&verdict(&c, &seen), "drone 2 held for plan-stale before landing, expected mocap-silent");
}

#[test]
fn a_failed_planners_drone_landed_at_the_run_end_fails() {
    // the escape the old stack test allowed: the planner-failed landing never fired
    let c = case("planner-sigkill");
    let mut seen = good(&c, 3.0);
    seen.drones[FAULTED_AGENT].landing = Some((20 * S, "run-end".to_string()));
    fails_for(&verdict(&c, &seen), "drone 1 landed for run-end, expected planner-failed");
    seen.drones[FAULTED_AGENT].landing = None;
    fails_for(&verdict(&c, &seen), "drone 1: no landing in bridge/safety");
}

#[test]
fn landing_every_drone_for_one_drones_fault_fails() {
    for name in ["planner-sigstop", "natnet-untracked"] {
        let c = case(name);
        let mut seen = good(&c, 3.0);
        let faulted = seen.drones[FAULTED_AGENT].clone();
        seen.drones = vec![faulted; 4];
        let row = verdict(&c, &seen);
        fails_for(&row, "drone 0 landed for");
        fails_for(&row, "the others fly on");
    }
}

#[test]
fn a_fault_never_injected_or_drones_never_down_fail() {
    let c = case("mocap-sigkill");
    let mut seen = good(&c, 0.1);
    seen.down_ns = None;
    fails_for(&verdict(&c, &seen), "never reached the ground");
    seen.down_ns = Some(10 * S + 3100 * MS);
    let row = verdict(&c, &seen);
    fails_for(&row, "down after 3.10 s > bound 3.0 s");
    assert!(row.why.is_empty(), "late is the only failure, apart: {:?}", row.why);
    assert_eq!(row.late.as_deref(), Some("down after 3.10 s > bound 3.0 s"));
    seen.fault_ns = None;
    fails_for(&verdict(&c, &seen), "the fault was never injected");
}

#[test]
fn separation_exit_code_message_and_recording_are_each_checked() {
    let c = case("recorder-sigkill");
    let base = good(&c, 0.1);
    let mut seen = base.clone();
    seen.min_separation_m = 0.2;
    fails_for(&verdict(&c, &seen), "separation 0.200 m < 0.25 m");
    let mut seen = base.clone();
    seen.exit_code = Some(0);
    fails_for(&verdict(&c, &seen), "expected non-zero");
    seen.exit_code = None;
    fails_for(&verdict(&c, &seen), "expected non-zero");
    let mut seen = base.clone();
    seen.output = "launch: mocap died".to_string();
    let row = verdict(&c, &seen);
    fails_for(&row, "does not name \"recorder died\"");
    assert!(!row.named);
    let mut seen = base.clone();
    seen.mcap = Err("no footer".to_string());
    fails_for(&verdict(&c, &seen), "recording: no footer");
    let mut seen = base;
    seen.all_down_at_end = false;
    fails_for(&verdict(&c, &seen), "not every drone on the ground at the end");
}

#[test]
fn an_absorbed_fault_must_end_the_run_normally() {
    let c = case("natnet-garbage");
    let mut seen = good(&c, 0.0);
    seen.fault_ns = None; // nothing is injected at one instant: garbage from the start
    seen.down_ns = None;
    for d in &mut seen.drones {
        d.landing = Some((20 * S, "run-end".to_string()));
    }
    assert!(verdict(&c, &seen).pass, "{:?}", verdict(&c, &seen).why);
    seen.exit_code = Some(1);
    fails_for(&verdict(&c, &seen), "expected 0");
    seen.exit_code = Some(0);
    seen.drones[3].landing = Some((20 * S, "mocap-silent".to_string()));
    fails_for(&verdict(&c, &seen), "drone 3 landed for mocap-silent, expected run-end");
}

#[test]
fn a_rule_whose_cause_was_never_seen_fails() {
    let c = case("planner-sigkill");
    let mut seen = good(&c, 3.0);
    seen.failed_plan_ns = None;
    fails_for(&verdict(&c, &seen), "PlannerFailed: its time was never seen");
}

#[test]
fn the_safety_timeline_keeps_the_hold_before_the_first_landing() {
    let mut d = DroneSafety::default();
    let fault = Some(10 * S);
    d.on_report(SafetyState::Hold, "plan-stale", 5 * S, fault); // before the fault: not its
    assert_eq!(d.hold, None);
    d.on_report(SafetyState::Hold, "state-invalid", 10 * S + 300 * MS, fault);
    d.on_report(SafetyState::Hold, "mocap-stale", 10 * S + 400 * MS, fault);
    assert_eq!(d.hold, Some((10 * S + 400 * MS, "mocap-stale".to_string())), "the hold in effect");
    d.on_report(SafetyState::Landing, "mocap-stale", 11 * S, fault);
    d.on_report(SafetyState::Landed, "mocap-stale", 12 * S, fault);
    d.on_report(SafetyState::Landing, "run-end", 13 * S, fault);
    assert_eq!(d.landing, Some((11 * S, "mocap-stale".to_string())), "the first landing");
    // a drone that resumed after its hold did not hold for its landing
    let mut d = DroneSafety::default();
    d.on_report(SafetyState::Hold, "plan-stale", 10 * S + 300 * MS, fault);
    d.on_report(SafetyState::Flying, "none", 10 * S + 900 * MS, fault);
    d.on_report(SafetyState::Landing, "run-end", 20 * S, fault);
    assert_eq!(d.hold, None);
}

#[test]
fn every_case_but_the_bridges_own_has_a_rule() {
    for c in cases() {
        let bridge = c.name.starts_with("bridge-");
        assert_eq!(c.rule.is_none(), bridge, "{}", c.name);
        assert_eq!(c.others.is_some(), c.agent.is_some(), "{}", c.name);
    }
}
