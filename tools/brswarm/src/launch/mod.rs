//! `brswarm launch CONFIG`: the multi-process stack.
//!
//! Creates the run id and `runs/<run-id>/`, writes the effective config there, starts
//! recorder, mocap, bridge, one planner per agent (pinned to cores round-robin over
//! `launch.cores`) and the coordinator as separate OS processes, supervises them,
//! ends the run when the coordinator reports the scenario finished, lands the drones,
//! finalizes the recording, prints the summary and the MCAP path. ctrl-c lands the
//! drones, finalizes the recording and exits 0; a failed process makes it exit
//! non-zero naming the process.

mod children;
mod plan_log;
mod run_id;

pub use children::{Child, ChildSpec, Children};
pub use plan_log::PlanLog;
pub use run_id::new_run_id;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_config::RunConfig;
use brswarm_msgs::{AgentStatus, Bus, Command, Control, Health, MocapState, Plan, ProcessKind, topic};
use brswarm_service::Shutdown;

use crate::summary::Summary;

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
    /// Extra arguments for one planner, `AGENT:ARG` (repeatable; test hooks such as
    /// `2:--inject-delay-ms=150`).
    #[arg(long = "planner-arg", value_name = "AGENT:ARG", hide = true)]
    pub planner_args: Vec<String>,
}

/// How long the launcher waits for the drones to land after `land` (s).
const LAND_TIMEOUT: Duration = Duration::from_secs(8);
/// How long processes get to exit after `stop` before SIGTERM, then SIGKILL.
const STOP_TIMEOUT: Duration = Duration::from_secs(10);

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
    /// Processes that failed, with why.
    pub failures: Vec<String>,
    /// True when the run was ended by ctrl-c.
    pub interrupted: bool,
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

/// The planners' cores: `launch.cores`, or every online core, round-robin over agents.
pub fn planner_cores(config: &RunConfig, agents: usize) -> Vec<usize> {
    let cores: Vec<usize> = if config.launch.cores.is_empty() {
        (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect()
    } else {
        config.launch.cores.clone()
    };
    (0..agents).map(|i| cores[i % cores.len()]).collect()
}

/// Runs the stack and returns its outcome; the caller decides the exit code.
pub fn launch(args: &LaunchArgs) -> anyhow::Result<LaunchOutcome> {
    let shutdown = Shutdown::install()?;
    brswarm_msgs::init_iceoryx_log_level();
    let mut sets = args.set.clone();
    if args.dry_run {
        sets.extend(["bridge.dry_run=true".to_string(), "mocap.source=\"sim\"".to_string()]);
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
    let control = bus.publisher(topic::CONTROL)?;
    let plans = bus.subscriber(topic::PLAN)?;
    let health = bus.subscriber(topic::HEALTH)?;
    let mocap = bus.subscriber(topic::MOCAP_STATE)?;

    let common = |name: &str, bin: &str| {
        ChildSpec::new(name, bins.join(bin))
            .arg("--run-id")
            .arg(&run_id)
            .arg("--config")
            .arg(config_path.display().to_string())
            .log(run_dir.join("logs").join(format!("{name}.log")))
    };
    let cores = planner_cores(&config, n);
    let mut specs = vec![
        common("recorder", "brswarm-recorder")
            .arg("--output")
            .arg(mcap.display().to_string())
            .arg("--config-source")
            .arg(args.config.display().to_string()),
        common("mocap", "brswarm-mocap"),
        common("bridge", "brswarm-bridge"),
    ];
    for (i, core) in cores.iter().enumerate() {
        let mut s = common(&format!("planner-{i}"), "brswarm-planner")
            .arg("--agent")
            .arg(i.to_string())
            .arg("--core")
            .arg(core.to_string());
        for extra in &args.planner_args {
            match extra.split_once(':') {
                Some((a, arg)) if a.parse() == Ok(i) => s = s.arg(arg),
                Some((a, _)) if a.parse::<usize>().is_ok() => {}
                _ => bail!("--planner-arg {extra:?}: expected AGENT:ARG, e.g. 2:--inject-delay-ms=150"),
            }
        }
        specs.push(s);
    }
    specs.push(common("coordinator", "brswarm-coordinator"));

    println!("run {run_id}: {n} agents, planners on cores {cores:?}, folder {}", run_dir.display());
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
    let mut children = Children::spawn_all(specs)?;
    let mut log = PlanLog::default();
    let mut last_mocap: Option<MocapState> = None;
    let mut seq = 0u64;
    let mut send = |cmd: Command| -> anyhow::Result<()> {
        seq += 1;
        control.publish(&Control::new(bus.header(0), seq, cmd))?;
        Ok(())
    };
    let mut interrupted = false;
    let mut fatal: Option<String> = None;
    let started = Instant::now();
    let waitset = bus.waitset()?;
    let _guard = plans.attach(&waitset)?;
    // Supervise until the coordinator ends the scenario, a vital process fails, or ctrl-c.
    loop {
        let _ = waitset.wait_and_process_once_with_timeout(
            |_| iceoryx2::prelude::CallbackProgression::Stop,
            Duration::from_millis(50),
        );
        plans.drain_with(|p: &Plan| log.push(p))?;
        health.drain_with(|_h: &Health| {})?;
        if let Some(m) = mocap.latest()? {
            last_mocap = Some(m);
        }
        if shutdown.is_requested() {
            interrupted = true;
            println!("ctrl-c: landing, finalizing the recording");
            break;
        }
        children.poll();
        if let Some(c) = children.get("coordinator")
            && let Some(status) = c.exit_status()
        {
            if !status.success() {
                fatal = Some(format!("coordinator exited with {status}"));
            }
            break;
        }
        if let Some(dead) = children.first_failed_vital() {
            fatal = Some(dead);
            break;
        }
        let _ = started;
    }
    // Land, then stop everyone and collect the last plans.
    send(Command::Land)?;
    let land_started = Instant::now();
    let mut landed = false;
    while land_started.elapsed() < LAND_TIMEOUT {
        let mut all_landed = false;
        health.drain_with(|h: &Health| {
            if h.kind() == Ok(ProcessKind::Bridge) && h.message().starts_with("landed") {
                all_landed = true;
            }
        })?;
        plans.drain_with(|p: &Plan| log.push(p))?;
        children.poll();
        if all_landed || children.get("bridge").is_none_or(|b| b.exit_status().is_some()) {
            landed = all_landed;
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    send(Command::Stop)?;
    children.wait_all(STOP_TIMEOUT);
    plans.drain_with(|p: &Plan| log.push(p))?;
    if !landed {
        eprintln!("warning: the bridge did not report all drones landed within {LAND_TIMEOUT:?}");
    }
    drop(_guard);
    let _ = last_mocap;

    let summary = stack_summary(&args.config.display().to_string(), &config, &log)?;
    let mut failures = children.failures();
    if let Some(f) = fatal {
        failures.insert(0, f);
    }
    summary.write_json(&run_dir.join("summary.json"))?;
    if let Some(p) = &args.json {
        summary.write_json(p)?;
    }
    drop(children);
    Ok(LaunchOutcome { run_id, run_dir, mcap, summary, failures, interrupted })
}

/// The summary of a stack run from its committed plans: the run summary `launch` prints and
/// `brswarm analyze` recomputes from the recording (DESIGN §7.1). `dt_s` is the cycle period,
/// `steps` the cycles; per agent `status` and, for failed agents, `final_state`.
pub fn stack_summary(config_label: &str, config: &RunConfig, log: &PlanLog) -> anyhow::Result<Summary> {
    let game = config.game()?;
    let n = game.scenario.len();
    let timing = Some(log.timing());
    let (states, iterations, converged) = log.episode();
    let metrics = brswarm_game::EpisodeMetrics::compute(
        &game.scenario,
        &states,
        1.0 / config.coordinator.cycle_hz,
        game.params.safety_distance_m,
        game.params.goal_tolerance_m,
    );
    let mut summary = Summary::new(config_label, config.seed(), &game, &metrics, &iterations, &converged, timing);
    summary.dt_s = 1.0 / config.coordinator.cycle_hz;
    let floor = game.scenario.floor_z_m.unwrap_or(0.0);
    for (a, status) in summary.agents.iter_mut().zip(log.statuses(n)) {
        a.status = Some(status.as_str().to_string());
        if status == AgentStatus::Failed {
            a.final_state = Some(log.final_state(a.id, config.coordinator.cycle_hz.ceil() as usize, floor).to_string());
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
        println!("run interrupted by ctrl-c");
    }
    if !out.failures.is_empty() {
        bail!("processes failed: {}", out.failures.join("; "));
    }
    Ok(())
}
