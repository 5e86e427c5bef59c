//! `brswarm launch CONFIG`: the multi-process stack.
//!
//! Creates the run id and `runs/<run-id>/`, writes the effective config there, starts
//! recorder, mocap, bridge, one planner per agent (pinned to `launch.cores` as
//! [`placement`] decides: all of them each under Gauss-Seidel, a share each under
//! Jacobi) and the coordinator (pinned with the planners' main threads) as separate OS
//! processes, and supervises them
//! (`docs/safety.md`, "The launcher"):
//!
//! - the run ends when the coordinator reports the scenario finished, at ctrl-c, when a
//!   vital process (coordinator, mocap, bridge, recorder) dies or hangs (no heartbeat for
//!   `launch.watchdog_s`: it is killed and treated as dead), or when the bridge's safety
//!   state machine has put every drone down on its own;
//! - a planner that dies or hangs is restarted with `launch.restart = "planners"`
//!   (back-off, `launch.restart_limit`); its drone holds meanwhile;
//! - then every drone lands (`land` on `control`, with the reason); a dead bridge is
//!   replaced by a *lander* (`brswarm-bridge --land-from`) that lands the drones from
//!   their last known positions; a second ctrl-c sends `emergency` (motors off);
//! - a recording cut short by a dead recorder is recovered up to its last chunk;
//! - it prints the summary (or that the run never started), the MCAP path, and exits
//!   non-zero naming every fault, with the last lines of the failed process's log.
//!
//! While it flies, on a terminal, one live status line stays under its messages
//! ([`Console`]: cycle, time, agents at goal, min separation, budget use, from a
//! [`TopState`] of the plans); without a terminal, none; with `--monitor`, the
//! `brswarm top` view ([`crate::top`]) takes the terminal.

pub mod backoff;
mod children;
mod console;
pub mod placement;
mod plan_log;
mod run_id;
#[cfg(test)]
mod supervision_tests;
mod watchdog;

pub use children::{Child, ChildSpec, Children, describe};
pub use console::{Console, on_terminal};
pub use plan_log::PlanLog;
pub use run_id::new_run_id;
pub use watchdog::Watchdog;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_config::{RestartPolicy, RunConfig};
use brswarm_msgs::{
    AgentStatus, Bus, Command, Control, Health, MocapState, Plan, Publisher, SafetyReason, SafetyReport, SimTruth,
    Subscriber, topic,
};
use brswarm_service::Shutdown;

use crate::summary::Summary;
use crate::top::{RunInfo, RunTarget, TopState};

/// Options of `brswarm launch`.
#[derive(Debug, Clone, clap::Args)]
pub struct LaunchArgs {
    /// The run config (TOML), e.g. `configs/swap6.toml`.
    pub config: PathBuf,
    /// Override a config key by its dotted path (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Write the summary JSON here (it is always written to `runs/<run-id>/summary.json` too).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Use this run id instead of a fresh one.
    #[arg(long)]
    pub run_id: Option<String>,
    /// Where the service binaries are (default: beside this executable, or `$BRSWARM_BIN_DIR`).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
    /// Dry run: connects to everything (with `bridge.backend = "crazyswarm2"`: waits for
    /// the Crazyswarm2 server and every robot, then mirrors the whole flight sequence on
    /// the wire, high-level commands addressed to the unused group 8) while the closed
    /// loop flies local simulated drones (`mocap.source` is forced to `"sim"`). Point it
    /// at Crazyswarm2's `backend:=sim` or the test peer, never at powered drones
    /// (README, "Dry run"). Sets `bridge.dry_run = true`.
    #[arg(long)]
    pub dry_run: bool,
    /// Serve the run's Foxglove view live on `HOST:PORT` (Foxglove: Open connection →
    /// Foxglove WebSocket → `ws://HOST:PORT`), or `off`; sets `launch.live` (default
    /// `127.0.0.1:8765`).
    #[arg(long, value_name = "HOST:PORT|off")]
    pub live: Option<String>,
    /// Extra arguments for one planner, `AGENT:ARG` (repeatable; test hooks such as
    /// `2:--inject-delay-ms=150`).
    #[arg(long = "planner-arg", value_name = "AGENT:ARG", hide = true)]
    pub planner_args: Vec<String>,
    /// Show the `brswarm top` view of the run in this terminal while it flies (ctrl-c
    /// still lands, twice: emergency stop; `q` closes the view). Without it, a terminal
    /// gets one live status line; no terminal, none.
    #[arg(long)]
    pub monitor: bool,
}

/// How long processes get to exit after `stop` before SIGTERM, then SIGKILL.
const STOP_TIMEOUT: Duration = Duration::from_secs(10);
/// A planner that ran this long before it failed is restarted after the base back-off.
const RESTART_RESET: Duration = Duration::from_secs(30);
/// Lines of a failed process's log printed with its fault.
const LOG_TAIL_LINES: usize = 6;

/// How long the launcher waits for every drone to be down after `land`: the bridge's own
/// landing limit ([`brswarm_bridge::LAND_TIMEOUT_S`], 30 s: from 2 m at 0.25 m/s is 8 s,
/// plus retried service calls), plus a margin for a lander to start.
pub fn land_wait() -> Duration {
    Duration::from_secs_f64(brswarm_bridge::LAND_TIMEOUT_S + 5.0)
}

/// What a launch produced.
#[derive(Debug)]
pub struct LaunchOutcome {
    /// The run id.
    pub run_id: String,
    /// The run folder.
    pub run_dir: PathBuf,
    /// The recording.
    pub mcap: PathBuf,
    /// The summary.
    pub summary: Summary,
    /// What went wrong (a process failed or hung, drones landed on their own), each with
    /// why; empty for a clean run.
    pub failures: Vec<String>,
    /// True when the run was ended by ctrl-c.
    pub interrupted: bool,
    /// True when an emergency stop was sent (second ctrl-c).
    pub emergency: bool,
}

fn bin_dir(args: &LaunchArgs) -> anyhow::Result<PathBuf> {
    if let Some(d) = &args.bin_dir {
        return Ok(d.clone());
    }
    if let Some(d) = std::env::var_os("BRSWARM_BIN_DIR") {
        return Ok(PathBuf::from(d));
    }
    let exe = std::env::current_exe().context("locating the brswarm executable")?;
    exe.parent().map(Path::to_path_buf).context("the brswarm executable has no parent folder")
}

/// Why the flight phase ended.
#[derive(Debug, Clone, PartialEq)]
enum FlightEnd {
    /// The coordinator finished the scenario.
    Finished,
    /// ctrl-c.
    Interrupted,
    /// A vital process died or hung.
    Fault,
    /// Every drone is down on its own (the bridge's safety state machine).
    AllDown,
}

/// The ports the launcher reads and writes.
struct Ports {
    control: Publisher<Control>,
    plans: Subscriber<Plan>,
    health: Subscriber<Health>,
    safety: Subscriber<SafetyReport>,
    truth: Subscriber<SimTruth>,
    mocap: Subscriber<MocapState>,
}

/// The supervisor's state through the run.
struct Supervisor {
    children: Children,
    watchdog: Watchdog,
    log: PlanLog,
    /// Faults, in the order they happened.
    faults: Vec<String>,
    /// Planners waiting for a restart, and when.
    pending_restarts: Vec<(String, Instant)>,
    restarts: usize,
    /// Last known position of every drone (sim truth, else mocap), m.
    positions: Vec<[f64; 3]>,
    from_truth: bool,
    lander: bool,
    seq: u64,
    bus_header: Box<dyn Fn() -> brswarm_msgs::Header>,
    /// Where messages go (plain, with the status line, or into the view).
    console: Console,
    /// The run as `brswarm top` sees it, from the plans and safety reports: the status line.
    status: TopState,
}

impl Supervisor {
    fn send(&mut self, ports: &Ports, cmd: Command, reason: SafetyReason) -> anyhow::Result<()> {
        self.seq += 1;
        ports.control.publish(&Control::new((self.bus_header)(), self.seq, cmd).because(reason))?;
        Ok(())
    }

    /// Reads every port: plans, safety reports, positions, heartbeats.
    fn drain(&mut self, ports: &Ports) -> anyhow::Result<()> {
        let (log, status) = (&mut self.log, &mut self.status);
        ports.plans.drain_with(|p: &Plan| {
            log.push(p);
            status.on_plan(p);
        })?;
        ports.safety.drain_with(|r: &SafetyReport| {
            log.push_safety(r);
            status.on_safety(r);
        })?;
        let w = &mut self.watchdog;
        ports.health.drain_with(|h: &Health| w.on_health(h))?;
        let (pos, from_truth) = (&mut self.positions, &mut self.from_truth);
        ports.truth.drain_with(|t: &SimTruth| {
            *from_truth = true;
            for (i, p) in pos.iter_mut().enumerate().take(t.agent_count()) {
                *p = t.position_m[i];
            }
        })?;
        ports.mocap.drain_with(|m: &MocapState| {
            if !*from_truth {
                for (i, p) in pos.iter_mut().enumerate().take(m.agent_count()) {
                    if m.valid[i] {
                        *p = m.position_m[i];
                    }
                }
            }
        })?;
        Ok(())
    }

    fn fault(&mut self, name: &str, what: String) {
        let mut text = format!("{name} {what}");
        if let Some(c) = self.children.get(name) {
            let tail = c.log_tail(LOG_TAIL_LINES);
            if !tail.is_empty() {
                text.push_str(&format!(
                    "; last lines of {}:\n    {}",
                    c.spec.log.as_ref().map_or_else(String::new, |p| p.display().to_string()),
                    tail.join("\n    ")
                ));
            }
        }
        self.console.err(&format!("fault: {text}"));
        self.faults.push(text);
    }

    /// Kills hung processes (they are dead from now on). Returns their names.
    fn kill_hung(&mut self) -> Vec<String> {
        let now = Instant::now();
        let mut hung = Vec::new();
        for c in self.children.iter() {
            if c.exit_status().is_none() && !c.stopping && self.watchdog.is_hung(c.pid(), now) {
                let silent = self.watchdog.silent_for(c.pid(), now).unwrap_or_default();
                hung.push((c.spec.name.clone(), c.pid(), silent));
            }
        }
        let mut names = Vec::new();
        for (name, pid, silent) in hung {
            if let Some(c) = self.children.get(&name) {
                c.signal(libc::SIGKILL);
            }
            self.watchdog.forget(pid);
            self.fault(
                &name,
                format!(
                    "hung: no heartbeat for {:.1} s (watchdog {:.1} s); killed",
                    silent.as_secs_f64(),
                    self.watchdog.timeout().as_secs_f64()
                ),
            );
            names.push(name);
        }
        names
    }

    /// Processes that exited unexpectedly since the last look (not asked to stop).
    fn newly_dead(&mut self, seen: &mut Vec<(String, u32)>) -> Vec<(String, String)> {
        self.children.poll();
        let mut out = Vec::new();
        for c in self.children.iter() {
            if let Some(status) = c.exit_status()
                && !c.stopping
                && !seen.contains(&(c.spec.name.clone(), c.restarts))
            {
                seen.push((c.spec.name.clone(), c.restarts));
                out.push((c.spec.name.clone(), describe(status)));
            }
        }
        out
    }

    /// Starts the lander: a bridge that lands every drone from its last known position.
    fn start_lander(&mut self, lander: ChildSpec) -> anyhow::Result<()> {
        if self.lander {
            return Ok(());
        }
        if self.log.safety.is_none() {
            // it never reported a drone state: it never got to flying (e.g. the server
            // was not found), so there is nothing to land
            self.console.err("bridge lost before it flew anything: no lander needed");
            self.lander = true;
            return Ok(());
        }
        self.lander = true;
        let positions: Vec<String> = self.positions.iter().map(|p| format!("{},{},{}", p[0], p[1], p[2])).collect();
        // `=`: a negative first coordinate is not an option
        let spec = lander.arg(format!("--land-from={}", positions.join(";")));
        self.console.err("bridge lost: starting a lander for the drones at their last known positions");
        self.children.spawn(spec)
    }
}

/// Runs the stack and returns its outcome; the caller decides the exit code.
pub fn launch(args: &LaunchArgs) -> anyhow::Result<LaunchOutcome> {
    let shutdown = Shutdown::install()?;
    brswarm_msgs::init_iceoryx_log_level();
    let mut sets = args.set.clone();
    if args.dry_run {
        sets.extend(["bridge.dry_run=true".to_string(), "mocap.source=\"sim\"".to_string()]);
    }
    if let Some(live) = &args.live {
        sets.push(format!("launch.live={live:?}"));
    }
    let config = RunConfig::load(&args.config, &sets)?;
    let game = config.game()?;
    let n = game.scenario.len();
    let stem = args.config.file_stem().map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
    let run_id = args.run_id.clone().unwrap_or_else(|| new_run_id(&stem));
    let run_dir = config.launch.run_dir.join(&run_id);
    std::fs::create_dir_all(run_dir.join("logs")).with_context(|| format!("creating {}", run_dir.display()))?;
    let config_path = run_dir.join("config.toml");
    let toml = config.to_toml_string()?;
    std::fs::write(&config_path, format!("# effective config of run {run_id}, from {}\n{toml}", args.config.display()))
        .with_context(|| format!("writing {}", config_path.display()))?;
    let mcap = run_dir.join("run.mcap");
    let bins = bin_dir(args)?;

    let bus = Bus::open(&run_id, "launcher")?;
    let ports = Ports {
        control: bus.publisher(topic::CONTROL)?,
        plans: bus.subscriber(topic::PLAN)?,
        health: bus.subscriber(topic::HEALTH)?,
        safety: bus.subscriber(topic::BRIDGE_SAFETY)?,
        truth: bus.subscriber(topic::SIM_TRUTH)?,
        mocap: bus.subscriber(topic::MOCAP_STATE)?,
    };

    let common = |name: &str, bin: &str| {
        ChildSpec::new(name, bins.join(bin))
            .arg("--run-id")
            .arg(&run_id)
            .arg("--config")
            .arg(config_path.display().to_string())
            .log(run_dir.join("logs").join(format!("{name}.log")))
    };
    let placement = placement::config_placement(&config, n);
    let mut recorder = common("recorder", "brswarm-recorder")
        .arg("--output")
        .arg(mcap.display().to_string())
        .arg("--config-source")
        .arg(args.config.display().to_string())
        .arg("--core-assignment")
        .arg(placement::describe(&placement));
    if let Some(addr) = config.launch.live_addr() {
        // the recorder serves the Foxglove view it writes (docs/recording.md, "Live view")
        recorder = recorder.arg("--live").arg(addr.to_string());
    }
    let mut specs = vec![recorder, common("mocap", "brswarm-mocap"), common("bridge", "brswarm-bridge")];
    for (i, cores) in placement.iter().enumerate() {
        let list: Vec<String> = cores.iter().map(ToString::to_string).collect();
        let mut s = common(&format!("planner-{i}"), "brswarm-planner")
            .arg("--agent")
            .arg(i.to_string())
            .arg("--cores")
            .arg(list.join(","));
        for extra in &args.planner_args {
            match extra.split_once(':') {
                Some((a, arg)) if a.parse() == Ok(i) => s = s.arg(arg),
                Some((a, _)) if a.parse::<usize>().is_ok() => {}
                _ => bail!("--planner-arg {extra:?}: expected AGENT:ARG, e.g. 2:--inject-delay-ms=150"),
            }
        }
        specs.push(s);
    }
    // The coordinator shares a core with the planners' main threads: handing a round over
    // and back is then a switch on one core, not a wake-up across cores (≈ 40 µs on a VM).
    specs.push(common("coordinator", "brswarm-coordinator").cores(&placement::coordinator_cores(&placement)));
    let lander = common("bridge-lander", "brswarm-bridge");

    println!(
        "run {run_id}: {n} agents, planners on cores {:?} ({}), folder {}",
        placement::launch_cores(&config),
        match config.game.ibr_order {
            brswarm_game::IbrOrder::Jacobi => "jacobi: a share each",
            _ => "one computes at a time, on all of them",
        },
        run_dir.display()
    );
    match config.launch.live_addr() {
        Some(a) => println!("live view: ws://{a} (Foxglove: Open connection → Foxglove WebSocket; off: --live off)"),
        None => println!("live view: off (launch.live = \"off\")"),
    }
    if config.bridge.dry_run {
        println!(
            "dry run: simulated drones close the loop; bridge.backend = {:?}{}",
            config.bridge.backend.as_str(),
            if config.bridge.backend == brswarm_config::BridgeBackend::Crazyswarm2 {
                " mirrors the flight on the ROS 2 wire (high-level commands to group 8)"
            } else {
                " (nothing leaves this machine)"
            }
        );
    }
    let run_bus = Bus::open(&run_id, "launcher-clock")?;
    let status = TopState::new(RunInfo::from_config(&run_id, &config));
    let console = if args.monitor {
        Console::monitor(RunTarget { run_id: run_id.clone(), dir: run_dir.clone(), config: config.clone() })
    } else {
        Console::status_line()
    };
    let starts: Vec<[f64; 3]> = game.scenario.agents.iter().map(|a| a.start.into()).collect();
    let mut sup = Supervisor {
        children: Children::spawn_all(specs)?,
        watchdog: Watchdog::new(Duration::from_secs_f64(config.launch.watchdog_s)),
        log: PlanLog::default(),
        faults: Vec::new(),
        pending_restarts: Vec::new(),
        restarts: 0,
        positions: starts,
        from_truth: false,
        lander: false,
        seq: 0,
        bus_header: Box::new(move || run_bus.header(0)),
        console,
        status,
    };
    let waitset = bus.waitset()?;
    let _plan_guard = ports.plans.attach(&waitset)?;
    let _safety_guard = ports.safety.attach(&waitset)?;

    // Phase 1, flight: until the scenario ends, a vital process fails, every drone is
    // down on its own, or ctrl-c.
    let mut dead_seen: Vec<(String, u32)> = Vec::new();
    let end = loop {
        let _ = waitset.wait_and_process_once_with_timeout(
            |_| iceoryx2::prelude::CallbackProgression::Stop,
            Duration::from_millis(50),
        );
        sup.drain(&ports)?;
        if let Some(line) = sup.status.status_line() {
            sup.console.status(&line);
        }
        if shutdown.is_requested() {
            sup.console.out(
                "ctrl-c: landing every drone, finalizing the recording (ctrl-c again: emergency stop, motors off)",
            );
            break FlightEnd::Interrupted;
        }
        let mut lost: Vec<String> = sup.kill_hung();
        for (name, how) in sup.newly_dead(&mut dead_seen) {
            if name == "coordinator" && how == "exit code 0" {
                continue;
            }
            if !lost.contains(&name) {
                sup.fault(&name, format!("died ({how})"));
                lost.push(name);
            }
        }
        let mut vital_lost = false;
        for name in lost {
            if name.starts_with("planner-") {
                if config.launch.restart == RestartPolicy::Planners && sup.restarts < config.launch.restart_limit {
                    // the back-off doubles per quick restart; a planner that ran for
                    // RESTART_RESET starts again from launch.restart_backoff_s
                    let k = sup
                        .children
                        .get(&name)
                        .map_or(0, |c| if c.started.elapsed() > RESTART_RESET { 0 } else { c.restarts });
                    let backoff = config.launch.restart_backoff_s * f64::from(1u32 << k.min(10));
                    sup.pending_restarts.push((name.clone(), Instant::now() + Duration::from_secs_f64(backoff)));
                    sup.restarts += 1;
                    sup.console.err(&format!(
                        "{name}: restarting in {backoff:.1} s (restart {} of {})",
                        sup.restarts, config.launch.restart_limit
                    ));
                } else {
                    sup.console.err(&format!(
                        "{name}: not restarted (launch.restart = {:?}); its drone holds, then lands",
                        config.launch.restart.as_str()
                    ));
                }
            } else if name == "bridge" {
                sup.start_lander(lander.clone())?;
                vital_lost = true;
            } else if name != "bridge-lander" {
                vital_lost = true;
            }
        }
        let now = Instant::now();
        let due: Vec<String> =
            sup.pending_restarts.iter().filter(|(_, at)| *at <= now).map(|(n, _)| n.clone()).collect();
        sup.pending_restarts.retain(|(_, at)| *at > now);
        for name in due {
            sup.children.poll();
            match sup.children.respawn(&name) {
                Ok(()) => sup.console.err(&format!("{name}: restarted")),
                Err(e) => sup.fault(&name, format!("could not be restarted: {e:#}")),
            }
        }
        if vital_lost {
            break FlightEnd::Fault;
        }
        if sup.children.get("coordinator").is_some_and(|c| c.exit_status().is_some_and(|s| s.success())) {
            break FlightEnd::Finished;
        }
        if sup.log.started() && sup.log.safety.is_some_and(|s| s.all_down()) {
            break FlightEnd::AllDown;
        }
    };

    // Phase 2, landing: every drone down (the bridge, or the lander if the bridge is gone).
    let reason = match end {
        FlightEnd::Finished => SafetyReason::RunEnd,
        FlightEnd::Interrupted => SafetyReason::Operator,
        FlightEnd::Fault | FlightEnd::AllDown => SafetyReason::ProcessFault,
    };
    sup.send(&ports, Command::Land, reason)?;
    let land_started = Instant::now();
    let mut emergency = false;
    let all_down = loop {
        sup.drain(&ports)?;
        if sup.log.safety.is_some_and(|s| s.all_down()) {
            break true;
        }
        let down = sup
            .log
            .safety
            .map_or(0, |s| (0..s.agent_count()).filter(|&i| s.state(i).is_ok_and(|x| x.is_final())).count());
        sup.console.status(&format!("landing: {down}/{n} down, {:.1} s", land_started.elapsed().as_secs_f64()));
        if !emergency && shutdown.signals() >= 2 {
            sup.console.out("second ctrl-c: emergency stop, motors off");
            sup.send(&ports, Command::Emergency, SafetyReason::Emergency)?;
            emergency = true;
        }
        sup.children.poll();
        for (name, how) in sup.newly_dead(&mut dead_seen) {
            if !name.starts_with("planner-") && name != "coordinator" {
                sup.fault(&name, format!("died while landing ({how})"));
            }
            if name == "bridge" {
                sup.start_lander(lander.clone())?;
            }
        }
        for name in sup.kill_hung() {
            if name == "bridge" {
                sup.start_lander(lander.clone())?;
            }
        }
        let bridges_gone =
            ["bridge", "bridge-lander"].iter().all(|b| sup.children.get(b).is_none_or(|c| c.exit_status().is_some()));
        if bridges_gone || land_started.elapsed() > land_wait() {
            break false;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    // Phase 3: stop everyone, collect the last plans and reports.
    sup.send(&ports, Command::Stop, reason)?;
    sup.children.wait_all(STOP_TIMEOUT);
    sup.drain(&ports)?;
    if !all_down && sup.log.safety.is_some() {
        let what = format!("did not report every drone down within {:.0} s of `land`", land_wait().as_secs_f64());
        sup.fault("bridge", what);
    }
    drop((_plan_guard, _safety_guard));
    sup.console.finish();

    // A recording cut short (the recorder died or hung) is recovered up to its last chunk.
    let recorder_failed = sup.children.get("recorder").is_some_and(|c| c.exit_status().is_some_and(|s| !s.success()));
    if recorder_failed || brswarm_record::Recording::open(&mcap).is_err() {
        let cut = run_dir.join("run.cut.mcap");
        std::fs::rename(&mcap, &cut).with_context(|| format!("moving {} aside", mcap.display()))?;
        match brswarm_record::recover(&cut, &mcap) {
            Ok(r) => eprintln!(
                "recording recovered up to its last complete chunk: {} messages in {}",
                r.messages,
                mcap.display()
            ),
            Err(e) => sup.faults.push(format!("recording {} could not be recovered: {e}", cut.display())),
        }
    }

    let summary = stack_summary(&args.config.display().to_string(), &config, &sup.log)?;
    let mut failures = sup.faults.clone();
    for f in sup.children.failures() {
        let name = f.split(' ').next().unwrap_or_default().to_string();
        if !failures.iter().any(|x| x.starts_with(&name)) {
            failures.push(f);
        }
    }
    if emergency {
        failures.insert(0, "emergency stop (second ctrl-c): motors cut, the drones fell".to_string());
    }
    if end == FlightEnd::AllDown {
        failures.insert(0, format!("every drone landed on its own ({})", landing_reasons(&summary)));
    } else if let Some(text) = safety_faults(&summary) {
        failures.push(text);
    }
    summary.write_json(&run_dir.join("summary.json"))?;
    if let Some(p) = &args.json {
        summary.write_json(p)?;
    }
    Ok(LaunchOutcome {
        run_id,
        run_dir,
        mcap,
        summary,
        failures,
        interrupted: end == FlightEnd::Interrupted,
        emergency,
    })
}

/// `cf1 mocap-silent, cf2 mocap-silent, ...`: each agent's safety reason.
fn landing_reasons(summary: &Summary) -> String {
    let parts: Vec<String> =
        summary.agents.iter().map(|a| format!("{} {}", a.name, a.reason.as_deref().unwrap_or("unknown"))).collect();
    parts.join(", ")
}

/// Drones that the safety state machine put down for a fault (not the run's end or the
/// operator), as one failure line, if any.
fn safety_faults(summary: &Summary) -> Option<String> {
    let faulty: Vec<String> = summary
        .agents
        .iter()
        .filter(|a| !matches!(a.reason.as_deref(), None | Some("none" | "run-end" | "operator" | "process-fault")))
        .map(|a| {
            format!("{} {} ({})", a.name, a.safety_state.as_deref().unwrap_or("?"), a.reason.as_deref().unwrap_or("?"))
        })
        .collect();
    (!faulty.is_empty()).then(|| format!("drones landed by the safety state machine: {}", faulty.join(", ")))
}

/// The summary of a stack run from its committed plans: the run summary `launch` prints and
/// `brswarm analyze` recomputes from the recording (`docs/architecture.md`, "Summary JSON"). `dt_s` is the cycle period,
/// `steps` the cycles; per agent `status` and, for failed agents, `final_state`.
pub fn stack_summary(config_label: &str, config: &RunConfig, log: &PlanLog) -> anyhow::Result<Summary> {
    let game = config.game()?;
    let n = game.scenario.len();
    let timing = Some(log.timing());
    if !log.started() {
        return Ok(Summary::never_started(config_label, config.seed(), 1.0 / config.coordinator.cycle_hz, timing));
    }
    let (states, iterations, converged) = log.episode();
    let metrics = brswarm_game::EpisodeMetrics::compute(
        &game.scenario,
        &states,
        1.0 / config.coordinator.cycle_hz,
        game.params.safety_distance_m,
        game.params.goal_tolerance_m,
    )
    .with_uncontrolled(&states, &log.uncontrolled(), game.params.safety_distance_m);
    let mut summary = Summary::new(config_label, config.seed(), &game, &metrics, &iterations, &converged, timing);
    summary.ibr.cut_by_budget_fraction = crate::summary::IbrSummary::cut_fraction(&log.stops());
    summary.set_rationality(&log.rationality());
    summary.dt_s = 1.0 / config.coordinator.cycle_hz;
    let floor = game.scenario.floor_z_m.unwrap_or(0.0);
    for (a, status) in summary.agents.iter_mut().zip(log.statuses(n)) {
        a.status = Some(status.as_str().to_string());
        if status == AgentStatus::Failed {
            a.final_state = Some(log.final_state(a.id, config.coordinator.cycle_hz.ceil() as usize, floor).to_string());
        }
    }
    if let (Some(report), Some(t0)) = (log.safety, log.start_mono_ns()) {
        for a in summary.agents.iter_mut().filter(|a| a.id < report.agent_count()) {
            a.safety_state = Some(report.state(a.id).map_or_else(|e| e.to_string(), |s| s.as_str().to_string()));
            a.reason = Some(report.reason(a.id).map_or_else(|e| e.to_string(), |s| s.as_str().to_string()));
            let landed = report.landed_mono_ns[a.id];
            a.landed_at_s = (landed != 0).then(|| (landed.saturating_sub(t0) as f64 * 1e-9 * 1e3).round() / 1e3);
        }
    }
    Ok(summary)
}

/// `brswarm launch` for the CLI: prints the summary, exits non-zero naming failed processes.
pub fn run(args: &LaunchArgs) -> anyhow::Result<()> {
    let out = launch(args)?;
    print!("{}", out.summary.table());
    println!("recording: {}", out.mcap.display());
    println!("summary:   {}", out.run_dir.join("summary.json").display());
    if out.interrupted {
        println!("run interrupted by ctrl-c{}", if out.emergency { " (emergency stop sent)" } else { "" });
    }
    if !out.failures.is_empty() {
        bail!("the run failed:\n  - {}", out.failures.join("\n  - "));
    }
    Ok(())
}
