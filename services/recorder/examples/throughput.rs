//! Sustained recorder throughput with the payload mix of a real run.
//!
//! The mix of 10 agents at 10 Hz with 10 IBR iterations per cycle, per second of run:
//! `ibr/round` 100 (≈ 50 KB each; ×10 = 1000 with `--order gauss-seidel`, one round per agent
//! per iteration), `ibr/strategy` 1000 (≈ 3 KB), `plan` 10 (≈ 50 KB), `sim/truth` 250,
//! `mocap/state` 100, `bridge/setpoints` 50, `health` 75. Payloads carry realistic numbers
//! (full-entropy mantissas in the 10 agents × 10 horizon steps in use, zeros elsewhere), so
//! compression sees what it will see in the lab.
//!
//! Three measurements per mix:
//! 1. **writer**: `McapRecorder` alone (postcard encode + chunking + compression + file), as
//!    fast as it goes;
//! 2. **end-to-end**: the recorder service on its own thread against a real iceoryx2 bus, a
//!    publisher pushing the mix as fast as the recorder keeps up (flow-controlled to stay
//!    below the 64-sample buffers, so nothing may be lost);
//! 3. **real time**: the mix at its real rate for a few seconds, with the process CPU time
//!    (recorder + the light publisher).
//!
//! `--keep DIR` copies the end-to-end recordings into DIR (e.g. to check them with the
//! python `mcap` reader).
//!
//! ```text
//! cargo run --release -p brswarm-recorder --example throughput -- [--seconds 30] [--order jacobi|gauss-seidel|both]
//!     [--compression zstd|lz4|none] [--realtime-seconds 5] [--keep DIR]
//! ```

use std::io::Cursor;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail, ensure};
use brswarm_msgs::{
    ActionSequence, BridgeSetpoints, Bus, Command, Control, Header, Health, IbrRound, IbrStrategy, MocapState, Plan,
    ProcessKind, SimTruth, Trajectory, topic,
};
use brswarm_record::{ChannelSpec, Compression, McapRecorder, RecorderOptions};
use brswarm_recorder::{CompressionArg, RecorderArgs, RecorderProgress};

const AGENTS: usize = 10;
const HORIZON: usize = 10;
const CYCLE_HZ: u64 = 10;
const ITERATIONS: u64 = 10;
const SIM_PER_CYCLE: u64 = 25; // 250 Hz
const MOCAP_PER_CYCLE: u64 = 10; // 100 Hz
const SETPOINTS_PER_CYCLE: u64 = 5; // 50 Hz
const PROCESSES: u64 = AGENTS as u64 + 5; // heartbeats at 5 Hz: one every other cycle each

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Order {
    Jacobi,
    GaussSeidel,
}

impl Order {
    fn rounds_per_iteration(self) -> u64 {
        match self {
            Order::Jacobi => 1,
            Order::GaussSeidel => AGENTS as u64,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Order::Jacobi => "jacobi",
            Order::GaussSeidel => "gauss-seidel",
        }
    }
}

/// One message of the mix.
enum Sample {
    Round(Box<IbrRound>),
    Strategy(Box<IbrStrategy>),
    Plan(Box<Plan>),
    Sim(Box<SimTruth>),
    Mocap(Box<MocapState>),
    Setpoints(Box<BridgeSetpoints>),
    Health(Box<Health>),
}

/// xorshift64*: deterministic, full-entropy mantissas.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn v3(&mut self, scale: f64) -> [f64; 3] {
        [(self.next() - 0.5) * scale, (self.next() - 0.5) * scale, self.next() * scale * 0.3]
    }
}

/// Generates the messages of one cycle, in publication order.
struct Mix {
    order: Order,
    noise: Noise,
    run_id: u64,
}

impl Mix {
    fn new(order: Order) -> Self {
        Self { order, noise: Noise(0x9e37_79b9_7f4a_7c15), run_id: brswarm_msgs::run_id_hash("bench") }
    }

    fn header(&self, cycle: u64, t_ns: u64) -> Header {
        Header { run_id: self.run_id, cycle, mono_ns: t_ns, wall_ns: 1_700_000_000_000_000_000 + t_ns }
    }

    fn trajectory(&mut self) -> Trajectory {
        let mut t = Trajectory::ZERO;
        for p in t.points.iter_mut().take(HORIZON) {
            *p = self.noise.v3(4.0);
        }
        t
    }

    fn actions(&mut self) -> ActionSequence {
        let mut a = ActionSequence::ZERO;
        for p in a.actions.iter_mut().take(HORIZON) {
            *p = self.noise.v3(2.0);
        }
        a
    }

    /// Every message of `cycle`, grouped in bursts of fewer than 64 per topic.
    fn cycle(&mut self, cycle: u64) -> Vec<Vec<Sample>> {
        let t0 = cycle * 1_000_000_000 / CYCLE_HZ;
        let mut bursts = Vec::new();
        let mut background = Vec::new();
        for k in 0..SIM_PER_CYCLE {
            let mut m = SimTruth {
                header: self.header(cycle, t0 + k * 4_000_000),
                step: cycle * SIM_PER_CYCLE + k,
                n_agents: AGENTS as u32,
                ..SimTruth::ZERO
            };
            for a in 0..AGENTS {
                m.position_m[a] = self.noise.v3(4.0);
                m.velocity_m_s[a] = self.noise.v3(1.0);
                m.valid[a] = true;
            }
            background.push(Sample::Sim(Box::new(m)));
        }
        for k in 0..MOCAP_PER_CYCLE {
            let mut m = MocapState {
                header: self.header(cycle, t0 + k * 10_000_000),
                frame: cycle * MOCAP_PER_CYCLE + k,
                n_agents: AGENTS as u32,
                ..MocapState::ZERO
            };
            for a in 0..AGENTS {
                m.position_m[a] = self.noise.v3(4.0);
                m.velocity_m_s[a] = self.noise.v3(1.0);
                m.stamp_mono_ns[a] = t0 + k * 10_000_000 - 5_000_000;
                m.valid[a] = true;
            }
            background.push(Sample::Mocap(Box::new(m)));
        }
        for k in 0..SETPOINTS_PER_CYCLE {
            let mut m = BridgeSetpoints {
                header: self.header(cycle, t0 + k * 20_000_000),
                seq: cycle * SETPOINTS_PER_CYCLE + k + 1,
                n_agents: AGENTS as u32,
                ..BridgeSetpoints::ZERO
            };
            for a in 0..AGENTS {
                m.position_m[a] = self.noise.v3(4.0);
                m.velocity_m_s[a] = self.noise.v3(1.0);
                m.acceleration_m_s2[a] = self.noise.v3(0.5);
                m.sent[a] = true;
            }
            background.push(Sample::Setpoints(Box::new(m)));
        }
        // Heartbeats: every process every other cycle (5 Hz).
        for p in 0..PROCESSES {
            if (cycle + p).is_multiple_of(2) {
                let mut h = Health::new(if (p as usize) < AGENTS { ProcessKind::Planner } else { ProcessKind::Other });
                h.header = self.header(cycle, t0);
                h.pid = 1000 + p as u32;
                h.heartbeat = cycle / 2 + 1;
                h.set_message("planner: β=0.1, 20000 samples");
                background.push(Sample::Health(Box::new(h)));
            }
        }
        bursts.push(background);

        let mut position = [[0.0; 3]; 16];
        for p in position.iter_mut().take(AGENTS) {
            *p = self.noise.v3(4.0);
        }
        let mut round = IbrRound {
            header: self.header(cycle, t0),
            n_agents: AGENTS as u32,
            horizon: HORIZON as u32,
            ..IbrRound::ZERO
        };
        round.position_m = position;
        for a in 0..AGENTS {
            round.velocity_m_s[a] = self.noise.v3(1.0);
            round.state_valid[a] = true;
            round.trajectories[a] = self.trajectory();
            round.actions[a] = self.actions();
        }
        let rounds_per_iteration = self.order.rounds_per_iteration();
        for it in 0..ITERATIONS {
            for r in 0..rounds_per_iteration {
                let mut burst = Vec::new();
                let index = it * rounds_per_iteration + r;
                round.iteration = index as u32;
                round.header = self.header(cycle, t0 + index * 1_000_000);
                round.respond_mask = if rounds_per_iteration == 1 { (1 << AGENTS) - 1 } else { 1 << r };
                burst.push(Sample::Round(Box::new(round)));
                let responders: Vec<usize> = (0..AGENTS).filter(|a| round.respond_mask & (1 << a) != 0).collect();
                for a in responders {
                    let s = IbrStrategy {
                        header: self.header(cycle, t0 + index * 1_000_000 + 500_000),
                        iteration: index as u32,
                        agent: a as u32,
                        horizon: HORIZON as u32,
                        compute_us: 4_000 + (self.noise.next() * 1000.0) as u32,
                        samples: 20_000,
                        beta: 0.1,
                        ess: 1.0 + self.noise.next() * 500.0,
                        kl_bits: self.noise.next() * 10.0,
                        log_z: -self.noise.next() * 100.0,
                        actions: self.actions(),
                        trajectory: self.trajectory(),
                        others_beta: [0.0; brswarm_msgs::MAX_AGENTS],
                    };
                    round.trajectories[a] = s.trajectory;
                    round.actions[a] = s.actions;
                    burst.push(Sample::Strategy(Box::new(s)));
                }
                bursts.push(burst);
            }
        }
        let mut plan = Plan {
            header: self.header(cycle, t0 + 90_000_000),
            iterations: ITERATIONS as u32,
            n_agents: AGENTS as u32,
            horizon: HORIZON as u32,
            ..Plan::ZERO
        };
        plan.trajectories = round.trajectories;
        plan.actions = round.actions;
        bursts.push(vec![Sample::Plan(Box::new(plan))]);
        bursts
    }
}

fn messages_per_second(order: Order) -> u64 {
    let per_cycle = SIM_PER_CYCLE
        + MOCAP_PER_CYCLE
        + SETPOINTS_PER_CYCLE
        + PROCESSES / 2
        + ITERATIONS * order.rounds_per_iteration()
        + ITERATIONS * AGENTS as u64
        + 1;
    per_cycle * CYCLE_HZ
}

struct Figures {
    messages: u64,
    raw_bytes: u64,
    file_bytes: u64,
    wall: Duration,
    simulated_s: f64,
}

impl Figures {
    fn print(&self, what: &str) {
        let s = self.wall.as_secs_f64();
        println!(
            "  {what:<11} {:>9.0} msg/s  {:>7.1} MB/s raw  ({} msgs, {:.1} MB raw in {:.2} s = {:.1}× real time)  file {:.1} MB = {:.1} MB per minute of run (ratio {:.1}×)",
            self.messages as f64 / s,
            self.raw_bytes as f64 / s / 1e6,
            self.messages,
            self.raw_bytes as f64 / 1e6,
            s,
            self.simulated_s / s,
            self.file_bytes as f64 / 1e6,
            self.file_bytes as f64 / self.simulated_s * 60.0 / 1e6,
            self.raw_bytes as f64 / self.file_bytes as f64,
        );
    }
}

/// 1. The writer alone.
fn writer_only(order: Order, seconds: u64, compression: Option<Compression>) -> Result<Figures> {
    let mut mix = Mix::new(order);
    let options = RecorderOptions { compression, ..RecorderOptions::default() };
    let mut recorder = McapRecorder::new(Cursor::new(Vec::with_capacity(64 << 20)), options)?;
    let c = [
        recorder.add_channel(&ChannelSpec::of::<IbrRound>("ibr/round"))?,
        recorder.add_channel(&ChannelSpec::of::<IbrStrategy>("ibr/strategy"))?,
        recorder.add_channel(&ChannelSpec::of::<Plan>("plan"))?,
        recorder.add_channel(&ChannelSpec::of::<SimTruth>("sim/truth"))?,
        recorder.add_channel(&ChannelSpec::of::<MocapState>("mocap/state"))?,
        recorder.add_channel(&ChannelSpec::of::<BridgeSetpoints>("bridge/setpoints"))?,
        recorder.add_channel(&ChannelSpec::of::<Health>("health"))?,
    ];
    // Generate one second of the mix at a time (a whole Gauss-Seidel run would not fit in
    // memory) and time only the writing.
    let mut wall = Duration::ZERO;
    let mut t = 0;
    for second in 0..seconds {
        let cycles: Vec<Vec<Vec<Sample>>> = (0..CYCLE_HZ).map(|k| mix.cycle(second * CYCLE_HZ + k)).collect();
        let start = Instant::now();
        for sample in cycles.iter().flatten().flatten() {
            t += 1;
            match sample {
                Sample::Round(m) => recorder.write_value(c[0], t, m.header.wall_ns, m.as_ref())?,
                Sample::Strategy(m) => recorder.write_value(c[1], t, m.header.wall_ns, m.as_ref())?,
                Sample::Plan(m) => recorder.write_value(c[2], t, m.header.wall_ns, m.as_ref())?,
                Sample::Sim(m) => recorder.write_value(c[3], t, m.header.wall_ns, m.as_ref())?,
                Sample::Mocap(m) => recorder.write_value(c[4], t, m.header.wall_ns, m.as_ref())?,
                Sample::Setpoints(m) => recorder.write_value(c[5], t, m.header.wall_ns, m.as_ref())?,
                Sample::Health(m) => recorder.write_value(c[6], t, m.header.wall_ns, m.as_ref())?,
            }
        }
        wall += start.elapsed();
    }
    let start = Instant::now();
    let (stats, file) = recorder.finish()?;
    Ok(Figures {
        messages: stats.messages_total(),
        raw_bytes: stats.bytes_total(),
        file_bytes: file.into_inner().len() as u64,
        wall: wall + start.elapsed(),
        simulated_s: seconds as f64,
    })
}

/// One publisher per recorded topic of the mix.
type Publishers = (
    brswarm_msgs::Publisher<IbrRound>,
    brswarm_msgs::Publisher<IbrStrategy>,
    brswarm_msgs::Publisher<Plan>,
    brswarm_msgs::Publisher<SimTruth>,
    brswarm_msgs::Publisher<MocapState>,
    brswarm_msgs::Publisher<BridgeSetpoints>,
    brswarm_msgs::Publisher<Health>,
);

/// Publishes one burst; returns how many samples.
fn publish(burst: &[Sample], p: &Publishers) -> Result<u64> {
    for sample in burst {
        match sample {
            Sample::Round(m) => p.0.publish(m)?,
            Sample::Strategy(m) => p.1.publish(m)?,
            Sample::Plan(m) => p.2.publish(m)?,
            Sample::Sim(m) => p.3.publish(m)?,
            Sample::Mocap(m) => p.4.publish(m)?,
            Sample::Setpoints(m) => p.5.publish(m)?,
            Sample::Health(m) => p.6.publish(m)?,
        };
    }
    Ok(burst.len() as u64)
}

fn process_cpu_s() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: a valid, writable timespec; CLOCK_PROCESS_CPUTIME_ID is supported on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// 2. and 3.: the service against a real bus; `realtime` paces cycles at 10 Hz.
fn end_to_end(
    order: Order,
    seconds: u64,
    compression: CompressionArg,
    dir: &Path,
    realtime: bool,
    keep: Option<&Path>,
) -> Result<(Figures, f64, u64)> {
    let run_id = format!("bench-rec-{}-{}-{}", std::process::id(), order.name(), realtime);
    let config = dir.join(format!("{run_id}.toml"));
    std::fs::write(&config, format!("[scenario]\nagents = {AGENTS}\n[game]\nibr_order = \"{}\"\n", order.name()))?;
    let output = dir.join(format!("{run_id}.mcap"));
    let mut args = RecorderArgs::new(&run_id, &config, &output);
    args.compression = compression;
    let progress = Arc::new(RecorderProgress::default());
    let shared = progress.clone();
    let recorder = std::thread::spawn(move || brswarm_recorder::run_with_progress(&args, shared));
    let start = Instant::now();
    while !progress.is_ready() {
        ensure!(start.elapsed() < Duration::from_secs(20), "the recorder did not start");
        if recorder.is_finished() {
            bail!("the recorder stopped: {:?}", recorder.join().map(|r| r.err()));
        }
        std::thread::sleep(Duration::from_millis(5));
    }

    let bus = Bus::open(&run_id, "bench-publisher")?;
    let publishers = (
        bus.publisher(topic::IBR_ROUND)?,
        bus.publisher(topic::IBR_STRATEGY)?,
        bus.publisher(topic::PLAN)?,
        bus.publisher(topic::SIM_TRUTH)?,
        bus.publisher(topic::MOCAP_STATE)?,
        bus.publisher(topic::BRIDGE_SETPOINTS)?,
        bus.publisher(topic::HEALTH)?,
    );
    let control = bus.publisher(topic::CONTROL)?;
    // The recorder's own heartbeats are received samples too: count them to know what is
    // outstanding of ours.
    let beats = bus.subscriber(topic::HEALTH)?;
    let mut own_beats = 0u64;
    let mut mix = Mix::new(order);
    let base = progress.received();
    let mut published = 0;
    let mut generating = Duration::ZERO;
    let mut generating_cpu = 0.0;
    let mut cycles = Vec::new();
    let cpu0 = process_cpu_s();
    let start = Instant::now();
    for k in 0..seconds * CYCLE_HZ {
        if k % CYCLE_HZ == 0 {
            // One second of the mix at a time; generation time is not the recorder's.
            let (t, cpu) = (Instant::now(), process_cpu_s());
            cycles = (k..k + CYCLE_HZ).map(|c| mix.cycle(c)).collect();
            cycles.reverse();
            generating += t.elapsed();
            generating_cpu += process_cpu_s() - cpu;
        }
        let Some(bursts) = cycles.pop() else { bail!("one second of the mix has {CYCLE_HZ} cycles") };
        if realtime {
            let due = Duration::from_nanos(k * 1_000_000_000 / CYCLE_HZ) + generating;
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        for burst in &bursts {
            published += publish(burst, &publishers)?;
            // Keep < 64 samples outstanding per subscriber: nothing may be overwritten.
            loop {
                while let Some(h) = beats.try_receive()? {
                    own_beats += u64::from(h.kind() == Ok(ProcessKind::Recorder));
                }
                let expected = published + base + own_beats;
                if expected.saturating_sub(progress.received()) <= 24 {
                    break;
                }
                if recorder.is_finished() {
                    bail!("the recorder stopped early: {:?}", recorder.join().map(|r| r.err()));
                }
                std::thread::yield_now();
            }
        }
    }
    while progress.written() < published + base + own_beats {
        while let Some(h) = beats.try_receive()? {
            own_beats += u64::from(h.kind() == Ok(ProcessKind::Recorder));
        }
        if recorder.is_finished() {
            bail!("the recorder stopped early: {:?}", recorder.join().map(|r| r.err()));
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    let wall = start.elapsed() - generating;
    let cpu = process_cpu_s() - cpu0 - generating_cpu;
    control.publish(&Control::new(bus.header(0), 1, Command::Stop))?;
    let outcome = recorder.join().map_err(|_| anyhow::anyhow!("recorder panicked"))??;
    let file_bytes = std::fs::metadata(&output).context("the recording")?.len();
    if let Some(keep) = keep {
        std::fs::create_dir_all(keep)?;
        let kept = keep.join(format!("{}-{}.mcap", order.name(), if realtime { "realtime" } else { "fast" }));
        std::fs::copy(&output, &kept).with_context(|| format!("copying the recording to {}", kept.display()))?;
    }
    drop((publishers, control, beats, bus));
    let _ = Bus::remove_run_leftovers(&run_id);
    let figures = Figures {
        messages: published,
        raw_bytes: outcome.stats.bytes_total(),
        file_bytes,
        wall,
        simulated_s: seconds as f64,
    };
    Ok((figures, cpu / wall.as_secs_f64(), outcome.stats.dropped_total()))
}

fn main() -> Result<()> {
    brswarm_msgs::init_iceoryx_log_level();
    let mut seconds = 30;
    let mut realtime_seconds = 5;
    let mut orders = vec![Order::Jacobi, Order::GaussSeidel];
    let mut compression = CompressionArg::Zstd;
    let mut keep: Option<std::path::PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().with_context(|| format!("{a} needs a value"));
        match a.as_str() {
            "--seconds" => seconds = value()?.parse().context("--seconds is a count")?,
            "--realtime-seconds" => realtime_seconds = value()?.parse().context("--realtime-seconds is a count")?,
            "--order" => {
                orders = match value()?.as_str() {
                    "jacobi" => vec![Order::Jacobi],
                    "gauss-seidel" => vec![Order::GaussSeidel],
                    "both" => vec![Order::Jacobi, Order::GaussSeidel],
                    other => bail!("--order {other:?}: jacobi, gauss-seidel or both"),
                }
            }
            "--compression" => {
                compression = match value()?.as_str() {
                    "zstd" => CompressionArg::Zstd,
                    "lz4" => CompressionArg::Lz4,
                    "none" => CompressionArg::None,
                    other => bail!("--compression {other:?}: zstd, lz4 or none"),
                }
            }
            "--keep" => keep = Some(value()?.into()),
            other => bail!("unknown argument {other:?}"),
        }
    }
    let dir = tempfile::tempdir()?;
    println!(
        "recorder throughput: {AGENTS} agents, {CYCLE_HZ} Hz, {ITERATIONS} IBR iterations, {seconds} s of run, compression {compression:?}"
    );
    for order in orders {
        println!("mix {} ({} msg/s of run):", order.name(), messages_per_second(order));
        writer_only(order, seconds, compression.codec())?.print("writer");
        let (figures, _, lost) = end_to_end(order, seconds, compression, dir.path(), false, keep.as_deref())?;
        figures.print("end-to-end");
        println!("  {:<11} lost {lost}", "");
        if realtime_seconds > 0 {
            let (figures, cpu, lost) =
                end_to_end(order, realtime_seconds, compression, dir.path(), true, keep.as_deref())?;
            println!(
                "  real time   {:.0} msg/s for {:.1} s: process CPU {:.1}% of one core (recorder + publisher), lost {lost}",
                figures.messages as f64 / figures.wall.as_secs_f64(),
                figures.wall.as_secs_f64(),
                cpu * 100.0
            );
        }
    }
    Ok(())
}
