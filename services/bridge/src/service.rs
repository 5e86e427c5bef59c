//! The `brswarm-bridge` process: the bridge core on the bus.

use std::time::{Duration, Instant};

use brswarm_config::{BridgeBackend, RunConfig};
use brswarm_msgs::{
    BridgeSetpoints, Control, MocapState, Plan, ProcessKind, SafetyReason, SimTruth, monotonic_ns, topic,
};
use brswarm_service::{HEARTBEAT_PERIOD, ServiceArgs, ServiceContext};
use iceoryx2::prelude::CallbackProgression;

use crate::{
    Backend, BackendError, Bridge, BridgeError, BridgeParams, BridgeState, Crazyswarm2Backend, DryRunBackend,
    LAND_TIMEOUT_S, SimBackend, fill_truth, truth_every_steps,
};

/// The bridge's node name on the bus.
pub const PROCESS_NAME: &str = "bridge";
/// How long the service stays on the bus after its last messages, so that readers get
/// them (iceoryx2 drops a departed publisher's unread samples).
pub const EXIT_LINGER: Duration = Duration::from_millis(200);

/// The backend `config.bridge.backend` names: `sim` ([`SimBackend`]) or `crazyswarm2`
/// ([`Crazyswarm2Backend`]; with `bridge.dry_run` the [`DryRunBackend`]). Connecting to
/// Crazyswarm2 waits up to `bridge.server_timeout_s` for the server.
pub fn make_backend(config: &RunConfig) -> Result<Box<dyn Backend>, BackendError> {
    match config.bridge.backend {
        BridgeBackend::Sim => Ok(Box::new(SimBackend::from_config(config)?)),
        BridgeBackend::Crazyswarm2 if config.bridge.dry_run => Ok(Box::new(DryRunBackend::new(
            SimBackend::from_config(config)?,
            Crazyswarm2Backend::from_config(config)?,
            config.bridge.takeoff_height_m,
        )?)),
        BridgeBackend::Crazyswarm2 => Ok(Box::new(Crazyswarm2Backend::from_config(config)?)),
    }
}

/// Runs the bridge service until it is told to stop (`control` Stop, SIGINT or
/// SIGTERM), then lands every drone and returns `Ok` once all are down.
///
/// Subscribes to `plan` and `control`, publishes `bridge/setpoints` every setpoint
/// period, `sim/truth` every [`truth_every_steps`] simulation steps (sim backend) and a
/// `health` heartbeat (kind `Bridge`, message = [`Bridge::status_message`], e.g.
/// `"flying: tracking 6"`, `"landing: landing 6"`, `"landed: landed 6"`). Sleeps on a
/// WaitSet between deadlines (no busy polling). At start it takes off drones that are
/// on the floor (real ones). A second signal while landing calls the backend's
/// emergency stop and aborts with [`BridgeError::Interrupted`]. Once landed it publishes the final truth and
/// heartbeat and stays [`EXIT_LINGER`] on the bus before returning.
pub fn run(args: &ServiceArgs) -> Result<(), BridgeError> {
    let mut ctx = ServiceContext::start(ProcessKind::Bridge, PROCESS_NAME, None, args)?;
    let backend = match make_backend(&ctx.config) {
        Ok(b) => b,
        Err(e) => {
            ctx.report_error(&e)?;
            return Err(e.into());
        }
    };
    let params = BridgeParams::from_config(&ctx.config);
    run_with(&mut ctx, backend, params)
}

/// The *lander*: a bridge started by the launcher after the bridge died or hung, to land
/// every drone from its last known position `positions_m` (m, one per agent).
///
/// Sim backend: simulated drones hovering at `positions_m` (the dead bridge's drones,
/// from its last `sim/truth`), landed at once and recorded. Crazyswarm2 backend: connects,
/// takes every robot as airborne at `positions_m`, and lands it. Node name
/// `bridge-lander`; reason `process-fault`.
pub fn run_lander(args: &ServiceArgs, positions_m: &[nalgebra::Vector3<f64>]) -> Result<(), BridgeError> {
    let mut ctx = ServiceContext::start(ProcessKind::Bridge, LANDER_NAME, None, args)?;
    let mut params = BridgeParams::from_config(&ctx.config);
    if positions_m.len() != params.starts.len() {
        let e = BridgeError::AgentCount {
            backend: "lander",
            config: params.starts.len(),
            backend_agents: positions_m.len(),
        };
        ctx.report_error(&e)?;
        return Err(e);
    }
    params.starts = positions_m.to_vec();
    let backend: Box<dyn Backend> = match ctx.config.bridge.backend {
        BridgeBackend::Sim => {
            Box::new(SimBackend::new(crate::SimDroneParams::from_config(&ctx.config), positions_m, ctx.config.seed())?)
        }
        BridgeBackend::Crazyswarm2 => match make_backend(&ctx.config) {
            Ok(mut b) => {
                for (agent, p) in positions_m.iter().enumerate() {
                    b.assume_airborne(agent, *p)?;
                }
                b
            }
            Err(e) => {
                ctx.report_error(&e)?;
                return Err(e.into());
            }
        },
    };
    run_landing(&mut ctx, backend, params, Some(SafetyReason::ProcessFault))
}

/// The lander's node name on the bus.
pub const LANDER_NAME: &str = "bridge-lander";

/// [`run`] with a given backend and parameters (tests, other backends).
pub fn run_with<B: Backend>(ctx: &mut ServiceContext, backend: B, params: BridgeParams) -> Result<(), BridgeError> {
    run_landing(ctx, backend, params, None)
}

/// [`run_with`], landing every drone at once for `land_now` when given (the lander).
fn run_landing<B: Backend>(
    ctx: &mut ServiceContext,
    backend: B,
    params: BridgeParams,
    land_now: Option<SafetyReason>,
) -> Result<(), BridgeError> {
    let sim_rate_hz = ctx.config.bridge.sim_rate_hz;
    let epoch_ns = monotonic_ns();
    let period_ns = ((1e9 / params.setpoint_hz).round() as u64).max(1);
    let mut bridge = Bridge::new(backend, params, epoch_ns)?;
    // Drones on the floor (real ones) take off now; the sim's start in the air.
    bridge.take_off_waiting()?;

    let plans = ctx.bus.subscriber(topic::PLAN)?;
    let mocap = ctx.bus.subscriber(topic::MOCAP_STATE)?;
    let controls = ctx.bus.subscriber(topic::CONTROL)?;
    let safety_pub = ctx.bus.publisher(topic::BRIDGE_SAFETY)?;
    let truth_pub = ctx.bus.publisher(topic::SIM_TRUTH)?;
    let setpoints_pub = ctx.bus.publisher(topic::BRIDGE_SETPOINTS)?;
    let waitset = ctx.bus.waitset()?;
    let _plan_guard = plans.attach(&waitset)?;
    let _control_guard = controls.attach(&waitset)?;
    let _mocap_guard = mocap.attach(&waitset)?;
    let mut last_safety: Option<Instant> = None;

    let truth_every = truth_every_steps(sim_rate_hz);
    let step_ns = 1e9 / sim_rate_hz;
    let mut next_truth_step = 0u64;
    let mut next_setpoint_ns = epoch_ns;
    let mut truth = SimTruth::ZERO;
    let mut setpoints = BridgeSetpoints::ZERO;
    let mut commands: Vec<Control> = Vec::new();
    let mut landing_since_ns: Option<u64> = None;
    let mut last_status: Option<Instant> = None;
    let mut publish_errors = 0u64;
    let mut deadline_misses = 0u64;
    if let Some(reason) = land_now {
        bridge.land_all(reason, 0.0);
        landing_since_ns = Some(epoch_ns);
    }

    loop {
        let now = monotonic_ns();
        mocap.drain_with(|m: &MocapState| bridge.on_mocap(m, now))?;
        plans.drain_with(|plan: &Plan| {
            bridge.on_plan(plan, now);
        })?;
        commands.clear();
        controls.drain_into(&mut commands)?;
        for c in &commands {
            if let Err(e) = bridge.on_control(c, now) {
                // The modes changed already (a refused emergency still stops streaming).
                publish_errors += 1;
                eprintln!("bridge: command {:?}: {e}", c.command());
            }
        }
        if landing_since_ns.is_none() && ctx.should_stop()? {
            let reason = if ctx.shutdown.is_requested() { SafetyReason::Operator } else { SafetyReason::RunEnd };
            bridge.land_all(reason, bridge.time_s(now));
            landing_since_ns = Some(now);
        }
        bridge.poll(now)?;
        if bridge.safety().changed != 0 || last_safety.is_none_or(|t| t.elapsed() >= HEARTBEAT_PERIOD) {
            let mut report = bridge.take_safety();
            report.header = ctx.bus.header(bridge.cycle());
            if safety_pub.publish(&report).is_err() {
                publish_errors += 1;
            }
            last_safety = Some(Instant::now());
        }

        if let Some(step) = bridge.backend().sim_step()
            && step >= next_truth_step
        {
            truth.header = ctx.bus.header(bridge.cycle());
            fill_truth(bridge.backend(), &mut truth);
            if truth_pub.publish(&truth).is_err() {
                publish_errors += 1;
            }
            next_truth_step = (step / truth_every + 1) * truth_every;
        }

        if now >= next_setpoint_ns {
            setpoints.header = ctx.bus.header(bridge.cycle());
            bridge.tick(now, &mut setpoints)?;
            if setpoints_pub.publish(&setpoints).is_err() {
                publish_errors += 1;
            }
            next_setpoint_ns += period_ns;
            if now >= next_setpoint_ns {
                deadline_misses += 1;
                next_setpoint_ns = now + period_ns;
            }
        }

        let done = landing_since_ns.is_some() && bridge.state() == BridgeState::Landed;
        if done {
            // The touchdown state, even if it fell between two truth periods.
            truth.header = ctx.bus.header(bridge.cycle());
            if fill_truth(bridge.backend(), &mut truth) && truth_pub.publish(&truth).is_err() {
                publish_errors += 1;
            }
        }
        if done || last_status.is_none_or(|t| t.elapsed() >= HEARTBEAT_PERIOD) {
            let status = bridge.status_message();
            let health = ctx.health_mut();
            health.header.cycle = bridge.cycle();
            health.errors = bridge.errors() + publish_errors;
            health.deadline_misses = deadline_misses;
            health.set_message(&status);
            ctx.beat_now()?;
            last_status = Some(Instant::now());
        }
        if let Some(since) = landing_since_ns {
            if done {
                std::thread::sleep(EXIT_LINGER);
                return Ok(());
            }
            let still_flying = bridge.airborne_count();
            if ctx.shutdown.signals() >= 2 {
                // Second ctrl-c: motors off.
                let emergency = bridge.emergency(bridge.time_s(now));
                let mut report = bridge.take_safety();
                report.header = ctx.bus.header(bridge.cycle());
                let _ = safety_pub.publish(&report);
                std::thread::sleep(EXIT_LINGER);
                let emergency = match emergency {
                    Err(BridgeError::Backend(e)) => Some(e),
                    _ => None,
                };
                return Err(BridgeError::Interrupted { still_flying, emergency });
            }
            if now.saturating_sub(since) as f64 * 1e-9 > LAND_TIMEOUT_S {
                return Err(BridgeError::LandTimeout { timeout_s: LAND_TIMEOUT_S, still_flying });
            }
        }

        let mut wake_ns = next_setpoint_ns.min(now + HEARTBEAT_PERIOD.as_nanos() as u64);
        if bridge.backend().sim_step().is_some() {
            wake_ns = wake_ns.min(epoch_ns + (next_truth_step as f64 * step_ns) as u64);
        }
        let timeout = Duration::from_nanos(wake_ns.saturating_sub(monotonic_ns()));
        if !timeout.is_zero() {
            waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, timeout)?;
        }
    }
}
