//! The NatNet protocol state, free of sockets: what the server said (ServerInfo, model
//! definitions) and decoded frames turned into [`Frame`]s of named bodies.

use std::collections::BTreeMap;

use nalgebra::Vector3;

use crate::{BodySample, Frame, NatnetError, NatnetFrame, NatnetVersion, Packet, ServerInfo, decode_packet};

/// A frame number this far below the last one means Motive restarted (its counter
/// starts over); smaller steps back are late or repeated datagrams and are dropped.
pub const NATNET_RESTART_FRAMES: i64 = 1000;

/// Counters of a [`NatnetClient`] (reported in the mocap service's health message).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NatnetStats {
    /// Datagrams received.
    pub packets: u64,
    /// Frames delivered.
    pub frames: u64,
    /// Datagrams that did not decode (malformed, truncated, unsupported).
    pub bad_packets: u64,
    /// Why the last bad datagram did not decode.
    pub last_error: Option<String>,
    /// Frames whose part after the rigid bodies did not decode (rigid bodies kept, no
    /// latency correction).
    pub frames_without_timing: u64,
    /// Frames that came before the bitstream version was known (dropped).
    pub frames_before_version: u64,
    /// Frames older than the last one (late or repeated datagrams, dropped).
    pub frames_out_of_order: u64,
    /// Rigid bodies in frames whose id no model definition named yet (ignored).
    pub unknown_ids: u64,
}

/// What a NatNet server told us and how its frames map to bodies.
///
/// Bodies are the rigid bodies of the model definitions, indexed in definition order
/// (new names are appended, so indices stay stable when Motive's scene changes); their
/// streaming ids come from the same definitions. A frame's rigid body is tracked when
/// its params bit 0 (tracking valid) is set and its position is finite; its capture
/// time is the receive time minus Motive's own mid-exposure-to-transmit latency (from
/// the frame's timestamps, when present and plausible).
///
/// # Example
/// ```
/// use brswarm_mocap::{Frame, NatnetClient, NatnetVersion};
/// let mut client = NatnetClient::new(Some(NatnetVersion::new(3, 1).unwrap()));
/// // MODELDEF (id 5): one rigid body "cf1", id 3, no markers.
/// let mut d = vec![5, 0, 0, 0];
/// d.extend(1i32.to_le_bytes()); // one data set
/// d.extend(1i32.to_le_bytes()); // type: rigid body
/// d.extend(b"cf1\0");
/// for v in [3i32, -1] { d.extend(v.to_le_bytes()); } // id, parent
/// d.extend([0u8; 12]); // offset
/// d.extend(0i32.to_le_bytes()); // markers
/// let mut frame = Frame::default();
/// assert!(!client.ingest(&d, 1_000, &mut frame));
/// assert_eq!(client.body_names(), ["cf1".to_string()]);
/// assert!(client.model_known());
/// assert_eq!(client.stats().bad_packets, 0);
/// assert!(!client.ingest(&[7, 0, 1], 2_000, &mut frame)); // garbage is counted
/// assert_eq!(client.stats().bad_packets, 1);
/// ```
#[derive(Debug, Clone)]
pub struct NatnetClient {
    configured_version: Option<NatnetVersion>,
    server: Option<ServerInfo>,
    names: Vec<String>,
    ids: BTreeMap<i32, usize>,
    model_known: bool,
    wants_model: bool,
    last_number: Option<i32>,
    next_frame: u64,
    stats: NatnetStats,
}

impl NatnetClient {
    /// A client; `version` fixes the bitstream version (`None`: the server's ServerInfo).
    pub fn new(version: Option<NatnetVersion>) -> Self {
        Self {
            configured_version: version,
            server: None,
            names: Vec::new(),
            ids: BTreeMap::new(),
            model_known: false,
            wants_model: true,
            last_number: None,
            next_frame: 0,
            stats: NatnetStats::default(),
        }
    }

    /// The bitstream version frames are decoded with (configured, else the server's).
    pub fn version(&self) -> Option<NatnetVersion> {
        self.configured_version.or_else(|| {
            let v = self.server.as_ref()?.natnet_version;
            NatnetVersion::new(v[0], v[1]).ok()
        })
    }

    /// The server's ServerInfo reply, once it came.
    pub fn server_info(&self) -> Option<&ServerInfo> {
        self.server.as_ref()
    }

    /// The rigid bodies' names, by body index.
    pub fn body_names(&self) -> &[String] {
        &self.names
    }

    /// A model definition arrived.
    pub fn model_known(&self) -> bool {
        self.model_known
    }

    /// The model definitions should be (re)requested: none came yet, or a frame had a
    /// rigid body they do not name.
    pub fn wants_model(&self) -> bool {
        self.wants_model
    }

    /// Counters so far.
    pub fn stats(&self) -> &NatnetStats {
        &self.stats
    }

    /// Handles one datagram received at `recv_ns` (`CLOCK_MONOTONIC` ns); returns true
    /// when it was a frame and `frame` now holds it. Bad datagrams are counted, never
    /// fatal.
    pub fn ingest(&mut self, datagram: &[u8], recv_ns: u64, frame: &mut Frame) -> bool {
        self.stats.packets += 1;
        match decode_packet(datagram, self.version()) {
            Ok(Packet::ServerInfo(info)) => {
                self.server = Some(info);
                false
            }
            Ok(Packet::ModelDef(bodies)) => {
                self.on_model(bodies);
                false
            }
            Ok(Packet::Frame(f)) => self.on_frame(&f, recv_ns, frame),
            Ok(Packet::Other { .. }) => false,
            Err(NatnetError::NoVersion { .. }) => {
                self.stats.frames_before_version += 1;
                false
            }
            Err(e) => {
                self.stats.bad_packets += 1;
                self.stats.last_error = Some(e.to_string());
                false
            }
        }
    }

    fn on_model(&mut self, bodies: Vec<(i32, String)>) {
        self.ids.clear();
        for (id, name) in bodies {
            let index = match self.names.iter().position(|n| *n == name) {
                Some(i) => i,
                None => {
                    self.names.push(name);
                    self.names.len() - 1
                }
            };
            self.ids.entry(id).or_insert(index);
        }
        self.model_known = true;
        self.wants_model = false;
    }

    fn on_frame(&mut self, f: &NatnetFrame, recv_ns: u64, frame: &mut Frame) -> bool {
        if let Some(last) = self.last_number {
            let step = i64::from(f.number) - i64::from(last);
            if step <= 0 && step > -NATNET_RESTART_FRAMES {
                self.stats.frames_out_of_order += 1;
                return false;
            }
        }
        self.last_number = Some(f.number);
        let clock_hz = self.server.as_ref().map_or(0, |s| s.clock_hz);
        let latency_ns = match &f.timing {
            Ok(t) => t.latency_s(clock_hz).map_or(0, |s| (s * 1e9) as u64),
            Err(_) => {
                self.stats.frames_without_timing += 1;
                0
            }
        };
        frame.number = self.next_frame;
        self.next_frame += 1;
        frame.capture_mono_ns = recv_ns.saturating_sub(latency_ns);
        frame.bodies.clear();
        for rb in &f.rigid_bodies {
            let Some(&body) = self.ids.get(&rb.id) else {
                self.stats.unknown_ids += 1;
                self.wants_model = true;
                continue;
            };
            let p = Vector3::new(f64::from(rb.position_m[0]), f64::from(rb.position_m[1]), f64::from(rb.position_m[2]));
            let tracked = rb.tracking_valid && p.iter().all(|x| x.is_finite());
            frame.bodies.push(BodySample { body, position_m: if tracked { p } else { Vector3::zeros() }, tracked });
        }
        self.stats.frames += 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame_31(number: i32, bodies: &[(i32, [f32; 3], bool)]) -> Vec<u8> {
        let mut d = vec![7, 0, 0, 0];
        d.extend(number.to_le_bytes());
        d.extend(0i32.to_le_bytes());
        d.extend(0i32.to_le_bytes());
        d.extend((bodies.len() as i32).to_le_bytes());
        for (id, p, ok) in bodies {
            d.extend(id.to_le_bytes());
            for v in [p[0], p[1], p[2], 0.0, 0.0, 0.0, 1.0, 0.0] {
                d.extend(v.to_le_bytes());
            }
            d.extend(u16::from(*ok).to_le_bytes());
        }
        d
    }

    fn client_with(names: &[(i32, &str)]) -> NatnetClient {
        let mut c = NatnetClient::new(Some(NatnetVersion::new(3, 1).expect("supported")));
        c.on_model(names.iter().map(|(i, n)| (*i, n.to_string())).collect());
        c
    }

    #[test]
    fn frames_map_ids_to_named_bodies_and_honour_the_tracking_flag() {
        let mut c = client_with(&[(3, "cf1"), (9, "cf2")]);
        let mut f = Frame::default();
        let d = frame_31(10, &[(9, [1.0, 2.0, 0.5], true), (3, [0.0; 3], false), (4, [1.0; 3], true)]);
        assert!(c.ingest(&d, 5_000, &mut f));
        assert_eq!(f.bodies.len(), 2);
        assert_eq!((f.bodies[0].body, f.bodies[0].tracked), (1, true));
        assert_eq!(f.bodies[0].position_m, Vector3::new(1.0, 2.0, 0.5));
        assert_eq!((f.bodies[1].body, f.bodies[1].tracked), (0, false));
        assert_eq!(c.stats().unknown_ids, 1);
        assert!(c.wants_model(), "an unknown id asks for the model again");
        assert_eq!(f.capture_mono_ns, 5_000, "no timing: the receive time");
        assert_eq!(c.stats().frames_without_timing, 1);
    }

    #[test]
    fn late_frames_are_dropped_and_a_restarted_counter_is_followed() {
        let mut c = client_with(&[(1, "cf1")]);
        let mut f = Frame::default();
        assert!(c.ingest(&frame_31(5000, &[(1, [0.0; 3], true)]), 1, &mut f));
        assert!(!c.ingest(&frame_31(4999, &[(1, [0.0; 3], true)]), 2, &mut f));
        assert!(!c.ingest(&frame_31(5000, &[(1, [0.0; 3], true)]), 3, &mut f));
        assert_eq!(c.stats().frames_out_of_order, 2);
        assert!(c.ingest(&frame_31(3, &[(1, [0.0; 3], true)]), 4, &mut f), "Motive restarted");
        assert_eq!(f.number, 1, "our frame numbers keep increasing");
    }

    #[test]
    fn nan_positions_are_untracked_and_a_new_model_keeps_body_indices() {
        let mut c = client_with(&[(1, "cf1"), (2, "cf2")]);
        let mut f = Frame::default();
        assert!(c.ingest(&frame_31(1, &[(1, [f32::NAN, 0.0, 0.0], true)]), 1, &mut f));
        assert!(!f.bodies[0].tracked);
        c.on_model(vec![(7, "cf3".into()), (2, "cf2".into())]);
        assert_eq!(c.body_names(), ["cf1", "cf2", "cf3"]);
        assert!(c.ingest(&frame_31(2, &[(7, [1.0; 3], true), (1, [1.0; 3], true)]), 2, &mut f));
        assert_eq!(f.bodies.len(), 1, "id 1 is no longer defined");
        assert_eq!(f.bodies[0].body, 2);
    }

    #[test]
    fn frames_before_the_version_is_known_are_counted_not_bad() {
        let mut c = NatnetClient::new(None);
        let mut f = Frame::default();
        assert!(!c.ingest(&frame_31(1, &[]), 1, &mut f));
        assert_eq!((c.stats().frames_before_version, c.stats().bad_packets), (1, 0));
    }
}
