//! Against a peer we did not write: PyPI `cyclonedds` playing the Crazyswarm2 server
//! (`tests/peers/crazyswarm2_server.py`) decodes our `FullState` stream and receives our
//! takeoff / notify_setpoints_stop / land / upload / start requests with the right values.
//!
//! Needs the python venv (`BRSWARM_PYTHON`, made by `.ci/run`). Without it a developer's
//! run skips loudly; under CI (`CI` set) or with `BRSWARM_PYTHON` set but unusable the
//! test fails.

use std::time::{Duration, Instant};

use brswarm_ros2::{
    CallPolicy, CallStatus, DdsOptions, EmptyRequest, EmptyResponse, FullState, GoToRequest, Header, LandRequest,
    NotifySetpointsStopRequest, Point, Pose, Quaternion, Ros2Node, StartTrajectoryRequest, TakeoffRequest,
    TrajectoryPolynomialPiece, Twist, UploadTrajectoryRequest, Vector3, qos, type_names,
};
use brswarm_test_kit::{Crazyswarm2Peer, peer_python};

/// A node `/brswarm/<name>` on ROS domain `domain`, loopback only.
fn loopback_node(domain: u16, name: &str) -> Ros2Node {
    let options =
        DdsOptions { domain_id: domain, only_networks: vec!["127.0.0.1".parse().unwrap()], ..DdsOptions::default() };
    Ros2Node::open("/brswarm", name, &options).unwrap()
}

#[test]
fn cyclonedds_server_sees_our_full_state_and_service_calls() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let domain = 100 + (std::process::id() % 60) as u16;
    let mut peer = Crazyswarm2Peer::start(&python, &["cf1"], domain, 60, &[]);

    let mut node = loopback_node(domain, "peer_test");
    let emergency = node.client::<EmptyRequest, EmptyResponse>("/all/emergency", &type_names::empty()).unwrap();
    let takeoff = node.client::<TakeoffRequest, EmptyResponse>("/cf1/takeoff", &type_names::takeoff()).unwrap();
    let land = node.client::<LandRequest, EmptyResponse>("/cf1/land", &type_names::land()).unwrap();
    let notify = node
        .client::<NotifySetpointsStopRequest, EmptyResponse>(
            "/cf1/notify_setpoints_stop",
            &type_names::notify_setpoints_stop(),
        )
        .unwrap();
    let upload = node
        .client::<UploadTrajectoryRequest, EmptyResponse>("/cf1/upload_trajectory", &type_names::upload_trajectory())
        .unwrap();
    let start = node
        .client::<StartTrajectoryRequest, EmptyResponse>("/cf1/start_trajectory", &type_names::start_trajectory())
        .unwrap();
    let publisher =
        node.publisher::<FullState>("/cf1/cmd_full_state", type_names::full_state(), qos::reliable()).unwrap();

    emergency.wait_for_service(&node, Duration::from_secs(30)).expect("the peer's /all/emergency appears");
    for c in [takeoff.name(), land.name()] {
        assert!(c.starts_with("/cf1/"));
    }
    takeoff.wait_for_service(&node, Duration::from_secs(10)).unwrap();
    let policy = CallPolicy { attempts: 10, attempt_timeout: Duration::from_millis(500) };
    takeoff
        .call(
            &TakeoffRequest { group_mask: 0, height: 0.3, duration: brswarm_ros2::Duration::from_secs_f64(2.5) },
            policy,
        )
        .unwrap_or_else(|e| panic!("takeoff: {e}; peer log: {:?}", peer.events()));

    // Stream 60 setpoints at 50 Hz with known values.
    let t = Instant::now();
    while publisher.get_subscription_count(node.node()) == 0 && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
    }
    for k in 0..60 {
        let s = k as f64 * 0.01;
        let msg = FullState {
            header: Header::now("world"),
            pose: Pose { position: Point { x: 1.0 + s, y: -0.5, z: 0.3 }, orientation: Quaternion::from_yaw(0.5) },
            twist: Twist { linear: Vector3 { x: 0.5, y: 0.0, z: -0.25 }, angular: Vector3::default() },
            acc: Vector3 { x: 0.0, y: 1.5, z: 0.0 },
        };
        publisher.publish(msg).expect("publish FullState");
        std::thread::sleep(Duration::from_millis(20));
    }
    notify
        .call(&NotifySetpointsStopRequest { group_mask: 0, remain_valid_millisecs: 100 }, policy)
        .expect("notify answered");
    let piece = TrajectoryPolynomialPiece {
        poly_x: (0..8).map(|k| k as f32 * 0.5).collect(),
        poly_y: vec![0.25; 8],
        poly_z: vec![0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        poly_yaw: vec![0.0; 8],
        duration: brswarm_ros2::Duration::from_secs_f64(1.5),
    };
    upload
        .call(
            &UploadTrajectoryRequest { trajectory_id: 1, piece_offset: 0, pieces: vec![piece.clone(), piece] },
            policy,
        )
        .expect("upload answered");
    start
        .call(
            &StartTrajectoryRequest {
                group_mask: 0,
                trajectory_id: 1,
                timescale: 1.0,
                reversed: false,
                relative: false,
            },
            policy,
        )
        .expect("start answered");
    land.call(
        &LandRequest { group_mask: 0, height: 0.0, duration: brswarm_ros2::Duration::from_secs_f64(3.0) },
        policy,
    )
    .expect("land answered");
    std::thread::sleep(Duration::from_millis(300));
    let ev = peer.stop();
    let services: Vec<&serde_json::Value> = ev.iter().filter(|e| e["kind"] == "service").collect();
    let first = |name: &str| {
        services.iter().find(|e| e["service"] == name).unwrap_or_else(|| panic!("peer never got {name}: {services:?}"))
    };
    let tk = &first("/cf1/takeoff")["request"];
    assert!((tk["height"].as_f64().unwrap() - 0.3).abs() < 1e-6, "{tk}");
    assert_eq!(tk["duration"]["sec"], 2);
    assert_eq!(tk["duration"]["nanosec"], 500_000_000);
    assert_eq!(first("/cf1/notify_setpoints_stop")["request"]["remain_valid_millisecs"], 100);
    let up = &first("/cf1/upload_trajectory")["request"];
    assert_eq!(up["trajectory_id"], 1);
    assert_eq!(up["pieces"].as_array().unwrap().len(), 2);
    assert_eq!(up["pieces"][0]["poly_x"][7].as_f64().unwrap(), 3.5);
    assert_eq!(up["pieces"][1]["duration"]["sec"], 1);
    let st = &first("/cf1/start_trajectory")["request"];
    assert_eq!((st["trajectory_id"].as_u64(), st["timescale"].as_f64()), (Some(1), Some(1.0)));
    assert!((first("/cf1/land")["request"]["duration"]["sec"]).as_i64() == Some(3));
    // Order: takeoff < notify < upload < start < land (first occurrences).
    let at = |name: &str| first(name)["t"].as_f64().unwrap();
    assert!(at("/cf1/takeoff") < at("/cf1/notify_setpoints_stop"));
    assert!(at("/cf1/notify_setpoints_stop") < at("/cf1/upload_trajectory"));
    assert!(at("/cf1/start_trajectory") < at("/cf1/land"));

    let fs: Vec<&serde_json::Value> = ev.iter().filter(|e| e["kind"] == "full_state").collect();
    assert!(fs.len() >= 50, "the peer decoded only {} of 60 FullState samples", fs.len());
    for f in &fs {
        assert_eq!(f["frame_id"], "world");
        let p = f["pos"].as_array().unwrap();
        let x = p[0].as_f64().unwrap();
        let k = ((x - 1.0) / 0.01).round();
        assert!((0.0..60.0).contains(&k) && (x - 1.0 - k * 0.01).abs() < 1e-12, "{f}");
        assert_eq!((p[1].as_f64(), p[2].as_f64()), (Some(-0.5), Some(0.3)));
        assert_eq!(f["vel"], serde_json::json!([0.5, 0.0, -0.25]));
        assert_eq!(f["acc"], serde_json::json!([0.0, 1.5, 0.0]));
        let q = f["quat"].as_array().unwrap();
        assert!((q[2].as_f64().unwrap() - 0.25f64.sin()).abs() < 1e-12 && q[0] == 0.0);
        assert!(f["stamp"].as_f64().unwrap() > 1.6e9, "header stamp is wall-clock time");
    }
}

/// The polled call ([`ServiceCaller::start_call`] / `poll_call`) against the stand-in's
/// fault modes: a late answer to the first attempt counts while later attempts are out;
/// a service that leaves its first 2 requests unanswered is answered on the 3rd; one
/// that never answers fails after exactly `attempts` requests; polling never blocks;
/// `is_service_available` turns false once the server has gone.
#[test]
fn polled_calls_survive_late_and_lost_answers() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let domain = 160 + (std::process::id() % 60) as u16;
    let faults = ["--delay", "takeoff=0.7", "--refuse", "land=2", "--drop", "go_to", "--exit-after", "6"];
    let mut peer = Crazyswarm2Peer::start(&python, &["cf1"], domain, 60, &faults);
    let mut node = loopback_node(domain, "polled_test");
    let emergency = node.client::<EmptyRequest, EmptyResponse>("/all/emergency", &type_names::empty()).unwrap();
    let takeoff = node.client::<TakeoffRequest, EmptyResponse>("/cf1/takeoff", &type_names::takeoff()).unwrap();
    let land = node.client::<LandRequest, EmptyResponse>("/cf1/land", &type_names::land()).unwrap();
    let go_to = node.client::<GoToRequest, EmptyResponse>("/cf1/go_to", &type_names::go_to()).unwrap();
    emergency.wait_for_service(&node, Duration::from_secs(30)).expect("the peer's /all/emergency appears");
    for ok in [
        takeoff.wait_for_service(&node, Duration::from_secs(10)),
        land.wait_for_service(&node, Duration::from_secs(10)),
        go_to.wait_for_service(&node, Duration::from_secs(10)),
    ] {
        ok.unwrap();
    }
    assert!(emergency.is_service_available(&node));
    let policy = CallPolicy { attempts: 4, attempt_timeout: Duration::from_millis(250) };
    // Drives a call to its end; returns (status, attempts, polls).
    fn drive<Req: brswarm_ros2::ros2_client::Message + Clone + 'static>(
        caller: &brswarm_ros2::ServiceCaller<Req, EmptyResponse>,
        mut call: brswarm_ros2::PendingCall<Req>,
    ) -> (CallStatus<EmptyResponse>, u32, u32) {
        let mut polls = 0;
        loop {
            let status = caller.poll_call(&mut call);
            polls += 1;
            if status != CallStatus::Pending {
                return (status, call.attempts_sent(), polls);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    let dur = brswarm_ros2::Duration::from_secs_f64(1.0);
    let (status, attempts, polls) = drive(
        &takeoff,
        takeoff.start_call(TakeoffRequest { group_mask: 0, height: 0.5, duration: dur }, policy).unwrap(),
    );
    assert_eq!(status, CallStatus::Answered(EmptyResponse::default()), "takeoff answered 0.7 s late");
    assert!(attempts >= 3, "the answer to attempt 1 came during attempt {attempts}");
    // polls do not wait for the answer (timing-free: a poll that waited out an attempt
    // would make about one poll per attempt; a free one makes many per attempt)
    assert!(polls > 3 * attempts, "{polls} polls for {attempts} attempts: a poll waited");
    let (status, attempts, _) =
        drive(&land, land.start_call(LandRequest { group_mask: 0, height: 0.04, duration: dur }, policy).unwrap());
    assert_eq!(
        (status, attempts),
        (CallStatus::Answered(EmptyResponse::default()), 3),
        "land answered on its 3rd request"
    );
    let req = GoToRequest { group_mask: 0, relative: false, goal: Point::default(), yaw: 0.0, duration: dur };
    let t = Instant::now();
    let (status, attempts, _) = drive(&go_to, go_to.start_call(req, policy).unwrap());
    assert!(
        matches!(status, CallStatus::Failed(brswarm_ros2::Ros2Error::ServiceTimeout { attempts: 4, .. })),
        "{status:?}"
    );
    assert_eq!(attempts, 4);
    assert!(
        t.elapsed() >= Duration::from_millis(1000) && t.elapsed() < Duration::from_millis(1500),
        "{:?}",
        t.elapsed()
    );

    // The server leaves (--exit-after 6): its services are no longer available.
    let t = Instant::now();
    while emergency.is_service_available(&node) && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!emergency.is_service_available(&node), "/all/emergency still matched after the server left");
    let ev = peer.stop(); // (it has exited by itself, or does in a moment)
    let count = |s: &str| ev.iter().filter(|e| e["kind"] == "service" && e["service"] == s).count();
    assert_eq!(count("/cf1/land"), 3);
    assert_eq!(count("/cf1/go_to"), 4);
    assert!(ev.iter().any(|e| e["kind"] == "exit"), "the peer logged its exit");
}
