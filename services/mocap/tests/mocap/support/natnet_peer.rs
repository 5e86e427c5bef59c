//! A NatNet server on loopback built from the `natnet` crate's encoders (ServerInfo,
//! MODELDEF and its `SyntheticServer` frames): a peer we did not write.

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use natnet::modeldef::{DataSet, ModelDef, RigidBodyDef};
use natnet::{PlannedBody, SyntheticServer, Version};

/// Where the peer streams frames.
#[derive(Debug, Clone, Copy)]
pub enum PeerRoute {
    /// To a multicast group and port, sent from loopback.
    Multicast { group: Ipv4Addr, port: u16 },
    /// Unicast to the client's host at `port` (libmotioncapture listens there).
    UnicastDataPort { port: u16 },
    /// Unicast back to the address NAT_CONNECT came from (the NatNet SDK sample's route).
    UnicastToSender,
}

/// How the peer behaves.
#[derive(Debug, Clone)]
pub struct PeerOptions {
    /// Bitstream version of ServerInfo, MODELDEF and frames.
    pub version: Version,
    /// Frame route.
    pub route: PeerRoute,
    /// NAT_CONNECT requests ignored before the first answer (a lost reply).
    pub drop_connects: usize,
    /// Frames per second.
    pub rate_hz: f64,
    /// Rigid bodies: (name, streaming id).
    pub bodies: Vec<(String, i32)>,
    /// Send a garbage datagram after every `garbage_every` frames (0: never).
    pub garbage_every: u64,
}

impl PeerOptions {
    /// `cf1..cf3` with ids 11, 22, 33 at 100 Hz, answering at once, no garbage.
    pub fn new(version: Version, route: PeerRoute) -> Self {
        Self {
            version,
            route,
            drop_connects: 0,
            rate_hz: 100.0,
            bodies: vec![("cf1".into(), 11), ("cf2".into(), 22), ("cf3".into(), 33)],
            garbage_every: 0,
        }
    }
}

/// Shared state of the running peer.
#[derive(Debug, Default)]
pub struct PeerState {
    /// Body positions by index into the bodies (`None`: not tracked).
    pub positions: Mutex<Vec<Option<[f32; 3]>>>,
    /// NAT_CONNECT requests seen.
    pub connects: AtomicUsize,
    /// Model requests seen.
    pub model_requests: AtomicUsize,
    /// Frames sent.
    pub frames: AtomicUsize,
    stop: AtomicBool,
}

/// The running peer (stopped on drop).
pub struct Peer {
    /// The command address the client must talk to.
    pub addr: SocketAddrV4,
    /// Shared state.
    pub state: Arc<PeerState>,
    handle: Option<JoinHandle<()>>,
}

impl Peer {
    /// Starts the peer on 127.0.0.1 (any port).
    pub fn start(options: PeerOptions) -> Peer {
        let socket = UdpSocket::bind("127.0.0.1:0").expect("peer command socket");
        socket.set_read_timeout(Some(Duration::from_millis(1))).expect("timeout");
        socket2::SockRef::from(&socket).set_multicast_if_v4(&Ipv4Addr::LOCALHOST).expect("multicast interface");
        socket.set_multicast_loop_v4(true).expect("multicast loop");
        let addr = match socket.local_addr().expect("bound") {
            SocketAddr::V4(a) => a,
            SocketAddr::V6(_) => unreachable!("bound to IPv4"),
        };
        let state = Arc::new(PeerState::default());
        *state.positions.lock().expect("lock") = vec![None; options.bodies.len()];
        let s = state.clone();
        let handle = std::thread::spawn(move || serve(&socket, &options, &s));
        Peer { addr, state, handle: Some(handle) }
    }

    /// Places body `i` (`None`: out of view).
    pub fn place(&self, i: usize, p: Option<[f32; 3]>) {
        if let Some(slot) = self.state.positions.lock().expect("lock").get_mut(i) {
            *slot = p;
        }
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        self.state.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn server_info(options: &PeerOptions) -> Vec<u8> {
    let (multicast, group, port) = match options.route {
        PeerRoute::Multicast { group, port } => (true, group.octets(), port),
        PeerRoute::UnicastDataPort { port } => (false, [0; 4], port),
        PeerRoute::UnicastToSender => (false, [0; 4], 1511),
    };
    natnet::ServerInfo {
        application_name: "natnet-crate peer".into(),
        server_version: Version::new(3, 1, 2, 1),
        protocol_version: options.version,
        high_res_clock_frequency: 10_000_000,
        connection: natnet::ConnectionInfo { data_port: port, multicast, multicast_group: group },
    }
    .to_datagram()
    .expect("ServerInfo encodes")
}

fn model_def(options: &PeerOptions) -> Vec<u8> {
    let datasets = options
        .bodies
        .iter()
        .map(|(name, id)| {
            DataSet::RigidBody(RigidBodyDef {
                name: name.clone(),
                id: *id,
                parent_id: -1,
                offset: [0.0; 3],
                tail: 0i32.to_le_bytes().to_vec(),
            })
        })
        .collect();
    ModelDef { datasets }.to_datagram(options.version).expect("MODELDEF encodes")
}

fn serve(socket: &UdpSocket, options: &PeerOptions, state: &PeerState) {
    let server = SyntheticServer::new(options.version, 10_000_000);
    let start = Instant::now();
    let period = Duration::from_secs_f64(1.0 / options.rate_hz);
    let mut next_frame = start;
    let mut client: Option<SocketAddr> = None;
    let mut number = 1000i32;
    let mut buf = [0u8; 2048];
    while !state.stop.load(Ordering::Relaxed) {
        if let Ok((n, from)) = socket.recv_from(&mut buf) {
            match buf.get(..2).map(|b| u16::from_le_bytes([b[0], b[1]])) {
                Some(0) if n >= 4 => {
                    let seen = state.connects.fetch_add(1, Ordering::Relaxed) + 1;
                    if seen > options.drop_connects {
                        let _ = socket.send_to(&server_info(options), from);
                        client = Some(from);
                    }
                }
                Some(4) => {
                    state.model_requests.fetch_add(1, Ordering::Relaxed);
                    let _ = socket.send_to(&model_def(options), from);
                }
                _ => {}
            }
        }
        let now = Instant::now();
        if now < next_frame {
            continue;
        }
        next_frame += period;
        let destination = match (options.route, client) {
            (PeerRoute::Multicast { group, port }, _) => Some(SocketAddr::V4(SocketAddrV4::new(group, port))),
            (PeerRoute::UnicastDataPort { port }, Some(c)) => Some(SocketAddr::new(c.ip(), port)),
            (PeerRoute::UnicastToSender, Some(c)) => Some(c),
            (_, None) => None,
        };
        let Some(to) = destination else { continue };
        let positions = state.positions.lock().expect("lock").clone();
        let bodies: Vec<PlannedBody> = options
            .bodies
            .iter()
            .zip(&positions)
            .map(|((_, id), p)| match p {
                Some(p) => PlannedBody::tracked(*id, *p, [0.0, 0.0, 0.0, 1.0]),
                None => PlannedBody::dropout(*id),
            })
            .collect();
        number += 1;
        let t = (now - start).as_secs_f64();
        let _ = socket.send_to(&server.datagram(number, t, &bodies).expect("frame encodes"), to);
        let sent = state.frames.fetch_add(1, Ordering::Relaxed) as u64 + 1;
        if options.garbage_every > 0 && sent.is_multiple_of(options.garbage_every) {
            let _ = socket.send_to(&[7, 0, 200, 0, 1, 2, 3, 0xff, 0xff, 0xff, 0x7f], to);
        }
    }
}
