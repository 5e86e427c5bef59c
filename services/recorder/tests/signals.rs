//! The real binary: SIGTERM finalises the file and exits 0; after SIGKILL every closed chunk
//! is recoverable.

mod common;

use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use brswarm_msgs::{Bus, Health, ProcessKind, Subscriber, topic};
use brswarm_record::{RecordError, Recording, recover};
use brswarm_recorder::READY_MESSAGE;
use common::*;

fn spawn(run: &TestRun, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_brswarm-recorder"))
        .arg("--run-id")
        .arg(&run.id)
        .arg("--config")
        .arg(run.config())
        .arg("--output")
        .arg(run.output())
        .args(extra)
        .stdin(Stdio::null())
        .spawn()
        .expect("the recorder binary starts")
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

fn wait_exit(child: &mut Child) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            return status;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "the recorder did not exit");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn sigterm_finalises_the_file_and_exits_zero() {
    let run = TestRun::new("sigterm");
    let bus = Bus::open(&run.id, "tester").expect("bus");
    let health = bus.subscriber(topic::HEALTH).expect("health");
    let plans = bus.publisher(topic::PLAN).expect("plans");
    let mut child = spawn(&run, &[]);
    wait_beat(&health, "ready", |h| h.message().starts_with(READY_MESSAGE));
    for i in 0..100 {
        plans.publish(&plan(&run.id, i)).expect("publish");
        if i % 20 == 19 {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    wait_beat(&health, "100 written", |h| h.header.cycle >= 100);
    // SAFETY: kill(2) on our own child's pid with a valid signal number.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let status = wait_exit(&mut child);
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
    let mut child = spawn(&run, &["--flush-interval-ms", "100"]);
    wait_beat(&health, "ready", |h| h.message().starts_with(READY_MESSAGE));
    for i in 0..100 {
        rounds.publish(&ibr_round(&run.id, i)).expect("publish"); // ≈ 5 MB: several chunks
        if i % 20 == 19 {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    wait_beat(&health, "100 written", |h| h.header.cycle >= 100);
    std::thread::sleep(Duration::from_millis(500)); // > flush interval + the writer's idle poll
    child.kill().expect("SIGKILL");
    let status = wait_exit(&mut child);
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
