//! Publish → wake-up latency between two OS processes, through real iceoryx2 and WaitSets.
//!
//! The process spawns itself as `pingpong pong RUN MODE N` and plays N round trips:
//! ping publishes a request, pong (asleep in a WaitSet) wakes, reads and answers, ping
//! (asleep in its WaitSet) wakes and reads the answer. Both stamp `CLOCK_MONOTONIC` before
//! publishing and on wake-up, so the one-way latencies are measured, not halved.
//!
//! Modes: `small` = `mocap/state` (976 B) → `health` (136 B), the mocap → coordinator path;
//! `ibr` = `ibr/round` (≈ 50 KB) → `ibr/strategy` (≈ 3 KB), the coordinator ↔ planner path.
//!
//! ```text
//! cargo run --release -p brswarm-msgs --example pingpong -- [ROUND_TRIPS] [small|ibr|both]
//! ```

use std::io::Write as _;
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail, ensure};
use brswarm_msgs::{Bus, Payload, Topic, init_iceoryx_log_level, monotonic_ns, topic};
use iceoryx2::prelude::CallbackProgression;

const WARMUP: usize = 200;
const STOP_CYCLE: u64 = u64::MAX;
const REPLY_TIMEOUT: Duration = Duration::from_secs(2);

fn main() -> Result<()> {
    init_iceoryx_log_level();
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("pong") {
        let [_, _, run_id, mode, total] = args.as_slice() else {
            bail!("usage: pingpong pong RUN_ID MODE TOTAL");
        };
        let total: usize = total.parse().context("TOTAL is a count")?;
        return match mode.as_str() {
            "small" => pong(run_id, topic::MOCAP_STATE, topic::HEALTH, total),
            "ibr" => pong(run_id, topic::IBR_ROUND, topic::IBR_STRATEGY, total),
            other => bail!("unknown mode {other:?}"),
        };
    }
    let round_trips: usize = match args.get(1) {
        Some(n) => n.parse().with_context(|| format!("ROUND_TRIPS {n:?} is a count"))?,
        None => 10_000,
    };
    let modes: &[&str] = match args.get(2).map(String::as_str) {
        None | Some("both") => &["small", "ibr"],
        Some("small") => &["small"],
        Some("ibr") => &["ibr"],
        Some(other) => bail!("unknown mode {other:?} (small|ibr|both)"),
    };
    println!("pingpong: {round_trips} round trips per mode after {WARMUP} warm-up, 2 processes, WaitSet wake-ups");
    for &mode in modes {
        match mode {
            "small" => ping(mode, topic::MOCAP_STATE, topic::HEALTH, round_trips)?,
            _ => ping(mode, topic::IBR_ROUND, topic::IBR_STRATEGY, round_trips)?,
        }
    }
    Ok(())
}

/// Parent: publishes requests, measures the reply's one-way latency and the round trip.
fn ping<Req: Payload, Rep: Payload>(
    mode: &str,
    request: Topic<Req>,
    reply: Topic<Rep>,
    round_trips: usize,
) -> Result<()> {
    let run_id = format!("pingpong-{}-{mode}", std::process::id());
    let total = WARMUP + round_trips;
    let bus = Bus::open(&run_id, "ping").context("ping joins the bus")?;
    let replies = bus.subscriber(reply)?;
    let requests = bus.publisher(request)?;

    let exe = std::env::current_exe().context("path of this example")?;
    let child = Process::new(exe)
        .args(["pong", &run_id, mode, &total.to_string()])
        .stdout(Stdio::piped())
        .spawn()
        .context("spawning the pong process")?;

    // Start-up only: wait (sleeping) until pong's ports exist.
    let start = Instant::now();
    while requests.subscriber_count() < 1 || replies.publisher_count() < 1 {
        ensure!(start.elapsed() < Duration::from_secs(10), "pong did not connect");
        std::thread::sleep(Duration::from_millis(1));
    }

    let waitset = bus.waitset()?;
    let guard = replies.attach(&waitset)?;
    let mut msg = Req::default();
    let mut got = Vec::with_capacity(4);
    let mut one_way_ns = Vec::with_capacity(round_trips);
    let mut round_trip_ns = Vec::with_capacity(round_trips);
    for i in 0..total as u64 {
        *msg.header_mut() = bus.header(i);
        let sent_ns = msg.header().mono_ns;
        requests.publish(&msg)?;
        let mut woke_ns = 0;
        got.clear();
        let deadline = Instant::now() + REPLY_TIMEOUT;
        while got.is_empty() {
            ensure!(Instant::now() < deadline, "no reply to cycle {i}");
            waitset
                .wait_and_process_once_with_timeout(
                    |id| {
                        if id.has_event_from(&guard) {
                            woke_ns = monotonic_ns();
                            if let Err(e) = replies.drain_into(&mut got) {
                                eprintln!("ping: {e}");
                            }
                        }
                        CallbackProgression::Continue
                    },
                    REPLY_TIMEOUT,
                )
                .context("ping waits for the reply")?;
        }
        let answer = got.last().expect("loop ends with a reply");
        ensure!(answer.header().cycle == i, "reply to {} while waiting for {i}", answer.header().cycle);
        if i as usize >= WARMUP {
            one_way_ns.push(woke_ns - answer.header().mono_ns);
            round_trip_ns.push(woke_ns - sent_ns);
        }
    }
    *msg.header_mut() = bus.header(STOP_CYCLE);
    requests.publish(&msg)?;
    drop(guard);

    let output = child.wait_with_output().context("waiting for pong")?;
    ensure!(output.status.success(), "pong failed: {}", output.status);
    let pong_report = String::from_utf8_lossy(&output.stdout);

    let req_bytes = size_of::<Req>();
    let rep_bytes = size_of::<Rep>();
    println!(
        "\nmode {mode}: request {} ({req_bytes} B), reply {} ({rep_bytes} B)",
        request.service_name(),
        reply.service_name()
    );
    println!("  {:<44} {:>8} {:>8} {:>8} {:>8}", "latency [µs]", "p50", "p99", "max", "mean");
    print!("{pong_report}");
    report(&format!("one-way {} → ping wake-up", reply.service_name()), &mut one_way_ns);
    report("round trip ping → pong → ping", &mut round_trip_ns);
    std::io::stdout().flush()?;
    drop(replies);
    drop(requests);
    drop(bus);
    Bus::remove_run_leftovers(&run_id)?;
    Ok(())
}

/// Child: sleeps in a WaitSet, answers every request with its cycle.
fn pong<Req: Payload, Rep: Payload>(run_id: &str, request: Topic<Req>, reply: Topic<Rep>, total: usize) -> Result<()> {
    let bus = Bus::open(run_id, "pong").context("pong joins the bus")?;
    let requests = bus.subscriber(request)?;
    let replies = bus.publisher(reply)?;
    let waitset = bus.waitset()?;
    let guard = requests.attach(&waitset)?;
    let mut answer = Rep::default();
    let mut got = Vec::with_capacity(4);
    let mut one_way_ns = Vec::with_capacity(total);
    let mut failure = None;
    'outer: loop {
        let mut woke_ns = 0;
        got.clear();
        waitset
            .wait_and_process_once_with_timeout(
                |id| {
                    if id.has_event_from(&guard) {
                        woke_ns = monotonic_ns();
                        if let Err(e) = requests.drain_into(&mut got) {
                            failure = Some(e);
                        }
                    }
                    CallbackProgression::Continue
                },
                Duration::from_secs(10),
            )
            .context("pong waits for requests")?;
        if let Some(e) = failure.take() {
            return Err(e.into());
        }
        ensure!(!got.is_empty() || woke_ns != 0, "pong: no request for 10 s");
        for req in &got {
            let cycle = req.header().cycle;
            if cycle == STOP_CYCLE {
                break 'outer;
            }
            if cycle as usize >= WARMUP {
                one_way_ns.push(woke_ns - req.header().mono_ns);
            }
            *answer.header_mut() = bus.header(cycle);
            replies.publish(&answer)?;
        }
    }
    report(&format!("one-way {} → pong wake-up", request.service_name()), &mut one_way_ns);
    Ok(())
}

fn report(label: &str, samples_ns: &mut [u64]) {
    samples_ns.sort_unstable();
    let n = samples_ns.len();
    if n == 0 {
        println!("  {label:<44} (no samples)");
        return;
    }
    let at = |q: f64| samples_ns[((n - 1) as f64 * q).round() as usize] as f64 / 1e3;
    let mean = samples_ns.iter().sum::<u64>() as f64 / n as f64 / 1e3;
    println!("  {label:<44} {:>8.1} {:>8.1} {:>8.1} {:>8.1}", at(0.5), at(0.99), samples_ns[n - 1] as f64 / 1e3, mean);
}
