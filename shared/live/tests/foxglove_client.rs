//! The live server against a client we did not write: PyPI `websockets` speaking the Foxglove
//! WebSocket protocol, decoding with the schemas the server advertises
//! (`tests/peers/foxglove_client.py`).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use brswarm_live::{LiveOptions, LiveServer};
use brswarm_record::ChannelSpec;
use brswarm_test_kit::{KillOnDrop, TestRun, peer_python, peer_script, wait_line, wait_output};
use foxglove::Encode;
use foxglove::messages::{
    CubePrimitive, FrameTransform, FrameTransforms, Quaternion, SceneEntity, SceneUpdate, Vector3,
};

fn protobuf_spec<T: Encode>(topic: &str) -> ChannelSpec {
    let s = T::get_schema().expect("a Foxglove type has a schema");
    ChannelSpec::foreign(topic, &s.name, &s.encoding, &s.data, &T::get_message_encoding())
}

fn bytes<T: Encode>(msg: &T) -> Vec<u8> {
    let mut buf = Vec::new();
    msg.encode(&mut buf).expect("a Vec grows");
    buf
}

fn client(python: &Path, url: &str, args: &[&str]) -> Command {
    let mut cmd = Command::new(python);
    cmd.arg(peer_script("foxglove_client.py")).args(["--url", url, "--timeout", "60"]).args(args);
    cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    cmd
}

fn report(out: std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "foxglove_client failed: {}\n{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    serde_json::from_slice(&out.stdout).expect("the client's JSON report")
}

const DIAGNOSTICS_SCHEMA: &str = r#"{"type": "object", "required": ["cycle", "agents"],
  "properties": {"cycle": {"type": "integer"}, "agents": {"type": "array"}}}"#;

#[test]
fn a_client_we_did_not_write_gets_the_advertised_channels_and_decodes_them() {
    let Some(python) = peer_python("websockets") else { return };
    let specs = [
        protobuf_spec::<SceneUpdate>("/scene/drones"),
        protobuf_spec::<FrameTransforms>("/tf"),
        ChannelSpec::foreign(
            "/diagnostics",
            "brswarm.Diagnostics",
            "jsonschema",
            DIAGNOSTICS_SCHEMA.as_bytes(),
            "json",
        ),
    ];
    let live = LiveServer::start("127.0.0.1:0".parse().expect("addr"), &specs, LiveOptions::default()).expect("start");
    let url = live.url();
    let expect =
        ["--agents", "cf1,cf2", "--expect", "/scene/drones=3", "--expect", "/tf=3", "--expect", "/diagnostics=3"];
    // the SDK's name for the protocol, and its first name (which the relay translates)
    let clients: Vec<_> = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
        .iter()
        .map(|p| {
            let mut args = vec!["--subprotocol", p];
            args.extend(expect);
            client(&python, &url, &args).spawn().expect("start the client")
        })
        .collect();
    let names = ["cf1", "cf2"];
    let drones = SceneUpdate {
        deletions: Vec::new(),
        entities: names
            .iter()
            .map(|n| SceneEntity {
                frame_id: (*n).into(),
                id: format!("drone/{n}"),
                frame_locked: true,
                cubes: vec![CubePrimitive::default()],
                ..SceneEntity::default()
            })
            .collect(),
    };
    let waiter = std::thread::spawn(move || {
        clients.into_iter().map(|c| wait_output(c, Duration::from_secs(90))).collect::<Vec<_>>()
    });
    let mut k = 0u64;
    while !waiter.is_finished() {
        let t = 1_700_000_000_000_000_000 + k * 20_000_000;
        live.log(0, t, &bytes(&drones));
        let tf = FrameTransforms {
            transforms: names
                .iter()
                .map(|n| FrameTransform {
                    timestamp: None,
                    parent_frame_id: "world".into(),
                    child_frame_id: (*n).into(),
                    translation: Some(Vector3 { x: k as f64 * 0.01, y: 0.0, z: 0.3 }),
                    rotation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
                })
                .collect(),
        };
        live.log(1, t, &bytes(&tf));
        live.log(2, t, format!(r#"{{"cycle": {k}, "agents": [{{}}, {{}}]}}"#).as_bytes());
        k += 1;
        std::thread::sleep(Duration::from_millis(20));
    }
    let outputs = waiter.join().expect("waiter");
    for (out, protocol) in outputs.into_iter().zip(["foxglove.sdk.v1", "foxglove.websocket.v1"]) {
        let r = report(out);
        assert_eq!(r["subprotocol"], protocol);
        assert_eq!(r["server_name"], "brswarm");
        assert_eq!(r["channels"]["/scene/drones"]["schema"], "foxglove.SceneUpdate");
        assert_eq!(r["channels"]["/scene/drones"]["schema_encoding"], "protobuf");
        assert_eq!(r["channels"]["/tf"]["schema"], "foxglove.FrameTransforms");
        assert_eq!(r["channels"]["/diagnostics"]["schema"], "brswarm.Diagnostics");
        assert_eq!(r["channels"]["/diagnostics"]["encoding"], "json");
        assert!(r["drone_entities"].as_array().expect("list").iter().all(|n| n == 2), "{r}");
        assert_eq!(r["tf_frames"], serde_json::json!(["cf1", "cf2"]));
        // log times pass through unchanged
        let first = r["log_times"]["/tf"][0].as_u64().expect("a log time");
        assert_eq!((first - 1_700_000_000_000_000_000) % 20_000_000, 0, "{first}");
    }
    let stats = live.stop();
    assert_eq!(stats.clients_total, 2);
    assert_eq!(stats.clients_now, 0);
    assert_eq!(stats.dropped, 0, "two clients that keep up lose nothing: {stats:?}");
    assert!(stats.sent >= 18, "{stats:?}");
    assert_eq!(stats.logged, 3 * k);
}

#[test]
fn a_client_that_never_reads_loses_the_oldest_messages_counted_and_slows_nothing() {
    let Some(python) = peer_python("websockets") else { return };
    let run = TestRun::new("live-slow");
    let specs = [ChannelSpec::foreign("/padded", "", "", b"", "json")];
    let options = LiveOptions { backlog: 16, send_buffer_bytes: 4096, ..LiveOptions::default() };
    let live = LiveServer::start("127.0.0.1:0".parse().expect("addr"), &specs, options).expect("start");
    let url = live.url();
    let slow_log = run.path("slow.jsonl");
    let slow_log_arg = slow_log.display().to_string();
    let _slow = KillOnDrop(client(&python, &url, &["--slow", "--log", &slow_log_arg]).spawn().expect("slow client"));
    wait_line(&slow_log, "event", "subscribed", Duration::from_secs(60));
    let fast_log = run.path("fast.jsonl");
    let fast_log_arg = fast_log.display().to_string();
    let fast = client(&python, &url, &["--until-close", "--log", &fast_log_arg]).spawn().expect("fast client");
    wait_line(&fast_log, "event", "subscribed", Duration::from_secs(60));
    while live.subscriptions() < 2 {
        std::thread::sleep(Duration::from_millis(10));
    }
    // 2000 messages of 2 KB, paced at about 1 ms: logging returns whether or not the slow
    // client reads (if it waited, this loop would never end)
    let pad = "x".repeat(2048);
    let n = 2000u64;
    for k in 0..n {
        live.log(0, k, format!(r#"{{"k": {k}, "pad": "{pad}"}}"#).as_bytes());
        if k % 4 == 0 {
            std::thread::sleep(Duration::from_millis(4));
        }
    }
    // the fast client's last messages are never the ones dropped (the oldest go first)
    std::thread::sleep(Duration::from_millis(500));
    let stats = live.stop();
    let r = report(wait_output(fast, Duration::from_secs(30)));
    assert_eq!(r["closed_by_server"], true);
    let times = r["log_times"]["/padded"].as_array().expect("received");
    assert_eq!(times.last().and_then(|t| t.as_u64()), Some(n - 1), "the fast client got the newest message");
    // What the slow client can hold besides its backlog of 16: the 4 KiB kernel buffers on
    // both sides and the python library's read buffer (64 KiB), i.e. well under 100 of
    // these 2 KB messages. Everything else is dropped, and counted.
    let slow_dropped = stats.dropped.saturating_sub(n - times.len() as u64);
    assert!(slow_dropped >= n - 16 - 100, "the slow client lost {slow_dropped} of {n}: {stats:?}");
    assert_eq!(stats.logged, n);
    assert_eq!(stats.clients_total, 2);
}
