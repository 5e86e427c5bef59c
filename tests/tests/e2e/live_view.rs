//! The live Foxglove view end to end, with a client we did not write
//! (`tests/peers/foxglove_client.py`: PyPI `websockets` speaking the Foxglove WebSocket
//! protocol, decoding with the schemas the server advertises):
//!
//! - during a real `brswarm launch` (sim backends, a short swap): a client gets the
//!   advertised channels and decodes `/scene/drones` (one cube per drone), `/tf` (every
//!   drone's frame), `/diagnostics`, `/safety` and the plans, then leaves mid-run; another
//!   joins later and stays to the end; a third subscribes and never reads — the run and the
//!   recording lose nothing, and what the slow one missed is counted in the recorder's stats;
//! - during `brswarm replay` of that run's file: the same channels with the same schemas,
//!   every message of the file with its recorded log time;
//! - a file replay cannot serve is refused, naming the file and what is wrong.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use brswarm_e2e::*;
use brswarm_record::Recording;

/// A TCP port free right now on loopback.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|s| s.local_addr()).expect("a free port").port()
}

fn client(python: &Path, url: &str, args: &[&str]) -> std::process::Child {
    Command::new(python)
        .arg(peer_script("foxglove_client.py"))
        .args(["--url", url])
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the Foxglove client")
}

fn report(out: std::process::Output, what: &str) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{what}: foxglove_client failed: {}\n{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{what}: the client's JSON report: {e}"))
}

const AGENTS: &str = "cf1,cf2,cf3,cf4";
const VIEW: [(&str, &str); 7] = [
    ("/scene/world", "foxglove.SceneUpdate"),
    ("/scene/drones", "foxglove.SceneUpdate"),
    ("/tf", "foxglove.FrameTransforms"),
    ("/scene/plan", "foxglove.SceneUpdate"),
    ("/scene/ibr", "foxglove.SceneUpdate"),
    ("/diagnostics", "brswarm.Diagnostics"),
    ("/safety", "brswarm.Safety"),
];

#[test]
fn a_client_we_did_not_write_watches_a_launch_live_and_its_replay() {
    let Some(python) = peer_python("websockets") else { return };
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-live";
    let url = format!("ws://127.0.0.1:{}", free_port());
    let addr = url.trim_start_matches("ws://").to_string();
    let wait = ["--connect-timeout", "60", "--timeout", "90"];
    // The clients start first and retry until the recorder serves.
    let slow_log = scratch.path("slow.jsonl");
    let slow_log_arg = slow_log.display().to_string();
    let mut slow_args = vec!["--slow", "--log", &slow_log_arg];
    slow_args.extend(wait);
    let _slow = KillOnDrop(client(&python, &url, &slow_args));
    let mut first_args = vec!["--agents", AGENTS];
    for e in
        ["/scene/world=1", "/scene/drones=2", "/tf=20", "/scene/plan=3", "/scene/ibr=3", "/diagnostics=5", "/safety=3"]
    {
        first_args.extend(["--expect", e]);
    }
    first_args.extend(wait);
    let first = client(&python, &url, &first_args);
    let sets = vec![
        scratch.run_dir_set(),
        "scenario.diameter_m=3.0".into(),
        "game.samples=2000".into(),
        "game.steps=50".into(),
    ];
    let launch = spawn_launch("configs/swap4.toml", &sets, &["--live", &addr], run_id);

    // The first client leaves as soon as it has seen every channel decode ...
    let first = report(wait_output(first, Duration::from_secs(120)), "first client (leaves mid-run)");
    assert_eq!(first["subprotocol"], "foxglove.sdk.v1");
    assert_eq!(first["server_name"], "brswarm");
    for (topic, schema) in VIEW {
        assert_eq!(first["channels"][topic]["schema"], schema, "{topic} advertised: {first}");
    }
    assert!(first["channels"].get("ibr/round").is_none(), "raw postcard channels are not served: {first}");
    let drones = first["drone_entities"].as_array().expect("drone updates");
    assert!(drones.len() >= 2 && drones.iter().all(|n| n == 4), "one drone entity per drone: {drones:?}");
    assert_eq!(first["tf_frames"], serde_json::json!(["cf1", "cf2", "cf3", "cf4"]));
    assert!(first["world_entities"].as_u64().unwrap_or(0) > 0 && first["ibr_entities"].as_u64().unwrap_or(0) > 0);
    // ... and a second one joins while the drones fly and stays until the recorder closes.
    let mut late_args = vec!["--agents", AGENTS, "--until-close", "--subprotocol", "foxglove.websocket.v1"];
    late_args.extend(wait);
    let late = client(&python, &url, &late_args);

    let out = wait_output(launch, Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "launch failed: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains(&format!("live view: {url}")), "launch says where to watch: {stdout}");
    let late = report(wait_output(late, Duration::from_secs(60)), "late client (to the end)");
    assert_eq!(late["subprotocol"], "foxglove.websocket.v1");
    assert_eq!(late["closed_by_server"], true, "{late}");
    assert!(late["decoded"]["/tf"].as_u64().unwrap_or(0) > 0, "{late}");
    let states = late["safety_states"].as_object().expect("safety states");
    assert_eq!(states.len(), 4, "{late}");
    assert!(states.values().all(|s| s == "landed"), "the last /safety it got: every drone landed: {states:?}");

    // The recording lost nothing to the live view; the slow client's losses are counted.
    let mcap = scratch.path("runs").join(run_id).join("run.mcap");
    let recording = Recording::open(&mcap).expect("finished recording");
    let stats = recording.recorder_stats().expect("stats").expect("recorder stats");
    let extra = |k: &str| stats.extra.get(k).and_then(|v| v.parse::<u64>().ok()).unwrap_or_else(|| panic!("{k}"));
    // (`sim/truth` is left out of the sequence-gap count: the bridge publishes the truth
    // every few simulation steps, and the recorder counts the steps it skips as gaps.)
    for c in stats.channels.iter().filter(|c| c.topic != "sim/truth") {
        assert_eq!(c.dropped, 0, "{}: nothing recorded was lost: {stats:?}", c.topic);
    }
    for topic in brswarm_msgs::TopicId::ALL {
        assert_eq!(extra(&format!("buffer_full.{}", topic.service_name())), 0, "{stats:?}");
    }
    assert_eq!(extra("writer_backpressure"), 0, "the recording never waited: {stats:?}");
    assert_eq!(stats.extra["live.addr"], url);
    assert_eq!(extra("live.clients"), 3, "{:?}", stats.extra);
    assert!(extra("live.dropped") > 0, "the client that never reads missed messages, counted: {:?}", stats.extra);
    assert!(extra("live.sent") > 0 && extra("live.logged") > 0);
    let slow = log_lines(&slow_log);
    assert!(slow.iter().any(|l| l["event"] == "subscribed"), "the slow client subscribed: {slow:?}");

    // Replay of that file: the same channels and schemas, every message at its log time.
    let replay_url = format!("ws://127.0.0.1:{}", free_port());
    let mut replay_client = vec!["--agents", AGENTS, "--until-close"];
    replay_client.extend(wait);
    let watcher = client(&python, &replay_url, &replay_client);
    let replay = Command::new(brswarm())
        .current_dir(workspace())
        .args(["replay", &mcap.display().to_string(), "--speed", "2", "--addr"])
        .arg(replay_url.trim_start_matches("ws://"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("brswarm replay");
    let replayed = wait_output(replay, Duration::from_secs(90));
    let replay_out = String::from_utf8_lossy(&replayed.stdout);
    assert!(replayed.status.success(), "replay failed: {replay_out}\n{}", String::from_utf8_lossy(&replayed.stderr));
    let watched = report(wait_output(watcher, Duration::from_secs(30)), "replay client");
    assert_eq!(watched["closed_by_server"], true);
    assert_eq!(watched["channels"], first["channels"], "replay serves the channels and schemas the run served");
    for (topic, _) in VIEW {
        let in_file: Vec<u64> = recording
            .messages()
            .map(|m| m.expect("message"))
            .filter(|m| m.channel.topic == topic)
            .map(|m| m.log_time)
            .collect();
        assert!(!in_file.is_empty(), "{topic} recorded");
        assert_eq!(watched["log_times"][topic], serde_json::json!(in_file), "{topic}: every message, its log time");
        assert_eq!(watched["decoded"][topic], in_file.len(), "{topic} decodes");
    }
    assert!(replay_out.contains("0 dropped"), "{replay_out}");
}

#[test]
fn replay_refuses_a_file_it_cannot_serve_naming_it_and_why() {
    let scratch = Scratch::new();
    let run = |file: &Path| {
        let out = Command::new(brswarm())
            .current_dir(workspace())
            .args(["replay", &file.display().to_string(), "--no-wait", "--addr", "127.0.0.1:0"])
            .output()
            .expect("brswarm replay");
        assert!(!out.status.success(), "replay of {} should fail", file.display());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let text = scratch.path("notes.txt");
    std::fs::write(&text, "not a recording\n").expect("write");
    let e = run(&text);
    assert!(e.contains(&text.display().to_string()) && e.contains("is not an MCAP file"), "{e}");
    // a recording cut short (no summary): the error says how to recover it
    let full = scratch.path("sim.mcap");
    brswarm_ok(&["sim", "configs/swap4.toml", "--set", "game.samples=500", "--mcap", &full.display().to_string()]);
    let bytes = std::fs::read(&full).expect("read");
    let cut = scratch.path("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let e = run(&cut);
    assert!(e.contains(&cut.display().to_string()) && e.contains("--recover"), "{e}");
    let missing = scratch.path("missing.mcap");
    let e = run(&missing);
    assert!(e.contains(&missing.display().to_string()), "{e}");
    let e = Command::new(brswarm())
        .current_dir(workspace())
        .args(["replay", &full.display().to_string(), "--speed", "0"])
        .output()
        .expect("brswarm replay");
    assert!(!e.status.success() && String::from_utf8_lossy(&e.stderr).contains("--speed 0"), "{e:?}");
}
