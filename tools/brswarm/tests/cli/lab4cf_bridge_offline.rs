//! Offline check of the bridge's envelope on `configs/lab-4cf-obstacles.toml`: the
//! episode's executed paths (outside every inflated obstacle, shielded) are streamed to
//! the bridge as plans every 0.1 s, as the coordinator would; the bridge's smoothed
//! reference may cut the obstacles' corners, the streamed setpoints (and so the
//! simulated drones) must not.

use brswarm_bridge::{Backend, Bridge, BridgeParams, SimBackend};
use brswarm_config::RunConfig;
use brswarm_msgs::{BridgeSetpoints, Plan};
use nalgebra::Vector3;

/// Signed depth of `p` inside box `b` (> 0: inside, m).
fn depth(p: &Vector3<f64>, b: &brswarm_game::Aabb) -> f64 {
    (0..3).map(|a| (p[a] - b.min[a]).min(b.max[a] - p[a])).fold(f64::INFINITY, f64::min)
}

#[test]
fn lab4cf_setpoints_stay_out_of_the_inflated_obstacles() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/lab-4cf-obstacles.toml");
    let mut config = RunConfig::load(&path, &["game.samples=4000".into()]).expect("config");
    config.bridge.sim_noise_m = 0.0;
    let game = config.game().expect("game");
    let states = game.run_episode(config.seed(), |_| {}).states;
    let dt = game.params.dt_s;
    let h = game.params.horizon;
    let params = BridgeParams::from_config(&config);
    let inflated = params.obstacles.clone();
    let n = params.starts.len();
    let mut b = Bridge::new(SimBackend::from_config(&config).expect("sim"), params, 0).expect("bridge");
    let mut out = BridgeSetpoints::ZERO;
    let (mut worst_sent, mut worst_reference, mut worst_truth) =
        (f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut flagged = 0;
    let period_ns = 20_000_000u64;
    let total_ticks = ((states.len() - 1) as f64 * dt / 0.02) as u64;
    for tick in 1..=total_ticks {
        let t_ns = tick * period_ns;
        let t_s = t_ns as f64 * 1e-9;
        if tick % 5 == 1 {
            // A plan every 0.1 s: the executed path from now on, points every dt.
            let k0 = ((t_s / dt).floor() as usize).min(states.len() - 1);
            let frac = t_s / dt - k0 as f64;
            let mut plan = Plan { n_agents: n as u32, horizon: h as u32, snapshot_mono_ns: t_ns, ..Plan::ZERO };
            plan.state_valid = [true; brswarm_msgs::MAX_AGENTS];
            plan.header.cycle = tick;
            for i in 0..n {
                for j in 0..h {
                    // The path at t + (j + 1)·dt, interpolated.
                    let s = k0 as f64 + frac + (j + 1) as f64;
                    let (a, f) = ((s.floor() as usize).min(states.len() - 1), s.fract());
                    let c = (a + 1).min(states.len() - 1);
                    let p = states[a][i] * (1.0 - f) + states[c][i] * f;
                    plan.trajectories[i].points[j] = p.into();
                    plan.actions[i].actions[j] = ((states[c][i] - states[a][i]) / dt).into();
                }
            }
            b.on_plan(&plan, t_ns + 1);
        }
        b.poll(t_ns).expect("poll");
        b.tick(t_ns, &mut out).expect("tick");
        for i in 0..n {
            let reference = b.reference(i).expect("agent").sample(t_s).position_m;
            let truth = b.backend().true_state(i).expect("drone").position_m;
            for o in &inflated {
                worst_reference = worst_reference.max(depth(&reference, o));
                worst_truth = worst_truth.max(depth(&truth, o));
                if out.sent[i] {
                    worst_sent = worst_sent.max(depth(&Vector3::from(out.position_m[i]), o));
                }
            }
            if out.clamps[i] & BridgeSetpoints::CLAMP_OBSTACLE != 0 {
                flagged += 1;
            }
        }
    }
    eprintln!(
        "lab-4cf offline: deepest into an inflated obstacle: reference {:.4} m, streamed setpoint {:.4} m, simulated drone {:.4} m; {flagged} obstacle-flagged setpoints",
        worst_reference, worst_sent, worst_truth
    );
    assert!(worst_sent <= 0.0, "a setpoint {worst_sent} m inside an inflated obstacle");
    // The envelope stops OBSTACLE_STANDOFF_M short of the faces: room for the drone's
    // overshoot (without it the simulated drone went ≈ 1 cm in).
    assert!(worst_truth <= 0.0, "the simulated drone went {worst_truth} m into an inflated obstacle");
}
