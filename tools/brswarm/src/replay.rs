//! `brswarm replay RUN.mcap [--speed X] [--loop] [--addr HOST:PORT]`: serves a recorded run's
//! Foxglove view live, as the recorder served it during the run (`docs/recording.md`, "Live
//! view"): the same channels with the schemas stored in the file, through the same server
//! ([`brswarm_live::LiveServer`]), each message at its log time (scaled by `--speed`) and
//! with its recorded log time.
//!
//! It waits for a client to subscribe before it starts (`--no-wait`: start at once), plays
//! the file once (`--loop`: again and again, each pass a new session for the clients) and
//! stops at ctrl-c.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_live::{LiveOptions, LiveServer, LiveStats};
use brswarm_record::{ChannelSpec, RecordError, Recording};
use brswarm_service::Shutdown;

/// Options of `brswarm replay`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// The recording, e.g. `runs/<run-id>/run.mcap`.
    pub file: PathBuf,
    /// Playback speed: 1 = as recorded, 2 = twice as fast, 0.5 = half speed (> 0).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Start over at the end, until ctrl-c.
    #[arg(long = "loop")]
    pub repeat: bool,
    /// Where to serve (Foxglove: Open connection → Foxglove WebSocket → `ws://HOST:PORT`).
    #[arg(long, default_value = brswarm_config::DEFAULT_LIVE, value_name = "HOST:PORT")]
    pub addr: SocketAddr,
    /// Start playing at once instead of waiting for the first client to subscribe.
    #[arg(long)]
    pub no_wait: bool,
}

/// What a replay served.
#[derive(Debug, Clone)]
pub struct ReplayOutcome {
    /// Foxglove channels served.
    pub channels: usize,
    /// Messages served (all passes).
    pub messages: u64,
    /// Passes over the file that ran to the end.
    pub passes: u64,
    /// The server's counters at the end.
    pub live: LiveStats,
}

/// A Foxglove channel of the file: its MCAP channel id and its spec.
type FileChannel = (u16, ChannelSpec);

/// The file's Foxglove channels (channel metadata `viewer = foxglove`, as the recorder and
/// `brswarm sim --mcap` mark them), as specs with the file's own schemas, and each one's
/// MCAP channel id, in channel id order (the order they were registered).
fn foxglove_channels(recording: &Recording<memmap2::Mmap>) -> Vec<FileChannel> {
    let mut channels: Vec<FileChannel> = recording
        .summary()
        .channels
        .values()
        .filter(|c| c.metadata.get("viewer").map(String::as_str) == Some("foxglove"))
        .map(|c| {
            let (name, encoding, data) = c.schema.as_ref().map_or((String::new(), String::new(), Vec::new()), |s| {
                (s.name.clone(), s.encoding.clone(), s.data.to_vec())
            });
            let mut spec = ChannelSpec::foreign(&c.topic, &name, &encoding, &data, &c.message_encoding);
            spec.metadata = c.metadata.clone();
            (c.id, spec)
        })
        .collect();
    channels.sort_by_key(|(id, _)| *id);
    channels
}

/// Opens `path` for replay: a finished MCAP file with Foxglove channels, or an error naming
/// the file and what is wrong with it.
fn open(path: &Path) -> anyhow::Result<(Recording<memmap2::Mmap>, Vec<FileChannel>)> {
    let recording = Recording::map(path).map_err(|e| match e {
        RecordError::Unfinished { .. } => anyhow::anyhow!(
            "{} has no summary: the recording was not finished (its recorder was killed?); \
             `brswarm analyze {} --recover` writes a finished copy to replay",
            path.display(),
            path.display()
        ),
        e => anyhow::Error::new(e).context(format!("cannot replay {}", path.display())),
    })?;
    let channels = foxglove_channels(&recording);
    if channels.is_empty() {
        let topics: Vec<&str> = recording.summary().channels.values().map(|c| c.topic.as_str()).collect();
        bail!(
            "{} has no Foxglove channels (none with channel metadata viewer = foxglove; it has {:?}): \
             not a brswarm recording?",
            path.display(),
            topics
        );
    }
    Ok((recording, channels))
}

/// Sleeps until `due`, waking every 100 ms to see ctrl-c; false when it came.
fn sleep_until(due: Instant, shutdown: &Shutdown) -> bool {
    loop {
        if shutdown.is_requested() {
            return false;
        }
        let now = Instant::now();
        if now >= due {
            return true;
        }
        std::thread::sleep((due - now).min(Duration::from_millis(100)));
    }
}

/// Serves the file (see the module docs) until its end (`--loop`: until ctrl-c).
pub fn replay(args: &ReplayArgs) -> anyhow::Result<ReplayOutcome> {
    if !(args.speed.is_finite() && args.speed > 0.0) {
        bail!("--speed {}: must be a positive number (1 = as recorded, 2 = twice as fast)", args.speed);
    }
    let (recording, channels) = open(&args.file)?;
    let shutdown = Shutdown::install()?;
    let specs: Vec<ChannelSpec> = channels.iter().map(|(_, s)| s.clone()).collect();
    let index = |id: u16| channels.iter().position(|(c, _)| *c == id);
    let live = LiveServer::start(args.addr, &specs, LiveOptions::default())
        .with_context(|| format!("replaying {}", args.file.display()))?;
    let topics: Vec<&str> = specs.iter().map(|s| s.topic.as_str()).collect();
    println!(
        "replaying {} at {}x{}: {} (Foxglove: Open connection → Foxglove WebSocket → {})",
        args.file.display(),
        args.speed,
        if args.repeat { ", looping" } else { "" },
        topics.join(", "),
        live.url()
    );
    if !args.no_wait {
        println!("waiting for a client to subscribe on {} ...", live.url());
        while live.subscriptions() == 0 {
            if !sleep_until(Instant::now() + Duration::from_millis(50), &shutdown) {
                return Ok(ReplayOutcome { channels: specs.len(), messages: 0, passes: 0, live: live.stop() });
            }
        }
        // the rest of its subscriptions follow within a moment
        sleep_until(Instant::now() + Duration::from_millis(300), &shutdown);
    }
    let (mut messages, mut passes) = (0u64, 0u64);
    'passes: loop {
        if passes > 0 {
            live.clear_session();
        }
        let (start, mut first_log_ns) = (Instant::now(), None);
        for m in recording.messages() {
            let m =
                m.with_context(|| format!("reading {} (message {} of this pass)", args.file.display(), messages))?;
            let Some(k) = index(m.channel.id) else { continue };
            let first = *first_log_ns.get_or_insert(m.log_time);
            let offset_s = m.log_time.saturating_sub(first) as f64 * 1e-9 / args.speed;
            if !sleep_until(start + Duration::from_secs_f64(offset_s), &shutdown) {
                break 'passes;
            }
            live.log(k, m.log_time, &m.data);
            messages += 1;
        }
        passes += 1;
        if !args.repeat || shutdown.is_requested() {
            break;
        }
    }
    // let the clients read the last messages before the connection closes
    sleep_until(Instant::now() + Duration::from_millis(500), &shutdown);
    Ok(ReplayOutcome { channels: specs.len(), messages, passes, live: live.stop() })
}

/// `brswarm replay` for the CLI: serves the file, then prints what it served.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let out = replay(args)?;
    println!(
        "replayed {} messages on {} channels ({} full passes); {} clients, {} messages sent, {} dropped for slow clients",
        out.messages, out.channels, out.passes, out.live.clients_total, out.live.sent, out.live.dropped
    );
    Ok(())
}
