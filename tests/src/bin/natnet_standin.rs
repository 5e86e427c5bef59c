//! `natnet_standin`: an OptiTrack Motive stand-in for end-to-end fault tests.
//!
//! A NatNet server on loopback whose every datagram (ServerInfo, MODELDEF, frames) is
//! encoded by the `natnet` crate — a peer we did not write the encoder of. It streams
//! named rigid bodies at static poses and can be told to misbehave: stop streaming,
//! lose a body, send garbage.
//!
//! ```text
//! natnet_standin --bodies "cf1=0.5,-1,0.25;cf2=-0.75,1.5,1" [--rate 100]
//!     [--bind 127.0.0.1] [--command-port 1510] [--data-port 1511] [--version 4.1]
//!     [--stop-after S] [--freeze-after S] [--untrack NAME@S]... [--garbage-every N]
//!     [--timeout S] [--log FILE] [--follow-run RUN_ID] [--noise-m M]
//! ```
//!
//! - **Route** (what the mocap `natnet` source does by default, `natnet_connection =
//!   "auto"`): the stand-in listens for commands on `--bind:--command-port` (default
//!   `127.0.0.1:1510`, Motive's; `0` picks a free port, named in the log). ServerInfo
//!   announces unicast with data port `--data-port` (default 1511); frames go unicast to
//!   the address every NAT_CONNECT came from (the NatNet SDK sample's route, the client's
//!   command socket), to every client that connected. NAT_REQUEST_MODELDEF is answered
//!   with one rigid-body definition per body; other requests are ignored.
//! - **Bodies** (`--bodies NAME=X,Y,Z;...`, metres, Z up): streaming ids 1, 2, ... in the
//!   given order, identity orientation, tracked (params bit 0 set).
//! - **Noise** `--noise-m M`: every tracked pose gets a jitter in [−M, M] m per axis
//!   (uniform, a deterministic function of the frame number, body and axis), as a real
//!   mocap's poses carry noise; 0 (the default): the exact positions, so a still body's
//!   pose repeats bit for bit, which the mocap service counts as a frozen stream.
//! - **Rate** `--rate HZ` (frames per second, default 100, in (0, 10000]); frame numbers
//!   count up from 1 and the frame timestamp is the time since streaming began (s).
//! - **Faults**, times in seconds since streaming began (the first NAT_CONNECT):
//!   - `--stop-after S`: no frame (and no garbage) from S on; the process stays alive and
//!     keeps answering commands, so the mocap source goes silent, not disconnected.
//!   - `--freeze-after S`: from S on, every frame repeats the poses of the last frame
//!     before S, bit for bit (a frozen stream: frames keep coming, nothing moves; with
//!     `--follow-run`, the drones fly on unseen). Without `--follow-run` the poses are
//!     static anyway: a frozen stream from the start.
//!   - `--untrack NAME@S` (repeatable): body NAME is sent as a dropout (tracking-valid
//!     bit clear, position zero) from S on.
//!   - `--garbage-every N`: a malformed datagram after every N frames (0, the default:
//!     never); a NatNet client must count it as bad and keep decoding.
//! - **End**: SIGTERM or SIGINT (exit 0), or `--timeout S` seconds after start (exit 0).
//! - **Log** (`--log FILE`, JSON lines, one object per line, `"event"` names it):
//!   `start` (command address, data port, version, rate, bodies with ids and positions,
//!   faults), `connect` (each new client's address), `untrack` (body, at_s), `silent`
//!   (frames stopped, at_s), `freeze` (poses frozen, at_s), `stop` (why, frames and garbage datagrams sent, clients).
//!
//! Bad arguments are rejected with the argument's name and why (exit 2); a failure at
//! run time (the command port is taken, the log cannot be written) exits 1 naming what
//! failed. Nothing panics on bad input.

use std::io::Write as _;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use clap::Parser;
use natnet::modeldef::{DataSet, ModelDef, RigidBodyDef};
use natnet::{ConnectionInfo, PlannedBody, ServerInfo, SyntheticServer, Version};
use serde_json::json;

/// NatNet message ids the stand-in answers (NatNet SDK `NAT_*`).
const NAT_CONNECT: u16 = 0;
const NAT_REQUEST_MODELDEF: u16 = 4;

/// At most this many clients get frames (the first ones that connected).
const MAX_CLIENTS: usize = 16;

/// The datagram sent by `--garbage-every`: message id 7 (a frame) claiming 200 bytes it
/// does not have.
const GARBAGE: [u8; 11] = [7, 0, 200, 0, 1, 2, 3, 0xff, 0xff, 0xff, 0x7f];

/// An OptiTrack Motive stand-in: streams named rigid bodies over NatNet (unicast to each
/// client), with faults on request. See the file's documentation.
#[derive(Debug, Parser)]
#[command(name = "natnet_standin")]
struct Args {
    /// Rigid bodies and their positions (m): `NAME=X,Y,Z;NAME=X,Y,Z`.
    #[arg(long, value_parser = parse_bodies)]
    bodies: Bodies,
    /// Frames per second (Hz), in (0, 10000].
    #[arg(long, default_value_t = 100.0, value_parser = parse_rate)]
    rate: f64,
    /// IPv4 address to listen on.
    #[arg(long, default_value_t = Ipv4Addr::LOCALHOST)]
    bind: Ipv4Addr,
    /// UDP port for commands (NAT_CONNECT, NAT_REQUEST_MODELDEF); 0: any free port (see the log).
    #[arg(long, default_value_t = 1510)]
    command_port: u16,
    /// Data port announced in ServerInfo (frames still go to each client's command socket).
    #[arg(long, default_value_t = 1511)]
    data_port: u16,
    /// NatNet bitstream version: 3.0, 3.1, 4.0 or 4.1.
    #[arg(long, default_value = "4.1", value_parser = parse_version)]
    version: Version,
    /// Stop streaming frames S seconds after streaming began (stay alive).
    #[arg(long, value_name = "S", value_parser = parse_seconds)]
    stop_after: Option<f64>,
    /// Jitter of every tracked pose, m per axis (uniform in [−M, M]; 0: none).
    #[arg(long, value_name = "M", default_value_t = 0.0, value_parser = parse_metres)]
    noise_m: f64,
    /// Repeat the last poses, bit for bit, from S seconds after streaming began.
    #[arg(long, value_name = "S", value_parser = parse_seconds)]
    freeze_after: Option<f64>,
    /// Body NAME stops being tracked S seconds after streaming began: `NAME@S` (repeatable).
    #[arg(long, value_name = "NAME@S", value_parser = parse_untrack)]
    untrack: Vec<(String, f64)>,
    /// Send a malformed datagram after every N frames (0: never).
    #[arg(long, value_name = "N", default_value_t = 0)]
    garbage_every: u64,
    /// Exit S seconds after start (default: run until SIGTERM/SIGINT).
    #[arg(long, value_name = "S", value_parser = parse_seconds)]
    timeout: Option<f64>,
    /// JSON-lines log file (start, connect, untrack, silent, stop).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Stream the bodies where run RUN_ID's simulated drones truly are (its `sim/truth`,
    /// body i = agent i) once that arrives, as a real mocap sees real drones; before it,
    /// at `--bodies`' positions.
    #[arg(long, value_name = "RUN_ID")]
    follow_run: Option<String>,
}

/// One rigid body of `--bodies`.
#[derive(Debug, Clone, PartialEq)]
struct Body {
    name: String,
    id: i32,
    position_m: [f32; 3],
}

/// `--bodies`, in order.
#[derive(Debug, Clone, PartialEq)]
struct Bodies(Vec<Body>);

/// Parses `NAME=X,Y,Z;NAME=X,Y,Z` (m): non-empty unique names without `=`, `;`, `@`,
/// finite coordinates, at most 256 bodies.
fn parse_bodies(text: &str) -> Result<Bodies, String> {
    let mut bodies: Vec<Body> = Vec::new();
    for item in text.split(';').map(str::trim).filter(|s| !s.is_empty()) {
        let (name, xyz) = item.split_once('=').ok_or_else(|| format!("`{item}` is not NAME=X,Y,Z"))?;
        let name = name.trim();
        if name.is_empty() || name.contains('@') {
            return Err(format!("`{item}`: the name must be non-empty and without `@`"));
        }
        if bodies.iter().any(|b| b.name == name) {
            return Err(format!("body `{name}` is listed twice"));
        }
        let coords: Vec<&str> = xyz.split(',').map(str::trim).collect();
        let [x, y, z] = coords[..] else {
            return Err(format!("`{item}`: the position needs three coordinates X,Y,Z (m)"));
        };
        let mut position_m = [0f32; 3];
        for (slot, c) in position_m.iter_mut().zip([x, y, z]) {
            *slot = c
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("`{item}`: `{c}` is not a finite number (m)"))?;
        }
        let id = i32::try_from(bodies.len() + 1).map_err(|_| "too many bodies".to_string())?;
        bodies.push(Body { name: name.to_string(), id, position_m });
    }
    if bodies.is_empty() {
        return Err("no body given (NAME=X,Y,Z;...)".into());
    }
    if bodies.len() > 256 {
        return Err(format!("{} bodies, at most 256", bodies.len()));
    }
    Ok(Bodies(bodies))
}

/// Parses a frame rate (Hz) in (0, 10000].
fn parse_rate(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 10_000.0 => Ok(v),
        _ => Err(format!("`{text}` is not a rate in (0, 10000] Hz")),
    }
}

/// Parses a time (s), finite and ≥ 0.
fn parse_seconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{text}` is not a time in seconds (finite, >= 0)")),
    }
}

/// `--noise-m`: a finite distance ≥ 0, m.
fn parse_metres(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(m) if m.is_finite() && m >= 0.0 => Ok(m),
        _ => Err(format!("{text:?} is not a distance >= 0 (m)")),
    }
}

/// A deterministic value in [−1, 1] for (frame, body, axis) (splitmix64).
fn jitter(frame: i32, body: usize, axis: usize) -> f64 {
    let mut z = (u64::from(frame as u32) << 32 | (body as u64) << 8 | axis as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Parses `NAME@S`.
fn parse_untrack(text: &str) -> Result<(String, f64), String> {
    let (name, at) = text.rsplit_once('@').ok_or_else(|| format!("`{text}` is not NAME@S"))?;
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("`{text}`: the body name is empty"));
    }
    Ok((name.to_string(), parse_seconds(at)?))
}

/// Parses a NatNet version `MAJOR.MINOR` the `natnet` crate encodes (3.0, 3.1, 4.0, 4.1).
fn parse_version(text: &str) -> Result<Version, String> {
    let bad = || format!("`{text}` is not a NatNet version (3.0, 3.1, 4.0 or 4.1)");
    let (major, minor) = text.trim().split_once('.').ok_or_else(bad)?;
    let v = Version::new(major.parse().map_err(|_| bad())?, minor.parse().map_err(|_| bad())?, 0, 0);
    v.validate().map_err(|_| bad())?;
    Ok(v)
}

/// The JSON-lines log (or nothing).
struct Log(Option<std::fs::File>);

impl Log {
    fn write(&mut self, line: &serde_json::Value) -> anyhow::Result<()> {
        if let Some(f) = self.0.as_mut() {
            writeln!(f, "{line}").context("writing --log")?;
            f.flush().context("writing --log")?;
        }
        Ok(())
    }
}

/// What the stand-in was asked to do, checked.
struct Plan {
    args: Args,
    /// Per body: untracked from this time (s since streaming began), if ever.
    untrack_at: Vec<Option<f64>>,
}

impl Plan {
    fn new(args: Args) -> anyhow::Result<Self> {
        let mut untrack_at = vec![None; args.bodies.0.len()];
        for (name, at) in &args.untrack {
            let Some(i) = args.bodies.0.iter().position(|b| b.name == *name) else {
                bail!("--untrack {name}@{at}: no body named `{name}` in --bodies");
            };
            let slot: &mut Option<f64> = &mut untrack_at[i];
            *slot = Some(slot.map_or(*at, |t| t.min(*at)));
        }
        Ok(Self { args, untrack_at })
    }

    /// The bodies at stream time `t`, at `truth` (m, body i = agent i) where given, else
    /// at their `--bodies` positions, with frame `noise_frame`'s jitter (`--noise-m`).
    fn frame_bodies(&self, t: f64, truth: &[[f64; 3]], noise_frame: i32) -> Vec<PlannedBody> {
        self.args
            .bodies
            .0
            .iter()
            .zip(&self.untrack_at)
            .enumerate()
            .map(|(i, (b, until))| match until {
                Some(at) if t >= *at => PlannedBody::dropout(b.id),
                _ => {
                    let mut at = truth.get(i).map_or(b.position_m, |p| [p[0] as f32, p[1] as f32, p[2] as f32]);
                    for (axis, x) in at.iter_mut().enumerate() {
                        *x += (self.args.noise_m * jitter(noise_frame, i, axis)) as f32;
                    }
                    PlannedBody::tracked(b.id, at, [0.0, 0.0, 0.0, 1.0])
                }
            })
            .collect()
    }

    fn server_info(&self) -> anyhow::Result<Vec<u8>> {
        ServerInfo {
            application_name: "brswarm natnet_standin".into(),
            server_version: Version::new(3, 1, 2, 1),
            protocol_version: self.args.version,
            high_res_clock_frequency: 10_000_000,
            connection: ConnectionInfo { data_port: self.args.data_port, multicast: false, multicast_group: [0; 4] },
        }
        .to_datagram()
        .map_err(|e| anyhow::anyhow!("encoding ServerInfo: {e}"))
    }

    fn model_def(&self) -> anyhow::Result<Vec<u8>> {
        let datasets = self
            .args
            .bodies
            .0
            .iter()
            .map(|b| {
                DataSet::RigidBody(RigidBodyDef {
                    name: b.name.clone(),
                    id: b.id,
                    parent_id: -1,
                    offset: [0.0; 3],
                    tail: 0i32.to_le_bytes().to_vec(),
                })
            })
            .collect();
        ModelDef { datasets }.to_datagram(self.args.version).map_err(|e| anyhow::anyhow!("encoding MODELDEF: {e}"))
    }

    fn start_line(&self, command: SocketAddr) -> serde_json::Value {
        let a = &self.args;
        let bodies: Vec<_> =
            a.bodies.0.iter().map(|b| json!({"name": b.name, "id": b.id, "position_m": b.position_m})).collect();
        let untrack: Vec<_> = a.untrack.iter().map(|(n, s)| json!({"body": n, "at_s": s})).collect();
        json!({
            "event": "start",
            "pid": std::process::id(),
            "command_addr": command.to_string(),
            "command_port": command.port(),
            "data_port": a.data_port,
            "version": a.version.to_string(),
            "rate_hz": a.rate,
            "route": "unicast to each NAT_CONNECT sender",
            "bodies": bodies,
            "stop_after_s": a.stop_after,
            "freeze_after_s": a.freeze_after,
            "noise_m": a.noise_m,
            "untrack": untrack,
            "garbage_every": a.garbage_every,
            "timeout_s": a.timeout,
        })
    }
}

/// Counters for the `stop` line.
#[derive(Debug, Default)]
struct Sent {
    frames: u64,
    garbage: u64,
    commands: u64,
}

fn run(plan: &Plan, log: &mut Log, stop: &AtomicBool) -> anyhow::Result<()> {
    let a = &plan.args;
    let bind = SocketAddrV4::new(a.bind, a.command_port);
    let socket = UdpSocket::bind(bind).with_context(|| format!("--bind/--command-port: binding {bind}"))?;
    socket.set_read_timeout(Some(Duration::from_millis(1))).context("socket read timeout")?;
    let command = socket.local_addr().context("the command socket's address")?;
    let server_info = plan.server_info()?;
    let model_def = plan.model_def()?;
    let server = SyntheticServer::new(a.version, 10_000_000);
    log.write(&plan.start_line(command))?;

    let began = Instant::now();
    let period = Duration::from_secs_f64(1.0 / a.rate);
    let mut streaming: Option<Instant> = None;
    let mut next_frame = began;
    let mut clients: Vec<SocketAddr> = Vec::new();
    let mut untracked = vec![false; a.bodies.0.len()];
    let mut silent = false;
    let mut sent = Sent::default();
    let mut number = 0i32;
    let mut buf = [0u8; 2048];
    // --follow-run: the run's sim/truth, read on its own bus
    let follow = match &a.follow_run {
        Some(run) => {
            let bus = brswarm_msgs::Bus::open(run, "natnet-standin").context("--follow-run: joining the run's bus")?;
            let sub = bus.subscriber(brswarm_msgs::topic::SIM_TRUTH).context("--follow-run: sim/truth")?;
            Some((bus, sub))
        }
        None => None,
    };
    let mut truth: Vec<[f64; 3]> = Vec::new();
    let mut frozen = false;
    let mut noise_frame = 0i32;
    let why = loop {
        if stop.load(Ordering::SeqCst) {
            break "signal";
        }
        if a.timeout.is_some_and(|t| began.elapsed().as_secs_f64() >= t) {
            break "timeout";
        }
        // Commands (the read times out after 1 ms: this is also the loop's pace).
        if let Ok((n, from)) = socket.recv_from(&mut buf) {
            sent.commands += 1;
            match buf.get(..2).map(|b| u16::from_le_bytes([b[0], b[1]])) {
                Some(NAT_CONNECT) if n >= 4 => {
                    let _ = socket.send_to(&server_info, from);
                    if !clients.contains(&from) && clients.len() < MAX_CLIENTS {
                        clients.push(from);
                        log.write(&json!({"event": "connect", "client": from.to_string()}))?;
                    }
                    if streaming.is_none() {
                        streaming = Some(Instant::now());
                        next_frame = Instant::now();
                    }
                }
                Some(NAT_REQUEST_MODELDEF) => {
                    let _ = socket.send_to(&model_def, from);
                }
                _ => {}
            }
        }
        let Some(stream_start) = streaming else { continue };
        let now = Instant::now();
        if now < next_frame || silent {
            continue;
        }
        let t = (now - stream_start).as_secs_f64();
        if a.stop_after.is_some_and(|s| t >= s) {
            silent = true;
            log.write(&json!({"event": "silent", "at_s": t, "frames": sent.frames}))?;
            continue;
        }
        for (i, done) in untracked.iter_mut().enumerate() {
            if !*done && plan.untrack_at[i].is_some_and(|at| t >= at) {
                *done = true;
                log.write(&json!({"event": "untrack", "body": a.bodies.0[i].name, "at_s": t}))?;
            }
        }
        // Catch up without a burst after a stall: the next frame is a period from now.
        next_frame = (next_frame + period).max(now);
        number = number.wrapping_add(1).max(1);
        if !frozen && a.freeze_after.is_some_and(|s| t >= s) {
            frozen = true;
            log.write(&json!({"event": "freeze", "at_s": t, "frames": sent.frames}))?;
        }
        if !frozen {
            noise_frame = number; // frozen: the last frame's jitter, again
        }
        if let Some((_, sub)) = &follow {
            let mut newest = None;
            sub.drain_with(|m: &brswarm_msgs::SimTruth| newest = Some(m.position_m[..m.agent_count()].to_vec()))
                .context("--follow-run: reading sim/truth")?;
            if let Some(p) = newest.filter(|_| !frozen) {
                truth = p; // frozen: the poses of the last frame, again
            }
        }
        let datagram = server
            .datagram(number, t, &plan.frame_bodies(t, &truth, noise_frame))
            .map_err(|e| anyhow::anyhow!("encoding frame {number}: {e}"))?;
        for c in &clients {
            let _ = socket.send_to(&datagram, c);
        }
        sent.frames += 1;
        if a.garbage_every > 0 && sent.frames.is_multiple_of(a.garbage_every) {
            for c in &clients {
                let _ = socket.send_to(&GARBAGE, c);
            }
            sent.garbage += 1;
        }
    };
    let clients: Vec<String> = clients.iter().map(ToString::to_string).collect();
    log.write(&json!({
        "event": "stop",
        "why": why,
        "uptime_s": began.elapsed().as_secs_f64(),
        "streamed_s": streaming.map(|s| s.elapsed().as_secs_f64()),
        "frames": sent.frames,
        "garbage": sent.garbage,
        "commands": sent.commands,
        "clients": clients,
    }))
}

fn main() -> anyhow::Result<()> {
    let plan = match Plan::new(Args::parse()) {
        Ok(plan) => plan,
        // like clap's own argument errors: the message, exit status 2
        Err(e) => <Args as clap::CommandFactory>::command().error(clap::error::ErrorKind::ValueValidation, e).exit(),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)).context("installing the SIGTERM handler")?;
    let file = match &plan.args.log {
        Some(p) => Some(std::fs::File::create(p).with_context(|| format!("--log: creating {}", p.display()))?),
        None => None,
    };
    let mut log = Log(file);
    run(&plan, &mut log, &stop)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bodies_parse_and_bad_ones_say_why() {
        let b = parse_bodies("cf1=0.5,-1,0.25; cf2 = -0.75, 1.5, 1 ;").expect("parses");
        assert_eq!(b.0.len(), 2);
        assert_eq!((b.0[1].name.as_str(), b.0[1].id, b.0[1].position_m), ("cf2", 2, [-0.75, 1.5, 1.0]));
        for (bad, why) in [
            ("", "no body"),
            ("cf1", "not NAME=X,Y,Z"),
            ("cf1=1,2", "three coordinates"),
            ("cf1=1,2,x", "`x` is not a finite number"),
            ("cf1=1,2,inf", "`inf` is not a finite number"),
            ("cf1=1,2,3;cf1=0,0,0", "listed twice"),
            ("=1,2,3", "non-empty"),
        ] {
            let e = parse_bodies(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    #[test]
    fn times_rates_versions_and_untracks_are_checked() {
        assert_eq!(parse_untrack("cf2@1.5"), Ok(("cf2".into(), 1.5)));
        assert!(parse_untrack("cf2").is_err() && parse_untrack("@1").is_err() && parse_untrack("cf2@-1").is_err());
        assert!(parse_rate("0").is_err() && parse_rate("nan").is_err() && parse_rate("1e5").is_err());
        assert_eq!(parse_rate("250"), Ok(250.0));
        assert!(parse_seconds("-0.1").is_err() && parse_seconds("inf").is_err());
        assert_eq!(parse_version("3.0").map(|v| (v.major, v.minor)), Ok((3, 0)));
        assert!(parse_version("5.0").is_err() && parse_version("4").is_err());
        let args =
            Args::try_parse_from(["natnet_standin", "--bodies", "cf1=0,0,0", "--untrack", "cf9@1"]).expect("args");
        let e = Plan::new(args).err().expect("cf9 is not a body").to_string();
        assert!(e.contains("--untrack cf9@1") && e.contains("no body named `cf9`"), "{e}");
        let e = Args::try_parse_from(["natnet_standin", "--bodies", "cf1=0,0"]).unwrap_err().to_string();
        assert!(e.contains("--bodies"), "the argument is named: {e}");
    }

    #[test]
    fn an_untracked_body_is_a_dropout_from_its_time_on() {
        let args = Args::try_parse_from(["natnet_standin", "--bodies", "cf1=1,2,3;cf2=4,5,6", "--untrack", "cf2@1"])
            .expect("args");
        let plan = Plan::new(args).expect("plan");
        let server = SyntheticServer::new(Version::V4_1, 10_000_000);
        assert_eq!(plan.frame_bodies(0.5, &[], 0)[1], PlannedBody::tracked(2, [4.0, 5.0, 6.0], [0.0, 0.0, 0.0, 1.0]));
        assert_eq!(plan.frame_bodies(1.0, &[], 0)[1], PlannedBody::dropout(2));
        assert_eq!(plan.frame_bodies(1.0, &[], 0)[0], PlannedBody::tracked(1, [1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0]));
        // --follow-run: where the drones truly are, for the agents the truth has
        let truth = [[7.0, 8.0, 0.0]];
        assert_eq!(
            plan.frame_bodies(0.5, &truth, 0)[0],
            PlannedBody::tracked(1, [7.0, 8.0, 0.0], [0.0, 0.0, 0.0, 1.0])
        );
        assert_eq!(
            plan.frame_bodies(0.5, &truth, 0)[1],
            PlannedBody::tracked(2, [4.0, 5.0, 6.0], [0.0, 0.0, 0.0, 1.0])
        );
        assert!(server.datagram(1, 1.0, &plan.frame_bodies(1.0, &[], 0)).is_ok());
        assert!(plan.server_info().is_ok() && plan.model_def().is_ok());
    }
}
