//! The committed plans of a run, one per cycle: the source of the run summary.

use brswarm_msgs::{AgentStatus, Plan, SafetyReport, SimTruth, StopReason};
use nalgebra::Vector3;

use crate::summary::TimingSummary;

/// What the summary needs of one cycle's `plan`.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleRecord {
    /// Cycle index.
    pub cycle: u64,
    /// The state the cycle planned from (m).
    pub positions: Vec<Vector3<f64>>,
    /// IBR iterations played.
    pub iterations: usize,
    /// Why IBR stopped.
    pub stop: Option<StopReason>,
    /// Cycle start to plan publication (µs).
    pub elapsed_us: u32,
    /// Rounds that missed their deadline in this cycle, over all agents.
    pub late_rounds: u64,
    /// The last plan of the run.
    pub finished: bool,
    /// Per agent: the planner's status in this cycle.
    pub status: Vec<AgentStatus>,
    /// When the cycle started, `CLOCK_MONOTONIC` ns.
    pub start_mono_ns: u64,
    /// Per agent: the β its committed strategy played and the KL (bits) it reached.
    pub rationality: Vec<[f64; 2]>,
    /// The uncontrolled bodies the cycle's snapshot saw, positions (m), in body order.
    pub uncontrolled: Vec<Vector3<f64>>,
}

/// The plans of a run in cycle order (duplicates of a cycle are ignored).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanLog {
    /// One record per cycle, in order of arrival.
    pub cycles: Vec<CycleRecord>,
    /// The bridge's latest safety report (the one with the most transitions).
    pub safety: Option<SafetyReport>,
    /// The smallest true centre distance of two drones in any `sim/truth`, m (`None`
    /// without simulated drones).
    pub min_true_separation_m: Option<f64>,
}

impl PlanLog {
    /// Adds a plan.
    pub fn push(&mut self, p: &Plan) {
        let cycle = p.header.cycle;
        if self.cycles.iter().rev().take(4).any(|c| c.cycle == cycle) {
            return;
        }
        let n = p.agent_count();
        self.cycles.push(CycleRecord {
            cycle,
            positions: p.position_m[..n].iter().map(|x| Vector3::new(x[0], x[1], x[2])).collect(),
            iterations: p.iterations as usize,
            stop: p.stop_reason().ok(),
            elapsed_us: p.cycle_elapsed_us,
            late_rounds: p.late_rounds[..n].iter().map(|&l| u64::from(l)).sum(),
            finished: p.finished,
            status: (0..n).map(|i| p.status(i).unwrap_or(AgentStatus::Failed)).collect(),
            start_mono_ns: p.cycle_start_mono_ns,
            rationality: (0..n).map(|i| [p.beta[i], p.kl_bits[i]]).collect(),
            uncontrolled: (0..(p.n_uncontrolled as usize).min(brswarm_msgs::MAX_UNCONTROLLED))
                .filter(|&b| p.uncontrolled_valid[b])
                .map(|b| Vector3::from(p.uncontrolled_position_m[b]))
                .collect(),
        });
    }

    /// Adds a `sim/truth`: the simulated drones' true positions (valid ones) count in
    /// [`PlanLog::min_true_separation_m`].
    pub fn push_truth(&mut self, t: &SimTruth) {
        let n = t.agent_count();
        let mut min = self.min_true_separation_m.unwrap_or(f64::INFINITY);
        for i in (0..n).filter(|i| t.valid[*i]) {
            for j in (i + 1..n).filter(|j| t.valid[*j]) {
                min = min.min((Vector3::from(t.position_m[i]) - Vector3::from(t.position_m[j])).norm());
            }
        }
        if min.is_finite() {
            self.min_true_separation_m = Some(min);
        }
    }

    /// Adds a `bridge/safety` report: kept when it has at least as many transitions as
    /// the one held (periodic reports repeat the states; only transitions change them).
    pub fn push_safety(&mut self, r: &SafetyReport) {
        if self.safety.is_none_or(|s| r.transitions >= s.transitions) {
            self.safety = Some(*r);
        }
    }

    /// When the run's first cycle started, `CLOCK_MONOTONIC` ns (`None` before any plan).
    pub fn start_mono_ns(&self) -> Option<u64> {
        self.cycles.iter().filter(|c| !c.finished).map(|c| c.start_mono_ns).min()
    }

    /// True when at least one cycle was planned (not only the final plan).
    pub fn started(&self) -> bool {
        self.cycles.iter().any(|c| !c.finished)
    }

    /// The executed states (one per cycle), IBR iterations and convergence per cycle.
    pub fn episode(&self) -> (Vec<Vec<Vector3<f64>>>, Vec<usize>, Vec<bool>) {
        let mut c: Vec<&CycleRecord> = self.cycles.iter().collect();
        c.sort_by_key(|r| r.cycle);
        (
            c.iter().map(|r| r.positions.clone()).collect(),
            c.iter().map(|r| r.iterations).collect(),
            c.iter().map(|r| r.stop == Some(StopReason::Converged)).collect(),
        )
    }

    /// Per cycle that played IBR (in cycle order), per agent: the β its committed strategy
    /// played and the KL (bits) it reached ([`crate::summary::Summary::set_rationality`]).
    pub fn rationality(&self) -> Vec<Vec<[f64; 2]>> {
        let mut c: Vec<&CycleRecord> = self.cycles.iter().filter(|r| r.iterations > 0).collect();
        c.sort_by_key(|r| r.cycle);
        c.iter().map(|r| r.rationality.clone()).collect()
    }

    /// Per cycle, in the order of [`episode`](Self::episode): the uncontrolled bodies its
    /// snapshot saw (m).
    pub fn uncontrolled(&self) -> Vec<Vec<Vector3<f64>>> {
        let mut c: Vec<&CycleRecord> = self.cycles.iter().collect();
        c.sort_by_key(|r| r.cycle);
        c.iter().map(|r| r.uncontrolled.clone()).collect()
    }

    /// Why IBR stopped, per cycle, in the order of [`episode`](Self::episode).
    pub fn stops(&self) -> Vec<Option<StopReason>> {
        let mut c: Vec<&CycleRecord> = self.cycles.iter().collect();
        c.sort_by_key(|r| r.cycle);
        c.iter().map(|r| r.stop).collect()
    }

    /// Per agent: `failed` if any cycle marked it failed, else its last status.
    pub fn statuses(&self, n: usize) -> Vec<AgentStatus> {
        (0..n)
            .map(|i| {
                let all = self.cycles.iter().filter_map(|c| c.status.get(i).copied());
                let mut last = AgentStatus::Ok;
                for s in all {
                    if s == AgentStatus::Failed {
                        return AgentStatus::Failed;
                    }
                    last = s;
                }
                last
            })
            .collect()
    }

    /// What agent `i`'s drone did over the last `window` cycles: `landed` when it ended
    /// within 5 cm of `floor_z_m`, `holding` when it moved less than 5 cm, else `moving`.
    pub fn final_state(&self, i: usize, window: usize, floor_z_m: f64) -> &'static str {
        let tail: Vec<Vector3<f64>> =
            self.cycles.iter().rev().take(window.max(2)).filter_map(|c| c.positions.get(i).copied()).collect();
        let Some(last) = tail.first() else { return "moving" };
        if last.z <= floor_z_m + 0.05 {
            return "landed";
        }
        let spread = tail.iter().map(|p| (p - last).norm()).fold(0.0, f64::max);
        if spread < 0.05 { "holding" } else { "moving" }
    }

    /// Cycle time percentiles and deadline misses.
    pub fn timing(&self) -> TimingSummary {
        let mut ms: Vec<f64> = self.cycles.iter().map(|c| f64::from(c.elapsed_us) / 1e3).collect();
        ms.sort_by(f64::total_cmp);
        let pct = |q: f64| {
            if ms.is_empty() { 0.0 } else { ms[((ms.len() - 1) as f64 * q).round() as usize] }
        };
        TimingSummary {
            cycle_ms_p50: pct(0.5),
            cycle_ms_p99: pct(0.99),
            deadline_misses: self.cycles.iter().map(|c| c.late_rounds).sum(),
        }
    }
}
