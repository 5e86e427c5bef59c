//! What a recording says about the safety chain and the budget: every drone's hold and
//! landing as `bridge/safety` reported them, the true heights at an instant, and the
//! coordinator's rounds against their cycles' budgets. Times are the messages' own
//! `CLOCK_MONOTONIC` ns.

use std::collections::BTreeMap;
use std::path::Path;

use brswarm_msgs::{IbrRound, Plan, SafetyReport, SafetyState, SimTruth, services};

/// One drone's transitions in a recording's `bridge/safety`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DroneSafety {
    /// Every (state, reason, since ns) it reported, in order, without repeats.
    pub transitions: Vec<(SafetyState, String, u64)>,
}

impl DroneSafety {
    /// Its first landing (landing, landed or emergency): since (ns) and reason.
    pub fn landing(&self) -> Option<(u64, &str)> {
        self.transitions
            .iter()
            .find(|(s, _, _)| matches!(s, SafetyState::Landing | SafetyState::Landed | SafetyState::Emergency))
            .map(|(_, r, t)| (*t, r.as_str()))
    }

    /// The hold in effect when it began landing (the last hold before its first landing,
    /// unless it flew again after it): since (ns) and reason.
    pub fn hold_before_landing(&self) -> Option<(u64, &str)> {
        let mut hold = None;
        for (s, r, t) in &self.transitions {
            match s {
                SafetyState::Hold => hold = Some((*t, r.as_str())),
                SafetyState::Flying => hold = None,
                _ => return hold,
            }
        }
        None
    }

    /// When it touched down per the report (`landed`), ns.
    pub fn landed_ns(&self) -> Option<u64> {
        self.transitions.iter().find(|(s, _, _)| *s == SafetyState::Landed).map(|(_, _, t)| *t)
    }
}

/// Per drone, its transitions in the recording's `bridge/safety`.
pub fn safety_timeline(path: &Path) -> Vec<DroneSafety> {
    let recording = brswarm_record::Recording::open(path).expect("open the recording");
    let mut drones: Vec<DroneSafety> = Vec::new();
    for m in recording.messages() {
        let m = m.expect("message");
        if m.channel.topic != services::BRIDGE_SAFETY {
            continue;
        }
        let r: SafetyReport = postcard::from_bytes(&m.data).expect("bridge/safety");
        if drones.len() < r.agent_count() {
            drones.resize(r.agent_count(), DroneSafety::default());
        }
        for (i, d) in drones.iter_mut().enumerate().take(r.agent_count()) {
            let (Ok(state), Ok(reason)) = (r.state(i), r.reason(i)) else { continue };
            let entry = (state, reason.as_str().to_string(), r.since_mono_ns[i]);
            if d.transitions.last() != Some(&entry) {
                d.transitions.push(entry);
            }
        }
    }
    drones
}

/// The true heights (m) of every drone in the last `sim/truth` at or before `mono_ns`.
pub fn truth_heights_at(path: &Path, mono_ns: u64) -> Vec<f64> {
    let recording = brswarm_record::Recording::open(path).expect("open the recording");
    let mut last: Option<SimTruth> = None;
    for m in recording.messages() {
        let m = m.expect("message");
        if m.channel.topic == services::SIM_TRUTH {
            let t: SimTruth = postcard::from_bytes(&m.data).expect("sim/truth");
            if t.header.mono_ns > mono_ns {
                break;
            }
            last = Some(t);
        }
    }
    let t = last.expect("sim/truth recorded before that instant");
    t.position_m[..t.agent_count()].iter().map(|p| p[2]).collect()
}

/// From a finalized recording: per cycle, its start (`CLOCK_MONOTONIC` ns) and budget
/// (µs) from the `plan` topic, and every `ibr/round` message.
pub fn plans_and_rounds(path: &Path) -> (BTreeMap<u64, (u64, u32)>, Vec<IbrRound>) {
    let recording = brswarm_record::Recording::open(path).expect("open the recording");
    let (mut budgets, mut rounds) = (BTreeMap::new(), Vec::new());
    for m in recording.messages() {
        let m = m.expect("message");
        match m.channel.topic.as_str() {
            services::PLAN => {
                let p: Plan = postcard::from_bytes(&m.data).expect("plan");
                if p.budget_us > 0 {
                    budgets.insert(p.header.cycle, (p.cycle_start_mono_ns, p.budget_us));
                }
            }
            services::IBR_ROUND => rounds.push(postcard::from_bytes(&m.data).expect("round")),
            _ => {}
        }
    }
    (budgets, rounds)
}

/// Checks the coordinator's budget from a recording: every `ibr/round` of a planned cycle
/// was published, and due, before its cycle's start + budget (`coordinator.budget`), so no
/// cycle waited for a slow, dead or hung planner. Returns the rounds checked (panics on a
/// late one).
pub fn assert_rounds_within_budget(path: &Path) -> usize {
    let (budgets, rounds) = plans_and_rounds(path);
    assert!(!rounds.is_empty() && !budgets.is_empty(), "{}: no rounds or plans recorded", path.display());
    let mut checked = 0;
    for r in &rounds {
        let Some(&(start, budget_us)) = budgets.get(&r.header.cycle) else { continue };
        let end = start + u64::from(budget_us) * 1000;
        assert!(r.header.mono_ns < end, "cycle {} round {} published after the budget", r.header.cycle, r.iteration);
        assert!(r.deadline_mono_ns <= end, "cycle {} round {} due after the budget", r.header.cycle, r.iteration);
        checked += 1;
    }
    checked
}
