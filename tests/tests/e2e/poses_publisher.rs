//! `tests/peers/poses_publisher.py --stop-after` (a PyPI `cyclonedds` publisher of
//! `/poses`, not our code) against the real `brswarm-mocap` process (`mocap.source =
//! "poses"`): poses arrive, then the publisher stops publishing but stays alive, and no
//! `mocap/state` arrives any more while the mocap process keeps beating.
//!
//! Needs `cargo build --workspace --bins` first and the python venv (`BRSWARM_PYTHON`;
//! skipped loudly without it on a developer machine, failed under CI).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use brswarm_e2e::{
    KillOnDrop, TestRun, at, bin_dir, log_lines, peer_python, peer_script, ros_domain, service_command, wait_line,
};
use brswarm_msgs::{Bus, Health, ProcessKind, topic};

#[test]
fn a_poses_publisher_that_stops_publishing_silences_the_mocap_process() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let run = TestRun::new("e2e-poses-stop");
    let dir = &run.dir;
    let domain = ros_domain();
    let bus = Bus::open(&run.id, "test-poses-stop").expect("bus");
    let states = bus.subscriber(topic::MOCAP_STATE).expect("sub");
    let health = bus.subscriber(topic::HEALTH).expect("sub");
    // the publisher sends static poses, bit for bit: a frozen stream to
    // `mocap.frozen_frames`, which this test of a silent source turns off
    let config = run.write_config("[scenario]\nagents = 2\ndiameter_m = 2.0\n[mocap]\nfrozen_frames = 0\n");
    let sets = ["mocap.source=poses".into(), format!("mocap.ros_domain_id={domain}")];
    let mocap = KillOnDrop(
        service_command(&bin_dir().join("brswarm-mocap"), &run.id, &config, &sets)
            .env("ROS_LOCALHOST_ONLY", "1")
            .stderr(std::fs::File::create(dir.path().join("mocap.log")).expect("log"))
            .spawn()
            .expect("start brswarm-mocap"),
    );
    let log = dir.path().join("publisher.jsonl");
    let mut publisher = KillOnDrop(
        Command::new(python)
            .arg(peer_script("poses_publisher.py"))
            .args(["--poses", "cf1=1.25,-0.5,0.75;cf2=-1,2,0.3", "--domain", &domain.to_string()])
            .args(["--rate", "100", "--stop-after", "4", "--timeout", "60", "--log"])
            .arg(&log)
            .stdin(Stdio::null())
            .spawn()
            .expect("start the cyclonedds publisher"),
    );
    let ready = wait_line(&log, "kind", "ready", Duration::from_secs(10));
    assert_eq!(ready["stop_after_s"], 4.0, "{ready}");

    let began = Instant::now();
    let mut arrivals: Vec<(Instant, [bool; 2])> = Vec::new();
    let mut beats: Vec<Instant> = Vec::new();
    let mut first_valid = None;
    let mut silent_since: Option<Instant> = None;
    while silent_since.is_none_or(|t| t.elapsed() < Duration::from_millis(1500)) {
        assert!(began.elapsed() < Duration::from_secs(15), "the publisher never went silent: {:?}", log_lines(&log));
        for s in states.wait(Duration::from_millis(20)).expect("wait") {
            if first_valid.is_none() && s.valid[0] && s.valid[1] {
                first_valid = Some(s);
            }
            arrivals.push((Instant::now(), [s.valid[0], s.valid[1]]));
        }
        health
            .drain_with(|h: &Health| {
                if h.kind() == Ok(ProcessKind::Mocap) {
                    beats.push(Instant::now());
                }
            })
            .expect("health");
        if silent_since.is_none() && log_lines(&log).iter().any(|l| l["kind"] == "silent") {
            silent_since = Some(Instant::now());
        }
    }
    let silent_at = silent_since.expect("silent");
    let mocap_log = std::fs::read_to_string(dir.path().join("mocap.log")).unwrap_or_default();
    let s = first_valid.unwrap_or_else(|| panic!("no pose arrived before the stop; mocap log: {mocap_log}"));
    assert!(at(s.position_m[0], [1.25, -0.5, 0.75]), "cf1 at {:?}", s.position_m[0]);
    assert!(at(s.position_m[1], [-1.0, 2.0, 0.3]), "cf2 at {:?}", s.position_m[1]);
    let before = arrivals.iter().filter(|(t, v)| *t < silent_at && v[0] && v[1]).count();
    assert!(before >= 20, "poses streamed before the stop: {before} states");
    // (a state in flight is given 1 s, a bound on the wait, not a speed: how soon the
    // last one arrives is this machine's)
    let after: Vec<_> = arrivals.iter().filter(|(t, _)| *t > silent_at + Duration::from_secs(1)).collect();
    assert!(after.is_empty(), "{} states after the publisher went silent", after.len());
    assert!(beats.iter().any(|t| *t > silent_at + Duration::from_secs(1)), "mocap beats on");
    assert!(publisher.0.try_wait().expect("try_wait").is_none(), "the silent publisher is still alive");

    assert!(publisher.stop().success(), "the publisher stops on SIGTERM");
    assert!(mocap.stop().success());
    let lines = log_lines(&log);
    let stopped = lines.iter().find(|l| l["kind"] == "stopped").unwrap_or_else(|| panic!("{lines:?}"));
    assert_eq!(stopped["silent"], true, "{stopped}");
    let silent = lines.iter().find(|l| l["kind"] == "silent").expect("silent line");
    assert_eq!(silent["written"], stopped["written"], "nothing written after the stop: {lines:?}");
    assert!(silent["after_s"].as_f64().is_some_and(|s| (4.0..4.5).contains(&s)), "{silent}");
    drop((states, health, bus));
}
