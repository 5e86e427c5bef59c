//! The `natnet` source: an OptiTrack NatNet client over UDP (multicast or unicast).

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::os::fd::AsRawFd as _;
use std::time::Duration;

use brswarm_config::{MocapConfig, NatnetConnection};
use socket2::{Domain, Protocol, Socket, Type};

use crate::{Frame, NAT_CONNECT, NAT_REQUEST_MODELDEF, NatnetClient, NatnetStats, NatnetVersion, Source, SourceError};

const NAME: &str = "natnet";
/// Largest datagram we read (UDP's limit).
const MAX_DATAGRAM: usize = 65_536;
/// Bytes of the NAT_CONNECT payload the SDK sends (sender name 256, versions 8, flag,
/// requested bitstream 4 = 0.0.0.0 "current", NUL).
const CONNECT_PAYLOAD_BYTES: usize = 270;

/// Where and how to reach the NatNet server (`[mocap]` `natnet_*` keys).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NatnetParams {
    /// The server's command address (`mocap.natnet_server`, default 127.0.0.1:1510).
    pub server: SocketAddrV4,
    /// The local interface (`mocap.natnet_local`, default 0.0.0.0).
    pub local: Ipv4Addr,
    /// Multicast, unicast or as the server says (`mocap.natnet_connection`, default auto).
    pub connection: NatnetConnection,
    /// Multicast group when the server does not say (`mocap.natnet_multicast_group`,
    /// default 239.255.42.99).
    pub multicast_group: Ipv4Addr,
    /// Data port when the server does not say (`mocap.natnet_data_port`, default 1511).
    pub data_port: u16,
    /// Fixed bitstream version (`mocap.natnet_version`; `None` = auto, the default).
    pub version: Option<NatnetVersion>,
    /// Period of NAT_CONNECT / model-definition retries, ns (`mocap.natnet_retry_ms`,
    /// default 1000 ms).
    pub retry_ns: u64,
}

impl NatnetParams {
    /// The parameters of `[mocap]` (validated config: errors name the key anyway).
    pub fn from_config(m: &MocapConfig) -> Result<Self, SourceError> {
        let bad =
            |key, value: &str, why| SourceError::BadParameter { source_name: NAME, key, value: value.to_string(), why };
        let server =
            m.natnet_server.parse().map_err(|_| bad("mocap.natnet_server", &m.natnet_server, "not ip:port"))?;
        let local =
            m.natnet_local.parse().map_err(|_| bad("mocap.natnet_local", &m.natnet_local, "not an IPv4 address"))?;
        let multicast_group = m
            .natnet_multicast_group
            .parse()
            .map_err(|_| bad("mocap.natnet_multicast_group", &m.natnet_multicast_group, "not an IPv4 address"))?;
        let data_port = u16::try_from(m.natnet_data_port)
            .ok()
            .filter(|p| *p != 0)
            .ok_or_else(|| bad("mocap.natnet_data_port", &m.natnet_data_port.to_string(), "not a UDP port"))?;
        let version = match m.natnet_version.as_str() {
            "auto" => None,
            v => Some(v.parse().map_err(|_| bad("mocap.natnet_version", v, "not a supported NatNet version"))?),
        };
        if !(m.natnet_retry_ms.is_finite() && m.natnet_retry_ms > 0.0) {
            return Err(bad("mocap.natnet_retry_ms", &m.natnet_retry_ms.to_string(), "must be finite and > 0"));
        }
        Ok(Self {
            server,
            local,
            connection: m.natnet_connection,
            multicast_group,
            data_port,
            version,
            retry_ns: (m.natnet_retry_ms * 1e6) as u64,
        })
    }
}

/// How the frames come, once known.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Route {
    Multicast { group: Ipv4Addr, port: u16 },
    Unicast { port: u16 },
}

/// OptiTrack Motive over NatNet: `mocap.source = "natnet"`.
///
/// The command socket (bound to `local`, any port) sends NAT_CONNECT every `retry_ns`
/// until the server's ServerInfo answers (libmotioncapture waits forever when that
/// reply is lost; we retry), then NAT_REQUEST_MODELDEF until the model definitions
/// arrive (again whenever a frame has a rigid body they do not name). Frames are read
/// from a data socket: multicast (the group and port of ServerInfo, or of the config)
/// joined on `local`, or unicast on `local:data_port` as libmotioncapture listens — and,
/// for unicast, also from the command socket, where the NatNet SDK sample reads them
/// (Motive answers to the address NAT_CONNECT came from). Every datagram goes through
/// [`NatnetClient`]: rigid bodies are mapped to names by the model definitions,
/// untracked ones reported untracked; malformed datagrams are counted in the health
/// message, never fatal.
///
/// Positions are passed as Motive streams them: set Motive's streaming "Up Axis" to Z
/// (Crazyswarm2's convention) and the rigid bodies' names to the agents' names.
#[derive(Debug)]
pub struct NatnetSource {
    params: NatnetParams,
    client: NatnetClient,
    command: UdpSocket,
    data: Option<(Route, UdpSocket)>,
    data_error: Option<String>,
    last_connect_ns: Option<u64>,
    last_model_ns: Option<u64>,
    buf: Vec<u8>,
}

impl NatnetSource {
    /// Opens the command socket (and, for a configured connection mode, the data socket).
    pub fn new(params: NatnetParams) -> Result<Self, SourceError> {
        let command = UdpSocket::bind(SocketAddrV4::new(params.local, 0))
            .and_then(|s| s.set_nonblocking(true).map(|()| s))
            .map_err(|e| net_error(format!("binding the command socket on {}", params.local), &e))?;
        let mut source = Self {
            params,
            client: NatnetClient::new(params.version),
            command,
            data: None,
            data_error: None,
            last_connect_ns: None,
            last_model_ns: None,
            buf: vec![0; MAX_DATAGRAM],
        };
        match params.connection {
            NatnetConnection::Auto => {}
            NatnetConnection::Multicast => {
                source.open_data(Route::Multicast { group: params.multicast_group, port: params.data_port })?;
            }
            NatnetConnection::Unicast => source.open_data(Route::Unicast { port: params.data_port })?,
        }
        Ok(source)
    }

    /// The source of a run config.
    pub fn from_config(m: &MocapConfig) -> Result<Self, SourceError> {
        Self::new(NatnetParams::from_config(m)?)
    }

    /// The protocol state (server info, names, counters).
    pub fn client(&self) -> &NatnetClient {
        &self.client
    }

    /// Counters so far.
    pub fn stats(&self) -> &NatnetStats {
        self.client.stats()
    }

    /// The command socket's local address (the server answers, and the SDK route streams
    /// unicast frames, to it).
    pub fn command_addr(&self) -> Option<SocketAddr> {
        self.command.local_addr().ok()
    }

    fn open_data(&mut self, route: Route) -> Result<(), SourceError> {
        if self.data.as_ref().is_some_and(|(r, _)| *r == route) {
            return Ok(());
        }
        let local = self.params.local;
        let socket = match route {
            Route::Multicast { group, port } => bind_reusable(Ipv4Addr::UNSPECIFIED, port)
                .and_then(|s| s.join_multicast_v4(&group, &local).map(|()| s))
                .map_err(|e| net_error(format!("joining multicast group {group}:{port} on {local}"), &e))?,
            Route::Unicast { port } => bind_reusable(local, port)
                .map_err(|e| net_error(format!("binding the data port {local}:{port}"), &e))?,
        };
        self.data = Some((route, socket));
        Ok(())
    }

    /// After ServerInfo in `auto` mode: the route it names.
    fn follow_server(&mut self) {
        if self.params.connection != NatnetConnection::Auto {
            return;
        }
        let Some(c) = self.client.server_info().and_then(|s| s.connection) else { return };
        let route = if c.multicast {
            Route::Multicast { group: c.multicast_group, port: c.data_port }
        } else {
            Route::Unicast { port: c.data_port }
        };
        if let Err(e) = self.open_data(route) {
            // Unicast frames still come to the command socket; say why the data port failed.
            self.data_error = Some(e.to_string());
        }
    }

    fn send_requests(&mut self, now_ns: u64) {
        let due = |last: Option<u64>, retry| last.is_none_or(|t| now_ns.saturating_sub(t) >= retry);
        if self.client.server_info().is_none() && due(self.last_connect_ns, self.params.retry_ns) {
            let mut payload = [0u8; CONNECT_PAYLOAD_BYTES];
            payload[..4].copy_from_slice(b"Ping");
            // A send failure (no route yet) is retried like a lost reply.
            let _ = self.command.send_to(&crate::request(NAT_CONNECT, &payload), self.params.server);
            self.last_connect_ns = Some(now_ns);
        }
        if self.client.version().is_some() && self.client.wants_model() && due(self.last_model_ns, self.params.retry_ns)
        {
            let _ = self.command.send_to(&crate::request(NAT_REQUEST_MODELDEF, &[]), self.params.server);
            self.last_model_ns = Some(now_ns);
        }
    }

    /// Reads datagrams from `socket` until one is a frame (true) or none is left.
    fn read(&mut self, which: Which, now_ns: u64, frame: &mut Frame) -> bool {
        loop {
            let socket = match which {
                Which::Command => &self.command,
                Which::Data => match &self.data {
                    Some((_, s)) => s,
                    None => return false,
                },
            };
            let n = match socket.recv_from(&mut self.buf) {
                Ok((n, _)) => n,
                Err(_) => return false, // WouldBlock (nothing left) or a transient error
            };
            let had_server = self.client.server_info().is_some();
            let got = self.client.ingest(&self.buf[..n], now_ns, frame);
            if !had_server && self.client.server_info().is_some() {
                self.follow_server();
            }
            if got {
                return true;
            }
        }
    }
}

#[derive(Clone, Copy)]
enum Which {
    Command,
    Data,
}

fn net_error(what: String, e: &std::io::Error) -> SourceError {
    SourceError::Network { source_name: NAME, what, error: e.to_string() }
}

/// A non-blocking UDP socket on `ip:port` with SO_REUSEADDR (several clients on one
/// machine may listen to the same NatNet stream).
fn bind_reusable(ip: Ipv4Addr, port: u16) -> std::io::Result<UdpSocket> {
    let s = Socket::new(Domain::IPV4, Type::DGRAM, Some(Protocol::UDP))?;
    s.set_reuse_address(true)?;
    s.bind(&SocketAddr::V4(SocketAddrV4::new(ip, port)).into())?;
    s.set_nonblocking(true)?;
    Ok(s.into())
}

impl Source for NatnetSource {
    fn name(&self) -> &'static str {
        NAME
    }

    fn body_names(&self) -> &[String] {
        self.client.body_names()
    }

    fn next_frame_due_ns(&self) -> Option<u64> {
        None
    }

    fn poll_frame(&mut self, now_ns: u64, frame: &mut Frame) -> Result<bool, SourceError> {
        self.send_requests(now_ns);
        // Replies (and SDK-route unicast frames) first, then the data stream.
        if self.read(Which::Command, now_ns, frame) {
            return Ok(true);
        }
        Ok(self.read(Which::Data, now_ns, frame))
    }

    /// Sleeps until a datagram is readable on either socket or `timeout` passes.
    fn wait(&mut self, timeout: Duration) {
        let mut fds = vec![libc::pollfd { fd: self.command.as_raw_fd(), events: libc::POLLIN, revents: 0 }];
        if let Some((_, s)) = &self.data {
            fds.push(libc::pollfd { fd: s.as_raw_fd(), events: libc::POLLIN, revents: 0 });
        }
        let ms = libc::c_int::try_from(timeout.as_millis().max(1)).unwrap_or(libc::c_int::MAX);
        // SAFETY: `fds` is a valid array of `fds.len()` pollfd structs for the whole call,
        // and both descriptors stay open (owned by `self`).
        unsafe { libc::poll(fds.as_mut_ptr(), fds.len() as libc::nfds_t, ms) };
    }

    fn health_note(&self) -> String {
        let s = self.client.stats();
        let link = match (self.client.server_info(), &self.data) {
            (None, _) => format!("waiting for ServerInfo from {}", self.params.server),
            (Some(info), data) => {
                let v = self.client.version().map_or("?".to_string(), |v| v.to_string());
                let route = match data {
                    Some((Route::Multicast { group, port }, _)) => format!("multicast {group}:{port}"),
                    Some((Route::Unicast { port }, _)) => format!("unicast :{port}"),
                    None => "unicast to the command socket".to_string(),
                };
                format!("NatNet {v} from {} ({route})", info.application)
            }
        };
        let mut text = format!(
            "{link}; {} bodies named, {} frames, {} bad packets",
            self.client.body_names().len(),
            s.frames,
            s.bad_packets
        );
        if let Some(e) = &s.last_error {
            text.push_str(&format!(" (last: {e})"));
        }
        if let Some(e) = &self.data_error {
            text.push_str(&format!("; data socket: {e}"));
        }
        text
    }

    fn bad_input_count(&self) -> u64 {
        self.client.stats().bad_packets
    }
}
