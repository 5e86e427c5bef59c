//! Each phase of the bridge's run loop on a real bus (iceoryx2) with simulated drones.

use brswarm_msgs::{Command, ProcessKind};
use brswarm_test_kit::TestRun;

use super::*;
use crate::{BridgeParams, SimBackend};

/// Runs `f` on a bridge loop over simulated drones in a fresh run, with its ports.
fn with_loop(test: &str, f: impl FnOnce(&mut ServiceContext, &BridgePorts, RunLoop<SimBackend>)) {
    let run = TestRun::new(&format!("bridge-loop-{test}"));
    let config = run.write_config("[scenario]\nagents = 2\n");
    let mut ctx = ServiceContext::start(ProcessKind::Bridge, "bridge", None, &run.args(&config, &[])).expect("context");
    let backend = SimBackend::from_config(&ctx.config).expect("sim backend");
    let params = BridgeParams::from_config(&ctx.config);
    let setpoint_hz = params.setpoint_hz;
    let epoch = monotonic_ns();
    let bridge = Bridge::new(backend, params, epoch).expect("bridge");
    let ports = BridgePorts::open(&ctx.bus).expect("ports");
    let sim_rate_hz = ctx.config.bridge.sim_rate_hz;
    let run_loop = RunLoop::new(bridge, setpoint_hz, sim_rate_hz, epoch, None);
    f(&mut ctx, &ports, run_loop);
}

#[test]
fn a_stop_on_control_starts_the_landing_and_the_loop_ends_with_every_drone_down() {
    with_loop("stop", |ctx, ports, mut run_loop| {
        let now = monotonic_ns();
        run_loop.take_inputs(ctx, ports, now).expect("inputs");
        assert_eq!(run_loop.landing_since_ns, None, "flying until told otherwise");
        let control = ctx.bus.publisher(topic::CONTROL).expect("control");
        let stop = Control::new(ctx.bus.header(0), 1, Command::Stop).because(SafetyReason::RunEnd);
        control.publish(&stop).expect("stop");
        let now = monotonic_ns();
        run_loop.take_inputs(ctx, ports, now).expect("inputs");
        assert_eq!(run_loop.landing_since_ns, Some(now));
        let waitset = ctx.bus.waitset().expect("waitset");
        let _guards = ports.attach(&waitset).expect("attach");
        let truth = ctx.bus.subscriber(topic::SIM_TRUTH).expect("truth reader");
        run_loop.run(ctx, ports, &waitset).expect("landed");
        let last = truth.drain().expect("truth").pop().expect("the touchdown truth");
        for z in last.position_m[..2].iter().map(|p| p[2]) {
            assert!(z <= 0.05, "on the ground: z = {z} m");
        }
    });
}

#[test]
fn stream_sends_setpoints_on_their_period_and_counts_a_whole_period_late_as_a_miss() {
    with_loop("stream", |ctx, ports, mut run_loop| {
        let setpoints = ctx.bus.subscriber(topic::BRIDGE_SETPOINTS).expect("setpoints reader");
        let t0 = run_loop.next_setpoint_ns;
        run_loop.stream(ctx, ports, t0).expect("stream");
        assert_eq!(setpoints.drain().expect("setpoints").len(), 1, "due at the epoch");
        run_loop.stream(ctx, ports, t0 + 1).expect("stream");
        assert!(setpoints.drain().expect("setpoints").is_empty(), "not due again within the period");
        let late = t0 + 3 * run_loop.period_ns;
        run_loop.stream(ctx, ports, late).expect("stream");
        assert_eq!(setpoints.drain().expect("setpoints").len(), 1);
        assert_eq!(run_loop.deadline_misses, 1);
        assert_eq!(run_loop.next_setpoint_ns, late + run_loop.period_ns, "the period is re-anchored");
    });
}

#[test]
fn finish_goes_on_while_flying_and_fails_once_the_landing_takes_too_long() {
    with_loop("timeout", |ctx, ports, mut run_loop| {
        let now = monotonic_ns();
        assert!(run_loop.finish(ctx, ports, now, false).is_none(), "not landing: go on");
        run_loop.landing_since_ns = Some(now);
        assert!(run_loop.finish(ctx, ports, now, false).is_none(), "landing: go on");
        let late = now + ((LAND_TIMEOUT_S + 1.0) * 1e9) as u64;
        match run_loop.finish(ctx, ports, late, false) {
            Some(Err(BridgeError::LandTimeout { still_flying, .. })) => assert_eq!(still_flying, 2),
            other => panic!("expected a landing timeout, got {other:?}"),
        }
    });
}
