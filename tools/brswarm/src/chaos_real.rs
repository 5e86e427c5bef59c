//! `brswarm chaos CONFIG --backend crazyswarm2`: the fault matrix on the real path.
//!
//! Each case starts the firmware-faithful Crazyflie stand-in
//! (`tests/peers/crazyswarm2_server.py --firmware`, `docs/crazyflie-standin.md`; needs
//! `BRSWARM_PYTHON` with `cyclonedds` and `yaml`) on a private ROS 2 domain, launches the
//! stack on it as a lab would fly it (`bridge.backend = "crazyswarm2"`, not a dry run,
//! `mocap.source = "poses"`: the stand-in's drones publish their true poses), injects the
//! fault once every drone streams, and judges the case **from the stand-in's truth**
//! ([`judge_flight`]): every drone ended on the floor by a landing — never a level-out,
//! never a fall (a motors-off gap longer than the high-level commander's hand-over), a
//! slow touch-down — except the emergency case, where every drone must be locked; the true
//! separation never below `game.safety_distance_m`; the launcher's exit and message; the
//! recording readable with nothing counted lost.

use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_config::RunConfig;
use serde::Serialize;
use serde_json::Value;

use crate::chaos::ChaosArgs;

/// Longest motors-off gap in the air that is the high-level commander's hand-over after
/// `notify_setpoints_stop` (the firmware gives the null setpoint until the next command),
/// s; longer is a fall.
pub const MAX_HAND_OVER_S: f64 = 0.1;

/// Fastest touch-down of a landing, m/s (the firmware stops the motors 0.04 m up at the
/// end of `land`: a 0.89 m/s drop; a fall from 0.3 m hits at 2.4 m/s).
pub const MAX_LANDING_VZ_M_S: f64 = 1.0;

/// What is done to the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RealFault {
    /// A signal to a process of the run (`exe`; planners: agent 1's).
    Signal {
        /// Executable, e.g. `brswarm-bridge`.
        exe: &'static str,
        /// The signal.
        signal: i32,
    },
    /// A signal to the launcher itself (SIGKILL, SIGTERM, SIGHUP: a closed terminal).
    Launcher(i32),
    /// Two SIGINTs to the launcher: the emergency stop.
    Emergency,
    /// The Crazyswarm2 server goes away mid-flight (its endpoints deleted; the drones and
    /// `/poses` go on), back after the given seconds if any.
    ServerDown(Option<f64>),
    /// Stand-in options from the start (a robot's calls refused or late).
    Standin(&'static [&'static str]),
}

/// One case of the real-path matrix.
#[derive(Debug, Clone, Copy)]
pub struct RealCase {
    /// Name in the table.
    pub name: &'static str,
    /// What is done.
    pub fault: RealFault,
    /// What the launcher's output must contain (empty: nothing asked).
    pub expect: &'static str,
    /// The launcher must exit 0 (a signal that lands and finishes, an absorbed fault).
    pub exit_zero: bool,
}

impl RealCase {
    /// The recorder is killed: its file is recovered by the launcher and carries no stats.
    fn recorder_killed(&self) -> bool {
        self.fault == (RealFault::Signal { exe: "brswarm-recorder", signal: libc::SIGKILL })
    }

    /// The drones' server is gone for good: no radio path is left to land them, and the
    /// firmware levels out after 0.5 s and cuts the motors after 2 s. What the stack must
    /// do then is say so (`link-lost`, exit non-zero); the drones' fall is the firmware's.
    fn no_radio_left(&self) -> bool {
        self.fault == RealFault::ServerDown(None)
    }
}

/// The real-path cases.
pub fn cases() -> Vec<RealCase> {
    use libc::{SIGHUP, SIGKILL, SIGSTOP, SIGTERM};
    let c = |name, fault, expect, exit_zero| RealCase { name, fault, expect, exit_zero };
    let sig = |exe, signal| RealFault::Signal { exe, signal };
    vec![
        c("planner-sigkill", sig("brswarm-planner", SIGKILL), "planner-1 died", false),
        c("coordinator-sigkill", sig("brswarm-coordinator", SIGKILL), "coordinator died", false),
        c("coordinator-sigstop", sig("brswarm-coordinator", SIGSTOP), "coordinator hung", false),
        c("mocap-sigkill", sig("brswarm-mocap", SIGKILL), "mocap died", false),
        c("mocap-sigstop", sig("brswarm-mocap", SIGSTOP), "mocap hung", false),
        c("recorder-sigkill", sig("brswarm-recorder", SIGKILL), "recorder died", false),
        c("bridge-sigkill", sig("brswarm-bridge", SIGKILL), "bridge died", false),
        c("bridge-sigstop", sig("brswarm-bridge", SIGSTOP), "bridge", false),
        c("terminal-closed", RealFault::Launcher(SIGHUP), "SIGHUP", true),
        c("launcher-sigterm", RealFault::Launcher(SIGTERM), "SIGTERM", true),
        c("launcher-sigkill", RealFault::Launcher(SIGKILL), "", false),
        c("server-killed", RealFault::ServerDown(None), "link-lost", false),
        c("cf2-land-refused", RealFault::Standin(&["--refuse", "/cf2/land=2"]), "", true),
        c("cf2-calls-late", RealFault::Standin(&["--delay", "/cf2/land=0.8", "--delay", "/cf2/go_to=0.8"]), "", true),
        c("emergency", RealFault::Emergency, "emergency stop", false),
    ]
}

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct RealRow {
    /// The case.
    pub case: String,
    /// Every drone's outcome by the stand-in's truth: `landed`, `locked`, or what went wrong.
    pub drones: Vec<String>,
    /// The true minimum separation while two drones were airborne, m.
    pub min_separation_m: f64,
    /// The launcher's exit code (`None`: killed, or it did not end).
    pub exit: Option<i32>,
    /// Messages the recorder counted lost (`None`: no stats in the file).
    pub lost: Option<u64>,
    /// Pass or why not.
    pub verdict: Result<(), String>,
}

/// Checks one robot's truth events (`mode`, `touchdown`, `locked` lines, in order) and its
/// last truth sample `last` (`{pos, mode}`): for a landing, it never levelled out, never
/// fell (a motors-off gap ≤ [`MAX_HAND_OVER_S`] is the hand-over) and touched down at ≤
/// [`MAX_LANDING_VZ_M_S`], either in `landed` (the high-level `land`: outcome `landed`)
/// or in `low-level` (the bridge's streamed landing: outcome `landed-streamed`), and ends
/// on the floor in `landed` or, after a streamed landing, `floor` (motors off there); for
/// `emergency`, it ends locked by the emergency. Returns the outcome word.
pub fn judge_flight(events: &[&Value], last: &Value, emergency: bool) -> Result<&'static str, String> {
    let mut fall_since: Option<f64> = None;
    let mut touched: Option<&'static str> = None;
    for e in events {
        let t = e["t"].as_f64().unwrap_or(0.0);
        match e["kind"].as_str() {
            Some("locked") if emergency && e["why"] == "emergency" => return Ok("locked"),
            Some("locked") => return Err(format!("locked at {t:.2} s ({})", e["why"])),
            Some("mode") => {
                let mode = e["mode"].as_str().unwrap_or("");
                if let Some(since) = fall_since.take()
                    && t - since > MAX_HAND_OVER_S
                {
                    return Err(format!("motors off in the air for {:.2} s from {since:.2} s: a fall", t - since));
                }
                match mode {
                    "level-out" => return Err(format!("level-out at {t:.2} s (no setpoint for 0.5 s)")),
                    "free-fall" if e["cause"] != "hl-idle" => {
                        return Err(format!("free fall at {t:.2} s ({})", e["cause"]));
                    }
                    "free-fall" => fall_since = Some(t),
                    _ => {}
                }
            }
            Some("touchdown") => {
                let vz = e["vz"].as_f64().unwrap_or(f64::NAN);
                let slow = vz.abs() <= MAX_LANDING_VZ_M_S; // false for NaN
                let how = match e["mode"].as_str() {
                    Some("landed") => "landed",
                    Some("low-level") => "landed-streamed",
                    _ => "",
                };
                if how.is_empty() || !slow {
                    return Err(format!("touched down at {t:.2} s in mode {} at {vz:.2} m/s", e["mode"]));
                }
                touched = Some(how);
            }
            _ => {}
        }
    }
    if emergency {
        return Err("not locked by the emergency".into());
    }
    if let Some(since) = fall_since {
        return Err(format!("falling since {since:.2} s at the end"));
    }
    let z = last["pos"][2].as_f64().unwrap_or(f64::NAN);
    let on_floor = z <= 0.01; // false for NaN
    let end_mode = match touched {
        Some("landed-streamed") => "floor",
        _ => "landed",
    };
    if last["mode"] != end_mode || !on_floor {
        return Err(format!("ends {} at z = {z:.2} m", last["mode"]));
    }
    touched.ok_or_else(|| "never touched down".into())
}

/// The smallest true distance between two airborne drones over the truth samples
/// (`{"kind": "truth", "robots": {name: {pos, mode}}}`), m; `inf` with fewer than two.
pub fn min_separation(truth: &[Value]) -> f64 {
    let mut min = f64::INFINITY;
    for s in truth.iter().filter(|s| s["kind"] == "truth") {
        let Some(robots) = s["robots"].as_object() else { continue };
        let up: Vec<[f64; 3]> = robots
            .values()
            .filter(|r| !matches!(r["mode"].as_str(), Some("floor" | "landed")))
            .filter_map(|r| {
                let p = r["pos"].as_array()?;
                Some([p.first()?.as_f64()?, p.get(1)?.as_f64()?, p.get(2)?.as_f64()?])
            })
            .collect();
        for i in 0..up.len() {
            for j in i + 1..up.len() {
                let d = (0..3).map(|k| (up[i][k] - up[j][k]).powi(2)).sum::<f64>().sqrt();
                min = min.min(d);
            }
        }
    }
    min
}

/// The case's verdict from its parts (pure: unit-tested on made-up rows).
pub fn judge(
    case: &RealCase,
    drones: &[Result<&'static str, String>],
    min_sep_m: f64,
    safety_m: f64,
    exit: Option<i32>,
    output: &str,
    lost: Option<u64>,
) -> Result<(), String> {
    let mut why = Vec::new();
    if !case.no_radio_left() {
        for (i, d) in drones.iter().enumerate() {
            if let Err(e) = d {
                why.push(format!("drone {i}: {e}"));
            }
        }
    }
    // with the motors cut (the emergency) the drones are ballistic: no separation to keep
    if min_sep_m < safety_m && case.fault != RealFault::Emergency {
        why.push(format!("true separation {min_sep_m:.3} m < {safety_m} m"));
    }
    match (case.fault, exit) {
        (RealFault::Launcher(libc::SIGKILL), _) => {}
        (_, None) => why.push("the launcher did not exit".into()),
        (_, Some(0)) if !case.exit_zero => why.push("exit 0, expected a failed run".into()),
        (_, Some(c)) if case.exit_zero && c != 0 => why.push(format!("exit {c}, expected 0")),
        _ => {}
    }
    if !case.expect.is_empty() && !output.contains(case.expect) {
        why.push(format!("the output does not name {:?}", case.expect));
    }
    match lost {
        Some(0) => {}
        Some(n) => why.push(format!("{n} messages counted lost")),
        None if case.recorder_killed() => {} // recovered up to its last chunk: no stats
        None => why.push("the recording has no recorder stats".into()),
    }
    if why.is_empty() { Ok(()) } else { Err(why.join("; ")) }
}

fn lines(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path).unwrap_or_default().lines().filter_map(|l| serde_json::from_str(l).ok()).collect()
}

/// Runs one case in `out`.
fn run_case(
    args: &ChaosArgs,
    case: &RealCase,
    index: usize,
    config: &RunConfig,
    out: &Path,
) -> anyhow::Result<RealRow> {
    let python = std::env::var_os("BRSWARM_PYTHON").map(PathBuf::from).context(
        "--backend crazyswarm2 needs BRSWARM_PYTHON (a python with cyclonedds and yaml: tests/requirements.txt)",
    )?;
    let dir = out.join(case.name);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let domain = 40 + (std::process::id() as usize % 20) * 8 + index % 8;
    let (requests, truth_path) = (dir.join("requests.jsonl"), dir.join("truth.jsonl"));
    let yaml = if config.bridge.crazyflies_yaml.is_empty() {
        bail!("--backend crazyswarm2: the config names no bridge.crazyflies_yaml (the robots and where they sit)");
    } else {
        PathBuf::from(&config.bridge.crazyflies_yaml)
    };
    let mut standin = Process::new(&python);
    standin
        .arg(args.peers.join("crazyswarm2_server.py"))
        .arg("--crazyflies-yaml")
        .arg(&yaml)
        .args(["--firmware", "--timeout", "300", "--domain", &domain.to_string()])
        // a real mocap's noise on /poses (noise-free, a still drone's pose would repeat bit for
        // bit: a frozen stream to the mocap service)
        .args(["--poses-noise-m", "0.0002"])
        .arg("--log")
        .arg(&requests)
        .arg("--truth")
        .arg(&truth_path)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("standin.log"))?);
    match case.fault {
        RealFault::Standin(opts) => {
            standin.args(opts);
        }
        RealFault::ServerDown(back) => {
            // ≈ 7 s from the stand-in's start to every drone streaming (launch, take-off,
            // the go_to to the starts), then the fault time
            standin.args(["--server-down-after", &format!("{}", 7.0 + args.fault_at_s)]);
            if let Some(b) = back {
                standin.args(["--server-back-after", &b.to_string()]);
            }
        }
        _ => {}
    }
    let mut standin = Peer(standin.spawn().context("starting the Crazyswarm2 stand-in")?);
    let ready = Instant::now();
    while !lines(&requests).iter().any(|l| l["kind"] == "ready") {
        if ready.elapsed() > Duration::from_secs(30) {
            bail!("the stand-in did not get ready in 30 s ({})", dir.join("standin.log").display());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let run_id = format!("chaos-real-{}-{}", case.name, std::process::id());
    let exe = std::env::current_exe().context("locating brswarm")?;
    let mut launch = Process::new(&exe);
    launch
        .arg("launch")
        .arg(&args.config)
        .args(["--run-id", &run_id])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(dir.join("launch.out"))?)
        .stderr(std::fs::File::create(dir.join("launch.err"))?);
    let mut sets = args.set.clone();
    sets.extend([
        "bridge.backend=\"crazyswarm2\"".to_string(),
        "mocap.source=\"poses\"".to_string(),
        format!("mocap.ros_domain_id={domain}"),
        "bridge.dds_interface=\"127.0.0.1\"".to_string(),
        "launch.live=\"off\"".to_string(),
        format!("launch.run_dir={:?}", dir.display().to_string()),
    ]);
    for s in &sets {
        launch.arg("--set").arg(s);
    }
    let mut child = launch.spawn().context("starting brswarm launch")?;
    // the fault: once every drone streams (low-level) for fault_at_s
    let streaming = Instant::now();
    let mut since: Option<Instant> = None;
    let n = config.agent_count();
    loop {
        let all = lines(&truth_path)
            .iter()
            .rev()
            .find(|l| l["kind"] == "truth")
            .and_then(|l| l["robots"].as_object().map(|r| r.values().filter(|v| v["mode"] == "low-level").count()))
            .unwrap_or(0);
        if all >= n {
            let at = *since.get_or_insert_with(Instant::now);
            if at.elapsed().as_secs_f64() >= args.fault_at_s {
                break;
            }
        }
        if child.try_wait()?.is_some() || streaming.elapsed() > Duration::from_secs(90) {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let pid = child.id() as i32;
    let signal_exe = |exe: &str, sig: i32| {
        for (p, a) in crate::chaos::run_processes(&run_id) {
            let is = a.first().is_some_and(|x| x.ends_with(exe));
            let agent_ok = exe != "brswarm-planner" || a.windows(2).any(|w| w[0] == "--agent" && w[1] == "1");
            if is && agent_ok {
                // SAFETY: kill(2) on a process of this case's run.
                unsafe { libc::kill(p, sig) };
                break;
            }
        }
    };
    match case.fault {
        RealFault::Signal { exe, signal } => signal_exe(exe, signal),
        // SAFETY: kill(2) on our own child.
        RealFault::Launcher(sig) => unsafe {
            libc::kill(pid, sig);
        },
        RealFault::Emergency => unsafe {
            libc::kill(pid, libc::SIGINT);
            std::thread::sleep(Duration::from_millis(300));
            libc::kill(pid, libc::SIGINT);
        },
        RealFault::ServerDown(_) | RealFault::Standin(_) => {}
    }
    // the end: the launcher's exit, and every process of the run gone
    let end = Instant::now() + Duration::from_secs(150);
    let mut exit = None;
    while Instant::now() < end {
        if let Some(s) = child.try_wait()? {
            exit = s.code();
            if crate::chaos::run_processes(&run_id).is_empty() {
                break;
            }
        } else if matches!(case.fault, RealFault::Launcher(libc::SIGKILL))
            && crate::chaos::run_processes(&run_id).is_empty()
        {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = child.kill();
    let _ = child.wait();
    std::thread::sleep(Duration::from_millis(500)); // the last truth lines
    standin.take();
    let truth = lines(&truth_path);
    let names: Vec<String> = config.scenario().agents.iter().map(|a| a.name.clone()).collect();
    let last_sample = truth.iter().rev().find(|l| l["kind"] == "truth").cloned().unwrap_or(Value::Null);
    let emergency = case.fault == RealFault::Emergency;
    let verdicts: Vec<Result<&'static str, String>> = names
        .iter()
        .map(|name| {
            let events: Vec<&Value> =
                truth.iter().filter(|l| l["kind"] != "truth" && l["robot"].as_str() == Some(name)).collect();
            judge_flight(&events, &last_sample["robots"][name], emergency)
        })
        .collect();
    let min_sep = min_separation(&truth);
    let output = format!(
        "{}\n{}",
        std::fs::read_to_string(dir.join("launch.out")).unwrap_or_default(),
        std::fs::read_to_string(dir.join("launch.err")).unwrap_or_default()
    );
    let mcap = dir.join(&run_id).join("run.mcap");
    let lost = brswarm_record::Recording::open(&mcap)
        .ok()
        .and_then(|r| r.recorder_stats().ok().flatten())
        .map(|s| s.dropped_total());
    let exit = if matches!(case.fault, RealFault::Launcher(libc::SIGKILL)) { None } else { exit };
    let verdict = judge(case, &verdicts, min_sep, config.game.safety_distance_m, exit, &output, lost);
    Ok(RealRow {
        case: case.name.to_string(),
        drones: verdicts.into_iter().map(|v| v.map_or_else(|e| e, str::to_string)).collect(),
        min_separation_m: min_sep,
        exit,
        lost,
        verdict,
    })
}

/// A stand-in process, stopped (SIGTERM: it flushes its logs) on drop.
struct Peer(std::process::Child);

impl Peer {
    fn take(&mut self) {
        // SAFETY: kill(2) on our own child.
        unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
        let until = Instant::now() + Duration::from_secs(5);
        while Instant::now() < until && matches!(self.0.try_wait(), Ok(None)) {
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        self.take();
    }
}

/// Runs the real-path matrix: prints the table, fails naming the failed cases.
pub fn run(args: &ChaosArgs, config: &RunConfig) -> anyhow::Result<Vec<RealRow>> {
    let all = cases();
    if args.list {
        for c in &all {
            crate::launch::output::out_line(c.name);
        }
        return Ok(Vec::new());
    }
    let out = args.out.clone().unwrap_or_else(|| config.launch.run_dir.join("chaos-real"));
    let mut rows = Vec::new();
    for (i, case) in
        all.iter().enumerate().filter(|(_, c)| args.only.is_empty() || args.only.iter().any(|o| o == c.name))
    {
        let row = run_case(args, case, i, config, &out)?;
        crate::launch::output::out_line(&format!(
            "{:<20} {:<60} min sep {:.3} m  exit {:<4} lost {:<4} {}",
            row.case,
            row.drones.join(", "),
            row.min_separation_m,
            row.exit.map_or("-".into(), |c| c.to_string()),
            row.lost.map_or("?".into(), |c| c.to_string()),
            match &row.verdict {
                Ok(()) => "✔".to_string(),
                Err(e) => format!("✘ {e}"),
            }
        ));
        rows.push(row);
    }
    if let Some(p) = &args.json {
        std::fs::write(p, serde_json::to_string_pretty(&rows)?).with_context(|| format!("writing {}", p.display()))?;
    }
    let failed: Vec<&str> = rows.iter().filter(|r| r.verdict.is_err()).map(|r| r.case.as_str()).collect();
    if !failed.is_empty() {
        bail!("{} of {} real-path cases failed: {}", failed.len(), rows.len(), failed.join(", "));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn ev(kind: &str, t: f64, mut extra: Value) -> Value {
        extra["kind"] = kind.into();
        extra["t"] = t.into();
        extra
    }

    fn flight() -> Vec<Value> {
        vec![
            ev("mode", 1.0, json!({"mode": "high-level"})),
            ev("mode", 5.0, json!({"mode": "low-level"})),
            ev("mode", 9.0, json!({"mode": "free-fall", "cause": "hl-idle"})),
            ev("mode", 9.02, json!({"mode": "high-level"})),
            ev("mode", 11.0, json!({"mode": "landed"})),
            ev("touchdown", 11.1, json!({"mode": "landed", "vz": -0.88})),
        ]
    }

    fn refs(v: &[Value]) -> Vec<&Value> {
        v.iter().collect()
    }

    #[test]
    fn a_landing_passes_and_level_outs_falls_and_hard_touch_downs_fail() {
        let down = json!({"pos": [1.0, 1.5, 0.0], "mode": "landed"});
        assert_eq!(judge_flight(&refs(&flight()), &down, false), Ok("landed"));
        let mut level_out = flight();
        level_out.insert(2, ev("mode", 8.0, json!({"mode": "level-out"})));
        let mut watchdog = flight();
        watchdog[2] = ev("mode", 9.0, json!({"mode": "free-fall", "cause": "watchdog"}));
        let mut long_gap = flight();
        long_gap[3] = ev("mode", 9.3, json!({"mode": "high-level"}));
        let mut hard = flight();
        hard[5] = ev("touchdown", 11.1, json!({"mode": "landed", "vz": -2.4}));
        let mut locked = flight();
        locked.push(ev("locked", 12.0, json!({"why": "watchdog"})));
        for (what, events) in [
            ("level-out", level_out),
            ("watchdog fall", watchdog),
            ("0.28 s gap", long_gap),
            ("hard", hard),
            ("locked", locked),
        ] {
            assert!(judge_flight(&refs(&events), &down, false).is_err(), "{what} passed");
        }
        // the streamed landing: down in low-level, motors off on the floor
        let mut streamed = flight()[..2].to_vec();
        streamed.push(ev("touchdown", 8.0, json!({"mode": "low-level", "vz": -0.24})));
        streamed.push(ev("mode", 8.4, json!({"mode": "floor"})));
        let floor = json!({"pos": [1.0, 1.5, 0.0], "mode": "floor"});
        assert_eq!(judge_flight(&refs(&streamed), &floor, false), Ok("landed-streamed"));
        assert!(
            judge_flight(&refs(&streamed), &down, false).is_err(),
            "a streamed landing ends motors-off on the floor"
        );
        let mut fast = streamed.clone();
        fast[2] = ev("touchdown", 8.0, json!({"mode": "low-level", "vz": -1.6}));
        assert!(judge_flight(&refs(&fast), &floor, false).is_err(), "driven into the floor");
        assert!(judge_flight(&refs(&flight()), &floor, false).is_err(), "a high-level landing ends landed");
        let up = json!({"pos": [1.0, 1.5, 0.3], "mode": "high-level"});
        assert!(judge_flight(&refs(&flight()), &up, false).is_err(), "ends in the air");
        assert!(judge_flight(&refs(&flight()[..5]), &down, false).is_err(), "no touch-down");
    }

    #[test]
    fn the_emergency_case_wants_every_drone_locked_by_the_emergency() {
        let down = json!({"pos": [1.0, 1.5, 0.0], "mode": "emergency"});
        let mut e = flight()[..2].to_vec();
        e.push(ev("locked", 7.0, json!({"why": "emergency"})));
        assert_eq!(judge_flight(&refs(&e), &down, true), Ok("locked"));
        assert!(judge_flight(&refs(&flight()), &down, true).is_err(), "a landing is not the emergency");
    }

    #[test]
    fn the_separation_counts_airborne_drones_only() {
        let s = |a: [f64; 3], am: &str, b: [f64; 3], bm: &str| json!({"kind": "truth", "robots": {"cf1": {"pos": a, "mode": am}, "cf2": {"pos": b, "mode": bm}}});
        let truth = vec![
            s([0.0, 0.0, 0.0], "floor", [0.1, 0.0, 0.0], "landed"),
            s([0.0, 0.0, 0.5], "low-level", [0.6, 0.0, 0.5], "low-level"),
            s([0.0, 0.0, 0.5], "low-level", [0.0, 0.8, 0.5], "high-level"),
        ];
        assert!((min_separation(&truth) - 0.6).abs() < 1e-12);
        assert_eq!(min_separation(&truth[..1]), f64::INFINITY);
    }

    #[test]
    fn the_verdict_fails_on_each_broken_part() {
        let case = cases().into_iter().find(|c| c.name == "bridge-sigkill").expect("case");
        let ok = [Ok("landed"), Ok("landed")];
        assert_eq!(judge(&case, &ok, 0.8, 0.5, Some(1), "bridge died", Some(0)), Ok(()));
        let bad = [Ok("landed"), Err("level-out at 3 s".to_string())];
        assert!(judge(&case, &bad, 0.8, 0.5, Some(1), "bridge died", Some(0)).is_err());
        assert!(judge(&case, &ok, 0.4, 0.5, Some(1), "bridge died", Some(0)).is_err(), "separation");
        assert!(judge(&case, &ok, 0.8, 0.5, Some(0), "bridge died", Some(0)).is_err(), "exit 0");
        assert!(judge(&case, &ok, 0.8, 0.5, Some(1), "", Some(0)).is_err(), "not named");
        assert!(judge(&case, &ok, 0.8, 0.5, Some(1), "bridge died", Some(3)).is_err(), "lost");
        assert!(judge(&case, &ok, 0.8, 0.5, None, "bridge died", Some(0)).is_err(), "no exit");
        let term = cases().into_iter().find(|c| c.name == "launcher-sigterm").expect("case");
        assert_eq!(judge(&term, &ok, 0.8, 0.5, Some(0), "SIGTERM: landing", Some(0)), Ok(()));
        assert!(judge(&term, &ok, 0.8, 0.5, Some(1), "SIGTERM", Some(0)).is_err());
        let kill = cases().into_iter().find(|c| c.name == "launcher-sigkill").expect("case");
        assert_eq!(judge(&kill, &ok, 0.8, 0.5, None, "", Some(0)), Ok(()));
        let rec = cases().into_iter().find(|c| c.name == "recorder-sigkill").expect("case");
        assert_eq!(judge(&rec, &ok, 0.8, 0.5, Some(1), "recorder died", None), Ok(()), "recovered: no stats");
        assert!(judge(&case, &ok, 0.8, 0.5, Some(1), "bridge died", None).is_err(), "no stats elsewhere");
        let gone = cases().into_iter().find(|c| c.name == "server-killed").expect("case");
        let fell = [Err("level-out at 9 s".to_string()), Ok("landed")];
        assert_eq!(judge(&gone, &fell, 0.8, 0.5, Some(1), "cf1 link-lost", Some(0)), Ok(()));
        assert!(judge(&gone, &fell, 0.8, 0.5, Some(0), "", Some(0)).is_err(), "must fail naming link-lost");
        let em = cases().into_iter().find(|c| c.name == "emergency").expect("case");
        let locked = [Ok("locked"), Ok("locked")];
        assert_eq!(judge(&em, &locked, 0.2, 0.5, Some(1), "emergency stop", Some(0)), Ok(()));
    }
}
