//! Shared helpers of the unit tests: unique run ids and one non-trivial sample per payload.

use std::sync::atomic::{AtomicU32, Ordering};

use crate::*;

/// A run id no other test (or test process) uses; removes the run's iceoryx2 leftovers
/// when dropped (declare it before the buses so it is dropped after them).
pub struct TestRun(String);

impl TestRun {
    pub fn new(test: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        Self(format!("test-{test}-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed)))
    }
}

impl core::ops::Deref for TestRun {
    type Target = str;

    fn deref(&self) -> &str {
        &self.0
    }
}

impl Drop for TestRun {
    fn drop(&mut self) {
        if let Err(e) = Bus::remove_run_leftovers(&self.0) {
            eprintln!("leftovers of {} not removed: {e}", self.0);
        }
    }
}

/// A header with every field set.
pub fn header(cycle: u64) -> Header {
    Header { run_id: run_id_hash("sample"), cycle, mono_ns: 1_000 + cycle, wall_ns: 2_000 + cycle }
}

fn v(i: usize, scale: f64) -> [f64; 3] {
    let x = i as f64 * scale;
    [x, -x, 0.5 * x + 0.125]
}

fn trajectory(agent: usize) -> Trajectory {
    let mut t = Trajectory::ZERO;
    for (k, p) in t.points.iter_mut().enumerate() {
        *p = v(agent * 100 + k, 0.01);
    }
    t
}

fn actions(agent: usize) -> ActionSequence {
    let mut a = ActionSequence::ZERO;
    for (k, p) in a.actions.iter_mut().enumerate() {
        *p = v(agent * 100 + k, -0.001);
    }
    a
}

pub fn sim_truth(cycle: u64) -> SimTruth {
    let mut m = SimTruth { header: header(cycle), step: 3 * cycle, n_agents: 6, ..SimTruth::ZERO };
    for i in 0..6 {
        m.position_m[i] = v(i, 1.5);
        m.velocity_m_s[i] = v(i, -0.25);
        m.valid[i] = i != 4;
    }
    m
}

pub fn mocap_state(cycle: u64) -> MocapState {
    let mut m = MocapState { header: header(cycle), frame: 10 * cycle + 1, n_agents: 6, ..MocapState::ZERO };
    for i in 0..6 {
        m.position_m[i] = v(i, 1.5);
        m.velocity_m_s[i] = v(i, -0.25);
        m.stamp_mono_ns[i] = 900 + i as u64;
        m.valid[i] = i != 2;
        m.stale[i] = i == 2;
    }
    m
}

pub fn ibr_round(cycle: u64) -> IbrRound {
    let mut m = IbrRound {
        header: header(cycle),
        iteration: 3,
        n_agents: MAX_AGENTS as u32,
        horizon: MAX_HORIZON as u32,
        deadline_mono_ns: 123_456_789,
        ..IbrRound::ZERO
    };
    for i in 0..MAX_AGENTS {
        m.position_m[i] = v(i, 0.3);
        m.velocity_m_s[i] = v(i, 0.1);
        m.state_valid[i] = true;
        m.trajectories[i] = trajectory(i);
        m.actions[i] = actions(i);
    }
    m.set_respond(2, true);
    m.set_respond(MAX_AGENTS - 1, true);
    m
}

pub fn ibr_strategy(cycle: u64) -> IbrStrategy {
    IbrStrategy {
        header: header(cycle),
        iteration: 2,
        agent: 5,
        horizon: 10,
        compute_us: 41_000,
        samples: 100_000,
        beta: 0.05,
        ess: 812.5,
        kl_bits: 3.25,
        log_z: -17.75,
        actions: actions(5),
        trajectory: trajectory(5),
        others_beta: std::array::from_fn(|j| if j == 5 { 0.0 } else { 0.01 * j as f64 }),
    }
}

pub fn plan(cycle: u64) -> Plan {
    let mut m = Plan {
        header: header(cycle),
        iterations: 10,
        n_agents: 8,
        horizon: 10,
        cycle_elapsed_us: 63_000,
        budget_us: 80_000,
        cycle_start_mono_ns: 5_000,
        snapshot_mono_ns: 4_900,
        max_move_m: 0.031,
        ..Plan::ZERO
    };
    m.set_stop_reason(StopReason::BudgetExhausted);
    for i in 0..8 {
        m.trajectories[i] = trajectory(i);
        m.actions[i] = actions(i);
        m.compute_us[i] = 40_000 + i as u32;
        m.late_rounds[i] = (i % 3) as u32;
    }
    m.set_status(3, AgentStatus::Late);
    m.set_status(7, AgentStatus::Failed);
    m
}

pub fn bridge_setpoints(cycle: u64) -> BridgeSetpoints {
    let mut m = BridgeSetpoints { header: header(cycle), seq: 5 * cycle, n_agents: 4, ..BridgeSetpoints::ZERO };
    for i in 0..4 {
        m.position_m[i] = v(i, 2.0);
        m.velocity_m_s[i] = v(i, 0.5);
        m.acceleration_m_s2[i] = v(i, 0.05);
        m.sent[i] = true;
    }
    m.clamps[1] = BridgeSetpoints::CLAMP_POSITION | BridgeSetpoints::CLAMP_VELOCITY;
    m
}

pub fn health(cycle: u64) -> Health {
    let mut m = Health::new(ProcessKind::Planner);
    m.header = header(cycle);
    m.heartbeat = cycle + 1;
    m.errors = 2;
    m.deadline_misses = 1;
    m.agent = 3;
    m.set_message("late in cycle 12 (41 ms > 40 ms)");
    m
}

pub fn control(cycle: u64) -> Control {
    let mut m = Control::new(header(cycle), cycle + 1, Command::Land);
    m.agents_mask = 0b1010;
    m
}
