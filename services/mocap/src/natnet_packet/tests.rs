//! The decoder against the `natnet` crate's encoder (which we did not write) for every
//! bitstream version, and over random, truncated and mutated bytes.

use natnet::frame::{LabeledMarker, MarkerSet, RigidBody, Skeleton};
use natnet::modeldef::{CameraDef, DataSet, MarkerSetDef, ModelDef, RigidBodyDef, SkeletonDef};
use natnet::{PlannedBody, PlannedSections, SyntheticServer, Version};
use proptest::prelude::*;

use super::*;

const VERSIONS: [(u8, u8); 4] = [(3, 0), (3, 1), (4, 0), (4, 1)];

fn ours(major: u8, minor: u8) -> NatnetVersion {
    NatnetVersion::new(major, minor).expect("supported")
}

fn bodies() -> Vec<PlannedBody> {
    vec![
        PlannedBody::tracked(3, [1.25, -0.5, 0.75], [0.0, 0.0, 0.38268343, 0.9238795]),
        PlannedBody::dropout(7),
        PlannedBody { mean_marker_error: 0.0007, ..PlannedBody::tracked(12, [-2.0, 2.5, 0.3], [0.5, 0.5, 0.5, 0.5]) },
    ]
}

/// A frame with every section filled (markers, skeleton, labeled markers) around the
/// rigid bodies, as the `natnet` crate encodes it for `v`.
fn full_frame(v: Version, number: i32) -> Vec<u8> {
    let server = SyntheticServer::new(v, 10_000_000);
    let sections = PlannedSections {
        skeletons: vec![Skeleton {
            id: 1,
            rigid_bodies: vec![RigidBody {
                id: 65537,
                position: [0.1, 0.2, 0.3],
                orientation: [0.0, 0.0, 0.0, 1.0],
                mean_marker_error: 0.0,
                params: 1,
            }],
        }],
        ..PlannedSections::default()
    };
    let mut frame = server.frame_with_sections(number, 12.5, &bodies(), &sections).expect("frame");
    frame.marker_sets = vec![MarkerSet { name: "cf1".into(), markers: vec![[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]] }];
    frame.other_markers = vec![[9.0, 8.0, 7.0]];
    frame.labeled_markers =
        vec![LabeledMarker { id: 5, position: [1.0, 1.0, 1.0], size: 0.014, params: 0, residual: 0.0001 }];
    frame.timing.transmit = frame.timing.camera_mid_exposure + 42_000; // 4.2 ms at 10 MHz
    frame.to_datagram(v).expect("the natnet crate encodes it")
}

fn model_def(v: Version) -> Vec<u8> {
    // An empty marker description: no markers (4.0+ has no names either).
    let tail = 0i32.to_le_bytes().to_vec();
    let rb =
        |name: &str, id| RigidBodyDef { name: name.into(), id, parent_id: -1, offset: [0.0; 3], tail: tail.clone() };
    let model = ModelDef {
        datasets: vec![
            DataSet::MarkerSet(MarkerSetDef { name: "cf1".into(), marker_names: vec!["m1".into(), "m2".into()] }),
            DataSet::RigidBody(rb("cf1", 3)),
            DataSet::Skeleton(SkeletonDef { name: "walker".into(), id: 1, rigid_bodies: vec![rb("hip", 1)] }),
            DataSet::RigidBody(rb("cf2", 7)),
            DataSet::Camera(CameraDef { name: "cam0".into(), position: [1.0; 3], orientation: [0.0, 0.0, 0.0, 1.0] }),
            DataSet::RigidBody(rb("wand", 12)),
        ],
    };
    SyntheticServer::new(v, 10_000_000).model_def_datagram(&model).expect("model def encodes")
}

#[test]
fn frames_from_the_natnet_crate_decode_with_ids_positions_quaternions_and_validity() {
    for (major, minor) in VERSIONS {
        let wire = full_frame(Version::new(major, minor, 0, 0), 4242);
        let Packet::Frame(f) = decode_packet(&wire, Some(ours(major, minor))).expect("decodes") else {
            panic!("not a frame")
        };
        assert_eq!(f.number, 4242, "{major}.{minor}");
        assert_eq!(f.rigid_bodies.len(), 3);
        for (got, want) in f.rigid_bodies.iter().zip(bodies()) {
            assert_eq!(got.id, want.id);
            assert_eq!(got.tracking_valid, want.tracking_valid, "{major}.{minor} body {}", want.id);
            if want.tracking_valid {
                assert_eq!(got.position_m, want.position);
                assert_eq!(got.orientation, want.orientation);
                assert_eq!(got.mean_error_m, want.mean_marker_error);
            }
        }
        let timing = f.timing.unwrap_or_else(|e| panic!("{major}.{minor}: timing: {e}"));
        assert_eq!(timing.timestamp_s, 12.5);
        assert_eq!(timing.mid_exposure_ticks, 125_000_000);
        let latency = timing.latency_s(10_000_000).expect("plausible");
        assert!((latency - 0.0042).abs() < 1e-9, "{latency}");
    }
}

#[test]
fn model_definitions_from_the_natnet_crate_give_the_rigid_body_names() {
    for (major, minor) in VERSIONS {
        let wire = model_def(Version::new(major, minor, 0, 0));
        let got = decode_packet(&wire, Some(ours(major, minor))).expect("decodes");
        let want = vec![(3, "cf1".to_string()), (7, "cf2".to_string()), (12, "wand".to_string())];
        assert_eq!(got, Packet::ModelDef(want), "{major}.{minor}");
    }
}

#[test]
fn server_info_from_the_natnet_crate_gives_version_and_connection() {
    let info = natnet::ServerInfo {
        application_name: "Motive".into(),
        server_version: Version::new(3, 1, 2, 1),
        protocol_version: Version::new(4, 1, 0, 0),
        high_res_clock_frequency: 10_000_000,
        connection: natnet::ConnectionInfo { data_port: 1511, multicast: true, multicast_group: [239, 255, 42, 99] },
    };
    let Packet::ServerInfo(got) = decode_packet(&info.to_datagram().expect("encodes"), None).expect("decodes") else {
        panic!("not a ServerInfo")
    };
    assert_eq!(got.application, "Motive");
    assert_eq!(got.server_version, [3, 1, 2, 1]);
    assert_eq!(got.natnet_version, [4, 1, 0, 0]);
    assert_eq!(got.clock_hz, 10_000_000);
    let c = got.connection.expect("3.0+ carries the connection");
    assert_eq!((c.data_port, c.multicast, c.multicast_group), (1511, true, std::net::Ipv4Addr::new(239, 255, 42, 99)));
}

#[test]
fn a_frame_decoded_with_the_wrong_layout_is_an_error_or_garbage_never_a_panic() {
    let wire = full_frame(Version::V4_1, 1);
    for (major, minor) in VERSIONS {
        let _ = decode_packet(&wire, Some(ours(major, minor)));
    }
    assert_eq!(decode_packet(&wire, None), Err(NatnetError::NoVersion { message_id: NAT_FRAMEOFDATA }));
}

#[test]
fn a_4_1_rigid_body_section_whose_size_disagrees_is_refused() {
    let mut wire = full_frame(Version::V4_1, 1);
    // header 4, frame 4, marker sets: count 4 + size 4 + body
    let ms_size = i32::from_le_bytes(wire[12..16].try_into().expect("4 bytes")) as usize;
    let lm = 16 + ms_size; // legacy markers: count, size, 12 bytes
    let rb = lm + 8 + 12;
    wire[rb + 4..rb + 8].copy_from_slice(&(3 * 38 + 2i32).to_le_bytes());
    let err = decode_packet(&wire, Some(ours(4, 1))).expect_err("size mismatch");
    assert!(matches!(err, NatnetError::SizeMismatch { .. } | NatnetError::BadCount { .. }), "{err}");
}

#[test]
fn every_truncation_of_valid_packets_is_an_error_and_names_its_offset() {
    for (major, minor) in VERSIONS {
        let v = Version::new(major, minor, 0, 0);
        for wire in [model_def(v), full_frame(v, 9)] {
            for len in 0..wire.len() {
                match decode_packet(&wire[..len], Some(ours(major, minor))) {
                    Err(e) => assert!(!e.to_string().is_empty()),
                    // A frame cut after its rigid bodies keeps them, without timing.
                    // A frame cut after its rigid bodies keeps them, without timing; only
                    // the optional 4-byte end marker may be missing from a complete one.
                    Ok(Packet::Frame(f)) => {
                        assert!(f.timing.is_err() || len >= wire.len() - 4, "{major}.{minor} cut at {len}")
                    }
                    Ok(other) => panic!("{major}.{minor} cut at {len} of {}: decoded {other:?}", wire.len()),
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600), v in 0usize..4) {
        let (major, minor) = VERSIONS[v];
        let _ = decode_packet(&bytes, Some(ours(major, minor)));
        let _ = decode_packet(&bytes, None);
    }

    #[test]
    fn random_payloads_behind_real_headers_never_panic(
        id in prop_oneof![Just(1u16), Just(5u16), Just(7u16)],
        payload in proptest::collection::vec(any::<u8>(), 0..600),
        v in 0usize..4,
    ) {
        let (major, minor) = VERSIONS[v];
        let _ = decode_packet(&request(id, &payload), Some(ours(major, minor)));
    }

    #[test]
    fn mutated_valid_packets_never_panic(
        which in 0usize..2,
        v in 0usize..4,
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
    ) {
        let (major, minor) = VERSIONS[v];
        let version = Version::new(major, minor, 0, 0);
        let mut wire = if which == 0 { full_frame(version, 3) } else { model_def(version) };
        for (at, byte) in flips {
            let i = at.index(wire.len());
            wire[i] = byte;
        }
        if let Ok(Packet::Frame(f)) = decode_packet(&wire, Some(ours(major, minor))) {
            prop_assert!(f.rigid_bodies.len() * 38 <= wire.len());
        }
    }
}
