//! `brswarm soak CONFIG --minutes N`: one long simulated launch with a planner fault
//! every minute (`--fault-every-s`; SIGKILL and SIGSTOP in turn, rotating over the
//! agents, with `launch.restart = "planners"`), watched from outside (`docs/safety.md`,
//! "Soak").
//!
//! Prints per minute the resident memory (RSS) of every process kind and the cycle-time
//! p99, and at the end checks: RSS of every process flat after warm-up (< 10 % growth
//! from its first sample once the run and the process are [`WARM_UP`] old, to its last;
//! a restarted planner counts from its own start), cycle p99 of the last minute within 25 % (+2 ms) of the second minute's, and
//! no message lost in the MCAP without being counted (per single-publisher counter topic,
//! the gaps in the file ≤ the recorder's `dropped` count). Exits non-zero when a check
//! fails.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_config::RunConfig;
use brswarm_msgs::{Bus, Plan, topic};
use serde::Serialize;

/// How long a process runs before its memory counts as warm.
pub const WARM_UP: Duration = Duration::from_secs(60);

/// Options of `brswarm soak`.
#[derive(Debug, Clone, clap::Args)]
pub struct SoakArgs {
    /// The run config (TOML), e.g. `configs/swap4.toml`.
    pub config: PathBuf,
    /// Override a config key by its dotted path (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Length of the run, minutes (≥ 2). Default 20.
    #[arg(long, default_value_t = 20)]
    pub minutes: u64,
    /// Seconds between two faults (the first comes at half of it). Default 60.
    #[arg(long, default_value_t = 60)]
    pub fault_every_s: u64,
    /// Where the run goes (default `launch.run_dir`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write the figures as JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// What one minute measured.
#[derive(Debug, Clone, Serialize)]
pub struct Minute {
    /// Minute from the start of the flight (0-based).
    pub minute: u64,
    /// Largest RSS seen in the minute per process (name), kB.
    pub rss_kb: BTreeMap<String, u64>,
    /// Cycle time p99 of the minute's plans, ms.
    pub cycle_p99_ms: f64,
    /// Cycles planned in the minute.
    pub cycles: usize,
    /// The faults injected in the minute.
    pub faults: Vec<String>,
}

/// The soak's figures and verdict.
#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    /// Per minute.
    pub minutes: Vec<Minute>,
    /// Per process: RSS growth from minute 1 to the last minute, %.
    pub rss_growth_pct: BTreeMap<String, f64>,
    /// Per counter topic: (gaps in the file, counted as dropped by the recorder).
    pub losses: BTreeMap<String, (u64, u64)>,
    /// The launcher's exit code.
    pub exit_code: Option<i32>,
    /// Failed checks.
    pub failures: Vec<String>,
}

/// `name → (pid, RSS kB)` of the run's live processes (`planner-I` for planners).
fn rss_of_run(run_id: &str) -> BTreeMap<String, (u32, u64)> {
    let mut out = BTreeMap::new();
    for (pid, args) in crate::chaos::run_processes(run_id) {
        let exe = args.first().and_then(|a| Path::new(a).file_name()).map(|f| f.to_string_lossy().into_owned());
        let Some(exe) = exe else { continue };
        let mut name = exe.trim_start_matches("brswarm-").to_string();
        if let Some(w) = args.windows(2).find(|w| w[0] == "--agent") {
            name = format!("{name}-{}", w[1]);
        }
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
        let rss = status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.split_whitespace().next()?.parse::<u64>().ok())
            .unwrap_or(0);
        out.insert(name, (pid as u32, rss));
    }
    out
}

fn p99(ms: &mut [f64]) -> f64 {
    ms.sort_by(f64::total_cmp);
    if ms.is_empty() { 0.0 } else { ms[((ms.len() - 1) as f64 * 0.99).round() as usize] }
}

/// `brswarm soak` for the CLI.
pub fn run(args: &SoakArgs) -> anyhow::Result<SoakReport> {
    if args.minutes < 2 {
        bail!("--minutes {}: a soak needs at least 2 minutes (minute 0 is warm-up)", args.minutes);
    }
    let config = RunConfig::load(&args.config, &args.set)?;
    let dt = config.game.dt_s;
    let steps = ((args.minutes * 60) as f64 / dt).ceil() as u64 + 25;
    let run_dir = args.out.clone().unwrap_or_else(|| config.launch.run_dir.clone());
    let run_id = format!("soak-{}", std::process::id());
    let exe = std::env::current_exe().context("locating brswarm")?;
    let mut cmd = Process::new(&exe);
    cmd.arg("launch").arg(&args.config).arg("--run-id").arg(&run_id);
    let mut sets = args.set.clone();
    sets.extend([
        format!("game.steps={steps}"),
        // the drones hover at their goals for the rest of the run instead of ending it
        "game.goal_tolerance_m=1e-9".to_string(),
        "launch.restart=\"planners\"".to_string(),
        "launch.restart_limit=1000".to_string(),
        format!("launch.run_dir={}", run_dir.display()),
    ]);
    for s in &sets {
        cmd.arg("--set").arg(s);
    }
    cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null()).env("RUST_BACKTRACE", "0");
    let mut child = cmd.spawn().context("starting brswarm launch")?;
    let bus = Bus::open(&run_id, "soak")?;
    let plans = bus.subscriber(topic::PLAN)?;
    let n = config.agent_count();

    let mut minutes: Vec<Minute> = Vec::new();
    let mut cycle_ms: Vec<f64> = Vec::new();
    let mut rss: BTreeMap<String, u64> = BTreeMap::new();
    let mut first_rss: BTreeMap<(String, u32), u64> = BTreeMap::new();
    let mut last_rss: BTreeMap<(String, u32), u64> = BTreeMap::new();
    let mut seen: BTreeMap<u32, Instant> = BTreeMap::new();
    let mut faults: Vec<String> = Vec::new();
    let mut injected = 0u64;
    let every = args.fault_every_s.max(2);
    let mut started: Option<Instant> = None;
    let mut next_sample = Instant::now();
    let mut k = 0u64;
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break s;
        }
        plans.drain_with(|p: &Plan| {
            if !p.finished {
                started.get_or_insert_with(Instant::now);
                cycle_ms.push(f64::from(p.cycle_elapsed_us) / 1e3);
            }
        })?;
        if let Some(t0) = started {
            if Instant::now() >= next_sample {
                next_sample = Instant::now() + Duration::from_secs(5);
                for (name, (pid, kb)) in rss_of_run(&run_id) {
                    let e = rss.entry(name.clone()).or_insert(0);
                    *e = (*e).max(kb);
                    // the baseline: the first sample once the run and this process are
                    // both a minute old (a process warms up after its own start too)
                    let born = *seen.entry(pid).or_insert_with(Instant::now);
                    if k >= 1 && born.elapsed() >= WARM_UP {
                        first_rss.entry((name.clone(), pid)).or_insert(kb);
                        last_rss.insert((name, pid), kb);
                    }
                }
            }
            // a planner fault every `every` s, the first at half of it
            if t0.elapsed() >= Duration::from_secs(injected * every + every / 2) {
                let agent = (injected as usize) % n.max(1);
                let (sig, what) =
                    if injected.is_multiple_of(2) { (libc::SIGKILL, "SIGKILL") } else { (libc::SIGSTOP, "SIGSTOP") };
                if let Some(pid) = crate::chaos::find_pid(&run_id, "brswarm-planner", agent) {
                    // SAFETY: kill(2) on a process of the run we started.
                    unsafe { libc::kill(pid, sig) };
                    faults.push(format!("{what} planner-{agent} at {:.0} s", t0.elapsed().as_secs_f64()));
                }
                injected += 1;
            }
            if t0.elapsed() >= Duration::from_secs((k + 1) * 60) {
                let m = Minute {
                    minute: k,
                    rss_kb: std::mem::take(&mut rss),
                    cycle_p99_ms: p99(&mut cycle_ms),
                    cycles: cycle_ms.len(),
                    faults: std::mem::take(&mut faults),
                };
                eprintln!(
                    "soak: minute {k}: cycles {}, p99 {:.1} ms, {:?}, rss {:?}",
                    m.cycles, m.cycle_p99_ms, m.faults, m.rss_kb
                );
                minutes.push(m);
                cycle_ms.clear();
                k += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    };

    let mut failures = Vec::new();
    let mut growth = BTreeMap::new();
    for ((name, pid), first) in &first_rss {
        let last = last_rss.get(&(name.clone(), *pid)).copied().unwrap_or(*first);
        let pct = 100.0 * (last as f64 - *first as f64) / (*first).max(1) as f64;
        let key = format!("{name} (pid {pid})");
        if pct >= 10.0 {
            failures.push(format!("{key}: RSS grew {pct:.1} % ({first} → {last} kB)"));
        }
        growth.insert(key, pct);
    }
    if minutes.len() >= 2 {
        let (ref_p99, last_p99) = (minutes[1].cycle_p99_ms, minutes[minutes.len() - 1].cycle_p99_ms);
        if last_p99 > ref_p99 * 1.25 + 2.0 {
            failures.push(format!("cycle p99 rose from {ref_p99:.1} ms (minute 1) to {last_p99:.1} ms"));
        }
    } else {
        failures.push(format!("only {} minutes measured", minutes.len()));
    }
    let mcap = run_dir.join(&run_id).join("run.mcap");
    let losses = counted_losses(&mcap)?;
    for (topic, (gaps, dropped)) in &losses {
        if gaps > dropped {
            failures.push(format!("{topic}: {gaps} messages missing from the file, {dropped} counted as dropped"));
        }
    }
    let report = SoakReport { minutes, rss_growth_pct: growth, losses, exit_code: status.code(), failures };
    if let Some(p) = &args.json {
        std::fs::write(p, serde_json::to_string_pretty(&report)? + "\n")
            .with_context(|| format!("writing {}", p.display()))?;
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    if !report.failures.is_empty() {
        bail!("soak failed: {}", report.failures.join("; "));
    }
    Ok(report)
}

/// Per single-publisher counter topic (`bridge/setpoints`, `bridge/safety`) of the recording: messages missing from the file
/// (gaps of the counter) and the recorder's `dropped` count.
fn counted_losses(mcap: &Path) -> anyhow::Result<BTreeMap<String, (u64, u64)>> {
    let recording = brswarm_record::Recording::open(mcap)?;
    let stats = recording
        .metadata()?
        .into_iter()
        .find(|m| m.name == brswarm_record::STATS_METADATA)
        .map(|m| m.metadata)
        .unwrap_or_default();
    let mut seqs: BTreeMap<&str, Vec<u64>> = BTreeMap::new();
    for m in recording.messages() {
        let m = m?;
        let seq = match m.channel.topic.as_str() {
            "bridge/setpoints" => {
                postcard::from_bytes::<brswarm_msgs::BridgeSetpoints>(&m.data).ok().map(|s| ("bridge/setpoints", s.seq))
            }
            "bridge/safety" => {
                postcard::from_bytes::<brswarm_msgs::SafetyReport>(&m.data).ok().map(|s| ("bridge/safety", s.seq))
            }
            _ => None,
        };
        if let Some((t, s)) = seq {
            seqs.entry(t).or_default().push(s);
        }
    }
    let mut out = BTreeMap::new();
    for (topic, mut v) in seqs {
        v.sort_unstable();
        v.dedup();
        let span = v[v.len() - 1] - v[0] + 1;
        let gaps = span.saturating_sub(v.len() as u64);
        let dropped = stats.get(&format!("dropped.{topic}")).and_then(|d| d.parse().ok()).unwrap_or(0);
        out.insert(topic.to_string(), (gaps, dropped));
    }
    Ok(out)
}
