//! The standby lander process (`brswarm-bridge --standby`): connected before take-off,
//! watching the bridge, taking over its landing when its setpoints stop.

use std::time::Duration;

use brswarm_config::{BridgeBackend, RunConfig};
use brswarm_msgs::{
    BridgeSetpoints, Bus, Health, MAX_AGENTS, ProcessKind, SafetyReason, SafetyReport, SimTruth, Subscriber,
    monotonic_ns, topic,
};
use brswarm_service::{HEARTBEAT_PERIOD, ServiceArgs, ServiceContext, Ticker};
use iceoryx2::prelude::CallbackProgression;
use nalgebra::Vector3;

use crate::run_loop::{BridgePorts, RunLoop};
use crate::{
    Backend, BackendError, Bridge, BridgeError, BridgeParams, Crazyswarm2Backend, Crazyswarm2Params, DryRunBackend,
    FINISH_WAIT_S, FinishCause, LANDER_NAME, SimBackend, SimDroneParams, StandbyAction, StandbyEnd, Takeover,
};

/// How often the standby looks at the bridge when no `bridge/setpoints` wakes it (10 ms).
pub const STANDBY_POLL: Duration = Duration::from_millis(10);

/// The ROS 2 node name of the standby lander's Crazyswarm2 client (`/brswarm/bridge_lander`).
const ROS_NODE: &str = "bridge_lander";

/// What the standby holds ready before take-off: the backend's connection.
enum StandbyLink {
    /// Simulated drones: nothing to connect; made at take-over from their last truth.
    Sim,
    /// Real Crazyflies: the Crazyswarm2 server and every robot discovered.
    Crazyswarm2(Crazyswarm2Backend),
    /// A dry run: the wire connected (its commands go to the dry-run group); the
    /// simulated side is made at take-over from the last truth.
    DryRun(Crazyswarm2Backend),
}

impl StandbyLink {
    fn connect(config: &RunConfig) -> Result<Self, BackendError> {
        Ok(match config.bridge.backend {
            BridgeBackend::Sim => Self::Sim,
            BridgeBackend::Crazyswarm2 => {
                let wire = Crazyswarm2Backend::connect_as(Crazyswarm2Params::from_config(config)?, ROS_NODE)?;
                if config.bridge.dry_run { Self::DryRun(wire) } else { Self::Crazyswarm2(wire) }
            }
        })
    }

    fn describe(&self) -> &'static str {
        match self {
            Self::Sim => "sim",
            Self::Crazyswarm2(_) => "crazyswarm2 connected",
            Self::DryRun(_) => "crazyswarm2 dry run connected",
        }
    }

    /// The backend of the take-over: the drones in `land` airborne at `positions_m` (m),
    /// the others down where they are; nothing is sent to any drone.
    fn into_backend(
        self,
        config: &RunConfig,
        positions_m: &[Vector3<f64>],
        land: &[usize],
    ) -> Result<Box<dyn Backend>, BackendError> {
        let sim = || -> Result<SimBackend, BackendError> {
            let mut sim = SimBackend::new(SimDroneParams::from_config(config), positions_m, config.seed())?;
            for agent in (0..positions_m.len()).filter(|a| !land.contains(a)) {
                sim.put_down(agent)?;
            }
            Ok(sim)
        };
        Ok(match self {
            Self::Sim => Box::new(sim()?),
            Self::Crazyswarm2(mut wire) => {
                for &agent in land {
                    wire.assume_airborne(agent, positions_m[agent])?;
                }
                Box::new(wire)
            }
            Self::DryRun(mut wire) => {
                for &agent in land {
                    wire.assume_airborne(agent, positions_m[agent])?;
                }
                Box::new(DryRunBackend::adopting(sim()?, wire)?)
            }
        })
    }
}

/// What the standby reads of the bridge besides [`BridgePorts`].
struct WatchPorts {
    setpoints: Subscriber<BridgeSetpoints>,
    safety: Subscriber<SafetyReport>,
    health: Subscriber<Health>,
    truth: Subscriber<SimTruth>,
}

impl WatchPorts {
    fn open(bus: &Bus) -> Result<Self, BridgeError> {
        Ok(Self {
            setpoints: bus.subscriber(topic::BRIDGE_SETPOINTS)?,
            safety: bus.subscriber(topic::BRIDGE_SAFETY)?,
            health: bus.subscriber(topic::HEALTH)?,
            truth: bus.subscriber(topic::SIM_TRUTH)?,
        })
    }
}

/// The last known position of every drone (m): sim truth, else mocap, else the last
/// streamed setpoint, else the scenario start.
struct LastKnown {
    truth: Vec<Option<Vector3<f64>>>,
    mocap: Vec<Option<Vector3<f64>>>,
    setpoint: Vec<Option<Vector3<f64>>>,
    starts: Vec<Vector3<f64>>,
}

impl LastKnown {
    fn new(starts: Vec<Vector3<f64>>) -> Self {
        let n = starts.len();
        Self { truth: vec![None; n], mocap: vec![None; n], setpoint: vec![None; n], starts }
    }

    fn positions(&self) -> Vec<Vector3<f64>> {
        (0..self.starts.len())
            .map(|i| self.truth[i].or(self.mocap[i]).or(self.setpoint[i]).unwrap_or(self.starts[i]))
            .collect()
    }
}

fn finite(p: [f64; 3]) -> Option<Vector3<f64>> {
    p.iter().all(|x| x.is_finite()).then(|| Vector3::from(p))
}

/// True while `pid` runs `brswarm-bridge` (not a zombie, not a recycled pid).
fn bridge_running(pid: u32) -> bool {
    let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else { return false };
    let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else { return false };
    let comm = &stat[open + 1..close];
    let state = stat[close + 1..].trim_start().chars().next();
    comm == "brswarm-bridge" && !matches!(state, Some('Z' | 'X' | 'x'))
}

/// The standby lander (`brswarm-bridge --standby`, node `bridge-lander`), started by the
/// launcher with the run beside the bridge (`docs/safety.md`, "The standby lander").
///
/// Connects the backend **before take-off** (Crazyswarm2: the server and every robot's
/// services, ROS 2 node `/brswarm/bridge_lander`; dry run: the same wire, commands to the
/// dry-run group; sim: nothing), then stands by: it publishes only its `health`
/// (`standby: watching bridge (pid N)`), and reads `bridge/setpoints`, `bridge/safety`,
/// the bridge's `health` (kind `Bridge`, its pid), `mocap/state` and `sim/truth`, and
/// feeds a [`Takeover`] every [`STANDBY_POLL`]. On its [`StandbyAction::TakeOver`] it
/// SIGKILLs the bridge's pid (a bridge resumed from SIGSTOP can never stream again), lands
/// exactly the drones not down from their last known positions (sim truth, else mocap,
/// else the last setpoint; Crazyswarm2: the hand-over, `land` then
/// `notify_setpoints_stop`, or a streamed landing; no take-off, no `go_to`) with reason `bridge-lost`, publishes `bridge/safety` from then on
/// (the drones already down with the bridge's last states), and runs the bridge's landing
/// loop (touch-down confirmation, retries, escalation) with the health message
/// `took over: …`. SIGTERM/SIGHUP or `control` Stop while standing by: it stands by until
/// the bridge has reported every drone down and exited (at most [`FINISH_WAIT_S`]), then
/// returns. Returns `Ok` once the drones it took over are down, or when there was nothing
/// to do; [`BridgeError::StandbyGaveUp`] after the finish wait.
pub fn run_standby(args: &ServiceArgs) -> Result<(), BridgeError> {
    let mut ctx = ServiceContext::start(ProcessKind::Bridge, LANDER_NAME, None, args)?;
    // (no heartbeat before the backend is connected: the launcher's watchdog arms at the
    // second one, as for the bridge)
    ctx.health_mut().set_message("standby: connecting");
    let link = StandbyLink::connect(&ctx.config).map_err(|e| ctx.fail(e))?;
    let params = BridgeParams::from_config(&ctx.config);
    let ports = BridgePorts::open(&ctx.bus)?;
    let watch = WatchPorts::open(&ctx.bus)?;
    eprintln!("{LANDER_NAME}: standing by ({}), watching the bridge", link.describe());
    let own_pid = std::process::id();
    let n = params.starts.len().min(MAX_AGENTS);
    let mut takeover = Takeover::new(n, params.floor_z_m);
    let mut known = LastKnown::new(params.starts.clone());
    let epoch_ns = monotonic_ns();
    let t_of = |ns: u64| (i128::from(ns) - i128::from(epoch_ns)) as f64 * 1e-9;
    let mut status = Ticker::heartbeat();
    let mut setpoints = Vec::new();
    let mut reports = Vec::new();
    let mut healths = Vec::new();
    let mut mocaps = Vec::new();
    let mut truths = Vec::new();
    let waitset = ctx.bus.waitset()?;
    let decision = {
        let _guard = watch.setpoints.attach(&waitset)?;
        loop {
            let now = monotonic_ns();
            setpoints.clear();
            watch.setpoints.drain_into(&mut setpoints)?;
            for sp in &setpoints {
                // publication time (CLOCK_MONOTONIC, comparable across processes), not later than now
                let at = if sp.header.mono_ns == 0 { now } else { sp.header.mono_ns.min(now) };
                takeover.on_setpoints(t_of(at));
                for i in 0..(sp.n_agents as usize).min(n) {
                    if sp.sent[i] {
                        known.setpoint[i] = finite(sp.position_m[i]);
                    }
                }
            }
            reports.clear();
            watch.safety.drain_into(&mut reports)?;
            if let Some(r) = reports.last() {
                takeover.on_safety(r);
            }
            healths.clear();
            watch.health.drain_into(&mut healths)?;
            for h in &healths {
                if h.kind() == Ok(ProcessKind::Bridge) && h.pid != own_pid {
                    takeover.on_bridge_health(h.pid);
                }
            }
            mocaps.clear();
            ports.mocap.drain_into(&mut mocaps)?;
            for m in &mocaps {
                for i in 0..m.agent_count().min(n) {
                    if m.valid[i]
                        && !m.stale[i]
                        && let Some(p) = finite(m.position_m[i])
                    {
                        known.mocap[i] = Some(p);
                        takeover.on_pose(i, p, t_of(now));
                    }
                }
            }
            truths.clear();
            watch.truth.drain_into(&mut truths)?;
            for t in &truths {
                for i in 0..(t.n_agents as usize).min(n) {
                    if t.valid[i] {
                        known.truth[i] = finite(t.position_m[i]);
                    }
                }
            }
            ports.plans.drain_with(|_| {})?;
            ports.controls.drain_with(|_| {})?;
            if let Some(pid) = takeover.bridge_pid()
                && !bridge_running(pid)
            {
                takeover.on_bridge_exited();
            }
            if ctx.should_stop()? {
                let cause = if ctx.shutdown.is_requested() { FinishCause::Signal } else { FinishCause::Stop };
                takeover.on_finish(cause, t_of(now));
            }
            match takeover.decide(t_of(now)) {
                StandbyAction::StandBy => {}
                other => break other,
            }
            if status.due() {
                let text = match (takeover.bridge_pid(), takeover.finish()) {
                    (Some(pid), None) => format!("standby: watching bridge (pid {pid})"),
                    (Some(pid), Some(_)) => format!("standby: finishing, watching bridge (pid {pid})"),
                    (None, _) => "standby: waiting for the bridge".to_string(),
                };
                ctx.health_mut().set_message(&text);
                ctx.beat_now()?;
            }
            let left = STANDBY_POLL.min(HEARTBEAT_PERIOD);
            waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, left)?;
        }
    };
    match decision {
        StandbyAction::Exit(StandbyEnd::BridgeLanded) => {
            eprintln!("{LANDER_NAME}: the bridge landed every drone and exited: nothing to do");
            ctx.leave("standby: bridge landed everything, done")?;
            Ok(())
        }
        StandbyAction::Exit(StandbyEnd::NothingFlew) => {
            eprintln!("{LANDER_NAME}: the bridge exited before it streamed anything: nothing to land");
            ctx.leave("standby: bridge never flew, done")?;
            Ok(())
        }
        StandbyAction::Exit(StandbyEnd::GaveUp) => {
            let e = BridgeError::StandbyGaveUp { waited_s: FINISH_WAIT_S };
            Err(ctx.fail(e))
        }
        StandbyAction::TakeOver { fence_pid, land, silent_s } => {
            take_over(&mut ctx, link, params, &ports, &takeover, fence_pid, &land, &known.positions(), silent_s)
        }
        StandbyAction::StandBy => unreachable!("the loop breaks on anything but StandBy"),
    }
}

/// The lander's bridge over `backend` (clock zero `epoch_ns`): the drones `report` has
/// down are down (never commanded), and exactly `land` is landed now, reason
/// `bridge-lost` (Crazyswarm2: `land`, then `notify_setpoints_stop`, or a streamed
/// landing; nothing else).
pub(crate) fn lander_bridge<B: Backend>(
    backend: B,
    params: BridgeParams,
    report: Option<&SafetyReport>,
    land: &[usize],
    epoch_ns: u64,
) -> Result<Bridge<B>, BridgeError> {
    let mut bridge = Bridge::new(backend, params, epoch_ns)?;
    if let Some(report) = report {
        bridge.adopt_down(report);
    }
    for &agent in land {
        bridge.land(agent, SafetyReason::BridgeLost, 0.0);
    }
    Ok(bridge)
}

/// The take-over: fence, adopt the bridge's down drones, land `land` from `positions_m`.
#[allow(clippy::too_many_arguments)]
fn take_over(
    ctx: &mut ServiceContext,
    link: StandbyLink,
    params: BridgeParams,
    ports: &BridgePorts,
    takeover: &Takeover,
    fence_pid: Option<u32>,
    land: &[usize],
    positions_m: &[Vector3<f64>],
    silent_s: f64,
) -> Result<(), BridgeError> {
    if let Some(pid) = fence_pid.filter(|p| bridge_running(*p)) {
        // SAFETY: kill(2) with a pid that runs brswarm-bridge (checked just now).
        let rc = unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
        let result = if rc == 0 { "done".to_string() } else { std::io::Error::last_os_error().to_string() };
        eprintln!("{LANDER_NAME}: fenced the bridge: SIGKILL to pid {pid}: {result}");
    }
    eprintln!(
        "{LANDER_NAME}: bridge lost (no bridge/setpoints for {silent_s:.3} s): taking over, landing drones {land:?}"
    );
    let mut params = params;
    params.starts = positions_m.to_vec();
    let mut backend = link.into_backend(&ctx.config, positions_m, land).map_err(|e| ctx.fail(e))?;
    let epoch_ns = monotonic_ns();
    // the backend's clock starts with the lander's bridge (Crazyswarm2: the land
    // durations are timed from the answers on this clock)
    backend.poll(0.0)?;
    let setpoint_hz = params.setpoint_hz;
    let bridge = lander_bridge(backend, params, takeover.report(), land, epoch_ns)?;
    let waitset = ctx.bus.waitset()?;
    let _guards = ports.attach(&waitset)?;
    let mut run = RunLoop::new(bridge, setpoint_hz, ctx.config.bridge.sim_rate_hz, epoch_ns, None);
    run.landing_since_ns = Some(epoch_ns);
    run.status_prefix = "took over: ";
    run.log_name = LANDER_NAME;
    run.run(ctx, ports, &waitset)
}

#[cfg(test)]
mod tests;
