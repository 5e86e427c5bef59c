//! The take-over rule, row by row (`docs/safety.md`, "The standby lander").

use super::*;
use brswarm_msgs::SafetyReason;

/// A report of `states` (one per agent).
fn report(states: &[SafetyState]) -> SafetyReport {
    let mut r = SafetyReport { n_agents: states.len() as u32, ..SafetyReport::ZERO };
    for (i, s) in states.iter().enumerate() {
        r.set(i, *s, SafetyReason::None, 1);
    }
    r
}

/// A standby watching a bridge (pid 77) that streamed every 20 ms up to `last_s` and
/// reported `states`.
fn streamed_until(last_s: f64, states: &[SafetyState]) -> Takeover {
    let mut t = Takeover::new(states.len(), 0.0);
    t.on_bridge_health(77);
    t.on_safety(&report(states));
    let mut s = 1.0;
    while s <= last_s + 1e-9 {
        t.on_setpoints(s);
        assert_eq!(t.decide(s + 0.01), StandbyAction::StandBy, "streaming at {s}");
        s += 0.02;
    }
    t.on_setpoints(last_s);
    t
}

fn take_over(a: StandbyAction) -> (Option<u32>, Vec<usize>, f64) {
    match a {
        StandbyAction::TakeOver { fence_pid, land, silent_s } => (fence_pid, land, silent_s),
        other => panic!("expected a take-over, got {other:?}"),
    }
}

use SafetyState::{Emergency, Flying, Hold, Landed, Landing};

#[test]
fn silence_of_the_setpoints_for_the_limit_takes_over_and_fences_the_bridge() {
    let mut t = streamed_until(2.0, &[Flying, Flying, Hold]);
    assert_eq!(t.decide(2.0 + TAKEOVER_SILENCE_S - 0.001), StandbyAction::StandBy);
    let (pid, land, silent) = take_over(t.decide(2.0 + TAKEOVER_SILENCE_S));
    assert_eq!((pid, land), (Some(77), vec![0, 1, 2]));
    assert!((silent - TAKEOVER_SILENCE_S).abs() < 1e-9);
    // decided once
    assert_eq!(t.decide(3.0), StandbyAction::StandBy);
    const { assert!(TAKEOVER_SILENCE_S < 0.2, "inside the 200 ms of issue #22") };
}

#[test]
fn a_hung_bridge_is_taken_over_from_its_stream_even_while_its_pid_lives() {
    // SIGSTOP: no exit, no new setpoint, heartbeats stop too; the stream decides
    let mut t = streamed_until(5.0, &[Flying]);
    let (pid, land, _) = take_over(t.decide(5.2));
    assert_eq!((pid, land), (Some(77), vec![0]));
}

#[test]
fn a_killed_bridge_is_not_fenced_once_its_pid_is_gone() {
    let mut t = streamed_until(5.0, &[Flying, Flying]);
    t.on_bridge_exited();
    assert_eq!(t.decide(5.1), StandbyAction::StandBy, "within the silence limit");
    let (pid, land, _) = take_over(t.decide(5.16));
    assert_eq!((pid, land), (None, vec![0, 1]));
}

#[test]
fn drones_already_down_are_not_landed_and_a_landing_one_is_landed_again() {
    let mut t = streamed_until(2.0, &[Landed, Landing, Emergency, Flying]);
    let (_, land, _) = take_over(t.decide(2.5));
    assert_eq!(land, vec![1, 3]);
}

#[test]
fn a_bridge_that_landed_everyone_and_exited_needs_nothing() {
    let mut t = streamed_until(2.0, &[Flying, Flying]);
    t.on_safety(&report(&[Landed, Emergency]));
    // it lingers on the bus without streaming: no take-over
    assert_eq!(t.decide(2.5), StandbyAction::StandBy);
    t.on_bridge_exited();
    assert_eq!(t.decide(2.6), StandbyAction::Exit(StandbyEnd::BridgeLanded));
    assert_eq!(t.decide(2.7), StandbyAction::StandBy, "decided once");
}

#[test]
fn a_bridge_that_exits_with_a_drone_up_is_taken_over() {
    let mut t = streamed_until(2.0, &[Landed, Landing]);
    t.on_bridge_exited();
    let (pid, land, _) = take_over(t.decide(2.2));
    assert_eq!((pid, land), (None, vec![1]));
}

#[test]
fn a_bridge_that_never_streamed_leaves_nothing_to_land() {
    let mut t = Takeover::new(2, 0.0);
    t.on_bridge_health(77);
    t.on_safety(&report(&[Flying, Flying]));
    assert_eq!(t.decide(30.0), StandbyAction::StandBy, "still connecting");
    t.on_bridge_exited();
    assert_eq!(t.decide(30.1), StandbyAction::Exit(StandbyEnd::NothingFlew));
}

#[test]
fn no_safety_report_at_all_lands_every_drone() {
    let mut t = Takeover::new(3, 0.0);
    t.on_setpoints(1.0);
    let (pid, land, _) = take_over(t.decide(1.2));
    assert_eq!((pid, land), (None, vec![0, 1, 2]));
}

#[test]
fn a_flying_drone_still_on_the_floor_is_left_alone_but_a_hovering_one_is_landed() {
    let mut t = streamed_until(2.0, &[Flying, Flying]);
    for k in 0..=40 {
        let s = 1.6 + 0.01 * k as f64;
        t.on_pose(0, Vector3::new(0.0, 0.0, 0.01), s); // on the floor, never took off
        t.on_pose(1, Vector3::new(1.0, 0.0, 0.30), s); // hovering
    }
    let (_, land, _) = take_over(t.decide(2.3));
    assert_eq!(land, vec![1]);
    // a drone in hold on the floor is landed all the same (its state says it was up)
    let mut t = streamed_until(2.0, &[Hold]);
    for k in 0..=40 {
        t.on_pose(0, Vector3::new(0.0, 0.0, 0.01), 1.6 + 0.01 * k as f64);
    }
    assert_eq!(take_over(t.decide(2.3)).1, vec![0]);
}

#[test]
fn asked_to_finish_it_waits_for_the_bridge_and_still_takes_over_a_silent_one() {
    // SIGTERM: the bridge lands everyone, then exits
    let mut t = streamed_until(2.0, &[Flying, Flying]);
    t.on_finish(FinishCause::Signal, 2.0);
    t.on_finish(FinishCause::Stop, 2.1);
    assert_eq!(t.finish(), Some(FinishCause::Signal), "the first request counts");
    t.on_safety(&report(&[Landing, Landing]));
    t.on_setpoints(2.1);
    assert_eq!(t.decide(2.12), StandbyAction::StandBy);
    t.on_safety(&report(&[Landed, Landed]));
    t.on_bridge_exited();
    assert_eq!(t.decide(4.0), StandbyAction::Exit(StandbyEnd::BridgeLanded));
    // the bridge dies while landing after the finish request: take over
    let mut t = streamed_until(2.0, &[Landing, Landed]);
    t.on_finish(FinishCause::Stop, 1.9);
    assert_eq!(take_over(t.decide(2.2)).1, vec![0]);
    // a bridge that streams on without ever landing: give up after the bound
    let mut t = streamed_until(2.0, &[Flying]);
    t.on_finish(FinishCause::Signal, 2.0);
    let mut s = 2.0;
    while s < 2.0 + FINISH_WAIT_S {
        t.on_setpoints(s);
        assert_eq!(t.decide(s), StandbyAction::StandBy, "{s}");
        s += 0.5;
    }
    t.on_setpoints(2.0 + FINISH_WAIT_S + 0.01);
    assert_eq!(t.decide(2.0 + FINISH_WAIT_S + 0.02), StandbyAction::Exit(StandbyEnd::GaveUp));
}

#[test]
fn setpoints_seen_out_of_order_keep_the_newest() {
    let mut t = streamed_until(2.0, &[Flying]);
    t.on_setpoints(1.5);
    assert_eq!(t.decide(2.1), StandbyAction::StandBy);
    assert!(matches!(t.decide(2.2), StandbyAction::TakeOver { .. }));
}
