//! The bridge (sim backend) and the mocap (sim source) on a real iceoryx2 bus, as
//! threads of this test: a plan goes in, `mocap/state` follows it, Stop lands and ends both.

use std::thread;
use std::time::Duration;

use brswarm_e2e::{TestRun, install_signal_handler, wait_for};
use brswarm_msgs::{Bus, Command, Control, Health, MocapState, Plan, ProcessKind, topic};
use nalgebra::Vector3;

const CONFIG: &str = "[scenario]\nagents = 2\ndiameter_m = 2.0\n\n[mocap]\nlatency_ms = 5.0\nnoise_m = 0.001\n";
const SPEED_MPS: f64 = 0.5;

/// A plan from `state`: agent 0 flies +y at 0.5 m/s from where it is, keeping its start's
/// x and z (as a planner heading for a goal would); agent 1 hovers at its start.
fn plan_from(bus: &Bus, cycle: u64, state: &MocapState, starts: &[Vector3<f64>; 2]) -> Plan {
    let mut plan = Plan { header: bus.header(cycle), n_agents: 2, horizon: 10, ..Plan::ZERO };
    plan.snapshot_mono_ns = state.header.mono_ns;
    for (agent, start) in starts.iter().enumerate() {
        let v = if agent == 0 { Vector3::new(0.0, SPEED_MPS, 0.0) } else { Vector3::zeros() };
        let p = Vector3::new(start.x, state.position_m[agent][1], start.z);
        plan.state_valid[agent] = state.valid[agent]; // the bridge ignores plans from invalid states
        for k in 0..10 {
            plan.actions[agent].actions[k] = v.into();
            plan.trajectories[agent].points[k] = (p + v * (0.2 * (k + 1) as f64)).into();
        }
    }
    plan
}

#[test]
fn mocap_follows_a_plan_flown_by_the_sim_bridge_and_stop_lands() {
    install_signal_handler();
    let run = TestRun::new("test-bridge-fly");
    let args = run.args(&run.write_config(CONFIG), &[]);

    let bus = Bus::open(&run.id, "test-coordinator").expect("bus");
    let states = bus.subscriber(topic::MOCAP_STATE).expect("sub");
    let truths = bus.subscriber(topic::SIM_TRUTH).expect("sub");
    let setpoints = bus.subscriber(topic::BRIDGE_SETPOINTS).expect("sub");
    let health = bus.subscriber(topic::HEALTH).expect("sub");
    let plans = bus.publisher(topic::PLAN).expect("pub");
    let control = bus.publisher(topic::CONTROL).expect("pub");

    let bridge_args = args.clone();
    let bridge = thread::spawn(move || brswarm_bridge::run(&bridge_args));
    let mocap = thread::spawn(move || brswarm_mocap::run(&args));

    // Both drones are tracked at their starts (±1, 0, 0.3).
    let first = wait_for(&states, Duration::from_secs(10), |s| s.valid[0] && s.valid[1]).expect("mocap tracks both");
    assert_eq!(first.n_agents, 2);
    let start0 = Vector3::from(first.position_m[0]);
    let start1 = Vector3::from(first.position_m[1]);
    assert!((start0 - Vector3::new(1.0, 0.0, 0.3)).norm() < 0.05, "{start0:?}");
    assert!((start1 - Vector3::new(-1.0, 0.0, 0.3)).norm() < 0.05, "{start1:?}");

    // 2 s of plans at 10 Hz, each from the latest mocap state.
    let mut latest = first;
    let mut velocities = Vec::new();
    let mut true_velocities = Vec::new();
    let mut first_plan_ns = None;
    let _ = truths.drain().expect("drain");
    for cycle in 1..=20 {
        for s in states.drain().expect("drain") {
            if cycle > 15 && s.valid[0] {
                velocities.push(Vector3::from(s.velocity_m_s[0]));
            }
            latest = s;
        }
        for t in truths.drain().expect("drain") {
            if cycle > 15 && t.valid[0] {
                true_velocities.push(Vector3::from(t.velocity_m_s[0]));
            }
        }
        let plan = plan_from(&bus, cycle, &latest, &[start0, start1]);
        first_plan_ns.get_or_insert(plan.header.mono_ns);
        plans.publish(&plan).expect("publish plan");
        thread::sleep(Duration::from_millis(100));
    }
    let end = wait_for(&states, Duration::from_secs(1), |s| s.valid[0] && s.valid[1]).expect("still tracked");
    let moved0 = Vector3::from(end.position_m[0]) - start0;
    let moved1 = Vector3::from(end.position_m[1]) - start1;
    // At 0.5 m/s from the first plan to the last state: no farther than that, from the
    // messages' own timestamps (a loaded machine stretches the 20 sleeps of 100 ms, and
    // the flight with them), and at least 0.6 m of the 1 m of 2 s (the speed-up lags).
    // (the sim's 2 mm-per-step disturbance makes the drones jitter by ≈ 1 cm)
    let flown_s = end.header.mono_ns.saturating_sub(first_plan_ns.expect("a plan")) as f64 * 1e-9;
    assert!(moved0.y > 0.6, "agent 0 moved {moved0:?} (0.5 m/s for 2 s)");
    assert!(moved0.y < SPEED_MPS * flown_s + 0.05, "agent 0 moved {moved0:?} in {flown_s:.2} s at {SPEED_MPS} m/s");
    assert!(moved0.x.abs() < 0.05 && moved0.z.abs() < 0.05, "agent 0 left its line: {moved0:?}");
    assert!(moved1.norm() < 0.05, "agent 1 drifted {moved1:?}");
    assert!(velocities.len() > 20, "{} states in the last 0.5 s", velocities.len());
    // the estimate against the simulated drone's true velocity over the same cycles (not
    // against the plan's 0.5 m/s: how closely the drone flew it is the machine's timing)
    assert!(true_velocities.len() > 20, "{} truths in the last 0.5 s", true_velocities.len());
    let mean_v = velocities.iter().sum::<Vector3<f64>>() / velocities.len() as f64;
    let true_v = true_velocities.iter().sum::<Vector3<f64>>() / true_velocities.len() as f64;
    assert!((mean_v - true_v).norm() < 0.1, "agent 0 mean velocity estimate {mean_v:?}, true {true_v:?}");
    assert!(true_v.y > 0.25, "agent 0 flew its plan: {true_v:?}");
    assert_eq!(end.header.cycle, 20, "mocap/state carries the latest plan cycle");

    let sent = setpoints.latest().expect("latest").expect("bridge/setpoints flows");
    assert!(sent.sent[0] && sent.sent[1], "{:?}", &sent.sent[..2]);
    assert!((sent.velocity_m_s[0][1] - SPEED_MPS).abs() < 0.1, "{:?}", sent.velocity_m_s[0]);
    let is_bridge = |h: &Health| h.kind() == Ok(ProcessKind::Bridge);
    wait_for(&health, Duration::from_secs(2), |h| is_bridge(h) && h.message() == "flying: tracking 2")
        .expect("a bridge heartbeat while tracking");
    let _ = truths.drain().expect("drain");

    // Stop: the bridge lands both drones, then both services exit cleanly.
    control.publish(&Control::new(bus.header(0), 1, Command::Stop)).expect("publish stop");
    // (read while the bridge runs: a publisher's unread samples may go with it)
    let (mut landing, mut beats) = (Vec::new(), Vec::new());
    while !bridge.is_finished() {
        landing.extend(truths.wait(Duration::from_millis(20)).expect("wait"));
        beats.extend(health.drain().expect("drain"));
    }
    let bridge = bridge.join().expect("bridge thread");
    assert!(bridge.is_ok(), "{bridge:?}");
    let mocap = mocap.join().expect("mocap thread");
    assert!(mocap.is_ok(), "{mocap:?}");
    assert!(landing.len() > 50, "{} truths while landing", landing.len());
    let last = landing.last().expect("truth while landing");
    assert!(last.position_m[0][2].abs() < 1e-9 && last.position_m[1][2].abs() < 1e-9, "{:?}", &last.position_m[..2]);
    let messages: Vec<String> = beats.iter().filter(|h| is_bridge(h)).map(|h| h.message().to_string()).collect();
    assert_eq!(messages.last().map(String::as_str), Some("landed: landed 2"), "{messages:?}");
    assert!(messages.iter().any(|m| m.starts_with("landing")), "{messages:?}");
}
