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

mod children;
mod console;
pub mod emergency;
pub mod output;
pub mod placement;
mod plan_log;
mod run_id;
mod shell;

pub use children::{Child, ChildSpec, Children, describe};
pub use console::{Console, on_terminal};
pub use emergency::{EMERGENCY_LIMIT_S, EmergencyClient, EmergencyLine};
pub use plan_log::PlanLog;
pub use run_id::new_run_id;

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, bail};
use brswarm_config::{BridgeBackend, RunConfig};
use brswarm_msgs::{AgentStatus, Bus, topic};
use brswarm_service::Shutdown;
use brswarm_supervisor::{FlightEnd, Supervisor, SupervisorParams};

use output::{err_line, out_line, out_text};
use shell::{Ports, Shell};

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
    /// True when the run was ended by a signal (ctrl-c, SIGTERM, SIGHUP).
    pub interrupted: bool,
    /// The signal that ended it, `SIGINT`, `SIGTERM` or `SIGHUP`.
    pub ended_by: Option<&'static str>,
    /// True when an emergency stop was sent (second ctrl-c, or a landing overdue).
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

/// Phase 1: what a run is, before anything starts — the config, its folder, the
/// processes to start.
struct Setup {
    config: RunConfig,
    run_id: String,
    run_dir: PathBuf,
    mcap: PathBuf,
    specs: Vec<ChildSpec>,
    lander: ChildSpec,
    n: usize,
    starts: Vec<[f64; 3]>,
}

impl Setup {
    fn prepare(args: &LaunchArgs) -> anyhow::Result<Self> {
        let mut sets = args.set.clone();
        if args.dry_run {
            sets.extend(["bridge.dry_run=true".to_string(), "mocap.source=\"sim\"".to_string()]);
        }
        if let Some(live) = &args.live {
            sets.push(format!("launch.live={live:?}"));
        }
        let config = RunConfig::load(&args.config, &sets)?;
        config.check_stack_mocap().with_context(|| format!("{}", args.config.display()))?;
        let game = config.game()?;
        let n = game.scenario.len();
        let stem = args.config.file_stem().map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
        let run_id = args.run_id.clone().unwrap_or_else(|| new_run_id(&stem));
        let run_dir = config.launch.run_dir.join(&run_id);
        std::fs::create_dir_all(run_dir.join("logs")).with_context(|| format!("creating {}", run_dir.display()))?;
        let config_path = run_dir.join("config.toml");
        // every process of the run loads this file: its paths mean the same files for all
        let mut recorded = config.clone();
        recorded.make_paths_absolute()?;
        let toml = recorded.to_toml_string()?;
        std::fs::write(
            &config_path,
            format!("# effective config of run {run_id}, from {}\n{toml}", args.config.display()),
        )
        .with_context(|| format!("writing {}", config_path.display()))?;
        let mcap = run_dir.join("run.mcap");
        let bins = bin_dir(args)?;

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
        // The standby lander starts with the run beside the bridge: connected and discovered
        // before take-off, it takes the drones over within 0.2 s of the bridge's last
        // setpoint (docs/safety.md, "The standby lander").
        let mut specs = vec![
            recorder,
            common("mocap", "brswarm-mocap"),
            common("bridge", "brswarm-bridge"),
            common("bridge-lander", "brswarm-bridge").arg("--standby"),
        ];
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
        let starts = game.scenario.agents.iter().map(|a| a.start.into()).collect();
        Ok(Self { config, run_id, run_dir, mcap, specs, lander, n, starts })
    }

    fn announce(&self) {
        let config = &self.config;
        out_line(&format!(
            "run {}: {} agents, planners on cores {:?} ({}), folder {}",
            self.run_id,
            self.n,
            placement::launch_cores(config),
            match config.game.ibr_order {
                brswarm_game::IbrOrder::Jacobi => "jacobi: a share each",
                _ => "one computes at a time, on all of them",
            },
            self.run_dir.display()
        ));
        match config.launch.live_addr() {
            Some(a) => out_line(&format!(
                "live view: ws://{a} (Foxglove: Open connection → Foxglove WebSocket; off: --live off)"
            )),
            None => out_line("live view: off (launch.live = \"off\")"),
        }
        if config.bridge.dry_run {
            out_line(&format!(
                "dry run: simulated drones close the loop; bridge.backend = {:?}{}",
                config.bridge.backend.as_str(),
                if config.bridge.backend == BridgeBackend::Crazyswarm2 {
                    " mirrors the flight on the ROS 2 wire (high-level commands to group 8)"
                } else {
                    " (nothing leaves this machine)"
                }
            ));
        }
    }
}

/// Runs the stack and returns its outcome; the caller decides the exit code.
///
/// Its phases: the setup (config, folder, what to start; nothing runs), the start (the
/// launcher's ports, its emergency line, the children), the supervision (flight, landing,
/// stop: [`Supervisor`] decides, the shell acts; an error or a panic there lands the drones
/// first), and the end (the recording recovered if cut, the summary).
pub fn launch(args: &LaunchArgs) -> anyhow::Result<LaunchOutcome> {
    let shutdown = Shutdown::install()?;
    brswarm_msgs::init_iceoryx_log_level();
    let setup = Setup::prepare(args)?;
    let run_id = setup.run_id.clone();
    let bus = Bus::open(&run_id, "launcher")?;
    let ports = Ports {
        control: bus.publisher(topic::CONTROL)?,
        plans: bus.subscriber(topic::PLAN)?,
        health: bus.subscriber(topic::HEALTH)?,
        safety: bus.subscriber(topic::BRIDGE_SAFETY)?,
        truth: bus.subscriber(topic::SIM_TRUTH)?,
        mocap: bus.subscriber(topic::MOCAP_STATE)?,
    };
    setup.announce();
    let config = setup.config.clone();
    // The launcher's own emergency line to the drones (Crazyswarm2), connected before take-off.
    let line = (config.bridge.backend == BridgeBackend::Crazyswarm2).then(|| EmergencyLine::start(&config));
    let run_bus = Bus::open(&run_id, "launcher-clock")?;
    let status = TopState::new(RunInfo::from_config(&run_id, &config));
    let console = if args.monitor {
        Console::monitor(RunTarget { run_id: run_id.clone(), dir: setup.run_dir.clone(), config: config.clone() })
    } else {
        Console::status_line()
    };
    // Started in order; a process that cannot be started leaves the others to end on
    // SIGTERM (`Children`'s drop: a bridge already up lands what it took off).
    let children = Children::spawn_all(setup.specs)?;
    // the landing wait comes from the bridge's own landing limit (one owner: land_wait)
    let params =
        SupervisorParams { land_wait_s: land_wait().as_secs_f64(), ..SupervisorParams::from_launch(&config.launch) };
    let sup = Supervisor::new(params);
    let mut shell = Shell::new(
        children,
        ports,
        sup,
        console,
        status,
        setup.starts,
        setup.lander,
        line,
        Box::new(move || run_bus.header(0)),
    );
    shell.supervise(&shutdown);
    shell.console.finish();

    // A recording cut short (the recorder died or hung) is recovered up to its last chunk.
    let mcap = setup.mcap;
    let run_dir = setup.run_dir;
    let mut faults = shell.faults.clone();
    let recorder_failed = shell.children.get("recorder").is_some_and(|c| c.exit_status().is_some_and(|s| !s.success()));
    if recorder_failed || brswarm_record::Recording::open(&mcap).is_err() {
        let cut = run_dir.join("run.cut.mcap");
        std::fs::rename(&mcap, &cut).with_context(|| format!("moving {} aside", mcap.display()))?;
        match brswarm_record::recover(&cut, &mcap) {
            Ok(r) => err_line(&format!(
                "recording recovered up to its last complete chunk: {} messages in {}",
                r.messages,
                mcap.display()
            )),
            Err(e) => faults.push(format!("recording {} could not be recovered: {e}", cut.display())),
        }
    }

    // One owner of the summary: the recording, when the recorder finished it. `analyze`
    // then prints the same for every run, a stopped or faulted one too (the launcher
    // stops reading the bus once the drones are down; the recorder records on to the
    // end). From the launcher's own reading of the bus when the recording was cut short.
    let from_bus = || stack_summary(&args.config.display().to_string(), &config, &shell.log);
    let summary = if recorder_failed {
        from_bus()?
    } else {
        match crate::analyze::RunFile::open(&mcap).and_then(|run| crate::analyze::summary(&run)) {
            Ok(s) => s,
            Err(e) => {
                err_line(&format!("the recording did not read back ({e:#}): the summary is the bus's"));
                from_bus()?
            }
        }
    };
    let mut failures = faults;
    for f in shell.children.failures() {
        let name = f.split(' ').next().unwrap_or_default().to_string();
        if !failures.iter().any(|x| x.starts_with(&name)) {
            failures.push(f);
        }
    }
    let emergency = shell.emergency_sent();
    if emergency {
        let why = shell.sup.emergency_why().unwrap_or("emergency").to_string();
        failures.insert(0, format!("emergency stop ({why}): motors cut, the drones fell"));
    }
    let end = shell.sup.end();
    if end == Some(FlightEnd::AllDown) {
        failures.insert(0, format!("every drone landed on its own ({})", landing_reasons(&summary)));
    } else if let Some(text) = safety_faults(&summary) {
        failures.push(text);
    }
    summary.write_json(&run_dir.join("summary.json"))?;
    if let Some(p) = &args.json {
        summary.write_json(p)?;
    }
    let ended_by = match end {
        Some(FlightEnd::Signal(s)) => Some(s.name()),
        _ => None,
    };
    Ok(LaunchOutcome { run_id, run_dir, mcap, summary, failures, interrupted: ended_by.is_some(), ended_by, emergency })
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
    summary.min_true_separation_m = log.min_true_separation_m;
    if let (Some(report), Some(t0)) = (log.safety, log.start_mono_ns()) {
        for a in summary.agents.iter_mut().filter(|a| a.id < report.agent_count()) {
            a.safety_state = Some(report.state(a.id).map_or_else(|e| e.to_string(), |s| s.as_str().to_string()));
            a.reason = Some(report.reason(a.id).map_or_else(|e| e.to_string(), |s| s.as_str().to_string()));
            a.separation_brakes = Some(report.separation_brakes[a.id]);
            let landed = report.landed_mono_ns[a.id];
            a.landed_at_s = (landed != 0).then(|| (landed.saturating_sub(t0) as f64 * 1e-9 * 1e3).round() / 1e3);
        }
    }
    Ok(summary)
}

/// `brswarm launch` for the CLI: prints the summary, exits non-zero naming failed processes.
pub fn run(args: &LaunchArgs) -> anyhow::Result<()> {
    let out = launch(args)?;
    out_text(&out.summary.table());
    out_line(&format!("recording: {}", out.mcap.display()));
    out_line(&format!("summary:   {}", out.run_dir.join("summary.json").display()));
    if out.interrupted {
        let by = match out.ended_by {
            Some("SIGINT") | None => "ctrl-c".to_string(),
            Some(s) => format!("{s} (landed and finished)"),
        };
        out_line(&format!("run interrupted by {by}{}", if out.emergency { " (emergency stop sent)" } else { "" }));
    }
    if !out.failures.is_empty() {
        bail!("the run failed:\n  - {}", out.failures.join("\n  - "));
    }
    Ok(())
}
