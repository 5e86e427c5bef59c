//! The `natnet` source against a NatNet server built from the `natnet` crate's encoders,
//! over real UDP on loopback: the conformance suite, every bitstream version, multicast
//! and both unicast routes, a lost ServerInfo reply, and garbage on the wire.

use std::net::{Ipv4Addr, UdpSocket};
use std::time::{Duration, Instant};

use crate::support::natnet_peer::{Peer, PeerOptions, PeerRoute};
use brswarm_config::NatnetConnection;
use brswarm_mocap::conformance::{self, SourceHarness};
use brswarm_mocap::{Frame, NatnetParams, NatnetSource, Source};
use brswarm_msgs::monotonic_ns;
use nalgebra::Vector3;
use natnet::Version;

/// A free UDP port on loopback (bound and released).
fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

fn params(peer: &Peer, connection: NatnetConnection, data_port: u16) -> NatnetParams {
    NatnetParams {
        server: peer.addr,
        local: Ipv4Addr::LOCALHOST,
        connection,
        multicast_group: Ipv4Addr::new(239, 255, 42, 99),
        data_port,
        version: None,
        retry_ns: 100_000_000,
    }
}

/// Polls `source` as the service does for `dt`, returning the frames.
fn run_for(source: &mut NatnetSource, dt: Duration) -> Vec<Frame> {
    let end = Instant::now() + dt;
    let mut frames = Vec::new();
    loop {
        let mut f = Frame::default();
        while source.poll_frame(monotonic_ns(), &mut f).expect("natnet never fails after start") {
            frames.push(std::mem::take(&mut f));
        }
        let now = Instant::now();
        if now >= end {
            return frames;
        }
        source.wait((end - now).min(Duration::from_millis(5)));
    }
}

/// Runs until the source knows its bodies and delivers frames (5 s at most).
fn connect(source: &mut NatnetSource) {
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        let frames = run_for(source, Duration::from_millis(50));
        if source.body_names().len() == 3 && !frames.is_empty() {
            return;
        }
    }
    panic!("no connection to the peer: {}", source.health_note());
}

struct NatnetHarness {
    peer: Peer,
    source: NatnetSource,
}

impl NatnetHarness {
    fn new(version: Version) -> Self {
        let port = free_port();
        let peer = Peer::start(PeerOptions::new(version, PeerRoute::UnicastDataPort { port }));
        let mut source = NatnetSource::new(params(&peer, NatnetConnection::Auto, 1511)).expect("source opens");
        connect(&mut source);
        Self { peer, source }
    }
}

impl SourceHarness for NatnetHarness {
    type Source = NatnetSource;

    fn source(&mut self) -> &mut NatnetSource {
        &mut self.source
    }

    fn place(&mut self, body: usize, position_m: Option<Vector3<f64>>) {
        self.peer.place(body, position_m.map(|p| [p.x as f32, p.y as f32, p.z as f32]));
    }

    fn advance(&mut self, dt_ns: u64) -> Vec<Frame> {
        run_for(&mut self.source, Duration::from_nanos(dt_ns))
    }

    fn noise_m(&self) -> f64 {
        0.0
    }

    fn rate_hz(&self) -> f64 {
        100.0
    }
}

#[test]
fn the_natnet_source_conforms_over_udp_with_natnet_4_1() {
    conformance::run_all(|| NatnetHarness::new(Version::V4_1));
}

#[test]
fn the_natnet_source_conforms_over_udp_with_natnet_3_1() {
    conformance::run_all(|| NatnetHarness::new(Version::new(3, 1, 0, 0)));
}

/// Frames of the peer decode with the right names, positions and validity.
fn check_stream(source: &mut NatnetSource, peer: &Peer) {
    peer.place(0, Some([1.5, -0.25, 0.75]));
    peer.place(1, None);
    peer.place(2, Some([-1.0, 2.0, 0.3]));
    connect(source);
    run_for(source, Duration::from_millis(50));
    let frames = run_for(source, Duration::from_millis(200));
    assert!(frames.len() >= 10, "{} frames in 0.2 s at 100 Hz", frames.len());
    assert_eq!(source.body_names(), ["cf1", "cf2", "cf3"]);
    for f in &frames {
        assert_eq!(f.bodies.len(), 3, "frame {}", f.number);
        assert!(f.bodies[0].tracked && !f.bodies[1].tracked && f.bodies[2].tracked);
        assert_eq!(f.bodies[0].position_m, Vector3::new(1.5, -0.25, 0.75));
        assert!((f.bodies[2].position_m - Vector3::new(-1.0, 2.0, 0.3)).norm() < 1e-6);
    }
    assert_eq!(source.stats().bad_packets, 0, "{}", source.health_note());
}

#[test]
fn every_version_over_unicast_to_the_data_port() {
    for version in [Version::new(3, 0, 0, 0), Version::new(3, 1, 0, 0), Version::new(4, 0, 0, 0), Version::V4_1] {
        let port = free_port();
        let peer = Peer::start(PeerOptions::new(version, PeerRoute::UnicastDataPort { port }));
        let mut source = NatnetSource::new(params(&peer, NatnetConnection::Auto, 1511)).expect("opens");
        check_stream(&mut source, &peer);
        assert!(source.health_note().contains(&format!("NatNet {}.{}", version.major, version.minor)));
    }
}

#[test]
fn unicast_frames_back_to_the_command_socket_as_the_sdk_reads_them() {
    let peer = Peer::start(PeerOptions::new(Version::V4_1, PeerRoute::UnicastToSender));
    // A configured unicast data port that gets nothing: frames come on the command socket.
    let mut source = NatnetSource::new(params(&peer, NatnetConnection::Unicast, free_port())).expect("opens");
    check_stream(&mut source, &peer);
}

#[test]
fn multicast_on_loopback() {
    let port = free_port();
    let group = Ipv4Addr::new(239, 255, 42, 117);
    let peer = Peer::start(PeerOptions::new(Version::V4_1, PeerRoute::Multicast { group, port }));
    let mut source = NatnetSource::new(params(&peer, NatnetConnection::Auto, 1511)).expect("opens");
    check_stream(&mut source, &peer);
    assert!(source.health_note().contains(&format!("multicast {group}:{port}")), "{}", source.health_note());
}

#[test]
fn a_lost_server_info_reply_is_retried() {
    let port = free_port();
    let mut options = PeerOptions::new(Version::V4_1, PeerRoute::UnicastDataPort { port });
    options.drop_connects = 2;
    let peer = Peer::start(options);
    let mut source = NatnetSource::new(params(&peer, NatnetConnection::Auto, 1511)).expect("opens");
    assert!(source.health_note().contains("waiting for ServerInfo"));
    check_stream(&mut source, &peer);
    assert!(peer.state.connects.load(std::sync::atomic::Ordering::Relaxed) >= 3);
}

#[test]
fn garbage_on_the_wire_is_counted_and_reported_not_fatal() {
    let port = free_port();
    let mut options = PeerOptions::new(Version::V4_1, PeerRoute::UnicastDataPort { port });
    options.garbage_every = 5;
    let peer = Peer::start(options);
    let mut source = NatnetSource::new(params(&peer, NatnetConnection::Auto, 1511)).expect("opens");
    peer.place(0, Some([0.5, 0.5, 0.5]));
    connect(&mut source);
    let frames = run_for(&mut source, Duration::from_millis(300));
    assert!(frames.len() >= 20, "{} frames", frames.len());
    let bad = source.stats().bad_packets;
    assert!(bad >= 3, "{bad} bad packets counted");
    assert_eq!(source.bad_input_count(), bad);
    let note = source.health_note();
    assert!(note.contains("bad packets") && note.contains("last: NatNet packet"), "{note}");
}
