//! `brswarm chaos CONFIG`: the fault matrix. Launches the stack once per fault, injects
//! the fault mid-flight, and checks that every drone ends on the ground (`docs/safety.md`).
//!
//! For each case the runner watches the run's own bus (so a dead recorder does not blind
//! it): `sim/truth` for the drones' true heights and separations, `bridge/safety` for who
//! landed them and why, and checks after the launcher exits ([`judge`], a pure function
//! of what was seen, [`Observed`]):
//!
//! 1. every drone on the ground (sim truth z ≤ floor + [`GROUND_M`]) within the case's
//!    stated time after the fault (the drones the fault concerns: all, or the faulted
//!    planner's drone), and every drone down when the run ended;
//! 2. the true separation never below `game.safety_distance_m`;
//! 3. the recording readable (the official python `mcap` reader through
//!    `tests/peers/mcap_check.py` when `BRSWARM_PYTHON` is set, else our own reader);
//! 4. the launcher's exit code non-zero and its message naming the fault (or zero for a
//!    fault the stack absorbs, such as malformed mocap packets);
//! 5. on `bridge/safety`, the case's [`SafetyRule`]: each concerned drone landed for the
//!    rule's reason (the bridge's own rule, or the launcher's `process-fault`, told apart),
//!    after a hold for it when the rule holds first, and no earlier than the rule's wait
//!    after its cause (the last plan, the last mocap state, the first `Failed` plan: the
//!    bus's own timestamps); when one drone is concerned, the others landed for
//!    `run-end` (they flew on).
//!
//! Prints the table (case, fault → down time, bound, min separation, exit, verdict) and
//! exits non-zero when any case fails (`--timing-report-only`: a case late on its
//! wall-clock bound only is printed, not failed). `--json FILE` writes the rows.

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_config::RunConfig;
use brswarm_msgs::{
    AgentStatus, Bus, Health, MocapState, Plan, ProcessKind, SafetyReport, SafetyState, SimTruth, monotonic_ns, topic,
};
use serde::Serialize;

/// Height above the floor that counts as on the ground, m.
pub const GROUND_M: f64 = 0.05;

/// Options of `brswarm chaos`.
#[derive(Debug, Clone, clap::Args)]
pub struct ChaosArgs {
    /// The run config (TOML), e.g. `configs/swap4.toml`.
    pub config: PathBuf,
    /// Override a config key by its dotted path (repeatable); applied to every case.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Run only these cases (repeatable; names as in the table, e.g. `coordinator-sigstop`).
    #[arg(long = "only", value_name = "CASE")]
    pub only: Vec<String>,
    /// Seconds after the first plan at which the fault is injected. Default 3.
    #[arg(long, default_value_t = 3.0)]
    pub fault_at_s: f64,
    /// Where the runs go (default: a `chaos` folder in `launch.run_dir`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write the table's rows as JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Where the python peers are (`mcap_check.py`). Default `tests/peers`.
    #[arg(long, value_name = "DIR", default_value = "tests/peers")]
    pub peers: PathBuf,
    /// Print the cases and exit.
    #[arg(long)]
    pub list: bool,
    /// `sim` (default): simulated drones, the matrix below; `crazyswarm2`: the real path
    /// against the firmware-faithful Crazyflie stand-in, judged from its truth
    /// ([`crate::chaos_real`]; needs `BRSWARM_PYTHON`).
    #[arg(long, value_enum, default_value = "sim")]
    pub backend: ChaosBackend,
    /// Print the wall-clock bound of each case (`late`) without failing on it: the other
    /// checks still fail the command (a shared, loaded machine's delays are not the
    /// stack's; the rules' own waits are judged from the bus's timestamps either way).
    #[arg(long)]
    pub timing_report_only: bool,
}

/// Which drones the matrix flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ChaosBackend {
    /// Simulated drones (the bridge's sim backend).
    Sim,
    /// The Crazyswarm2 path against the firmware-faithful stand-in.
    Crazyswarm2,
}

/// A fault to inject.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// A signal to one process of the run (`exe`, and for planners `--agent 1`).
    Signal {
        /// Executable name, e.g. `brswarm-coordinator`.
        exe: &'static str,
        /// The signal.
        signal: i32,
    },
    /// `mocap.source = "natnet"` against the NatNet stand-in (`natnet_standin`, beside
    /// this executable) streaming every drone at its start, which then misbehaves.
    Natnet(SourceFault),
    /// `mocap.source = "poses"` against the cyclonedds `/poses` stand-in
    /// (`tests/peers/poses_publisher.py`, needs `BRSWARM_PYTHON`), which then misbehaves.
    Poses(SourceFault),
    /// A dry run (`bridge.backend = "crazyswarm2"`, simulated drones close the loop)
    /// against the cyclonedds Crazyswarm2 stand-in (`tests/peers/crazyswarm2_server.py`,
    /// needs `BRSWARM_PYTHON`), which disappears mid-flight ([`SERVER_EXIT_S`]).
    Crazyswarm2Gone,
}

/// When the Crazyswarm2 stand-in disappears, s after it is ready (take-off and the
/// `go_to` to the starts take ≈ 4 s of that).
pub const SERVER_EXIT_S: f64 = 7.0;

/// What a mocap stand-in does wrong ([`STANDIN_FAULT_S`] after it started streaming).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceFault {
    /// Stops streaming (stays alive): the source goes silent.
    Silent,
    /// Body `cf2` (agent 1) is no longer tracked.
    Untracked,
    /// A malformed packet after every 5 frames (the stack must absorb it).
    Garbage,
    /// Frames go on with every body's last pose repeated, bit for bit (NatNet
    /// `--freeze-after`): every drone's pose is frozen.
    Frozen,
}

/// When a mocap stand-in's fault begins, s after it started streaming (≈ 3 s of flight).
pub const STANDIN_FAULT_S: f64 = 6.0;

/// One row of the fault matrix.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// Name in the table.
    pub name: &'static str,
    /// What is done.
    pub fault: Fault,
    /// What the launcher's message must contain.
    pub expect: &'static str,
    /// The stated time from the fault to the concerned drones on the ground, s (a lost
    /// body: from the first `mocap/state` showing it untracked; a frozen stream: from the
    /// first showing it frozen).
    pub bound_s: f64,
    /// Only this agent's drone must be down within the bound (a planner fault); else all.
    pub agent: Option<usize>,
    /// The stack absorbs the fault: the run must end normally (exit 0) with every drone
    /// down at the end; no down time is measured.
    pub absorbed: bool,
    /// Who lands the concerned drones, and why, as `bridge/safety` must show it (`None`:
    /// not checked: a dead or hung bridge cannot report).
    pub rule: Option<SafetyRule>,
    /// The other drones' landing reason in `bridge/safety` when the fault concerns one
    /// drone (`run-end`: they flew on to the end of the run).
    pub others: Option<&'static str>,
}

/// The rule that lands a case's concerned drones (`docs/safety.md`, the fault table), as
/// checked on `bridge/safety`: each concerned drone's landing has this reason, came after
/// a hold for the same reason when the rule holds first, and no earlier than the rule's
/// wait after its cause (from the bus's own timestamps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyRule {
    /// The landing's [`SafetyReason`](brswarm_msgs::SafetyReason), e.g. `plan-stale`.
    pub reason: &'static str,
    /// The drones hold (for the same reason) before they land.
    pub holds_first: bool,
    /// What the wait counts from.
    pub after: Since,
    /// How long the rule waits after it, s.
    pub wait: Wait,
}

/// What a rule's wait counts from (a time on the bus).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Since {
    /// The injection of the fault (a command lands at once).
    Fault,
    /// The last `plan` published (the coordinator is gone).
    LastPlan,
    /// The last `mocap/state` published (the mocap is silent).
    LastMocap,
    /// The last `mocap/state` with the faulted agent's pose fresh (its body is lost).
    LastFreshPose,
    /// The first `plan` with the faulted agent `Failed`.
    PlannerFailed,
}

/// How long a rule waits, from the run's `[safety]` config.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wait {
    /// At once (0 s).
    AtOnce,
    /// `safety.plan_land_s`.
    PlanLand,
    /// `safety.mocap_land_s`.
    MocapLand,
    /// `safety.planner_land_s`.
    PlannerLand,
}

impl Wait {
    /// The wait, s.
    pub fn seconds(self, safety: &brswarm_config::SafetyConfig) -> f64 {
        match self {
            Wait::AtOnce => 0.0,
            Wait::PlanLand => safety.plan_land_s,
            Wait::MocapLand => safety.mocap_land_s,
            Wait::PlannerLand => safety.planner_land_s,
        }
    }
}

impl Since {
    /// How much earlier than its wait after this time a landing may come, s: one lost
    /// message (50 ms); from a mocap time, also one cycle (100 ms), since the plan rule
    /// may land first, from the last plan planned on a fresh pose, for the mocap reason.
    pub fn slack_s(self) -> f64 {
        match self {
            Since::LastMocap | Since::LastFreshPose => 0.15,
            Since::Fault | Since::LastPlan | Since::PlannerFailed => 0.05,
        }
    }
}

/// The agent whose planner the planner faults hit.
pub const FAULTED_AGENT: usize = 1;

/// Every case of the matrix that needs nothing but the stack's own binaries.
///
/// Bounds, from the defaults (`[safety]`, `launch.watchdog_s` = 2 s, descent from 0.3 m at
/// 0.5 m/s ≈ 0.7 s): a death the launcher sees at once lands at once (bound 3 s); a hung
/// coordinator or mocap is caught by the bridge (plan/mocap land after 1.5 s) and the
/// watchdog (2 s): bound 4.5 s; a hung bridge or recorder by the watchdog: bound 4.5 s; a
/// planner fault lands its drone after `safety.planner_land_s` = 3 s plus detection
/// (`coordinator.dead_after` = 3 cycles or the watchdog): bound 6 s. These are for drones
/// flying at 0.3 m; higher starts add the longer descent, (z − 0.3 m) / 0.5 m/s
/// ([`brswarm_bridge::LAND_SPEED_MPS`]).
pub fn cases() -> Vec<Case> {
    use libc::{SIGKILL, SIGSTOP};
    let case = |name, fault, expect, bound_s, agent, rule| Case {
        name,
        fault,
        expect,
        bound_s,
        agent,
        absorbed: false,
        rule,
        others: agent.map(|_| "run-end"),
    };
    let sig = |exe, signal| Fault::Signal { exe, signal };
    let one = Some(FAULTED_AGENT);
    let rule = |reason, holds_first, after, wait| Some(SafetyRule { reason, holds_first, after, wait });
    // the launcher's `land`, at once
    let launcher = rule("process-fault", false, Since::Fault, Wait::AtOnce);
    let planner = rule("planner-failed", true, Since::PlannerFailed, Wait::PlannerLand);
    let mocap_silent = rule("mocap-silent", true, Since::LastMocap, Wait::MocapLand);
    vec![
        case("planner-sigkill", sig("brswarm-planner", SIGKILL), "planner-1", 6.0, one, planner),
        case("planner-sigstop", sig("brswarm-planner", SIGSTOP), "planner-1 hung", 6.0, one, planner),
        case("coordinator-sigkill", sig("brswarm-coordinator", SIGKILL), "coordinator died", 3.0, None, launcher),
        // a hung coordinator: the bridge's plan rule (1.5 s) comes before the watchdog (2 s)
        case(
            "coordinator-sigstop",
            sig("brswarm-coordinator", SIGSTOP),
            "coordinator hung",
            4.5,
            None,
            rule("plan-stale", true, Since::LastPlan, Wait::PlanLand),
        ),
        case("mocap-sigkill", sig("brswarm-mocap", SIGKILL), "mocap died", 3.0, None, launcher),
        case("mocap-sigstop", sig("brswarm-mocap", SIGSTOP), "mocap hung", 4.5, None, mocap_silent),
        // the lander lands the drones of a dead or hung bridge: no bridge to report
        case("bridge-sigkill", sig("brswarm-bridge", SIGKILL), "bridge died", 3.0, None, None),
        // a hung bridge is fenced (SIGKILL) by the standby lander 0.15 s after its last setpoint
        case("bridge-sigstop", sig("brswarm-bridge", SIGSTOP), "bridge died", 4.5, None, None),
        case("recorder-sigkill", sig("brswarm-recorder", SIGKILL), "recorder died", 3.0, None, launcher),
        case("recorder-sigstop", sig("brswarm-recorder", SIGSTOP), "recorder hung", 4.5, None, launcher),
        // the mocap source goes silent: every drone holds after 0.3 s, lands after 1.5 s
        case("natnet-silent", Fault::Natnet(SourceFault::Silent), "mocap-silent", 3.0, None, mocap_silent),
        case("poses-silent", Fault::Poses(SourceFault::Silent), "mocap-silent", 3.0, None, mocap_silent),
        // one body lost: its drone holds, then lands; the others fly on
        case(
            "natnet-untracked",
            Fault::Natnet(SourceFault::Untracked),
            "cf2 landed (mocap-stale)",
            3.0,
            one,
            rule("mocap-stale", true, Since::LastFreshPose, Wait::MocapLand),
        ),
        // the stream freezes (every pose repeated bit for bit): 30 frames later every pose
        // is stale; every drone holds, then lands 1.5 s after its last fresh pose
        case(
            "natnet-frozen",
            Fault::Natnet(SourceFault::Frozen),
            "mocap-frozen",
            3.0,
            None,
            rule("mocap-frozen", true, Since::LastFreshPose, Wait::MocapLand),
        ),
        // the drones' link: the Crazyswarm2 server disappears (detected within 1 s)
        case(
            "crazyswarm2-server-exits",
            Fault::Crazyswarm2Gone,
            "link-lost",
            3.0,
            None,
            rule("link-lost", false, Since::Fault, Wait::AtOnce),
        ),
        // malformed packets are counted and dropped; the run goes on to its end
        Case {
            absorbed: true,
            ..case(
                "natnet-garbage",
                Fault::Natnet(SourceFault::Garbage),
                ", bad ",
                0.0,
                None,
                rule("run-end", false, Since::Fault, Wait::AtOnce),
            )
        },
    ]
}

/// What one case measured.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Case name.
    pub case: String,
    /// From the fault to the concerned drones on the ground, s (`null`: never).
    pub down_after_s: Option<f64>,
    /// From the first `plan` to the concerned drones on the ground, s, by the messages'
    /// own stamps (`null`: never).
    pub down_after_start_s: Option<f64>,
    /// The stated bound, s.
    pub bound_s: f64,
    /// Every drone on the ground when the run ended.
    pub all_down_at_end: bool,
    /// Smallest true distance between two drones over the run, m.
    pub min_separation_m: f64,
    /// `game.safety_distance_m`.
    pub safety_distance_m: f64,
    /// The launcher's exit code (`null`: killed).
    pub exit_code: Option<i32>,
    /// The launcher's message named the fault.
    pub named: bool,
    /// The recording was readable (and by which reader).
    pub mcap: String,
    /// Per drone: the reason of its landing in `bridge/safety` (`null`: never seen landing).
    pub reasons: Vec<Option<String>>,
    /// Per drone: from the fault to its landing in `bridge/safety`, s (`null`: never).
    pub landing_after_s: Vec<Option<f64>>,
    /// The concerned drones' earliest landing after the rule's cause ([`SafetyRule::after`]),
    /// s (`null`: no rule, or not seen).
    pub rule_wait_s: Option<f64>,
    /// The rule's wait, s.
    pub rule_s: Option<f64>,
    /// Everything held.
    pub pass: bool,
    /// Not run: its stand-in is not available here (`why` says which).
    pub skipped: bool,
    /// Why not, when it did not: every check but the timing bound (those a loaded
    /// machine cannot change).
    pub why: Vec<String>,
    /// The concerned drones were down later than the bound (a wall-clock figure of this
    /// machine: the command fails on it, the tests that run the matrix print it).
    pub late: Option<String>,
}

/// The pid of a live process of `run_id` whose executable is `exe` (planners: the one of
/// `agent`).
pub fn find_pid(run_id: &str, exe: &str, agent: usize) -> Option<i32> {
    run_processes(run_id).into_iter().find_map(|(pid, args)| {
        let is_exe = args.first().is_some_and(|a| Path::new(a).file_name().is_some_and(|f| f == exe));
        let of_agent =
            exe != "brswarm-planner" || args.windows(2).any(|w| w[0] == "--agent" && w[1] == agent.to_string());
        (is_exe && of_agent).then_some(pid)
    })
}

/// Every live process started for `run_id` (its command line carries `--run-id ID`),
/// the launcher itself left out: pid and command line.
pub fn run_processes(run_id: &str) -> Vec<(i32, Vec<String>)> {
    let Ok(entries) = std::fs::read_dir("/proc") else { return Vec::new() };
    let mut out = Vec::new();
    for e in entries.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else { continue };
        let Ok(raw) = std::fs::read(e.path().join("cmdline")) else { continue };
        let args: Vec<String> =
            raw.split(|b| *b == 0).filter(|s| !s.is_empty()).map(|s| String::from_utf8_lossy(s).into_owned()).collect();
        let of_run = args.windows(2).any(|w| w[0] == "--run-id" && w[1] == run_id);
        if of_run && args.get(1).is_none_or(|a| a != "launch") {
            out.push((pid, args));
        }
    }
    out
}

/// A stand-in process, killed on drop.
struct Peer(std::process::Child);

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts the mocap stand-in a case needs; returns it and the `--set`s pointing the run
/// at it. `None` for a signal fault.
fn start_standin(
    args: &ChaosArgs,
    case: &Case,
    config: &RunConfig,
    out: &Path,
    run_id: &str,
) -> anyhow::Result<Option<(Peer, Vec<String>)>> {
    let bodies: Vec<String> = config
        .scenario()
        .agents
        .iter()
        .map(|a| format!("{}={},{},{}", a.name, a.start.x, a.start.y, a.start.z))
        .collect();
    let log = out.join(format!("{}.standin.jsonl", case.name));
    let _ = std::fs::remove_file(&log);
    let at = format!("{STANDIN_FAULT_S}");
    match case.fault {
        Fault::Signal { .. } => Ok(None),
        Fault::Natnet(f) => {
            let exe = std::env::current_exe()?.with_file_name("natnet_standin");
            anyhow::ensure!(exe.exists(), "{} is missing: cargo build --workspace --bins builds it", exe.display());
            let mut cmd = Process::new(&exe);
            cmd.arg("--bodies").arg(bodies.join(";")).arg("--command-port").arg("0").arg("--timeout").arg("120");
            // the bodies where the simulated drones truly are (the bridge confirms their
            // touch-downs by mocap)
            cmd.arg("--follow-run").arg(run_id);
            // a real mocap's noise (0.2 mm): a pose repeated bit for bit while the bridge's
            // sim/truth lags on a loaded machine would count as a frozen stream
            cmd.arg("--noise-m").arg("0.0002");
            cmd.arg("--log").arg(&log).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null());
            match f {
                SourceFault::Silent => cmd.arg("--stop-after").arg(&at),
                SourceFault::Untracked => cmd.arg("--untrack").arg(format!("cf2@{at}")),
                SourceFault::Garbage => cmd.arg("--garbage-every").arg("5"),
                SourceFault::Frozen => cmd.arg("--freeze-after").arg(&at),
            };
            let peer = Peer(cmd.spawn().with_context(|| format!("starting {}", exe.display()))?);
            let addr = poll_log(&log, |v| v["event"] == "start", Duration::from_secs(10))
                .and_then(|v| v["command_addr"].as_str().map(str::to_string))
                .with_context(|| format!("natnet_standin did not start (log {})", log.display()))?;
            let sets = vec![
                "mocap.source=\"natnet\"".to_string(),
                format!("mocap.natnet_server=\"{addr}\""),
                "mocap.natnet_local=\"127.0.0.1\"".to_string(),
            ];
            Ok(Some((peer, sets)))
        }
        Fault::Poses(_) => {
            let domain = 120 + std::process::id() % 40;
            let peer_args = ["--poses".to_string(), bodies.join(";"), "--stop-after".to_string(), at];
            let peer = python_peer(&args.peers.join("poses_publisher.py"), domain, &peer_args, &log)?;
            let sets = vec![
                "mocap.source=\"poses\"".to_string(),
                format!("mocap.ros_domain_id={domain}"),
                // the publisher's poses are static (the starts, bit for bit): the drones fly
                // away from them, which mocap integrity catches first (a frozen stream, the
                // tracking error, plans from the starts: docs/safety.md); this case is about
                // a source that goes silent, so those rules are off for it
                "mocap.frozen_frames=0".to_string(),
                "safety.tracking_error_m=1000".to_string(),
                "safety.plan_start_m=1000".to_string(),
            ];
            Ok(Some((peer, sets)))
        }
        Fault::Crazyswarm2Gone => {
            let domain = 100 + std::process::id() % 20; // DDS domain ids end at 232
            let names: Vec<String> = config.scenario().agents.iter().map(|a| a.name.clone()).collect();
            let peer_args =
                ["--robots".to_string(), names.join(","), "--exit-after".to_string(), format!("{SERVER_EXIT_S}")];
            let peer = python_peer(&args.peers.join("crazyswarm2_server.py"), domain, &peer_args, &log)?;
            let sets = vec![
                "bridge.backend=\"crazyswarm2\"".to_string(),
                "bridge.dry_run=true".to_string(),
                "mocap.source=\"sim\"".to_string(),
                "bridge.dds_interface=\"127.0.0.1\"".to_string(),
                format!("ROS_DOMAIN_ID={domain}"),
            ];
            Ok(Some((peer, sets)))
        }
    }
}

/// Starts a cyclonedds stand-in `script` (`BRSWARM_PYTHON`) on DDS `domain` with
/// `peer_args`, `--timeout 120` and `--log log`, and waits for its `ready` line.
fn python_peer(script: &Path, domain: u32, peer_args: &[String], log: &Path) -> anyhow::Result<Peer> {
    let py = std::env::var_os("BRSWARM_PYTHON")
        .with_context(|| format!("{} needs BRSWARM_PYTHON (a venv with tests/requirements.txt)", script.display()))?;
    let mut cmd = Process::new(py);
    cmd.arg(script).args(peer_args).arg("--domain").arg(domain.to_string());
    cmd.arg("--timeout").arg("120").arg("--log").arg(log);
    cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null());
    let peer = Peer(cmd.spawn().with_context(|| format!("starting {}", script.display()))?);
    poll_log(log, |v| v["kind"] == "ready", Duration::from_secs(20))
        .with_context(|| format!("{} did not start (log {})", script.display(), log.display()))?;
    Ok(peer)
}

/// The first JSON line of `path` that `f` accepts, waiting up to `timeout`.
fn poll_log(path: &Path, f: impl Fn(&serde_json::Value) -> bool, timeout: Duration) -> Option<serde_json::Value> {
    let t = Instant::now();
    while t.elapsed() < timeout {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        if let Some(v) = text.lines().filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok()).find(|v| f(v)) {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// Runs one case and measures it.
fn run_case(args: &ChaosArgs, case: &Case, config: &RunConfig, out: &Path) -> anyhow::Result<Row> {
    let run_id = format!("chaos-{}-{}", case.name, std::process::id());
    let run_dir = out.join("runs");
    let exe = std::env::current_exe().context("locating brswarm")?;
    let standin = start_standin(args, case, config, out, &run_id)?;
    let mut cmd = Process::new(&exe);
    cmd.arg("launch").arg(&args.config).arg("--run-id").arg(&run_id);
    for s in args.set.iter().chain(standin.iter().flat_map(|(_, sets)| sets)) {
        match s.strip_prefix("ROS_DOMAIN_ID=") {
            Some(domain) => cmd.env("ROS_DOMAIN_ID", domain),
            None => cmd.arg("--set").arg(s),
        };
    }
    let mut standin = standin;
    // last, so the runs land where this runner looks
    cmd.arg("--set").arg(format!("launch.run_dir={}", run_dir.display()));
    cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).env("RUST_BACKTRACE", "0");
    let mut child = cmd.spawn().context("starting brswarm launch")?;
    // Read its output on threads (it can be long).
    let mut stdout = child.stdout.take().context("stdout")?;
    let mut stderr = child.stderr.take().context("stderr")?;
    let out_thread = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let err_thread = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });

    let bus = Bus::open(&run_id, "chaos")?;
    let plans = bus.subscriber(topic::PLAN)?;
    let truth = bus.subscriber(topic::SIM_TRUTH)?;
    let mocap = bus.subscriber(topic::MOCAP_STATE)?;
    let health = bus.subscriber(topic::HEALTH)?;
    let safety_reports = bus.subscriber(topic::BRIDGE_SAFETY)?;
    let mut bad_input = String::new();
    let n = config.agent_count();
    let floor = config.scenario().floor_z_m.unwrap_or(0.0);
    let mut seen = Observed::new(n);
    let mut first_plan: Option<Instant> = None;
    let started = Instant::now();
    let deadline = Duration::from_secs(120);
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break Some(s);
        }
        if started.elapsed() > deadline {
            let _ = child.kill();
            break None;
        }
        plans.drain_with(|p: &Plan| {
            if !p.finished {
                first_plan.get_or_insert_with(Instant::now);
                seen.first_plan_ns.get_or_insert(p.header.mono_ns);
                seen.last_plan_ns = Some(p.header.mono_ns);
            }
            let failed = p.agent_count() > FAULTED_AGENT && matches!(p.status(FAULTED_AGENT), Ok(AgentStatus::Failed));
            if failed && seen.fault_ns.is_some() && seen.failed_plan_ns.is_none() {
                seen.failed_plan_ns = Some(p.header.mono_ns);
            }
        })?;
        truth.drain_with(|t: &SimTruth| {
            let k = t.agent_count().min(n);
            let z_down = |i: usize| t.position_m[i][2] <= floor + GROUND_M;
            for i in 0..k {
                for j in i + 1..k {
                    let d: f64 = (0..3).map(|a| (t.position_m[i][a] - t.position_m[j][a]).powi(2)).sum::<f64>().sqrt();
                    seen.min_separation_m = seen.min_separation_m.min(d);
                }
            }
            seen.all_down_at_end = k == n && (0..k).all(z_down);
            let concerned = match case.agent {
                Some(a) => a < k && z_down(a),
                None => seen.all_down_at_end,
            };
            if let Some(f) = seen.fault_ns
                && concerned
                && seen.down_ns.is_none()
            {
                seen.down_ns = Some(t.header.mono_ns.max(f));
            }
        })?;
        safety_reports.drain_with(|r: &SafetyReport| {
            for (i, drone) in seen.drones.iter_mut().enumerate().take(r.agent_count()) {
                let (Ok(state), Ok(reason)) = (r.state(i), r.reason(i)) else { continue };
                drone.on_report(state, reason.as_str(), r.since_mono_ns[i], seen.fault_ns);
            }
        })?;
        let flying = first_plan.is_some();
        let untracked =
            matches!(case.fault, Fault::Natnet(SourceFault::Untracked) | Fault::Poses(SourceFault::Untracked));
        let frozen = matches!(case.fault, Fault::Natnet(SourceFault::Frozen) | Fault::Poses(SourceFault::Frozen));
        mocap.drain_with(|m: &MocapState| {
            seen.last_mocap_ns = Some(m.header.mono_ns);
            let tracked = m.agent_count() > FAULTED_AGENT && m.valid[FAULTED_AGENT] && !m.stale[FAULTED_AGENT];
            if tracked {
                seen.last_fresh_pose_ns = Some(m.header.mono_ns);
            }
            if untracked
                && flying
                && seen.fault_ns.is_none()
                && m.agent_count() > FAULTED_AGENT
                && !m.valid[FAULTED_AGENT]
            {
                seen.fault_ns = Some(m.header.mono_ns);
            }
            // a frozen stream: from the first state that has the faulted agent frozen (a
            // lone invalid frame before it is not the fault)
            if frozen
                && flying
                && seen.fault_ns.is_none()
                && m.agent_count() > FAULTED_AGENT
                && m.integrity[FAULTED_AGENT] & MocapState::INTEGRITY_FROZEN != 0
            {
                seen.fault_ns = Some(m.header.mono_ns);
            }
        })?;
        health.drain_with(|h: &Health| {
            if h.kind() == Ok(ProcessKind::Mocap) && h.message().contains(", bad ") && bad_input.is_empty() {
                bad_input = format!("mocap health: {}", h.message());
            }
        })?;
        let silent = matches!(case.fault, Fault::Natnet(SourceFault::Silent) | Fault::Poses(SourceFault::Silent));
        if silent
            && flying
            && seen.fault_ns.is_none()
            && seen.last_mocap_ns.is_some_and(|t| monotonic_ns().saturating_sub(t) > 250_000_000)
        {
            seen.fault_ns = seen.last_mocap_ns; // the silence began after the last state
        }
        if case.fault == Fault::Crazyswarm2Gone
            && seen.fault_ns.is_none()
            && let Some((peer, _)) = standin.as_mut()
            && peer.0.try_wait()?.is_some()
        {
            seen.fault_ns = Some(monotonic_ns()); // the server is gone
        }
        if let Fault::Signal { exe, signal } = case.fault
            && seen.fault_ns.is_none()
            && first_plan.is_some_and(|t| t.elapsed().as_secs_f64() >= args.fault_at_s)
        {
            match find_pid(&run_id, exe, FAULTED_AGENT) {
                Some(pid) => {
                    // SAFETY: kill(2) on a process of the run we started; no memory is touched.
                    unsafe { libc::kill(pid, signal) };
                    seen.fault_ns = Some(monotonic_ns());
                }
                None => bail!("{}: no {exe} process of run {run_id} to signal", case.name),
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stdout = out_thread.join().unwrap_or_default();
    let stderr = err_thread.join().unwrap_or_default();
    seen.output = format!("{stdout}\n{stderr}\n{bad_input}");
    drop(standin);
    std::fs::write(out.join(format!("{}.log", case.name)), &seen.output)?;
    let mcap_path = run_dir.join(&run_id).join("run.mcap");
    seen.mcap = check_mcap(&mcap_path, &args.peers).map_err(|e| format!("{e:#}"));
    seen.exit_code = status.and_then(|s| s.code());
    let top_m = config.scenario().agents.iter().map(|a| a.start.z - floor).fold(0.0, f64::max);
    let bound_s = case.bound_s + (top_m - 0.3).max(0.0) / brswarm_bridge::LAND_SPEED_MPS;
    Ok(judge(case, bound_s, &Limits::of(config), &seen))
}

/// One drone's transitions in `bridge/safety`, as a case's verdict reads them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DroneSafety {
    /// The hold in effect when it began landing, if it held after the fault: since
    /// (`CLOCK_MONOTONIC` ns) and reason.
    pub hold: Option<(u64, String)>,
    /// Its first landing (landing, landed or emergency): since (ns) and reason.
    pub landing: Option<(u64, String)>,
}

impl DroneSafety {
    /// Takes this drone's entry of a report: `state` since `since_ns` for `reason`, with
    /// the fault injected at `fault_ns` (holds before it are not the fault's).
    pub fn on_report(&mut self, state: SafetyState, reason: &str, since_ns: u64, fault_ns: Option<u64>) {
        if self.landing.is_some() {
            return;
        }
        match state {
            SafetyState::Landing | SafetyState::Landed | SafetyState::Emergency => {
                self.landing = Some((since_ns, reason.to_string()));
            }
            SafetyState::Hold if fault_ns.is_some_and(|f| since_ns >= f) => {
                self.hold = Some((since_ns, reason.to_string()));
            }
            SafetyState::Flying if self.hold.as_ref().is_some_and(|(t, _)| since_ns > *t) => self.hold = None,
            SafetyState::Hold | SafetyState::Flying => {}
        }
    }
}

/// What a case's run showed: the plain rows its verdict ([`judge`]) reads. Times are
/// `CLOCK_MONOTONIC` ns from the run's bus.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    /// When the fault was injected (`None`: never).
    pub fault_ns: Option<u64>,
    /// The first `plan` published (the flight's start).
    pub first_plan_ns: Option<u64>,
    /// When the concerned drones were first all on the ground (sim truth) after it.
    pub down_ns: Option<u64>,
    /// Every drone on the ground in the last `sim/truth`.
    pub all_down_at_end: bool,
    /// Smallest true distance between two drones, m.
    pub min_separation_m: f64,
    /// The launcher's exit code (`None`: killed).
    pub exit_code: Option<i32>,
    /// The launcher's output (stdout, stderr, and what the mocap's health said).
    pub output: String,
    /// The recording's check: which reader read how much, or why it failed.
    pub mcap: Result<String, String>,
    /// Per drone, from `bridge/safety`.
    pub drones: Vec<DroneSafety>,
    /// The last `plan` published.
    pub last_plan_ns: Option<u64>,
    /// The last `mocap/state` published.
    pub last_mocap_ns: Option<u64>,
    /// The last `mocap/state` with the faulted agent's pose fresh.
    pub last_fresh_pose_ns: Option<u64>,
    /// The first `plan` after the fault with the faulted agent `Failed`.
    pub failed_plan_ns: Option<u64>,
}

impl Observed {
    /// Nothing seen yet, of `agents` drones.
    pub fn new(agents: usize) -> Self {
        Self {
            fault_ns: None,
            first_plan_ns: None,
            down_ns: None,
            all_down_at_end: false,
            min_separation_m: f64::INFINITY,
            exit_code: None,
            output: String::new(),
            mcap: Err("not read".to_string()),
            drones: vec![DroneSafety::default(); agents],
            last_plan_ns: None,
            last_mocap_ns: None,
            last_fresh_pose_ns: None,
            failed_plan_ns: None,
        }
    }

    fn since_ns(&self, since: Since) -> Option<u64> {
        match since {
            Since::Fault => self.fault_ns,
            Since::LastPlan => self.last_plan_ns,
            Since::LastMocap => self.last_mocap_ns,
            Since::LastFreshPose => self.last_fresh_pose_ns,
            Since::PlannerFailed => self.failed_plan_ns,
        }
    }
}

/// The run's limits a verdict checks against.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// `game.safety_distance_m`, m.
    pub safety_distance_m: f64,
    /// The `[safety]` waits.
    pub safety: brswarm_config::SafetyConfig,
}

impl Limits {
    /// The limits of `config`.
    pub fn of(config: &RunConfig) -> Self {
        Self { safety_distance_m: config.game.safety_distance_m, safety: config.safety.clone() }
    }
}

/// Seconds from `from_ns` to `to_ns` (negative when `to_ns` is earlier).
fn seconds_between(from_ns: u64, to_ns: u64) -> f64 {
    (i128::from(to_ns) - i128::from(from_ns)) as f64 * 1e-9
}

/// The verdict of one case on what its run showed, `bound_s` being its stated bound
/// (adjusted for the starting height): the row of the table, `pass` and `why` included.
///
/// Checks (module docs): the concerned drones on the ground within the bound; every
/// drone down at the end; the separation; the exit code and message; the recording; and
/// on `bridge/safety`, the case's [`SafetyRule`] (reason, hold first, no landing before
/// the rule's wait) and the other drones' reason ([`Case::others`]).
pub fn judge(case: &Case, bound_s: f64, limits: &Limits, seen: &Observed) -> Row {
    let mut why = Vec::new();
    let mut late = None;
    let down_after_s = match (seen.fault_ns, seen.down_ns) {
        (Some(f), Some(d)) => Some(seconds_between(f, d).max(0.0)),
        _ => None,
    };
    if case.absorbed {
        // nothing to measure: the run must go on as if nothing happened
    } else if seen.fault_ns.is_none() {
        why.push("the fault was never injected (the run did not start?)".to_string());
    } else {
        match down_after_s {
            Some(s) if s <= bound_s => {}
            Some(s) => late = Some(format!("down after {s:.2} s > bound {bound_s:.1} s")),
            None => why.push("the concerned drones never reached the ground".to_string()),
        }
    }
    if !seen.all_down_at_end {
        why.push("not every drone on the ground at the end".to_string());
    }
    if seen.min_separation_m < limits.safety_distance_m {
        why.push(format!("separation {:.3} m < {} m", seen.min_separation_m, limits.safety_distance_m));
    }
    let exit_code = seen.exit_code;
    if case.absorbed && exit_code != Some(0) {
        why.push(format!("exit code {exit_code:?}, expected 0 (the stack absorbs this fault)"));
    } else if !case.absorbed && (exit_code == Some(0) || exit_code.is_none()) {
        why.push(format!("exit code {exit_code:?}, expected non-zero"));
    }
    let named = seen.output.contains(case.expect);
    if !named {
        why.push(format!("the message does not name {:?}", case.expect));
    }
    if let Err(e) = &seen.mcap {
        why.push(format!("recording: {e}"));
    }
    let n = seen.drones.len();
    let concerned: Vec<usize> = match case.agent {
        Some(a) => vec![a],
        None => (0..n).collect(),
    };
    let mut rule_wait_s: Option<f64> = None;
    let mut rule_s = None;
    if let Some(rule) = case.rule {
        let wait = rule.wait.seconds(&limits.safety);
        rule_s = Some(wait);
        let cause = seen.since_ns(rule.after);
        if cause.is_none() && !case.absorbed {
            why.push(format!("{:?}: its time was never seen on the bus", rule.after));
        }
        for &i in &concerned {
            let Some((landing_ns, reason)) = seen.drones.get(i).and_then(|d| d.landing.as_ref()) else {
                why.push(format!("drone {i}: no landing in bridge/safety"));
                continue;
            };
            if reason != rule.reason {
                why.push(format!("drone {i} landed for {reason}, expected {}", rule.reason));
            }
            if rule.holds_first {
                match &seen.drones[i].hold {
                    Some((hold_ns, held)) if held == rule.reason && hold_ns <= landing_ns => {}
                    Some((_, held)) => {
                        why.push(format!("drone {i} held for {held} before landing, expected {}", rule.reason))
                    }
                    None => why.push(format!("drone {i} landed without holding first")),
                }
            }
            if let Some(c) = cause
                && !case.absorbed
            {
                let after = seconds_between(c, *landing_ns);
                rule_wait_s = Some(rule_wait_s.map_or(after, |w| w.min(after)));
                if after < wait - rule.after.slack_s() {
                    why.push(format!(
                        "drone {i} landed {after:.2} s after {:?}, before the rule's {wait} s",
                        rule.after
                    ));
                }
            }
        }
    }
    if let Some(others) = case.others {
        for j in (0..n).filter(|j| !concerned.contains(j)) {
            match seen.drones[j].landing.as_ref() {
                Some((_, reason)) if reason == others => {}
                Some((_, reason)) => {
                    why.push(format!("drone {j} landed for {reason}, expected {others}: the others fly on"))
                }
                None => why.push(format!("drone {j}: no landing in bridge/safety")),
            }
        }
    }
    fn landing(d: &DroneSafety) -> Option<&(u64, String)> {
        d.landing.as_ref()
    }
    Row {
        case: case.name.to_string(),
        down_after_s,
        down_after_start_s: seen.first_plan_ns.zip(seen.down_ns).map(|(p, d)| seconds_between(p, d)),
        bound_s,
        all_down_at_end: seen.all_down_at_end,
        min_separation_m: seen.min_separation_m,
        safety_distance_m: limits.safety_distance_m,
        exit_code,
        named,
        mcap: seen.mcap.clone().unwrap_or_else(|e| format!("unreadable: {e}")),
        reasons: seen.drones.iter().map(|d| landing(d).map(|(_, r)| r.clone())).collect(),
        landing_after_s: seen
            .drones
            .iter()
            .map(|d| landing(d).zip(seen.fault_ns).map(|((t, _), f)| seconds_between(f, *t)))
            .collect(),
        rule_wait_s,
        rule_s,
        pass: why.is_empty() && late.is_none(),
        skipped: false,
        why,
        late,
    }
}

/// Reads the recording: with the official python reader when `BRSWARM_PYTHON` is set,
/// else with ours. Returns which reader read how many messages.
fn check_mcap(path: &Path, peers: &Path) -> anyhow::Result<String> {
    if let Some(py) = std::env::var_os("BRSWARM_PYTHON") {
        let script = peers.join("mcap_check.py");
        let out = Process::new(py)
            .arg(&script)
            .arg(path)
            .output()
            .with_context(|| format!("running {}", script.display()))?;
        if !out.status.success() {
            bail!("{} failed: {}", script.display(), String::from_utf8_lossy(&out.stderr).trim());
        }
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).context("mcap_check.py output")?;
        return Ok(format!("python mcap: {} messages", report["messages"]));
    }
    let recording = brswarm_record::Recording::open(path)?;
    let count = recording.messages().count();
    Ok(format!("brswarm reader: {count} messages"))
}

/// `brswarm chaos` for the CLI.
pub fn run(args: &ChaosArgs) -> anyhow::Result<Vec<Row>> {
    if args.backend == ChaosBackend::Crazyswarm2 {
        let config = RunConfig::load(&args.config, &args.set)?;
        crate::chaos_real::run(args, &config)?;
        return Ok(Vec::new());
    }
    let all = cases();
    if args.list {
        for c in &all {
            println!("{:<22} bound {:.1} s, expects {:?}", c.name, c.bound_s, c.expect);
        }
        return Ok(Vec::new());
    }
    for o in &args.only {
        if !all.iter().any(|c| c.name == o) {
            bail!("--only {o:?}: no such case (brswarm chaos --list)");
        }
    }
    let config = RunConfig::load(&args.config, &args.set)?;
    let out = args.out.clone().unwrap_or_else(|| config.launch.run_dir.join("chaos"));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut rows = Vec::new();
    for case in all.iter().filter(|c| args.only.is_empty() || args.only.iter().any(|o| o == c.name)) {
        eprintln!("chaos: {} ...", case.name);
        let needs_python = matches!(case.fault, Fault::Poses(_) | Fault::Crazyswarm2Gone);
        if needs_python && std::env::var_os("BRSWARM_PYTHON").is_none() {
            eprintln!("SKIPPED: chaos {}: needs BRSWARM_PYTHON (a venv with tests/requirements.txt)", case.name);
            rows.push(Row {
                case: case.name.to_string(),
                down_after_s: None,
                down_after_start_s: None,
                bound_s: case.bound_s,
                all_down_at_end: false,
                min_separation_m: f64::NAN,
                safety_distance_m: config.game.safety_distance_m,
                exit_code: None,
                named: false,
                mcap: String::new(),
                reasons: Vec::new(),
                landing_after_s: Vec::new(),
                rule_wait_s: None,
                rule_s: None,
                pass: false,
                skipped: true,
                why: vec!["needs BRSWARM_PYTHON".to_string()],
                late: None,
            });
            continue;
        }
        let row = run_case(args, case, &config, &out)?;
        eprintln!("chaos: {} {}", case.name, if row.pass { "ok" } else { "FAILED" });
        rows.push(row);
    }
    print!("{}", table(&rows));
    if let Some(p) = &args.json {
        std::fs::write(p, serde_json::to_string_pretty(&rows)? + "\n")
            .with_context(|| format!("writing {}", p.display()))?;
    }
    // a row fails unless skipped, passed, or only late while the timing is reported only
    let excused = |r: &&Row| r.skipped || r.pass || args.timing_report_only && r.why.is_empty();
    let failed: Vec<&str> = rows.iter().filter(|r| !excused(r)).map(|r| r.case.as_str()).collect();
    if !failed.is_empty() {
        bail!("fault cases failed: {}", failed.join(", "));
    }
    Ok(rows)
}

/// The fault matrix as a table.
pub fn table(rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<22} {:>14} {:>8} {:>10} {:>9} {:>5}  verdict",
        "fault", "down after s", "bound s", "min sep m", "exit", "named"
    );
    for r in rows {
        let down = r.down_after_s.map_or_else(|| "never".to_string(), |d| format!("{d:.2}"));
        let exit = r.exit_code.map_or_else(|| "killed".to_string(), |c| c.to_string());
        let verdict = if r.skipped {
            format!("SKIPPED: {}", r.why.join("; "))
        } else if r.pass {
            "ok".to_string()
        } else {
            format!("FAILED: {}", r.why.iter().chain(&r.late).cloned().collect::<Vec<_>>().join("; "))
        };
        let _ = writeln!(
            s,
            "{:<22} {:>14} {:>8.1} {:>10.3} {:>9} {:>5}  {}",
            r.case, down, r.bound_s, r.min_separation_m, exit, r.named, verdict
        );
    }
    s
}

#[cfg(test)]
mod tests;
