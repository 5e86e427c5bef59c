//! One test suite for every mocap [`Source`].
//!
//! A source's tests implement [`SourceHarness`] (how to move the bodies of its world
//! and let time pass) and call [`run_all`].
//!
//! Who runs it, in `services/mocap/tests/`: the `sim` source through
//! [`SimSourceHarness`] (`conformance.rs`, with and without noise); the `natnet` source
//! against a NatNet server built from the `natnet` crate's encoders over loopback UDP,
//! bitstreams 4.1 and 3.1 (`natnet.rs`); the `poses` source against a `/poses` writer on
//! loopback DDS (`poses.rs`). The `replay` source does not: it plays back what a run
//! recorded, and is tested against recordings.
//!
//! Test code: built with the crate's `conformance` feature only (off by default; the
//! crate's own tests turn it on through a dev-dependency on the crate itself).
//!
//! Every check panics with a message naming what failed (this is test code).
//!
//! # Example
//! ```
//! use brswarm_mocap::conformance::{self, SimSourceHarness};
//! conformance::run_all(|| SimSourceHarness::new(0.001, 0.0, 3));
//! ```

use brswarm_msgs::SimTruth;
use nalgebra::Vector3;

use crate::{Frame, SimSource, SimSourceParams, Source};

/// A source under test and the world it observes.
pub trait SourceHarness {
    /// The source type.
    type Source: Source;

    /// The source.
    fn source(&mut self) -> &mut Self::Source;

    /// Places body `body` at `position_m` (m) from now on (`None`: out of view).
    fn place(&mut self, body: usize, position_m: Option<Vector3<f64>>);

    /// Lets `dt_ns` pass and returns the frames the source delivered meanwhile (polled
    /// as the service would).
    fn advance(&mut self, dt_ns: u64) -> Vec<Frame>;

    /// The source's position noise (standard deviation per axis), m.
    fn noise_m(&self) -> f64;

    /// The source's nominal frame rate, Hz.
    fn rate_hz(&self) -> f64;

    /// Whether [`SourceHarness::advance`] runs on a simulated clock (default: no). Then the
    /// frames of a second are the source's own rate, checked exactly; a real server's
    /// pace on the wall clock is the machine's, and only the order is checked.
    fn simulated_clock(&self) -> bool {
        false
    }
}

/// Runs every check, each on a fresh harness from `make` (at least 2 bodies, no dropouts).
pub fn run_all<H: SourceHarness>(mut make: impl FnMut() -> H) {
    frames_come_at_the_rate_in_order(&mut make());
    tracked_positions_are_true(&mut make());
    hidden_bodies_are_untracked(&mut make());
    names_every_body(&mut make());
}

fn place_all<H: SourceHarness>(h: &mut H, positions: &[Vector3<f64>]) {
    for (b, p) in positions.iter().enumerate() {
        h.place(b, Some(*p));
    }
}

fn grid(n: usize) -> Vec<Vector3<f64>> {
    (0..n).map(|i| Vector3::new(0.5 * i as f64, -0.25 * i as f64, 0.3 + 0.1 * i as f64)).collect()
}

/// Over 1 s: frames with numbers increasing and capture times increasing; on a simulated
/// clock ([`SourceHarness::simulated_clock`]) `rate_hz` of them (±2), spaced one period
/// apart (±10 %); on the wall clock at least a tenth of them (the test waits a second for
/// frames; how many a loaded machine delivers is not the source's rule).
pub fn frames_come_at_the_rate_in_order<H: SourceHarness>(h: &mut H) {
    let n = h.source().body_names().len();
    place_all(h, &grid(n));
    let mut frames = Vec::new();
    for _ in 0..100 {
        frames.extend(h.advance(10_000_000));
    }
    let rate = h.rate_hz();
    let got = frames.len() as f64;
    if !h.simulated_clock() {
        assert!(got >= rate * 0.1, "{got} frames in the 1 s waited for them at {rate} Hz");
    } else {
        assert!((got - rate).abs() <= 2.0, "{got} frames in 1 s at {rate} Hz");
    }
    for pair in frames.windows(2) {
        assert!(
            pair[1].number > pair[0].number,
            "frame numbers not increasing: {} then {}",
            pair[0].number,
            pair[1].number
        );
        assert!(
            pair[1].capture_mono_ns > pair[0].capture_mono_ns,
            "capture times not increasing at frame {}",
            pair[1].number
        );
    }
    let span_s = (frames.last().map_or(0, |f| f.capture_mono_ns) - frames.first().map_or(0, |f| f.capture_mono_ns))
        as f64
        * 1e-9;
    let mean_period = span_s / (got - 1.0).max(1.0);
    if h.simulated_clock() {
        assert!((mean_period * rate - 1.0).abs() < 0.1, "mean frame period {mean_period} s at {rate} Hz");
    }
}

/// Tracked bodies are where they are, within 5 noise standard deviations (+1 mm).
pub fn tracked_positions_are_true<H: SourceHarness>(h: &mut H) {
    let n = h.source().body_names().len();
    assert!(n >= 2, "the suite needs two bodies, got {n}");
    let truth = grid(n);
    place_all(h, &truth);
    h.advance(200_000_000); // settle: latency, first frames
    let tolerance = 5.0 * h.noise_m() + 0.001;
    let frames: Vec<Frame> = (0..20).flat_map(|_| h.advance(10_000_000)).collect();
    assert!(!frames.is_empty(), "no frames in 0.2 s");
    for f in &frames {
        for s in &f.bodies {
            assert!(s.tracked, "body {} untracked in frame {} although in view", s.body, f.number);
            let err = (s.position_m - truth[s.body]).norm();
            assert!(err <= tolerance * 3f64.sqrt(), "body {} is {err} m off in frame {}", s.body, f.number);
        }
    }
}

/// A body out of view is reported untracked (or left out), never as tracked; it is
/// tracked again once back.
pub fn hidden_bodies_are_untracked<H: SourceHarness>(h: &mut H) {
    let n = h.source().body_names().len();
    let truth = grid(n);
    place_all(h, &truth);
    h.advance(200_000_000);
    h.place(1, None);
    h.advance(100_000_000); // latency
    let frames: Vec<Frame> = (0..10).flat_map(|_| h.advance(10_000_000)).collect();
    assert!(!frames.is_empty(), "no frames while a body is hidden");
    for f in &frames {
        let hidden = f.bodies.iter().find(|s| s.body == 1);
        assert!(hidden.is_none_or(|s| !s.tracked), "hidden body 1 reported tracked in frame {}", f.number);
        let other = f.bodies.iter().find(|s| s.body == 0);
        assert!(other.is_some_and(|s| s.tracked), "body 0 lost while body 1 hidden (frame {})", f.number);
    }
    h.place(1, Some(truth[1]));
    h.advance(200_000_000);
    let back: Vec<Frame> = (0..5).flat_map(|_| h.advance(10_000_000)).collect();
    assert!(
        back.iter().all(|f| f.bodies.iter().any(|s| s.body == 1 && s.tracked)),
        "body 1 not tracked again after coming back"
    );
}

/// Every body has a distinct, non-empty name, and frames only use known body indices.
pub fn names_every_body<H: SourceHarness>(h: &mut H) {
    let names = h.source().body_names().to_vec();
    for (i, name) in names.iter().enumerate() {
        assert!(!name.is_empty(), "body {i} has an empty name");
        assert!(!names[..i].contains(name), "body name {name} is used twice");
    }
    place_all(h, &grid(names.len()));
    for f in (0..10).flat_map(|_| h.advance(10_000_000)) {
        for s in &f.bodies {
            assert!(s.body < names.len(), "frame {} names body {} of {}", f.number, s.body, names.len());
        }
    }
}

/// The `sim` source fed by a simulated `sim/truth` stream at 125 Hz, on a simulated clock.
#[derive(Debug)]
pub struct SimSourceHarness {
    /// The source.
    pub source: SimSource,
    /// The clock, ns.
    pub now_ns: u64,
    positions: Vec<Option<Vector3<f64>>>,
    next_truth_ns: u64,
}

/// Period of the harness's `sim/truth`, ns (125 Hz, the bridge's default).
const TRUTH_PERIOD_NS: u64 = 8_000_000;

impl SimSourceHarness {
    /// Three bodies `cf1..cf3`, 100 Hz, latency 5 ms, the given noise (m) and dropout.
    pub fn new(noise_m: f64, dropout: f64, seed: u64) -> Self {
        let params = SimSourceParams { noise_m, latency_ms: 5.0, dropout, rate_hz: 100.0, seed };
        let names = vec!["cf1".to_string(), "cf2".to_string(), "cf3".to_string()];
        let source = SimSource::new(params, names).expect("valid sim source parameters");
        Self { source, now_ns: 1_000_000_000, positions: vec![None; 3], next_truth_ns: 1_000_000_000 }
    }
}

impl SourceHarness for SimSourceHarness {
    type Source = SimSource;

    fn source(&mut self) -> &mut SimSource {
        &mut self.source
    }

    fn place(&mut self, body: usize, position_m: Option<Vector3<f64>>) {
        if let Some(slot) = self.positions.get_mut(body) {
            *slot = position_m;
        }
    }

    fn advance(&mut self, dt_ns: u64) -> Vec<Frame> {
        let end = self.now_ns + dt_ns;
        let mut frames = Vec::new();
        // Step at 1 ms, as a service loop would wake.
        while self.now_ns < end {
            self.now_ns = (self.now_ns + 1_000_000).min(end);
            while self.next_truth_ns <= self.now_ns {
                let mut truth = SimTruth { n_agents: self.positions.len() as u32, ..SimTruth::ZERO };
                truth.header.mono_ns = self.next_truth_ns;
                for (i, p) in self.positions.iter().enumerate() {
                    if let Some(p) = p {
                        truth.position_m[i] = (*p).into();
                        truth.valid[i] = true;
                    }
                }
                self.source.on_sim_truth(&truth);
                self.next_truth_ns += TRUTH_PERIOD_NS;
            }
            let mut frame = Frame::default();
            if self.source.poll_frame(self.now_ns, &mut frame).expect("the sim source does not fail") {
                frames.push(frame);
            }
        }
        frames
    }

    fn noise_m(&self) -> f64 {
        self.source.params().noise_m
    }

    fn rate_hz(&self) -> f64 {
        self.source.params().rate_hz
    }

    fn simulated_clock(&self) -> bool {
        true
    }
}
