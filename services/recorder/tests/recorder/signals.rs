//! The real binary: SIGTERM finalises the file and exits 0; after SIGKILL every closed chunk
//! is recoverable.

use std::path::Path;
use std::time::{Duration, Instant};

use crate::common::*;
use brswarm_msgs::{Bus, Health, Payload, ProcessKind, Publisher, Subscriber, topic};
use brswarm_record::{RecordError, Recording, recover};
use brswarm_recorder::READY_MESSAGE;
use brswarm_test_kit::{KillOnDrop, service_command};

/// How long the recorder may take to exit.
const EXIT_WITHIN: Duration = Duration::from_secs(20);

/// The recorder binary of `run` with `extra` arguments, once it said (on `health`) that
/// it is ready.
fn start(run: &TestRun, health: &Subscriber<Health>, extra: &[&str]) -> KillOnDrop {
    let exe = Path::new(env!("CARGO_BIN_EXE_brswarm-recorder"));
    let child = service_command(exe, &run.id, &run.config(), &[])
        .arg("--output")
        .arg(run.output())
        .args(extra)
        .spawn()
        .expect("the recorder binary starts");
    let child = KillOnDrop(child);
    wait_beat(health, "ready", |h| h.message().starts_with(READY_MESSAGE));
    child
}

/// Waits for a recorder heartbeat that satisfies `ok`.
fn wait_beat(health: &Subscriber<Health>, what: &str, ok: impl Fn(&Health) -> bool) {
    let start = Instant::now();
    loop {
        let beats = health.wait(Duration::from_millis(100)).expect("health");
        if beats.iter().any(|h| h.kind() == Ok(ProcessKind::Recorder) && ok(h)) {
            return;
        }
        assert!(start.elapsed() < Duration::from_secs(30), "timed out waiting for the recorder: {what}");
    }
}

/// Publishes `make(0..100)` in bursts of 20 and waits until the recorder says it wrote them.
fn publish_100<T: Payload>(publisher: &Publisher<T>, health: &Subscriber<Health>, make: impl Fn(u64) -> T) {
    for i in 0..100 {
        publisher.publish(&make(i)).expect("publish");
        if i % 20 == 19 {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    wait_beat(health, "100 written", |h| h.header.cycle >= 100);
}

#[test]
fn sigterm_finalises_the_file_and_exits_zero() {
    let run = TestRun::new("sigterm");
    let bus = Bus::open(&run.id, "tester").expect("bus");
    let health = bus.subscriber(topic::HEALTH).expect("health");
    let plans = bus.publisher(topic::PLAN).expect("plans");
    let mut child = start(&run, &health, &[]);
    publish_100(&plans, &health, |i| plan(&run.id, i));
    let status = child.terminate(EXIT_WITHIN).expect("the recorder exits on SIGTERM");
    assert!(status.success(), "exit status {status}");

    let recording = Recording::open(run.output()).expect("finalised");
    assert_eq!(recording.message_count("plan"), 100);
    let stats = recording.recorder_stats().unwrap().expect("stats");
    assert_eq!(stats.extra["stop_reason"], "signal");
    drop((health, plans, bus));
}

#[test]
fn after_sigkill_every_closed_chunk_is_recovered() {
    let run = TestRun::new("sigkill");
    let bus = Bus::open(&run.id, "tester").expect("bus");
    let health = bus.subscriber(topic::HEALTH).expect("health");
    let rounds = bus.publisher(topic::IBR_ROUND).expect("rounds");
    let mut child = start(&run, &health, &["--flush-interval-ms", "100"]);
    publish_100(&rounds, &health, |i| ibr_round(&run.id, i)); // ≈ 5 MB: several chunks
    std::thread::sleep(Duration::from_millis(500)); // > flush interval + the writer's idle poll
    child.0.kill().expect("SIGKILL");
    let status = child.wait_exit(EXIT_WITHIN);
    assert!(!status.success());

    assert!(matches!(Recording::open(run.output()), Err(RecordError::Unfinished { .. })));
    let recovered = run.dir.path().join("recovered.mcap");
    let report = recover(run.output(), &recovered).expect("recovers");
    assert!(report.chunks >= 3, "{report:?}");
    let recording = Recording::open(&recovered).expect("finalised copy");
    assert_eq!(recording.message_count("ibr/round"), 100, "{report:?}");
    assert_eq!(recording.run_metadata().unwrap().expect("metadata survives").run_id, run.id);
    let last =
        recording.decoded_messages().filter_map(Result::ok).filter(|m| m.topic == "ibr/round").last().expect("rounds");
    assert_eq!(last.value, serde_json::to_value(ibr_round(&run.id, 99)).unwrap());
    drop((health, rounds, bus));
}
