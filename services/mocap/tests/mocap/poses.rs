//! The `poses` source runs the conformance suite against a `/poses` writer on loopback
//! DDS (RustDDS through `brswarm-ros2`, in this process, with motion_capture_tracking's
//! QoS: best effort, keep last 1, a 10 ms deadline offered). The peer we did not write
//! (PyPI cyclonedds, `tests/peers/poses_publisher.py`) feeds the real mocap process in
//! `process.rs` here and, going silent, in `tests/tests/e2e/poses_publisher.rs`.

use std::sync::atomic::{AtomicU16, Ordering};
use std::time::{Duration, Instant};

use brswarm_mocap::conformance::{self, SourceHarness};
use brswarm_mocap::{Frame, PosesParams, PosesSource, Source};
use brswarm_msgs::monotonic_ns;
use brswarm_ros2::ros2_client::Publisher;
use brswarm_ros2::{DdsOptions, NamedPose, NamedPoseArray, Point, Pose, Quaternion, Ros2Node, qos, type_names};
use nalgebra::Vector3;

/// A domain per harness (and per test process), so that parallel tests do not cross-talk.
fn next_domain() -> u16 {
    static NEXT: AtomicU16 = AtomicU16::new(0);
    150 + ((std::process::id() as u16 % 8) * 8 + NEXT.fetch_add(1, Ordering::Relaxed) % 8)
}

fn loopback(domain_id: u16) -> DdsOptions {
    DdsOptions { domain_id, only_networks: vec!["127.0.0.1".parse().expect("ip")], ..DdsOptions::default() }
}

struct PosesHarness {
    source: PosesSource,
    publisher: Publisher<NamedPoseArray>,
    _node: Ros2Node,
    positions: Vec<Option<Vector3<f64>>>,
    next_publish: Instant,
}

const NAMES: [&str; 3] = ["cf1", "cf2", "cf3"];
const RATE_HZ: f64 = 100.0;

impl PosesHarness {
    fn new() -> Self {
        let domain = next_domain();
        let mut node = Ros2Node::open("/test", "poses_writer", &loopback(domain)).expect("writer node");
        let publisher = node
            .publisher::<NamedPoseArray>("/poses", type_names::named_pose_array(), qos::sensor_writer())
            .expect("writer");
        let params = PosesParams { topic: "/poses".into(), dds: loopback(domain) };
        let source = PosesSource::new(params).expect("source");
        let mut h = Self {
            source,
            publisher,
            _node: node,
            positions: (0..3).map(|i| Some(Vector3::new(i as f64, 0.0, 0.3))).collect(),
            next_publish: Instant::now(),
        };
        // Discovery, then every name seen once.
        let deadline = Instant::now() + Duration::from_secs(20);
        while h.source.body_names().len() < 3 {
            assert!(Instant::now() < deadline, "no /poses through DDS: {}", h.source.health_note());
            h.advance(50_000_000);
        }
        h
    }

    fn publish(&mut self) {
        let nan = Quaternion { x: f64::NAN, y: f64::NAN, z: f64::NAN, w: f64::NAN };
        let poses = NAMES
            .iter()
            .zip(&self.positions)
            .filter_map(|(name, p)| {
                let p = (*p)?; // motion_capture_tracking lists only the tracked bodies
                Some(NamedPose {
                    name: name.to_string(),
                    pose: Pose { position: Point { x: p.x, y: p.y, z: p.z }, orientation: nan },
                })
            })
            .collect();
        let _ = self.publisher.publish(NamedPoseArray { poses, ..NamedPoseArray::default() });
    }
}

impl SourceHarness for PosesHarness {
    type Source = PosesSource;

    fn source(&mut self) -> &mut PosesSource {
        &mut self.source
    }

    fn place(&mut self, body: usize, position_m: Option<Vector3<f64>>) {
        // Bodies are named in order of first appearance: cf1, cf2, cf3.
        let name = self.source.body_names().get(body).cloned().unwrap_or_else(|| NAMES[body].to_string());
        if let Some(i) = NAMES.iter().position(|n| *n == name) {
            self.positions[i] = position_m;
        }
    }

    fn advance(&mut self, dt_ns: u64) -> Vec<Frame> {
        let end = Instant::now() + Duration::from_nanos(dt_ns);
        let period = Duration::from_secs_f64(1.0 / RATE_HZ);
        let mut frames = Vec::new();
        loop {
            let now = Instant::now();
            if now >= self.next_publish {
                self.publish();
                self.next_publish += period;
                if self.next_publish < now {
                    self.next_publish = now + period;
                }
            }
            let mut f = Frame::default();
            if self.source.poll_frame(monotonic_ns(), &mut f).expect("poses never fails") {
                frames.push(f);
            }
            if now >= end {
                return frames;
            }
            self.source.wait((end - now).min(self.next_publish.saturating_duration_since(now)));
        }
    }

    fn noise_m(&self) -> f64 {
        0.0
    }

    fn rate_hz(&self) -> f64 {
        RATE_HZ
    }
}

#[test]
fn the_poses_source_conforms_over_loopback_dds() {
    conformance::run_all(PosesHarness::new);
}
