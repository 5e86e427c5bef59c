//! The track filter: velocity convergence, dropouts, staleness, outliers, robustness.

use super::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const FRAME_NS: u64 = 10_000_000; // 100 Hz

fn filter() -> BodyFilter {
    BodyFilter::new(FilterParams::new(100.0))
}

#[test]
fn the_velocity_estimate_converges_on_constant_velocity_motion() {
    let v = Vector3::new(0.8, -0.6, 0.1);
    let p0 = Vector3::new(1.0, 2.0, 0.3);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let noise = Normal::new(0.0, 0.001).expect("valid");
    let mut f = filter();
    let mut errors = Vec::new();
    for k in 0..300u64 {
        let t = k as f64 * 0.01;
        let z = p0 + v * t + Vector3::from_fn(|_, _| noise.sample(&mut rng));
        assert!(f.update(k * FRAME_NS, Some(z)).is_valid());
        if k >= 100 {
            let s = f.state(k * FRAME_NS);
            errors.push(((s.velocity_m_s - v).norm(), (s.position_m - (p0 + v * t)).norm()));
        }
    }
    let n = errors.len() as f64;
    let mean_v = errors.iter().map(|e| e.0).sum::<f64>() / n;
    let worst_v = errors.iter().map(|e| e.0).fold(0.0, f64::max);
    let mean_p = errors.iter().map(|e| e.1).sum::<f64>() / n;
    assert!(mean_v < 0.04, "mean velocity error {mean_v} m/s");
    assert!(worst_v < 0.12, "worst velocity error {worst_v} m/s");
    assert!(mean_p < 0.0015, "mean position error {mean_p} m (noise 1 mm)");

    // Without noise it is exact after the two-point start.
    let mut f = filter();
    for k in 0..20u64 {
        f.update(k * FRAME_NS, Some(p0 + v * (k as f64 * 0.01)));
    }
    assert!((f.state(19 * FRAME_NS).velocity_m_s - v).norm() < 1e-9);
}

#[test]
fn the_second_measurement_gives_a_finite_difference() {
    let mut f = filter();
    assert_eq!(f.update(0, Some(Vector3::new(0.0, 0.0, 0.3))), Update::Initialised);
    assert_eq!(f.state(0).velocity_m_s, Vector3::zeros());
    assert_eq!(f.update(FRAME_NS, Some(Vector3::new(0.01, 0.0, 0.3))), Update::Accepted);
    assert!((f.state(FRAME_NS).velocity_m_s - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-9);
}

#[test]
fn dropouts_are_flagged_and_the_last_estimate_kept() {
    let mut f = filter();
    for k in 0..10u64 {
        f.update(k * FRAME_NS, Some(Vector3::new(0.005 * k as f64, 0.0, 0.3)));
    }
    let good = f.state(9 * FRAME_NS);
    assert!(good.valid && !good.stale);
    assert_eq!(f.update(10 * FRAME_NS, None), Update::Untracked);
    let dropped = f.state(10 * FRAME_NS);
    assert!(!dropped.valid && !dropped.stale, "one missing frame is a dropout, not stale");
    assert_eq!(dropped.position_m, good.position_m);
    assert_eq!(dropped.stamp_mono_ns, 9 * FRAME_NS);
    assert_eq!(dropped.velocity_m_s, good.velocity_m_s);
    // a NaN from the source is a dropout too
    assert_eq!(f.update(11 * FRAME_NS, Some(Vector3::new(f64::NAN, 0.0, 0.0))), Update::Untracked);
    // back: the track goes on (5 mm per frame = 0.5 m/s)
    assert_eq!(f.update(12 * FRAME_NS, Some(Vector3::new(0.06, 0.0, 0.3))), Update::Accepted);
    assert!((f.state(12 * FRAME_NS).velocity_m_s.x - 0.5).abs() < 0.01);
}

#[test]
fn a_track_goes_stale_after_the_timeout_and_restarts_on_the_next_measurement() {
    let mut f = filter();
    for k in 0..10u64 {
        f.update(k * FRAME_NS, Some(Vector3::new(0.01 * k as f64, 0.0, 0.3)));
    }
    let last = 9 * FRAME_NS;
    for k in 10..30u64 {
        f.update(k * FRAME_NS, None);
        let s = f.state(k * FRAME_NS);
        assert_eq!(s.stale, k * FRAME_NS - last > 100_000_000, "frame {k}");
        if s.stale {
            assert_eq!(s.velocity_m_s, Vector3::zeros(), "no velocity from a stale track");
        }
    }
    assert!(f.is_stale(30 * FRAME_NS));
    // far away (a jump that would be an outlier on a live track): the stale track restarts
    assert_eq!(f.update(30 * FRAME_NS, Some(Vector3::new(2.0, 2.0, 1.0))), Update::Initialised);
    let s = f.state(30 * FRAME_NS);
    assert!(s.valid && !s.stale);
    assert_eq!(s.position_m, Vector3::new(2.0, 2.0, 1.0));
    // never seen: stale from the start
    assert!(filter().state(0).stale && !filter().state(0).valid);
}

#[test]
fn outliers_are_rejected_and_the_track_goes_on() {
    let mut f = filter();
    for k in 0..50u64 {
        f.update(k * FRAME_NS, Some(Vector3::new(0.01 * k as f64, 0.0, 0.3)));
    }
    let before = f.state(49 * FRAME_NS);
    // 20 cm off in 10 ms = 20 m/s: an outlier (a reflection, a swapped marker)
    assert_eq!(f.update(50 * FRAME_NS, Some(Vector3::new(0.5, 0.2, 0.3))), Update::Outlier);
    let after = f.state(50 * FRAME_NS);
    assert!(!after.valid);
    assert_eq!(after.position_m, before.position_m);
    assert_eq!(after.velocity_m_s, before.velocity_m_s);
    // 4 m/s worth of deviation in one frame is still believed (gate 5 m/s · Δt + 1 cm)
    let predicted = Vector3::new(0.51, 0.0, 0.3);
    assert_eq!(f.update(51 * FRAME_NS, Some(predicted + Vector3::new(0.0, 0.08, 0.0))), Update::Accepted);
    // and samples before the last accepted one are ignored
    assert_eq!(f.update(51 * FRAME_NS, Some(predicted)), Update::OutOfOrder);
    assert_eq!(f.update(3 * FRAME_NS, Some(predicted)), Update::OutOfOrder);
}

#[test]
fn gains_match_the_kalata_relation() {
    assert!((beta_for_alpha(0.5) - (3.0 - 4.0 * 0.5f64.sqrt())).abs() < 1e-12);
    assert_eq!(beta_for_alpha(1.0), 2.0);
    assert_eq!(beta_for_alpha(0.0), 0.0);
    let p = FilterParams::new(f64::NAN);
    assert_eq!(p.stale_after_ns, u64::MAX);
}

fn measurement() -> impl Strategy<Value = Option<Vector3<f64>>> {
    let x = prop_oneof![
        6 => -5.0..5.0f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
    ];
    proptest::option::weighted(0.8, (x.clone(), x.clone(), x).prop_map(|(a, b, c)| Vector3::new(a, b, c)))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// Any sequence of stamps (including repeats and jumps back) and measurements
    /// (NaN, ±∞, huge) is handled without a panic, and what is published is finite.
    #[test]
    fn the_filter_never_panics_and_publishes_finite_values(
        steps in proptest::collection::vec((0u64..400_000_000, any::<bool>(), measurement()), 1..80),
        stale_ms in prop_oneof![Just(100.0), 0.0..1e4f64, Just(f64::INFINITY)],
    ) {
        let mut f = BodyFilter::new(FilterParams::new(stale_ms));
        let mut t = 1_000_000_000u64;
        for (dt, back, z) in steps {
            t = if back { t.saturating_sub(dt) } else { t.saturating_add(dt) };
            let outcome = f.update(t, z);
            let s = f.state(t);
            prop_assert!(s.position_m.iter().all(|x| x.is_finite()));
            prop_assert!(s.velocity_m_s.iter().all(|x| x.is_finite()));
            prop_assert_eq!(s.valid, outcome.is_valid() && !s.stale);
        }
    }
}

/// The gate of an agent: the bridge's default limits (1.5 m/s, 3 m/s²), slack 0.1 m.
fn gated(frozen_frames: u32) -> FilterParams {
    FilterParams {
        frozen_frames,
        reacquire_max_speed_mps: 1.5,
        reacquire_max_accel_mps2: 3.0,
        ..FilterParams::new(100.0)
    }
}

#[test]
fn a_frozen_stream_goes_stale_after_frozen_frames_and_comes_back_when_the_pose_changes() {
    for frozen_frames in [30, 0] {
        let mut f = BodyFilter::new(FilterParams { frozen_frames, ..FilterParams::new(100.0) });
        for k in 0..50u64 {
            assert!(f.update(k * FRAME_NS, Some(Vector3::new(0.001 * k as f64, 0.0, 0.3))).is_valid());
        }
        // from frame 50 on the stream repeats frame 50's pose, bit for bit
        let z0 = Vector3::new(0.05, 0.0, 0.3);
        for k in 50..90u64 {
            let outcome = f.update(k * FRAME_NS, Some(z0));
            let s = f.state(k * FRAME_NS);
            // frames 50..=78 are 29 identical poses: still believed; the 30th is frozen
            let frozen = frozen_frames > 0 && k >= 79;
            assert_eq!(outcome == Update::Frozen, frozen, "frame {k}: {outcome:?}");
            assert_eq!((s.frozen, s.stale, s.valid), (frozen, frozen, !frozen), "frame {k}");
            assert_eq!(f.is_stale(k * FRAME_NS), frozen);
        }
        // a missing frame does not end the freeze; a changed pose does (0.12 s after the
        // last accepted one: a re-acquisition, here without a gate)
        f.update(90 * FRAME_NS, None);
        assert_eq!(f.state(90 * FRAME_NS).frozen, frozen_frames > 0);
        let back = f.update(91 * FRAME_NS, Some(z0 + Vector3::new(0.0001, 0.0, 0.0)));
        assert!(back.is_valid(), "{back:?}");
        let s = f.state(91 * FRAME_NS);
        assert!(s.valid && !s.stale && !s.frozen);
    }
}

#[test]
fn a_stale_track_is_reacquired_only_within_the_braking_reach_of_its_last_pose() {
    let p0 = Vector3::new(1.0, 0.0, 0.5);
    let ghost = p0 + Vector3::new(0.0, 1.0, 0.0); // another drone's body, 1 m away
    let hover = |f: &mut BodyFilter| {
        for k in 0..50u64 {
            f.update(k * FRAME_NS, Some(p0 + Vector3::new(1e-4 * (k % 3) as f64, 0.0, 0.0)));
        }
    };
    let last = 49 * FRAME_NS;
    // without a gate (the uncontrolled bodies, and every track before): taken at once
    let mut f = BodyFilter::new(FilterParams::new(100.0));
    hover(&mut f);
    assert_eq!(f.update(last + 200 * MS, Some(ghost)), Update::Initialised);
    // with the gate: out of reach (0.06 m + 0.1 m after 0.2 s) until the drone could have
    // got there, 1 m away: ½·3·0.5² + 1.5·(Δt − 0.5) + 0.1 ≥ 1 from Δt = 0.85 s
    let mut f = BodyFilter::new(gated(0));
    hover(&mut f);
    for dt_ms in (200..850).step_by(10) {
        assert_eq!(f.update(last + dt_ms * MS, Some(ghost)), Update::Jump, "{dt_ms} ms after");
        let s = f.state(last + dt_ms * MS);
        assert!(s.stale && !s.valid && s.jumped);
        assert_eq!(s.position_m, f.state(last).position_m, "the ghost leaked out");
    }
    assert_eq!(f.update(last + 860 * MS, Some(ghost)), Update::Initialised);
    assert!(!f.state(last + 860 * MS).jumped);
    // a body back where it was is re-acquired at once
    let mut f = BodyFilter::new(gated(0));
    hover(&mut f);
    assert_eq!(f.update(last + 200 * MS, Some(p0 + Vector3::new(0.1, 0.0, 0.0))), Update::Initialised);
}

/// One millisecond, ns.
const MS: u64 = 1_000_000;

/// The length of the run of bit-identical poses `sequence` ends with (misses skipped).
fn trailing_run(sequence: &[Option<Vector3<f64>>]) -> u32 {
    let seen: Vec<&Vector3<f64>> = sequence.iter().flatten().collect();
    let Some(last) = seen.last() else { return 0 };
    seen.iter().rev().take_while(|z| **z == *last).count() as u32
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    /// Whatever the poses (a few distinct ones, so that runs happen) and misses, a track
    /// is frozen exactly while its last `frozen_frames` poses were bit-identical, and a
    /// frozen track is published stale, not valid.
    #[test]
    fn a_track_is_frozen_exactly_after_frozen_frames_identical_poses(
        picks in proptest::collection::vec(proptest::option::weighted(0.9, 0usize..3), 1..120),
        frozen_frames in 2u32..8,
    ) {
        let poses = [Vector3::new(0.0, 0.0, 0.3), Vector3::new(0.001, 0.0, 0.3), Vector3::new(0.0, 0.002, 0.3)];
        let mut f = BodyFilter::new(FilterParams { frozen_frames, ..FilterParams::new(100.0) });
        let mut sequence = Vec::new();
        for (k, pick) in picks.iter().enumerate() {
            let z = pick.map(|i| poses[i]);
            sequence.push(z);
            let t = (k as u64 + 1) * FRAME_NS;
            let outcome = f.update(t, z);
            let frozen = trailing_run(&sequence) >= frozen_frames;
            let s = f.state(t);
            prop_assert_eq!(s.frozen, frozen, "frame {}", k);
            prop_assert_eq!(outcome == Update::Frozen, frozen && z.is_some(), "frame {}", k);
            if frozen {
                prop_assert!(s.stale && !s.valid);
            }
        }
    }

    /// A stale track takes a pose exactly when it lies within the braking reach of its
    /// last accepted pose (from its last speed, over the time since) plus the slack.
    #[test]
    fn a_stale_track_takes_a_pose_iff_it_lies_within_the_reach(
        speed in 0.0..1.5f64,
        gap_ms in 101u64..3000,
        distance in 0.0..6.0f64,
        (theta, phi) in (0.0..std::f64::consts::TAU, -1.5..1.5f64),
    ) {
        let p = gated(0);
        let mut f = BodyFilter::new(p);
        let p0 = Vector3::new(0.0, 0.0, 1.0);
        let v = Vector3::new(speed, 0.0, 0.0);
        for k in 0..20u64 {
            f.update(k * FRAME_NS, Some(p0 + v * (k as f64 * 0.01)));
        }
        let last = f.state(19 * FRAME_NS);
        prop_assume!((last.velocity_m_s - v).norm() < 1e-6);
        let dir = Vector3::new(theta.cos() * phi.cos(), theta.sin() * phi.cos(), phi.sin());
        let dt = gap_ms as f64 * 1e-3;
        let reach = brswarm_game::dynamics::reach_m(speed, 1.5, 3.0, dt) + p.reacquire_slack_m;
        prop_assume!((distance - reach).abs() > 1e-6);
        let outcome = f.update(19 * FRAME_NS + gap_ms * MS, Some(last.position_m + dir * distance));
        prop_assert_eq!(outcome == Update::Initialised, distance <= reach, "{:?} at {} m, reach {} m", outcome, distance, reach);
        prop_assert_eq!(outcome == Update::Jump, distance > reach);
    }
}
