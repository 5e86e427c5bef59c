//! The tracker: names to agents, dropouts and staleness per agent, counters.

use super::*;
use nalgebra::Vector3;

const FRAME_NS: u64 = 10_000_000;

fn sample(body: usize, x: f64, tracked: bool) -> crate::BodySample {
    crate::BodySample { body, position_m: Vector3::new(x, 0.0, 0.3), tracked }
}

#[test]
fn bodies_map_to_agents_by_name_whatever_their_order() {
    let mut t = Tracker::new(vec!["cf1".into(), "cf2".into(), "cf3".into()], FilterParams::new(100.0));
    t.set_body_names(&["cf3".into(), "cf1".into(), "wand".into()]);
    let frame = Frame {
        number: 1,
        capture_mono_ns: FRAME_NS,
        bodies: vec![sample(0, 3.0, true), sample(1, 1.0, true), sample(2, 9.0, true)],
    };
    let mut s = MocapState::ZERO;
    t.process(&frame, &mut s);
    assert_eq!(s.position_m[0][0], 1.0);
    assert_eq!(s.position_m[2][0], 3.0);
    assert!(s.valid[0] && s.valid[2]);
    assert!(!s.valid[1] && s.stale[1], "cf2 has no body");
    assert_eq!(t.stats().unknown_bodies, 1);
    assert_eq!(s.stamp_mono_ns[0], FRAME_NS);
    assert_eq!(t.map().agents_without_body().collect::<Vec<_>>(), vec![1]);
}

#[test]
fn dropouts_are_flagged_per_agent_and_become_stale_after_the_timeout() {
    let mut t = Tracker::new(vec!["cf1".into(), "cf2".into()], FilterParams::new(100.0));
    t.set_body_names(&["cf1".into(), "cf2".into()]);
    let mut s = MocapState::ZERO;
    for k in 0..30u64 {
        let cf2_seen = k < 10;
        let frame = Frame {
            number: k,
            capture_mono_ns: k * FRAME_NS,
            bodies: vec![sample(0, 0.01 * k as f64, true), sample(1, 1.0, cf2_seen)],
        };
        t.process(&frame, &mut s);
        assert!(s.valid[0] && !s.stale[0], "frame {k}");
        assert_eq!(s.valid[1], cf2_seen, "frame {k}");
        let silent_ns = (k * FRAME_NS).saturating_sub(9 * FRAME_NS);
        assert_eq!(s.stale[1], silent_ns > 100_000_000, "frame {k}");
        assert_eq!(s.frame, k);
    }
    assert_eq!(t.stats().untracked, 20);
    assert_eq!(t.stats().frames, 30);
    assert_eq!(t.tracked_count(29 * FRAME_NS), 1);
    assert_eq!(t.stale_count(29 * FRAME_NS), 1);
    // a stalled source: refreshing marks everything invalid and, in time, stale
    t.refresh(30, 40 * FRAME_NS, &mut s);
    assert!(!s.valid[0] && s.stale[0] && s.stale[1]);
}

#[test]
fn outliers_are_counted_and_not_published() {
    let mut t = Tracker::new(vec!["cf1".into()], FilterParams::new(100.0));
    t.set_body_names(&["cf1".into()]);
    let mut s = MocapState::ZERO;
    for k in 0..10u64 {
        let x = if k == 6 { 3.0 } else { 0.01 * k as f64 };
        t.process(&Frame { number: k, capture_mono_ns: k * FRAME_NS, bodies: vec![sample(0, x, true)] }, &mut s);
        assert_eq!(s.valid[0], k != 6, "frame {k}");
        assert!(s.position_m[0][0] < 0.1, "frame {k}: the outlier leaked out");
    }
    assert_eq!(t.stats().outliers, 1);
}

#[test]
fn odd_frames_do_not_panic() {
    let mut t = Tracker::new((0..40).map(|i| format!("cf{i}")).collect(), FilterParams::new(100.0));
    assert_eq!(t.agent_count(), brswarm_msgs::MAX_AGENTS);
    t.set_body_names(&["cf1".into(), "cf1".into()]);
    let frame = Frame {
        number: 0,
        capture_mono_ns: 5,
        bodies: vec![sample(0, 1.0, true), sample(1, 2.0, true), sample(0, 3.0, true), sample(999, 0.0, true)],
    };
    let mut s = MocapState::ZERO;
    t.process(&frame, &mut s);
    assert_eq!(s.position_m[1][0], 1.0, "the first body named cf1 counts");
    assert_eq!(s.n_agents, 16);
}

#[test]
fn the_integrity_bits_say_why_a_track_is_not_fresh() {
    let mut c = brswarm_config::RunConfig::default();
    c.mocap.source = brswarm_config::MocapSource::Natnet;
    let mut t = Tracker::new(vec!["cf1".into(), "cf2".into()], FilterParams::for_agents(&c));
    t.set_body_names(&["cf1".into(), "cf2".into()]);
    let mut s = MocapState::ZERO;
    for k in 0..60u64 {
        // cf1 frozen from frame 0 (a stalled stream); cf2 moves, lost from frame 30, back
        // 1.2 m away at frame 45 (a swap): out of its braking reach
        let cf2 = if k < 45 { 0.001 * k as f64 } else { 1.2 + 0.001 * k as f64 };
        let frame = Frame {
            number: k,
            capture_mono_ns: k * FRAME_NS,
            bodies: vec![sample(0, 0.5, true), sample(1, cf2, !(30..45).contains(&k))],
        };
        t.process(&frame, &mut s);
        assert_eq!(s.integrity[0] == MocapState::INTEGRITY_FROZEN, k >= 29, "frame {k}");
        assert_eq!(s.stale[0], k >= 29, "frame {k}");
        assert_eq!(s.integrity[1] == MocapState::INTEGRITY_JUMP, k >= 45, "frame {k}");
        assert_eq!(s.valid[1], k < 30, "frame {k}");
    }
    assert_eq!(t.frozen_count(), 1);
    assert_eq!((t.stats().frozen, t.stats().jumps), (31, 15));
}

/// The sim source without noise (`mocap.noise_m = 0`) shows a hovering simulated drone at
/// bit-identical poses, which a real source never does: frozen detection is off for it,
/// so such a drone stays tracked; the same frames counted as a NatNet stream freeze.
#[test]
fn a_hovering_sim_drone_without_noise_repeats_its_pose_and_is_not_frozen() {
    use crate::{SimSource, SimSourceParams, Source};
    let params = SimSourceParams { noise_m: 0.0, latency_ms: 5.0, dropout: 0.0, rate_hz: 100.0, seed: 1 };
    let mut source = SimSource::new(params, vec!["cf1".into()]).expect("sim source");
    let mut c = brswarm_config::RunConfig::default();
    c.mocap.noise_m = 0.0;
    let sim = FilterParams::for_agents(&c);
    c.mocap.source = brswarm_config::MocapSource::Natnet;
    let natnet = FilterParams::for_agents(&c);
    let mut trackers = [sim, natnet].map(|p| Tracker::new(vec!["cf1".into()], p));
    trackers.iter_mut().for_each(|t| t.set_body_names(source.body_names()));
    let (mut frame, mut states) = (Frame::default(), [MocapState::ZERO; 2]);
    let mut poses = Vec::new();
    for k in 0..200u64 {
        let now = k * 8_000_000; // sim/truth at 125 Hz, the drone hovering
        let mut truth = brswarm_msgs::SimTruth { n_agents: 1, ..brswarm_msgs::SimTruth::ZERO };
        truth.header.mono_ns = now;
        truth.position_m[0] = [1.0, 0.0, 0.3];
        truth.valid[0] = true;
        source.on_sim_truth(&truth);
        if source.poll_frame(now, &mut frame).expect("frame") {
            poses.push(frame.bodies[0].position_m);
            for (t, s) in trackers.iter_mut().zip(&mut states) {
                t.process(&frame, s);
            }
            assert!(states[0].valid[0] && !states[0].stale[0], "sim frame {k} not tracked");
        }
    }
    assert!(poses.len() > 100 && poses.windows(2).all(|w| w[0] == w[1]), "the sim repeats its pose exactly");
    assert_eq!(trackers[0].stats().frozen, 0);
    assert!(states[1].stale[0] && states[1].integrity[0] == MocapState::INTEGRITY_FROZEN);
}
