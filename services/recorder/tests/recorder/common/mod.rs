//! Shared helpers: the recorder's run (its config and output), sample payloads, waiting.

#![allow(dead_code)] // each test binary uses a different subset

use std::path::PathBuf;
use std::time::{Duration, Instant};

use brswarm_msgs::{
    BridgeSetpoints, Header, IbrRound, IbrStrategy, MAX_AGENTS, MAX_HORIZON, MocapState, Plan, SimTruth, run_id_hash,
};

/// A recorder run: a [`brswarm_test_kit::TestRun`] with a 4-agent config (seed 11) and
/// the recording's path (declare it before the buses).
pub struct TestRun {
    run: brswarm_test_kit::TestRun,
    config: PathBuf,
}

impl TestRun {
    pub fn new(test: &str) -> Self {
        let run = brswarm_test_kit::TestRun::new(&format!("test-rec-{test}"));
        let config = run.write_config("[scenario]\nagents = 4\n[game]\nseed = 11\n");
        Self { run, config }
    }

    pub fn config(&self) -> PathBuf {
        self.config.clone()
    }

    pub fn output(&self) -> PathBuf {
        self.run.path("runs").join(&self.run.id).join("run.mcap")
    }
}

impl std::ops::Deref for TestRun {
    type Target = brswarm_test_kit::TestRun;

    /// The run (its `id` and `dir`).
    fn deref(&self) -> &Self::Target {
        &self.run
    }
}

/// Waits up to 20 s for `done`.
pub fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < Duration::from_secs(20), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

pub fn header(run: &str, cycle: u64, i: u64) -> Header {
    Header { run_id: run_id_hash(run), cycle, mono_ns: 1_000 + i, wall_ns: 1_700_000_000_000_000_000 + i * 1_000 }
}

fn v(i: u64, k: usize, scale: f64) -> [f64; 3] {
    let x = (i as f64 + k as f64 * 0.01) * scale;
    [x, -x, 0.3 + x * 0.5]
}

pub fn sim_truth(run: &str, i: u64) -> SimTruth {
    let mut m = SimTruth { header: header(run, i / 10, i), step: i, n_agents: 4, ..SimTruth::ZERO };
    for a in 0..4 {
        m.position_m[a] = v(i, a, 0.1);
        m.valid[a] = true;
    }
    m
}

pub fn mocap_state(run: &str, i: u64) -> MocapState {
    let mut m = MocapState { header: header(run, i / 10, i), frame: 3 * i, n_agents: 4, ..MocapState::ZERO };
    for a in 0..4 {
        m.position_m[a] = v(i, a, 0.1);
        m.stamp_mono_ns[a] = 900 + i;
        m.valid[a] = a != 1;
    }
    m
}

pub fn ibr_round(run: &str, i: u64) -> IbrRound {
    let mut m = IbrRound {
        header: header(run, i / 10, i),
        iteration: (i % 10) as u32,
        n_agents: MAX_AGENTS as u32,
        horizon: MAX_HORIZON as u32,
        respond_mask: 0xffff,
        ..IbrRound::ZERO
    };
    for a in 0..MAX_AGENTS {
        for k in 0..MAX_HORIZON {
            m.trajectories[a].points[k] = v(i, k + 100 * a, 0.01);
            m.actions[a].actions[k] = v(i, k, -0.5);
        }
    }
    m
}

pub fn ibr_strategy(run: &str, i: u64) -> IbrStrategy {
    let mut m = IbrStrategy {
        header: header(run, i / 10, i),
        iteration: (i % 10) as u32,
        agent: (i % 4) as u32,
        horizon: 10,
        samples: 20_000,
        beta: 0.1,
        ess: 100.0 + i as f64,
        kl_bits: 2.5,
        log_z: f64::NEG_INFINITY, // recorded and decoded as null, like serde_json
        ..IbrStrategy::ZERO
    };
    for k in 0..10 {
        m.actions.actions[k] = v(i, k, 0.2);
        m.trajectory.points[k] = v(i, k, 0.02);
    }
    m
}

pub fn plan(run: &str, i: u64) -> Plan {
    let mut m = Plan { header: header(run, i, i), iterations: 10, n_agents: 4, horizon: 10, ..Plan::ZERO };
    for a in 0..4 {
        m.trajectories[a].points[0] = v(i, a, 1.0);
    }
    m
}

pub fn bridge_setpoints(run: &str, i: u64) -> BridgeSetpoints {
    let mut m = BridgeSetpoints { header: header(run, i / 5, i), seq: i + 1, n_agents: 4, ..BridgeSetpoints::ZERO };
    for a in 0..4 {
        m.position_m[a] = v(i, a, 0.1);
        m.sent[a] = true;
    }
    m
}
