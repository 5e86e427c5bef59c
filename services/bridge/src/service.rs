//! The `brswarm-bridge` process: the bridge core on the bus.

use brswarm_config::{BridgeBackend, RunConfig};
use brswarm_msgs::{ProcessKind, SafetyReason, monotonic_ns};
use brswarm_service::{ServiceArgs, ServiceContext};

use crate::run_loop::{BridgePorts, RunLoop};
use crate::{Backend, BackendError, Bridge, BridgeError, BridgeParams, Crazyswarm2Backend, DryRunBackend, SimBackend};

/// The bridge's node name on the bus.
pub const PROCESS_NAME: &str = "bridge";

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
/// on the floor (real ones). A second SIGINT while landing calls the backend's
/// emergency stop and aborts with [`BridgeError::Interrupted`]. Once landed it publishes the final truth and
/// heartbeat and stays [`EXIT_LINGER`](brswarm_service::EXIT_LINGER) on the bus before returning.
pub fn run(args: &ServiceArgs) -> Result<(), BridgeError> {
    let mut ctx = ServiceContext::start(ProcessKind::Bridge, PROCESS_NAME, None, args)?;
    let backend = make_backend(&ctx.config).map_err(|e| ctx.fail(e))?;
    let params = BridgeParams::from_config(&ctx.config);
    run_with(&mut ctx, backend, params)
}

/// The *lander*: a bridge started by the launcher after the bridge died or hung, to land
/// every drone from its last known position `positions_m` (m, one per agent).
///
/// Sim backend: simulated drones hovering at `positions_m` (the dead bridge's drones,
/// from its last `sim/truth`), landed at once and recorded. Crazyswarm2 backend: connects,
/// takes every robot as airborne at `positions_m`, and lands it (`notify_setpoints_stop`,
/// `land`; no take-off, also in a dry run). Node name `bridge-lander`; reason
/// `process-fault`. The launcher's fallback when the standby lander
/// ([`run_standby`](crate::run_standby)) is gone too: it must connect first (≈ 0.7 s in a
/// dry run), past the firmware's 0.5 s level-out.
pub fn run_lander(args: &ServiceArgs, positions_m: &[nalgebra::Vector3<f64>]) -> Result<(), BridgeError> {
    let mut ctx = ServiceContext::start(ProcessKind::Bridge, LANDER_NAME, None, args)?;
    let mut params = BridgeParams::from_config(&ctx.config);
    if positions_m.len() != params.starts.len() {
        let e = BridgeError::AgentCount {
            backend: "lander",
            config: params.starts.len(),
            backend_agents: positions_m.len(),
        };
        return Err(ctx.fail(e));
    }
    params.starts = positions_m.to_vec();
    let backend: Box<dyn Backend> = match ctx.config.bridge.backend {
        BridgeBackend::Sim => {
            Box::new(SimBackend::new(crate::SimDroneParams::from_config(&ctx.config), positions_m, ctx.config.seed())?)
        }
        BridgeBackend::Crazyswarm2 => {
            let config = &ctx.config;
            let wire = Crazyswarm2Backend::from_config(config);
            let mut b: Box<dyn Backend> = match wire {
                // no take-off on the wire: the drones are in the air
                Ok(wire) if config.bridge.dry_run => {
                    let sim = SimBackend::new(crate::SimDroneParams::from_config(config), positions_m, config.seed());
                    match sim {
                        Ok(sim) => Box::new(DryRunBackend::adopting(sim, wire).map_err(|e| ctx.fail(e))?),
                        Err(e) => return Err(ctx.fail(e).into()),
                    }
                }
                Ok(wire) => Box::new(wire),
                Err(e) => return Err(ctx.fail(e).into()),
            };
            for (agent, p) in positions_m.iter().enumerate() {
                b.assume_airborne(agent, *p)?;
            }
            b
        }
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
    let epoch_ns = monotonic_ns();
    let setpoint_hz = params.setpoint_hz;
    let mut bridge = Bridge::new(backend, params, epoch_ns)?;
    // Drones on the floor (real ones) take off now; the sim's start in the air. The
    // lander takes nothing off.
    if land_now.is_none() {
        bridge.take_off_waiting()?;
    }
    let ports = BridgePorts::open(&ctx.bus)?;
    let waitset = ctx.bus.waitset()?;
    let _guards = ports.attach(&waitset)?;
    let sim_rate_hz = ctx.config.bridge.sim_rate_hz;
    RunLoop::new(bridge, setpoint_hz, sim_rate_hz, epoch_ns, land_now).run(ctx, &ports, &waitset)
}
