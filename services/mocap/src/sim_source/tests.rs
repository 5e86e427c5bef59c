//! The simulated mocap: latency, interpolation, noise, dropouts, seeding, bad parameters.

use super::*;

const MS: u64 = 1_000_000;

fn params(noise_m: f64, dropout: f64, seed: u64) -> SimSourceParams {
    SimSourceParams { noise_m, latency_ms: 5.0, dropout, rate_hz: 100.0, seed }
}

fn truth(t_ns: u64, positions: &[[f64; 3]]) -> SimTruth {
    let mut t = SimTruth { n_agents: positions.len() as u32, ..SimTruth::ZERO };
    t.header.mono_ns = t_ns;
    for (i, p) in positions.iter().enumerate() {
        t.position_m[i] = *p;
        t.valid[i] = true;
    }
    t
}

fn names(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("cf{i}")).collect()
}

/// Feeds a body moving at 1 m/s along x (truth at 125 Hz) and polls every ms for
/// `seconds`; returns the frames.
fn moving(source: &mut SimSource, seconds: f64) -> Vec<Frame> {
    let mut frames = Vec::new();
    let end = (seconds * 1000.0) as u64;
    for ms in 0..=end {
        let now = 1000 * MS + ms * MS;
        if ms % 8 == 0 {
            let x = now as f64 * 1e-9;
            let mut t = truth(now, &[[x, 0.0, 0.3], [0.0, x, 0.3]]);
            t.velocity_m_s[0] = [1.0, 0.0, 0.0];
            t.velocity_m_s[1] = [0.0, 1.0, 0.0];
            source.on_sim_truth(&t);
        }
        let mut f = Frame::default();
        if source.poll_frame(now, &mut f).expect("sim") {
            frames.push(f);
        }
    }
    frames
}

#[test]
fn frames_are_late_by_the_latency_and_interpolate_the_truth() {
    let mut s = SimSource::new(params(0.0, 0.0, 1), names(2)).expect("valid");
    let frames = moving(&mut s, 1.0);
    assert_eq!(frames.len(), 101, "100 Hz for 1 s, both ends");
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f.number, k as u64);
        let delivered = 1000 * MS + 10 * MS * k as u64;
        assert_eq!(f.capture_mono_ns, delivered - 5 * MS, "frame {k}");
        if f.capture_mono_ns >= 1000 * MS {
            let x = f.capture_mono_ns as f64 * 1e-9;
            assert!(f.bodies[0].tracked && f.bodies[1].tracked);
            assert!((f.bodies[0].position_m - Vector3::new(x, 0.0, 0.3)).norm() < 1e-9, "frame {k}");
            assert!((f.bodies[1].position_m - Vector3::new(0.0, x, 0.3)).norm() < 1e-9, "frame {k}");
        } else {
            assert!(!f.bodies[0].tracked, "no truth before the capture time yet");
        }
    }
}

#[test]
fn noise_has_the_configured_spread() {
    let mut s = SimSource::new(params(0.002, 0.0, 5), names(1)).expect("valid");
    let mut errors = Vec::new();
    for k in 0..2000u64 {
        let now = 1000 * MS + k * 10 * MS;
        s.on_sim_truth(&truth(now - 8 * MS, &[[1.0, 2.0, 0.5]]));
        s.on_sim_truth(&truth(now, &[[1.0, 2.0, 0.5]]));
        let mut f = Frame::default();
        assert!(s.poll_frame(now, &mut f).expect("sim"));
        errors.extend((f.bodies[0].position_m - Vector3::new(1.0, 2.0, 0.5)).iter().copied());
    }
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 0.0002, "mean {mean}");
    assert!((std - 0.002).abs() < 0.0002, "std {std}");
}

#[test]
fn dropouts_happen_at_the_configured_rate_and_are_seeded() {
    let run = |seed| {
        let mut s = SimSource::new(params(0.001, 0.2, seed), names(2)).expect("valid");
        moving(&mut s, 5.0)
    };
    let a = run(9);
    let missing = a.iter().skip(1).flat_map(|f| &f.bodies).filter(|b| !b.tracked).count();
    let total = (a.len() - 1) * 2;
    let rate = missing as f64 / total as f64;
    assert!((rate - 0.2).abs() < 0.04, "dropout rate {rate}");
    assert_eq!(a, run(9), "same seed, same frames");
    assert_ne!(a, run(10), "another seed, other frames");
}

#[test]
fn without_fresh_truth_bodies_are_not_seen() {
    let mut s = SimSource::new(params(0.0, 0.0, 1), names(2)).expect("valid");
    s.on_sim_truth(&truth(1000 * MS, &[[0.0, 0.0, 0.3], [1.0, 0.0, 0.3]]));
    let mut f = Frame::default();
    // 20 ms after the last truth (capture 15 ms after): extrapolated, still seen
    assert!(s.poll_frame(1020 * MS, &mut f).expect("sim"));
    assert!(f.bodies.iter().all(|b| b.tracked));
    // 40 ms after (capture 35 ms after, > 25 ms): the bridge is gone
    assert!(s.poll_frame(1040 * MS, &mut f).expect("sim"));
    assert!(f.bodies.iter().all(|b| !b.tracked));
    // an invalid slot and a body beyond n_agents are not seen either
    let mut t = truth(1050 * MS, &[[0.0, 0.0, 0.3]]);
    t.valid[0] = false;
    s.on_sim_truth(&t);
    assert!(s.poll_frame(1055 * MS, &mut f).expect("sim"));
    assert!(f.bodies.iter().all(|b| !b.tracked));
    // an older truth sample is dropped
    s.on_sim_truth(&truth(900 * MS, &[[5.0, 5.0, 5.0], [5.0, 5.0, 5.0]]));
    assert_eq!(s.truth_at(0, 905 * MS), None);
}

#[test]
fn a_late_poll_gives_one_frame_not_a_burst() {
    let mut s = SimSource::new(params(0.0, 0.0, 1), names(1)).expect("valid");
    let mut f = Frame::default();
    assert!(s.poll_frame(1000 * MS, &mut f).expect("sim"));
    assert!(!s.poll_frame(1005 * MS, &mut f).expect("sim"), "not due yet");
    assert!(s.poll_frame(1100 * MS, &mut f).expect("sim"), "late");
    assert!(!s.poll_frame(1101 * MS, &mut f).expect("sim"), "no burst of missed frames");
    assert_eq!(s.next_frame_due_ns(), Some(1110 * MS));
    assert_eq!(f.number, 1);
}

#[test]
fn the_queue_stays_bounded() {
    let mut s = SimSource::new(params(0.0, 0.0, 1), names(1)).expect("valid");
    for k in 0..10_000u64 {
        s.on_sim_truth(&truth(k * MS, &[[0.0, 0.0, 0.3]]));
    }
    assert!(s.truths.len() <= 32, "{} samples kept", s.truths.len());
    assert!(s.truth_at(0, 9_990 * MS).is_some());
}

#[test]
fn bad_parameters_name_their_key() {
    let bad = |p: SimSourceParams, key: &str| {
        let e = SimSource::new(p, names(1)).unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
    };
    bad(SimSourceParams { rate_hz: 0.0, ..params(0.0, 0.0, 1) }, "mocap.rate_hz");
    bad(SimSourceParams { latency_ms: -1.0, ..params(0.0, 0.0, 1) }, "mocap.latency_ms");
    bad(params(0.0, 1.0, 1), "mocap.dropout");
    bad(params(0.0, f64::NAN, 1), "mocap.dropout");
    bad(params(-0.1, 0.0, 1), "mocap.noise_m");
    bad(params(f64::INFINITY, 0.0, 1), "mocap.noise_m");
}

#[test]
fn scripted_bodies_wait_for_the_first_cycle_then_follow_their_script() {
    use brswarm_game::ScriptedPath;
    let script = ScriptedPath {
        waypoints_m: vec![Vector3::new(0.0, 0.0, 0.3), Vector3::new(2.0, 0.0, 0.3)],
        speed_mps: 1.0,
        start_s: 0.0,
    };
    let p = SimSourceParams { latency_ms: 0.0, ..params(0.0, 0.0, 1) };
    let mut source = SimSource::new(p, names(1)).expect("valid").with_scripted(vec![("person".into(), script)]);
    assert_eq!(source.body_names(), ["cf1".to_string(), "person".to_string()]);
    source.on_sim_truth(&truth(1000 * MS, &[[1.0, 1.0, 0.3]]));
    let mut f = Frame::default();
    assert!(source.poll_frame(1000 * MS, &mut f).expect("sim"));
    let person = f.bodies.iter().find(|b| b.body == 1).expect("the body is in the frame");
    assert!(person.tracked && person.position_m == Vector3::new(0.0, 0.0, 0.3), "waits before the first plan");
    // the first cycle starts at 1.5 s; 0.5 s later the body is 0.5 m along
    let mut plan = Plan::ZERO;
    plan.cycle_start_mono_ns = 1500 * MS;
    source.on_plan(&plan);
    plan.cycle_start_mono_ns = 1900 * MS; // later plans do not move time 0
    source.on_plan(&plan);
    source.on_sim_truth(&truth(2000 * MS, &[[1.0, 1.0, 0.3]]));
    assert!(source.poll_frame(2000 * MS, &mut f).expect("sim"));
    let person = f.bodies.iter().find(|b| b.body == 1).expect("the body is in the frame");
    assert!((person.position_m - Vector3::new(0.5, 0.0, 0.3)).norm() < 1e-9, "{person:?}");
    let drone = f.bodies.iter().find(|b| b.body == 0).expect("the drone");
    assert_eq!(drone.position_m, Vector3::new(1.0, 1.0, 0.3));
}
