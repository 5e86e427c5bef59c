//! `brswarm soak CONFIG --minutes N`: one long simulated launch with a planner fault
//! every minute (`--fault-every-s`; SIGSTOP and SIGKILL in turn, SIGSTOP first, rotating over the
//! agents, with `launch.restart = "planners"`), watched from outside (`docs/safety.md`,
//! "Soak").
//!
//! The run is cut into windows of `--window-s` (default 60 s: minutes); window 0 is the
//! warm-up, and has the first fault, a SIGSTOP: every process grows by ≈ 3 MB once, at the
//! first restart of a planner the watchdog killed (`docs/safety.md`, "Soak"). Prints per window the resident memory (RSS) of every process kind and the
//! cycle-time p99, and at the end judges ([`judge`], a pure function of the samples):
//!
//! - at least [`MIN_WINDOWS`] windows, so that the reference (window 1, after warm-up) and
//!   the compared (the last) are distinct;
//! - RSS of every process flat after warm-up: < 10 % growth from its first sample once the
//!   run and the process are a window old, to its last (a restarted planner counts from
//!   its own start); and every process of the run (each service, each agent's planner)
//!   followed so for at least one window by one of its incarnations;
//! - the cycle p99 of the last window within 25 % (+2 ms) of window 1's
//!   (`--timing-report-only`: printed, not judged);
//! - no message lost in the MCAP without being counted (per single-publisher counter
//!   topic, the gaps in the file ≤ the recorder's `dropped` count).
//!
//! Exits non-zero when a check fails.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_config::RunConfig;
use brswarm_msgs::{Bus, Plan, topic};
use serde::Serialize;

/// Windows a soak needs at least: the warm-up (0), the reference (1), the compared (last).
pub const MIN_WINDOWS: usize = 3;

/// RSS growth from the first warm sample to the last that fails the soak, %.
pub const RSS_GROWTH_MAX_PCT: f64 = 10.0;

/// Seconds between two RSS samples.
pub const RSS_SAMPLE_S: u64 = 5;

/// Options of `brswarm soak`.
#[derive(Debug, Clone, clap::Args)]
pub struct SoakArgs {
    /// The run config (TOML), e.g. `configs/swap4.toml`.
    pub config: PathBuf,
    /// Override a config key by its dotted path (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Length of the run, minutes. Default 20.
    #[arg(long, default_value_t = 20)]
    pub minutes: u64,
    /// Length of one measured window, s (window 0 is the warm-up; the run needs at least
    /// 3 windows). Default 60.
    #[arg(long, default_value_t = 60)]
    pub window_s: u64,
    /// Print the cycle-p99 comparison without judging it (a shared machine's load is not
    /// the run's).
    #[arg(long)]
    pub timing_report_only: bool,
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

/// What one window measured.
#[derive(Debug, Clone, Serialize)]
pub struct Minute {
    /// Window from the start of the flight (0-based).
    pub minute: u64,
    /// Largest RSS seen in the window per process (name), kB.
    pub rss_kb: BTreeMap<String, u64>,
    /// Cycle time p99 of the window's plans, ms.
    pub cycle_p99_ms: f64,
    /// Cycles planned in the window.
    pub cycles: usize,
    /// The faults injected in the window.
    pub faults: Vec<String>,
}

/// One RSS sample of one process of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RssSample {
    /// Process name (`bridge`, `planner-2`, ...).
    pub name: String,
    /// Its pid (one incarnation of the name).
    pub pid: u32,
    /// Run age at the sample (since the first plan), s.
    pub run_s: f64,
    /// The process's age at the sample (since the soak first saw it), s.
    pub age_s: f64,
    /// Resident memory, kB.
    pub kb: u64,
}

/// The soak's verdict on its samples.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Verdict {
    /// Per incarnation (`name (pid N)`): RSS growth over the time it was followed, %.
    pub rss_growth_pct: BTreeMap<String, f64>,
    /// Per process name: the longest time one incarnation was followed warm, s.
    pub rss_followed_s: BTreeMap<String, f64>,
    /// The cycle p99 of the reference window (1) and of the last, ms.
    pub cycle_p99_ms: Option<(f64, f64)>,
    /// Failed checks.
    pub failures: Vec<String>,
    /// What was measured but not judged.
    pub notes: Vec<String>,
}

/// The soak's figures and verdict.
#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    /// Per window (named minutes: a window is a minute by default).
    pub minutes: Vec<Minute>,
    /// The window length, s.
    pub window_s: u64,
    /// Per process incarnation: RSS growth over the time it was followed warm, %.
    pub rss_growth_pct: BTreeMap<String, f64>,
    /// Per process name: the longest time one incarnation was followed warm, s.
    pub rss_followed_s: BTreeMap<String, f64>,
    /// The cycle p99 of the reference window (1) and of the last, ms.
    pub cycle_p99_ms: Option<(f64, f64)>,
    /// What was measured but not judged.
    pub notes: Vec<String>,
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
    let windows = (args.minutes * 60).checked_div(args.window_s).unwrap_or(0) as usize;
    if windows < MIN_WINDOWS {
        bail!(
            "--minutes {} --window-s {}: {windows} windows; a soak needs at least {MIN_WINDOWS} (window 0 is the warm-up, 1 the reference, the last is compared with it)",
            args.minutes,
            args.window_s
        );
    }
    let window = Duration::from_secs(args.window_s);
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
    let mut samples: Vec<RssSample> = Vec::new();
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
                next_sample = Instant::now() + Duration::from_secs(RSS_SAMPLE_S);
                for (name, (pid, kb)) in rss_of_run(&run_id) {
                    let e = rss.entry(name.clone()).or_insert(0);
                    *e = (*e).max(kb);
                    let born = *seen.entry(pid).or_insert_with(Instant::now);
                    let (run_s, age_s) = (t0.elapsed().as_secs_f64(), born.elapsed().as_secs_f64());
                    samples.push(RssSample { name, pid, run_s, age_s, kb });
                }
            }
            // a planner fault every `every` s, the first at half of it
            if t0.elapsed() >= Duration::from_secs(injected * every + every / 2) {
                let agent = (injected as usize) % n.max(1);
                let (sig, what) =
                    if injected.is_multiple_of(2) { (libc::SIGSTOP, "SIGSTOP") } else { (libc::SIGKILL, "SIGKILL") };
                if let Some(pid) = crate::chaos::find_pid(&run_id, "brswarm-planner", agent) {
                    // SAFETY: kill(2) on a process of the run we started.
                    unsafe { libc::kill(pid, sig) };
                    faults.push(format!("{what} planner-{agent} at {:.0} s", t0.elapsed().as_secs_f64()));
                }
                injected += 1;
            }
            if t0.elapsed() >= window * (k as u32 + 1) {
                let m = Minute {
                    minute: k,
                    rss_kb: std::mem::take(&mut rss),
                    cycle_p99_ms: p99(&mut cycle_ms),
                    cycles: cycle_ms.len(),
                    faults: std::mem::take(&mut faults),
                };
                eprintln!(
                    "soak: window {k}: cycles {}, p99 {:.1} ms, {:?}, rss {:?}",
                    m.cycles, m.cycle_p99_ms, m.faults, m.rss_kb
                );
                minutes.push(m);
                cycle_ms.clear();
                k += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    };

    let mcap = run_dir.join(&run_id).join("run.mcap");
    let losses = counted_losses(&mcap)?;
    let mut expected: Vec<String> = ["bridge", "coordinator", "mocap", "recorder"].map(String::from).to_vec();
    expected.extend((0..n).map(|i| format!("planner-{i}")));
    let rules = Rules { window_s: args.window_s as f64, judge_timing: !args.timing_report_only };
    let v = judge(&rules, &minutes, &samples, &expected, &losses);
    let report = SoakReport {
        minutes,
        window_s: args.window_s,
        rss_growth_pct: v.rss_growth_pct,
        rss_followed_s: v.rss_followed_s,
        cycle_p99_ms: v.cycle_p99_ms,
        notes: v.notes,
        losses,
        exit_code: status.code(),
        failures: v.failures,
    };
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

/// The soak's rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    /// Window length, s (the warm-up of the run and of each process).
    pub window_s: f64,
    /// Judge the cycle p99 (else it is noted only).
    pub judge_timing: bool,
}

/// The verdict on a soak's windows, its RSS samples, the process names that must have
/// been followed (`expected`), and its losses per counter topic (gaps in the file,
/// counted as dropped) (module docs).
pub fn judge(
    rules: &Rules,
    windows: &[Minute],
    samples: &[RssSample],
    expected: &[String],
    losses: &BTreeMap<String, (u64, u64)>,
) -> Verdict {
    let mut v = Verdict::default();
    // RSS: per incarnation, from its first warm sample to its last
    let mut spans: BTreeMap<(&str, u32), (&RssSample, &RssSample)> = BTreeMap::new();
    for s in samples.iter().filter(|s| s.run_s >= rules.window_s && s.age_s >= rules.window_s) {
        spans.entry((s.name.as_str(), s.pid)).and_modify(|e| e.1 = s).or_insert((s, s));
    }
    for ((name, pid), (first, last)) in &spans {
        let pct = 100.0 * (last.kb as f64 - first.kb as f64) / first.kb.max(1) as f64;
        let key = format!("{name} (pid {pid})");
        if pct >= RSS_GROWTH_MAX_PCT {
            v.failures.push(format!("{key}: RSS grew {pct:.1} % ({} → {} kB)", first.kb, last.kb));
        }
        v.rss_growth_pct.insert(key, pct);
        let followed = v.rss_followed_s.entry(name.to_string()).or_insert(0.0);
        *followed = followed.max(last.run_s - first.run_s);
    }
    for name in expected {
        let followed = v.rss_followed_s.get(name).copied().unwrap_or(0.0);
        // (samples come every RSS_SAMPLE_S: a window followed is one sample short of it)
        if followed < rules.window_s - RSS_SAMPLE_S as f64 {
            v.failures.push(format!(
                "{name}: RSS followed warm for {followed:.0} s only, less than a window ({} s)",
                rules.window_s
            ));
        }
    }
    // cycle p99: the reference window (1, after warm-up) against the last
    if windows.len() < MIN_WINDOWS {
        v.failures.push(format!(
            "only {} windows measured: at least {MIN_WINDOWS} are needed to compare distinct ones",
            windows.len()
        ));
    } else {
        let (reference, last) = (&windows[1], &windows[windows.len() - 1]);
        let (ref_p99, last_p99) = (reference.cycle_p99_ms, last.cycle_p99_ms);
        v.cycle_p99_ms = Some((ref_p99, last_p99));
        if last_p99 > ref_p99 * 1.25 + 2.0 {
            let text = format!(
                "cycle p99 rose from {ref_p99:.1} ms (window {}) to {last_p99:.1} ms (window {})",
                reference.minute, last.minute
            );
            if rules.judge_timing { v.failures.push(text) } else { v.notes.push(format!("{text} (not judged)")) }
        }
        for w in windows.iter().filter(|w| w.cycles == 0) {
            v.failures.push(format!("window {}: no cycle planned", w.minute));
        }
    }
    for (topic, (gaps, dropped)) in losses {
        if gaps > dropped {
            v.failures.push(format!("{topic}: {gaps} messages missing from the file, {dropped} counted as dropped"));
        }
    }
    v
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

#[cfg(test)]
mod tests;
