//! The Crazyswarm2 stand-in (`tests/peers/crazyswarm2_server.py`, PyPI `cyclonedds`) as a
//! child process, and the events it logged; with [`Crazyswarm2Peer::start_firmware`] the
//! firmware-faithful drones behind it and their truth log (`docs/crazyflie-standin.md`).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::Value;

use crate::{KillOnDrop, log_lines, peer_script};

/// A running `crazyswarm2_server.py`: serves `robots` on ROS domain `domain` (loopback)
/// and logs every request and `cmd_full_state` sample it decodes to a JSON-lines file of
/// its own. Killed on drop.
pub struct Crazyswarm2Peer {
    process: KillOnDrop,
    log: PathBuf,
    truth: Option<PathBuf>,
    _dir: tempfile::TempDir,
}

impl Crazyswarm2Peer {
    /// Starts the stand-in with `python` (see [`peer_python`](crate::peer_python)) for
    /// `robots` on `domain`, exiting by itself after `timeout_s` (s), with the fault
    /// options `faults` (`--delay`, `--drop`, `--refuse`, `--exit-after`; see the script).
    pub fn start(python: &Path, robots: &[&str], domain: u16, timeout_s: u32, faults: &[&str]) -> Self {
        Self::spawn(python, robots, domain, timeout_s, faults, false)
    }

    /// As [`start`](Self::start), with `--firmware`: a simulated Crazyflie behind each
    /// robot, their true poses on `/poses`, their status on `/<name>/status`, and a truth
    /// log ([`truth`](Self::truth)). `options` are the script's (fault and firmware
    /// options: `--crazyflies-yaml`, `--initial`, `--group`, `--battery`,
    /// `--server-down-after`, ...).
    pub fn start_firmware(python: &Path, robots: &[&str], domain: u16, timeout_s: u32, options: &[&str]) -> Self {
        Self::spawn(python, robots, domain, timeout_s, options, true)
    }

    fn spawn(python: &Path, robots: &[&str], domain: u16, timeout_s: u32, options: &[&str], firmware: bool) -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        let log = dir.path().join("peer.jsonl");
        let truth = firmware.then(|| dir.path().join("truth.jsonl"));
        let mut cmd = Command::new(python);
        cmd.arg(peer_script("crazyswarm2_server.py"))
            .args(["--robots", &robots.join(","), "--timeout", &timeout_s.to_string()])
            .args(["--domain", &domain.to_string()])
            .args(options)
            .arg("--log")
            .arg(&log)
            .stdin(Stdio::null());
        if let Some(truth) = &truth {
            // a real mocap's noise on /poses: a noise-free pose of a still drone repeats bit
            // for bit, which the mocap service counts as a frozen stream (docs/safety.md)
            cmd.arg("--firmware").arg("--truth").arg(truth).args(["--poses-noise-m", "0.0002"]);
        }
        let child = cmd.spawn().expect("start the cyclonedds Crazyswarm2 peer");
        Self { process: KillOnDrop(child), log, truth, _dir: dir }
    }

    /// The truth log of a [`start_firmware`](Self::start_firmware) peer, so far (a line
    /// still being written is left out): `truth`, `mode`, `touchdown`, `command`, ...
    /// lines (`tests/peers/firmware_swarm.py`). Empty for a peer without firmware.
    pub fn truth(&self) -> Vec<Value> {
        self.truth.as_deref().map(log_lines).unwrap_or_default()
    }

    /// The peer's log file.
    pub fn log(&self) -> &Path {
        &self.log
    }

    /// Whether the peer has exited (e.g. after `--exit-after`).
    pub fn exited(&mut self) -> bool {
        self.process.exited()
    }

    /// What the peer logged so far (a line still being written is left out).
    pub fn events(&self) -> Vec<Value> {
        log_lines(&self.log)
    }

    /// SIGTERM (the peer flushes its log and exits, within 5 s), then every event it
    /// logged; panics on a log line that is not JSON.
    pub fn stop(&mut self) -> Vec<Value> {
        self.process.terminate(Duration::from_secs(5));
        std::fs::read_to_string(&self.log)
            .expect("peer log")
            .lines()
            .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("peer log line {l:?} is not JSON: {e}")))
            .collect()
    }
}
