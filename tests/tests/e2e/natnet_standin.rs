//! The real `brswarm-mocap` process (`mocap.source = "natnet"`, its default unicast
//! route) against `natnet_standin`, a NatNet server built from the `natnet` crate's
//! encoders, with the stand-in's faults: a body untracked at 1 s, garbage every 10 frames,
//! streaming stopped at 2 s. The test reads `mocap/state` and the mocap heartbeat on the
//! iceoryx2 bus.
//!
//! Needs `cargo build --workspace --bins` first (it starts `target/<profile>/brswarm-mocap`).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use brswarm_e2e::{KillOnDrop, TestRun, at, bin_dir, log_lines, service_command, wait_line};
use brswarm_msgs::{Bus, Health, MocapState, ProcessKind, topic};

/// A UDP port free right now on loopback.
fn free_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0").and_then(|s| s.local_addr()).expect("a free port").port()
}

/// What the test saw of the mocap process, in order of arrival.
#[derive(Default)]
struct Seen {
    states: Vec<(Instant, MocapState)>,
    notes: Vec<(Instant, String)>,
}

#[test]
fn the_mocap_process_follows_the_standin_through_untracking_garbage_and_silence() {
    let run = TestRun::new("e2e-natnet-standin");
    let dir = &run.dir;
    let log = dir.path().join("standin.jsonl");
    let data_port = free_port();
    let standin = KillOnDrop(
        Command::new(env!("CARGO_BIN_EXE_natnet_standin"))
            .args(["--bodies", "cf1=0.5,-1,0.25;cf2=-0.75,1.5,1", "--rate", "100", "--command-port", "0"])
            .args(["--data-port", &data_port.to_string(), "--untrack", "cf2@1", "--stop-after", "2"])
            .args(["--garbage-every", "10", "--timeout", "60"])
            .arg("--log")
            .arg(&log)
            .stdin(Stdio::null())
            .spawn()
            .expect("start natnet_standin"),
    );
    let start = wait_line(&log, "event", "start", Duration::from_secs(5));
    let command_addr = start["command_addr"].as_str().expect("command_addr").to_string();
    assert_eq!(start["bodies"][1]["name"], "cf2", "{start}");
    assert_eq!(start["data_port"], data_port, "{start}");

    let bus = Bus::open(&run.id, "test-standin").expect("bus");
    let states = bus.subscriber(topic::MOCAP_STATE).expect("sub");
    let health = bus.subscriber(topic::HEALTH).expect("sub");
    // the stand-in streams static poses, bit for bit: a frozen stream to
    // `mocap.frozen_frames`, which this test of the source's faults turns off
    let config = run.write_config("[scenario]\nagents = 2\ndiameter_m = 2.0\n[mocap]\nfrozen_frames = 0\n");
    let sets = [
        "mocap.source=natnet".into(),
        format!("mocap.natnet_server={command_addr}"),
        "mocap.natnet_local=127.0.0.1".into(),
    ];
    let mocap = KillOnDrop(
        service_command(&bin_dir().join("brswarm-mocap"), &run.id, &config, &sets)
            .stderr(std::fs::File::create(dir.path().join("mocap.log")).expect("log"))
            .spawn()
            .expect("start brswarm-mocap"),
    );

    // Until streaming has been off for a while: every state and every mocap heartbeat.
    let mut seen = Seen::default();
    let began = Instant::now();
    let mut silent_since: Option<Instant> = None;
    while silent_since.is_none_or(|t| t.elapsed() < Duration::from_millis(1500)) {
        assert!(began.elapsed() < Duration::from_secs(20), "the stand-in never went silent: {:?}", log_lines(&log));
        for s in states.wait(Duration::from_millis(20)).expect("wait") {
            seen.states.push((Instant::now(), s));
        }
        health
            .drain_with(|h: &Health| {
                if h.kind() == Ok(ProcessKind::Mocap) {
                    seen.notes.push((Instant::now(), h.message().to_string()));
                }
            })
            .expect("health");
        if silent_since.is_none() && log_lines(&log).iter().any(|l| l["event"] == "silent") {
            silent_since = Some(Instant::now());
        }
    }
    let silent_at = silent_since.expect("silent");
    let mocap_log = || std::fs::read_to_string(dir.path().join("mocap.log")).unwrap_or_default();

    // Bodies arrive at their positions.
    let first =
        seen.states.iter().position(|(_, s)| s.valid[0] && s.valid[1]).unwrap_or_else(|| {
            panic!("never both tracked; mocap log: {}; notes: {:?}", mocap_log(), seen.notes.last())
        });
    let (_, s) = &seen.states[first];
    assert_eq!(s.n_agents, 2);
    assert!(at(s.position_m[0], [0.5, -1.0, 0.25]), "cf1 at {:?}", s.position_m[0]);
    assert!(at(s.position_m[1], [-0.75, 1.5, 1.0]), "cf2 at {:?}", s.position_m[1]);
    // cf2 untracked at 1 s goes stale; cf1 stays valid in every state to the end.
    let stale = first + seen.states[first..].iter().position(|(_, s)| s.stale[1]).expect("cf2 never went stale");
    assert!(seen.states[first..].iter().all(|(_, s)| s.valid[0] && at(s.position_m[0], [0.5, -1.0, 0.25])));
    assert!(seen.states[stale..].iter().all(|(_, s)| s.stale[1] && !s.valid[1]), "cf2 stays stale");
    // (cf2 is untracked 1 s into the stand-in's stream: however few frames a loaded
    // machine sent by then, more than a handful of states had it tracked)
    assert!(stale - first >= 10, "cf2 was tracked in {} states only", stale - first);
    // Garbage is counted and does not stop the stream.
    let bad = |n: &str| n.rsplit_once(", bad ").and_then(|(_, b)| b.parse::<u64>().ok()).unwrap_or(0);
    let (first_bad, _) = seen.notes.iter().find(|(_, n)| bad(n) > 0).expect("garbage is counted in the mocap health");
    let after_bad = seen.states.iter().filter(|(t, _)| t > first_bad).count();
    assert!(after_bad >= 10, "the stream goes on after garbage: {after_bad} states");
    let last_bad = seen.notes.iter().map(|(_, n)| bad(n)).max().unwrap_or(0);
    assert!(
        seen.notes.iter().any(|(_, n)| n.starts_with("natnet: tracked 1/2, stale 1, outliers 0, bad ")),
        "{:?}",
        seen.notes
    );
    // After the stop, no state arrives any more (the test waited 1.5 s after it; a state
    // in flight is given 1 s, a bound on the wait, not a speed); the mocap process is
    // alive and beating.
    let late: Vec<_> = seen.states.iter().filter(|(t, _)| *t > silent_at + Duration::from_secs(1)).collect();
    assert!(late.is_empty(), "{} states after the stand-in went silent", late.len());
    assert!(seen.notes.iter().any(|(t, _)| *t > silent_at + Duration::from_secs(1)), "beats on");

    assert!(mocap.stop().success());
    assert!(standin.stop().success(), "the stand-in stops on SIGTERM");
    let lines = log_lines(&log);
    let stop = lines.iter().find(|l| l["event"] == "stop").unwrap_or_else(|| panic!("no stop line: {lines:?}"));
    assert_eq!(stop["why"], "signal", "{stop}");
    // Frames by the stand-in's own count: none after it went silent, never more than its
    // rate allows in 2 s (how many a loaded machine let it send is not the mocap's rule);
    // every state's frame is one it sent; every garbage datagram (one per 10 frames) was
    // counted by the mocap, none lost on loopback.
    let frames = stop["frames"].as_u64().expect("frames");
    let silent = lines.iter().find(|l| l["event"] == "silent").expect("silent line");
    assert_eq!(silent["frames"].as_u64(), Some(frames), "no frame after the stop: {silent} {stop}");
    assert!((1..=201).contains(&frames), "at most 2 s at 100 Hz: {stop}");
    assert!(seen.states.iter().all(|(_, s)| s.frame <= frames), "a state of a frame never sent");
    assert_eq!(stop["garbage"].as_u64(), Some(frames / 10), "{stop}");
    assert_eq!(Some(last_bad), stop["garbage"].as_u64(), "the mocap counted every garbage datagram: {stop}");
    assert_eq!(stop["clients"].as_array().map(Vec::len), Some(1), "{stop}");
    let untrack = lines.iter().find(|l| l["event"] == "untrack").expect("untrack line");
    assert_eq!(untrack["body"], "cf2");
    assert!(mocap_log().contains("from brswarm natnet_standin"), "the server's name is logged: {}", mocap_log());
    drop((states, health, bus));
}
