//! NatNet decoding throughput: `cargo bench -p brswarm-mocap --bench natnet_decode`.
//!
//! Frames of 16 rigid bodies (the stack's MAX_AGENTS) plus 64 labeled markers, encoded by
//! the `natnet` crate for 3.1 and 4.1; and the whole client step (decode + map to named
//! bodies) for 4.1.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use natnet::frame::LabeledMarker;
use natnet::{PlannedBody, SyntheticServer, Version};

use brswarm_mocap::{Frame, NatnetClient, NatnetVersion, decode_packet};

fn frame(v: Version) -> Vec<u8> {
    let bodies: Vec<PlannedBody> =
        (0..16).map(|i| PlannedBody::tracked(i + 1, [0.1 * i as f32, -0.2, 0.5], [0.0, 0.0, 0.0, 1.0])).collect();
    let mut f = SyntheticServer::new(v, 10_000_000).frame(123_456, 42.0, &bodies);
    f.labeled_markers = (0..64)
        .map(|i| LabeledMarker { id: i, position: [0.0, 0.0, 1.0], size: 0.014, params: 0, residual: 0.0 })
        .collect();
    f.to_datagram(v).expect("encodes")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("natnet");
    for (major, minor) in [(3u8, 1u8), (4, 1)] {
        let wire = frame(Version::new(major, minor, 0, 0));
        let v = NatnetVersion::new(major, minor).expect("supported");
        g.throughput(Throughput::Elements(1));
        g.bench_function(format!("decode_frame_16_bodies_v{major}.{minor}"), |b| {
            b.iter(|| decode_packet(std::hint::black_box(&wire), Some(v)).expect("decodes"))
        });
    }
    let wire = frame(Version::V4_1);
    let mut client = NatnetClient::new(Some(NatnetVersion::new(4, 1).expect("supported")));
    let mut out = Frame::default();
    let mut n = 0i32;
    g.bench_function("client_ingest_16_bodies_v4.1", |b| {
        b.iter(|| {
            // A fresh frame number each time (a repeated one is dropped as late).
            n += 1;
            let mut w = wire.clone();
            w[4..8].copy_from_slice(&n.to_le_bytes());
            client.ingest(&w, 1, &mut out)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
