//! The real `brswarm-mocap` process fed by peers we did not write: a PyPI `cyclonedds`
//! publisher of `NamedPoseArray` on `rt/poses` (`tests/peers/poses_publisher.py`) and a
//! NatNet server built from the `natnet` crate's encoders. The test reads the process's
//! `mocap/state` on the iceoryx2 bus: names mapped to agents, positions, validity. And a
//! source that cannot start: the process exits with the reason.
//!
//! The cyclonedds test needs the python venv (`BRSWARM_PYTHON`, made by `.ci/run` from
//! `tests/requirements.txt`). Without it a developer's run skips loudly; under CI (`CI`
//! set) or with `BRSWARM_PYTHON` set but unusable the test fails.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::support::natnet_peer::{Peer, PeerOptions, PeerRoute};
use brswarm_msgs::{Bus, Health, MocapState, ProcessKind, topic};
use brswarm_test_kit::{KillOnDrop, TestRun, peer_python, peer_script, service_command};
use natnet::Version;

/// The mocap service of `run` with `sets` on three agents `cf1..cf3`, its log in the
/// run's folder.
fn mocap(run: &TestRun, sets: &[String]) -> KillOnDrop {
    // the peers stream static poses, bit for bit: a frozen stream to `mocap.frozen_frames`,
    // which these tests of the sources turn off
    let config = run.write_config("[scenario]\nagents = 3\ndiameter_m = 2.0\n[mocap]\nfrozen_frames = 0\n");
    let log = std::fs::File::create(run.path("mocap.log")).expect("log");
    let exe = Path::new(env!("CARGO_BIN_EXE_brswarm-mocap"));
    let mut cmd = service_command(exe, &run.id, &config, sets);
    cmd.env("ROS_LOCALHOST_ONLY", "1").stderr(log);
    KillOnDrop(cmd.spawn().expect("start brswarm-mocap"))
}

/// What the service logged (its source's notes).
fn log_of(run: &TestRun) -> String {
    std::fs::read_to_string(run.path("mocap.log")).unwrap_or_default()
}

/// Waits for a `mocap/state` for which `ok` holds and a mocap heartbeat after it; returns
/// both (the heartbeat's message).
fn wait_state(bus: &Bus, timeout: Duration, ok: impl Fn(&MocapState) -> bool) -> (MocapState, String) {
    let states = bus.subscriber(topic::MOCAP_STATE).expect("sub");
    let health = bus.subscriber(topic::HEALTH).expect("sub");
    let start = Instant::now();
    let mut note = String::new();
    let mut found: Option<MocapState> = None;
    while start.elapsed() < timeout {
        for h in health.drain().expect("drain") {
            let h: Health = h;
            if h.kind() == Ok(ProcessKind::Mocap) {
                note = h.message().to_string();
                if let Some(s) = found {
                    return (s, note);
                }
            }
        }
        for s in states.wait(Duration::from_millis(50)).expect("wait") {
            if found.is_none() && ok(&s) {
                found = Some(s);
            }
        }
    }
    panic!("no matching mocap/state in {timeout:?}; last mocap health: {note:?}");
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

#[test]
fn the_mocap_process_publishes_the_poses_of_a_cyclonedds_publisher() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let run = TestRun::new("test-mocap-poses");
    let domain = 110 + std::process::id() % 40;
    let publisher_log = run.path("publisher.jsonl");
    // cf1 and cf3 tracked with NaN orientations (position only), a "wand" no agent has,
    // cf2 not in view.
    let publisher = KillOnDrop(
        Command::new(python)
            .arg(peer_script("poses_publisher.py"))
            .args(["--poses", "cf1=1.25,-0.5,0.75;wand=0,0,1;cf3=-1,2,0.3"])
            .args(["--domain", &domain.to_string(), "--rate", "100", "--timeout", "60"])
            .arg("--log")
            .arg(&publisher_log)
            .stdin(Stdio::null())
            .spawn()
            .expect("start the cyclonedds publisher"),
    );
    let bus = Bus::open(&run.id, "test-poses").expect("bus");
    let service = mocap(&run, &["mocap.source=poses".into(), format!("mocap.ros_domain_id={domain}")]);

    let (state, _) = wait_state(&bus, Duration::from_secs(30), |s| s.valid[0] && s.valid[2]);
    assert_eq!(state.n_agents, 3);
    assert!(close(state.position_m[0], [1.25, -0.5, 0.75]), "cf1 at {:?}", state.position_m[0]);
    assert!(close(state.position_m[2], [-1.0, 2.0, 0.3]), "cf3 at {:?}", state.position_m[2]);
    assert!(!state.valid[1] && state.stale[1], "cf2 is not published");
    // A second later: still tracked, not moving.
    std::thread::sleep(Duration::from_secs(1));
    let (state, note) = wait_state(&bus, Duration::from_secs(5), |s| s.valid[0] && s.valid[2]);
    assert!(state.velocity_m_s[0].iter().all(|v| v.abs() < 1e-6), "{:?}", state.velocity_m_s[0]);
    assert_eq!(note, "poses: tracked 2/3, stale 1, outliers 0");
    assert!(service.stop().success());
    let log = log_of(&run);
    assert!(log.contains(&format!("/poses on ROS 2 domain {domain}")), "{log}");
    assert!(log.contains("3 bodies named"), "cf1, wand, cf3: {log}");
    assert!(publisher.stop().success(), "the publisher stops on SIGTERM");
    let text = std::fs::read_to_string(&publisher_log).expect("publisher log");
    assert!(text.contains("\"nan_orientation\": true"), "it sent NaN orientations: {text}");
}

#[test]
fn the_mocap_process_publishes_the_rigid_bodies_of_a_natnet_server() {
    let run = TestRun::new("test-mocap-natnet");
    let group = std::net::Ipv4Addr::new(239, 255, 42, 201);
    let port = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port();
    let mut options = PeerOptions::new(Version::V4_1, PeerRoute::Multicast { group, port });
    options.garbage_every = 10;
    let peer = Peer::start(options);
    peer.place(0, Some([0.5, -1.0, 0.25]));
    peer.place(2, Some([-0.75, 1.5, 1.0]));
    let bus = Bus::open(&run.id, "test-natnet").expect("bus");
    let service = mocap(
        &run,
        &[
            "mocap.source=natnet".into(),
            format!("mocap.natnet_server={}", peer.addr),
            "mocap.natnet_local=127.0.0.1".into(),
        ],
    );
    let (state, _) = wait_state(&bus, Duration::from_secs(20), |s| s.valid[0] && s.valid[2]);
    assert!(close(state.position_m[0], [0.5, -1.0, 0.25]), "cf1 at {:?}", state.position_m[0]);
    assert!(close(state.position_m[2], [-0.75, 1.5, 1.0]), "cf3 at {:?}", state.position_m[2]);
    assert!(!state.valid[1], "cf2 is a dropout (tracking-valid clear)");
    std::thread::sleep(Duration::from_millis(1500));
    let (_, note) = wait_state(&bus, Duration::from_secs(5), |s| s.valid[0]);
    assert!(note.starts_with("natnet: tracked 2/3, stale 1, outliers 0, bad "), "garbage is counted: {note}");
    assert!(service.stop().success());
    let log = log_of(&run);
    assert!(log.contains(&format!("NatNet 4.1 from natnet-crate peer (multicast {group}:{port})")), "{log}");
    assert!(log.contains("(last: NatNet packet"), "the bad packet's error is logged: {log}");
}

#[test]
fn a_mocap_source_that_cannot_start_exits_with_a_clear_error() {
    let run = TestRun::new("test-mocap-badsource");
    let sets = ["mocap.source=replay".into(), "mocap.replay_file=no/such/run.mcap".into()];
    let mut service = mocap(&run, &sets);
    assert!(!service.wait_exit(Duration::from_secs(10)).success());
    let log = log_of(&run);
    assert!(log.contains("cannot replay no/such/run.mcap"), "{log}");
}
