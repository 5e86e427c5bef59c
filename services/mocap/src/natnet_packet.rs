//! Decoding NatNet datagrams: a pure function over bytes ([`decode_packet`]).
//!
//! Layouts follow the NatNet SDK (`NatNetClient.py`, `PacketClient.cpp`) and
//! libmotioncapture's `optitrack.cpp`: a 4-byte header (u16 message id, u16 byte count)
//! and a little-endian payload. Frames (id 7) carry marker sets, legacy markers and
//! rigid bodies (i32 id; f32 x, y, z; f32 qx, qy, qz, qw; f32 mean error; i16 params,
//! bit 0 = tracking valid), then skeletons, assets (4.1), labeled markers, force plates,
//! devices, timestamps, params and a 4-byte end marker (not required here). From 4.1 every section count is followed by an i32 byte size
//! and every model-definition entry has an i32 size after its type. Nothing in a packet
//! is trusted: counts and sizes are checked against the bytes left, and every failure is
//! a [`NatnetError`] naming the field and offset.

use std::fmt;

use crate::NatnetError;
use crate::byte_reader::ByteReader;

/// NatNet message id of NAT_CONNECT (client → server).
pub const NAT_CONNECT: u16 = 0;
/// NatNet message id of NAT_SERVERINFO (server → client, the reply to NAT_CONNECT).
pub const NAT_SERVERINFO: u16 = 1;
/// NatNet message id of NAT_REQUEST_MODELDEF (client → server).
pub const NAT_REQUEST_MODELDEF: u16 = 4;
/// NatNet message id of NAT_MODELDEF (server → client).
pub const NAT_MODELDEF: u16 = 5;
/// NatNet message id of NAT_FRAMEOFDATA (server → client).
pub const NAT_FRAMEOFDATA: u16 = 7;
/// NatNet message id of NAT_KEEPALIVE (client → server, unicast).
pub const NAT_KEEPALIVE: u16 = 10;

/// Bytes of one rigid body in a frame (NatNet ≥ 3.0).
const RIGID_BODY_BYTES: usize = 38;
/// Bytes of one labeled marker in a frame (NatNet ≥ 3.0).
const LABELED_MARKER_BYTES: usize = 26;
/// Width of ServerInfo's application name field.
const APP_NAME_BYTES: usize = 256;

/// A NatNet bitstream version `major.minor` (3.0 to 4.1 are decoded).
///
/// # Example
/// ```
/// use brswarm_mocap::NatnetVersion;
/// let v: NatnetVersion = "4.1".parse().unwrap();
/// assert!(v.has_section_sizes());
/// assert!(!NatnetVersion::new(3, 1).unwrap().has_section_sizes());
/// assert!(NatnetVersion::new(2, 9).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NatnetVersion {
    major: u8,
    minor: u8,
}

impl NatnetVersion {
    /// The version `major.minor`, if we decode it (3.x, 4.0, 4.1).
    pub fn new(major: u8, minor: u8) -> Result<Self, NatnetError> {
        match (major, minor) {
            (3, _) | (4, 0 | 1) => Ok(Self { major, minor }),
            _ => Err(NatnetError::UnsupportedVersion { major, minor }),
        }
    }

    /// Major version.
    pub fn major(&self) -> u8 {
        self.major
    }

    /// Minor version.
    pub fn minor(&self) -> u8 {
        self.minor
    }

    /// Every section count (and model-definition entry) is followed by a byte size (4.1).
    pub fn has_section_sizes(&self) -> bool {
        (self.major, self.minor) >= (4, 1)
    }

    /// Rigid-body definitions list their markers' names (4.0+).
    fn has_marker_names(&self) -> bool {
        self.major >= 4
    }
}

impl fmt::Display for NatnetVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.major, self.minor)
    }
}

impl std::str::FromStr for NatnetVersion {
    type Err = NatnetError;

    /// `"4.1"`, `"3.0"`, ... (a text that is no version gives version 0.0, unsupported).
    fn from_str(s: &str) -> Result<Self, NatnetError> {
        let mut parts = s.trim().split('.');
        let mut next = || parts.next().and_then(|p| p.parse::<u8>().ok()).unwrap_or(0);
        let (major, minor) = (next(), next());
        Self::new(major, minor)
    }
}

/// Where the server streams frames, from ServerInfo (NatNet ≥ 3.0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConnectionInfo {
    /// UDP port of the frame stream.
    pub data_port: u16,
    /// Frames go to `multicast_group`; otherwise unicast.
    pub multicast: bool,
    /// The multicast group.
    pub multicast_group: std::net::Ipv4Addr,
}

/// The server's reply to NAT_CONNECT.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServerInfo {
    /// The server application (e.g. `"Motive"`).
    pub application: String,
    /// The server application's version `[major, minor, build, revision]`.
    pub server_version: [u8; 4],
    /// The bitstream version `[major, minor, build, revision]` frames use.
    pub natnet_version: [u8; 4],
    /// Ticks per second of the frame timestamps' high-resolution clock (0 when absent).
    pub clock_hz: u64,
    /// Data-stream parameters (absent before NatNet 3.0 or in a short reply).
    pub connection: Option<ConnectionInfo>,
}

/// One rigid body of a frame, in Motive's world frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyPose {
    /// The streaming id (see the model definitions for its name).
    pub id: i32,
    /// Position `[x, y, z]`, m.
    pub position_m: [f32; 3],
    /// Orientation quaternion `[qx, qy, qz, qw]`.
    pub orientation: [f32; 4],
    /// Mean marker error, m.
    pub mean_error_m: f32,
    /// Params bit 0: Motive tracked the body in this frame.
    pub tracking_valid: bool,
}

/// The frame's timestamps (high-resolution clock ticks, see [`ServerInfo::clock_hz`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTiming {
    /// Software timestamp, s since Motive started.
    pub timestamp_s: f64,
    /// Mid-exposure of the cameras, ticks.
    pub mid_exposure_ticks: u64,
    /// When the camera data reached Motive, ticks.
    pub data_received_ticks: u64,
    /// When Motive sent the frame, ticks.
    pub transmit_ticks: u64,
}

impl FrameTiming {
    /// Mid-exposure to transmission, s, when plausible (in [0, 1) s with a known clock).
    pub fn latency_s(&self, clock_hz: u64) -> Option<f64> {
        let ticks = self.transmit_ticks.checked_sub(self.mid_exposure_ticks)?;
        let s = ticks as f64 / clock_hz as f64;
        (clock_hz > 0 && s < 1.0).then_some(s)
    }
}

/// One decoded FrameOfData.
#[derive(Debug, Clone, PartialEq)]
pub struct NatnetFrame {
    /// Motive's frame number.
    pub number: i32,
    /// The rigid bodies.
    pub rigid_bodies: Vec<RigidBodyPose>,
    /// The timestamps, or why the rest of the frame after the rigid bodies could not be
    /// read (the rigid bodies are still good: they come first).
    pub timing: Result<FrameTiming, NatnetError>,
}

/// A decoded NatNet datagram.
#[derive(Debug, Clone, PartialEq)]
pub enum Packet {
    /// NAT_SERVERINFO.
    ServerInfo(ServerInfo),
    /// NAT_MODELDEF: the rigid bodies' `(streaming id, name)` in definition order.
    ModelDef(Vec<(i32, String)>),
    /// NAT_FRAMEOFDATA.
    Frame(NatnetFrame),
    /// Any other message (responses, message strings, echo...), by id.
    Other {
        /// The message id.
        message_id: u16,
    },
}

/// Decodes one datagram. Frames and model definitions need the bitstream `version`
/// (from ServerInfo or `mocap.natnet_version`); without it they are
/// [`NatnetError::NoVersion`]. Never panics, whatever the bytes.
///
/// The header's byte count is not trusted (Motive saturates it for large model
/// definitions): the payload is the rest of the datagram.
///
/// # Example
/// ```
/// use brswarm_mocap::{NatnetVersion, Packet, decode_packet};
/// // A NatNet 3.1 frame: number 9, no marker sets, no legacy markers, one rigid body.
/// let mut d = vec![7, 0, 0, 0];
/// d.extend(9i32.to_le_bytes());
/// d.extend(0i32.to_le_bytes());
/// d.extend(0i32.to_le_bytes());
/// d.extend(1i32.to_le_bytes());
/// d.extend(3i32.to_le_bytes());
/// for v in [1.0f32, 2.0, 0.5, 0.0, 0.0, 0.0, 1.0, 0.001] {
///     d.extend(v.to_le_bytes());
/// }
/// d.extend(1u16.to_le_bytes()); // tracking valid
/// let v = NatnetVersion::new(3, 1).unwrap();
/// let Packet::Frame(frame) = decode_packet(&d, Some(v)).unwrap() else { panic!() };
/// assert_eq!((frame.number, frame.rigid_bodies[0].id), (9, 3));
/// assert_eq!(frame.rigid_bodies[0].position_m, [1.0, 2.0, 0.5]);
/// assert!(frame.rigid_bodies[0].tracking_valid);
/// assert!(frame.timing.is_err()); // the sections after the rigid bodies are missing
/// assert!(decode_packet(&d[..30], Some(v)).is_err());
/// ```
pub fn decode_packet(bytes: &[u8], version: Option<NatnetVersion>) -> Result<Packet, NatnetError> {
    let mut r = ByteReader::new(bytes, 0);
    let message_id = r.u16("message id")?;
    let _declared = r.u16("byte count")?;
    let need_version = || version.ok_or(NatnetError::NoVersion { message_id });
    match message_id {
        NAT_SERVERINFO => decode_server_info(&mut r).map(Packet::ServerInfo),
        NAT_MODELDEF => decode_model_def(&mut r, need_version()?).map(Packet::ModelDef),
        NAT_FRAMEOFDATA => decode_frame(&mut r, need_version()?).map(Packet::Frame),
        _ => Ok(Packet::Other { message_id }),
    }
}

/// A client request: header and payload (NAT_CONNECT, NAT_REQUEST_MODELDEF, ...).
pub fn request(message_id: u16, payload: &[u8]) -> Vec<u8> {
    let mut d = Vec::with_capacity(4 + payload.len());
    d.extend(message_id.to_le_bytes());
    d.extend(u16::try_from(payload.len()).unwrap_or(u16::MAX).to_le_bytes());
    d.extend(payload);
    d
}

fn decode_server_info(r: &mut ByteReader<'_>) -> Result<ServerInfo, NatnetError> {
    let application = r.fixed_str(APP_NAME_BYTES, "ServerInfo application name")?;
    let server_version: [u8; 4] = r.take(4, "ServerInfo server version")?.try_into().unwrap_or([0; 4]);
    let natnet_version: [u8; 4] = r.take(4, "ServerInfo NatNet version")?.try_into().unwrap_or([0; 4]);
    // From NatNet 3.0 the connection info follows; an older or short reply has none.
    let mut tail = *r;
    let extra = (|| {
        let clock = tail.u64("ServerInfo clock")?;
        let port = tail.u16("ServerInfo data port")?;
        let multicast = tail.u8("ServerInfo multicast flag")? != 0;
        let g = tail.take(4, "ServerInfo multicast group")?;
        Ok::<_, NatnetError>((
            clock,
            ConnectionInfo {
                data_port: port,
                multicast,
                multicast_group: std::net::Ipv4Addr::new(g[0], g[1], g[2], g[3]),
            },
        ))
    })();
    let (clock_hz, connection) = match extra {
        Ok((clock, c)) if natnet_version[0] >= 3 => (clock, Some(c)),
        _ => (0, None),
    };
    Ok(ServerInfo { application, server_version, natnet_version, clock_hz, connection })
}

fn decode_model_def(r: &mut ByteReader<'_>, v: NatnetVersion) -> Result<Vec<(i32, String)>, NatnetError> {
    let n = r.count("model definition count", if v.has_section_sizes() { 8 } else { 4 })?;
    let mut bodies = Vec::new();
    for _ in 0..n {
        let type_offset = r.pos();
        let type_id = r.i32("data-set type")?;
        if v.has_section_sizes() {
            let (_, size) = r.size("data-set size")?;
            let mut body = r.sub(size, "data-set")?;
            if type_id == 1 {
                let name = body.cstr("rigid-body name")?;
                let id = body.i32("rigid-body id")?;
                bodies.push((id, name));
            }
            continue;
        }
        match type_id {
            0 => skip_marker_set_def(r)?,
            1 => bodies.push(read_rigid_body_def(r, v)?),
            2 => {
                r.cstr("skeleton name")?;
                r.i32("skeleton id")?;
                let n = r.count("skeleton rigid-body count", 25)?;
                for _ in 0..n {
                    read_rigid_body_def(r, v)?;
                }
            }
            3 => skip_force_plate_def(r)?,
            4 => {
                r.i32("device id")?;
                r.cstr("device name")?;
                r.cstr("device serial")?;
                r.skip(8, "device type")?;
                skip_names(r, "device channel count")?;
            }
            5 => {
                r.cstr("camera name")?;
                r.skip(28, "camera pose")?;
            }
            _ => return Err(NatnetError::UnknownDataSet { type_id, offset: type_offset, version: v }),
        }
    }
    Ok(bodies)
}

fn skip_names(r: &mut ByteReader<'_>, field: &'static str) -> Result<(), NatnetError> {
    let n = r.count(field, 1)?;
    for _ in 0..n {
        r.cstr("name")?;
    }
    Ok(())
}

fn skip_marker_set_def(r: &mut ByteReader<'_>) -> Result<(), NatnetError> {
    r.cstr("marker-set name")?;
    skip_names(r, "marker-set marker count")
}

fn read_rigid_body_def(r: &mut ByteReader<'_>, v: NatnetVersion) -> Result<(i32, String), NatnetError> {
    let name = r.cstr("rigid-body name")?;
    let id = r.i32("rigid-body id")?;
    r.skip(16, "rigid-body parent and offset")?;
    let n = r.count("rigid-body marker count", if v.has_marker_names() { 17 } else { 16 })?;
    r.skip(n * 16, "rigid-body markers")?;
    if v.has_marker_names() {
        for _ in 0..n {
            r.cstr("rigid-body marker name")?;
        }
    }
    Ok((id, name))
}

fn skip_force_plate_def(r: &mut ByteReader<'_>) -> Result<(), NatnetError> {
    r.i32("force-plate id")?;
    r.cstr("force-plate serial")?;
    // width, length, origin (5 f32), 12×12 calibration, 4 corners (12 f32), type, channel type
    r.skip(4 * (5 + 144 + 12) + 8, "force-plate geometry")?;
    skip_names(r, "force-plate channel count")
}

/// A section's entry count; from 4.1 with its byte size, checked to hold the entries
/// when they have a fixed size (`entry` bytes) and returned as a sub-reader.
fn section<'a>(
    r: &mut ByteReader<'a>,
    v: NatnetVersion,
    field: &'static str,
    entry: Option<usize>,
) -> Result<(usize, ByteReader<'a>), NatnetError> {
    let min = entry.unwrap_or(4);
    if !v.has_section_sizes() {
        let n = r.count(field, min)?;
        return Ok((n, *r));
    }
    let count_offset = r.pos();
    let raw = r.i32(field)?;
    let (size_offset, size) = r.size("section byte size")?;
    let body = r.sub(size, field)?;
    let n = match usize::try_from(raw) {
        Ok(n) if n.saturating_mul(min) <= size => n,
        _ => return Err(NatnetError::BadCount { field, offset: count_offset, count: i64::from(raw), available: size }),
    };
    if let Some(e) = entry
        && n * e != size
    {
        return Err(NatnetError::SizeMismatch { field, offset: size_offset, declared: size, used: n * e });
    }
    Ok((n, body))
}

/// Skips a section: from 4.1 by its size, before by walking its entries with `walk`.
fn skip_section(
    r: &mut ByteReader<'_>,
    v: NatnetVersion,
    field: &'static str,
    entry: Option<usize>,
    mut walk: impl FnMut(&mut ByteReader<'_>) -> Result<(), NatnetError>,
) -> Result<(), NatnetError> {
    let (n, mut body) = section(r, v, field, entry)?;
    if v.has_section_sizes() {
        return Ok(()); // `section` already moved `r` past the body
    }
    for _ in 0..n {
        walk(&mut body)?;
    }
    *r = body;
    Ok(())
}

fn decode_frame(r: &mut ByteReader<'_>, v: NatnetVersion) -> Result<NatnetFrame, NatnetError> {
    let number = r.i32("frame number")?;
    skip_section(r, v, "marker-set count", None, |b| {
        b.cstr("marker-set name")?;
        let n = b.count("marker-set marker count", 12)?;
        b.skip(n * 12, "marker-set markers")
    })?;
    skip_section(r, v, "legacy marker count", Some(12), |b| b.skip(12, "legacy marker"))?;

    let (n, mut body) = section(r, v, "rigid-body count", Some(RIGID_BODY_BYTES))?;
    let mut rigid_bodies = Vec::with_capacity(n);
    for _ in 0..n {
        let id = body.i32("rigid-body id")?;
        let mut f = [0f32; 8];
        for x in &mut f {
            *x = body.f32("rigid-body pose")?;
        }
        let params = body.u16("rigid-body params")?;
        rigid_bodies.push(RigidBodyPose {
            id,
            position_m: [f[0], f[1], f[2]],
            orientation: [f[3], f[4], f[5], f[6]],
            mean_error_m: f[7],
            tracking_valid: params & 1 != 0,
        });
    }
    if !v.has_section_sizes() {
        *r = body;
    }
    let timing = decode_frame_tail(r, v);
    Ok(NatnetFrame { number, rigid_bodies, timing })
}

/// Skeletons, assets, labeled markers, force plates, devices, then the timestamps.
fn decode_frame_tail(r: &mut ByteReader<'_>, v: NatnetVersion) -> Result<FrameTiming, NatnetError> {
    skip_section(r, v, "skeleton count", None, |b| {
        b.i32("skeleton id")?;
        let n = b.count("skeleton rigid-body count", RIGID_BODY_BYTES)?;
        b.skip(n * RIGID_BODY_BYTES, "skeleton rigid bodies")
    })?;
    if v.has_section_sizes() {
        skip_section(r, v, "asset count", None, |_| Ok(()))?;
    }
    skip_section(r, v, "labeled-marker count", Some(LABELED_MARKER_BYTES), |b| {
        b.skip(LABELED_MARKER_BYTES, "labeled marker")
    })?;
    let channels = |b: &mut ByteReader<'_>| {
        b.i32("device id")?;
        let n = b.count("channel count", 4)?;
        for _ in 0..n {
            let frames = b.count("channel frame count", 4)?;
            b.skip(frames * 4, "channel data")?;
        }
        Ok(())
    };
    skip_section(r, v, "force-plate count", None, channels)?;
    skip_section(r, v, "device count", None, channels)?;
    r.skip(8, "timecode")?;
    let timestamp_s = r.f64("timestamp")?;
    let mid_exposure_ticks = r.u64("mid-exposure timestamp")?;
    let data_received_ticks = r.u64("data-received timestamp")?;
    let transmit_ticks = r.u64("transmit timestamp")?;
    if v.has_section_sizes() {
        r.skip(8, "precision timestamp")?;
    }
    r.u16("frame params")?;
    // Motive ends the frame with a 4-byte zero ("end of data"); not required here.
    Ok(FrameTiming { timestamp_s, mid_exposure_ticks, data_received_ticks, transmit_ticks })
}

#[cfg(test)]
mod tests;
