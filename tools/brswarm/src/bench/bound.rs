//! The roofline of the best-response kernel on this core: the vector issue rate of the
//! core ([`CoreModel`] lanes per cycle × the measured clock) divided by the lane
//! operations the kernel spends per unit of work, counted from the code
//! ([`Sampler::count_lane_ops`] runs the kernel on the instrumented path).

use brswarm_game::{BestResponseInput, Game, GameParams, Kernel, Profile, Proposal, Scenario, StreamKey};
use serde::Serialize;

use super::core_model::CoreModel;

/// Lane operations of the kernel, counted by running it (`simd::counting`) on a
/// 2048-sample chunk of the swap at β = 0.1 (floor active, no obstacles or bounds,
/// hold = H), rescales of the running maximum included.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct OpCounts {
    /// Per pair-step (one sample-step tested against one other agent).
    pub per_pair_step: f64,
    /// Per sample-step, besides the pairs (rollout, goal distance, floor).
    pub per_sample_step: f64,
    /// Per sample, besides the steps, under the prior (draws, velocity, weights).
    pub per_sample_prior: f64,
    /// Per sample under the adaptive proposal.
    pub per_sample_adaptive: f64,
    /// Share of the per-sample-step total that are fused multiply-adds, 6 agents, H = 20.
    pub fma_share_6_agents: f64,
}

impl OpCounts {
    /// Counts the kernel's operations.
    pub fn count() -> anyhow::Result<Self> {
        let per = |agents: usize, h: usize, proposal: Proposal| -> anyhow::Result<(f64, f64)> {
            let mut params = GameParams { horizon: h, ..GameParams::default() };
            params.proposal.kind = proposal;
            let game = Game::new(Scenario::swap(agents, 6.0, 0.3, 0.1, 2048), params)?;
            let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
            let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
            let profile = Profile::straight_to_goals(&starts, &goals, h, game.params.dt_s, 1.0);
            let others = profile.others(0);
            let input = BestResponseInput {
                start: starts[0],
                goal: goals[0],
                beta: 0.1,
                samples: 2048,
                others: &others,
                key: StreamKey { seed: 1, agent: 0, cycle: 0, iteration: 0 },
                previous: &profile.actions[0],
                kl_bits: None,
            };
            let (tally, n, pair_steps) = game.sampler().without_culling().count_lane_ops(&input);
            anyhow::ensure!(pair_steps == (n as usize * h * (agents - 1)) as u64, "dense pairs expected");
            // one counted call = one operation on 16 lanes = one operation per sample
            let groups = f64::from(n) / 16.0;
            Ok((tally.total() as f64 / groups, tally.fma as f64 / groups))
        };
        let (a10, _) = per(1, 10, Proposal::Prior)?;
        let (a20, _) = per(1, 20, Proposal::Prior)?;
        let (c20, _) = per(2, 20, Proposal::Prior)?;
        let (d10, _) = per(1, 10, Proposal::Adaptive)?;
        let (s6, f6) = per(6, 20, Proposal::Prior)?;
        let step = (a20 - a10) / 10.0;
        Ok(Self {
            per_pair_step: (c20 - a20) / 20.0,
            per_sample_step: step,
            per_sample_prior: a10 - 10.0 * step,
            per_sample_adaptive: d10 - 10.0 * step,
            fma_share_6_agents: f6 / s6,
        })
    }

    /// Lane operations per sample-step with `pairs` pair tests per step on average and
    /// horizon `h`.
    pub fn per_sample_step_total(&self, pairs: f64, h: usize, proposal: Proposal) -> f64 {
        let per_sample = match proposal {
            Proposal::Prior => self.per_sample_prior,
            Proposal::Adaptive => self.per_sample_adaptive,
        };
        self.per_sample_step + self.per_pair_step * pairs + per_sample / h.max(1) as f64
    }
}

/// The bound of one core.
#[derive(Debug, Clone, Serialize)]
pub struct Bound {
    /// The core and its lanes per cycle.
    pub core: CoreModel,
    /// Clock used (GHz).
    pub clock_ghz: f64,
    /// Where the clock came from: "measured" (dependent-add chain), "--clock-ghz".
    pub clock_source: String,
    /// `cpu MHz` of /proc/cpuinfo, for comparison (GHz).
    pub cpuinfo_ghz: Option<f64>,
    /// The kernel's operation counts.
    pub ops: OpCounts,
    /// Measured FMA peak per kernel path (lane-ops/s per CPU-second), where it runs.
    pub fma_peak: Vec<(String, Option<f64>)>,
}

impl Bound {
    /// Lane operations per second per core of `kernel`: lanes per cycle × clock.
    pub fn lane_ops_per_s(&self, kernel: Kernel) -> f64 {
        self.core.lanes_per_cycle(kernel) * self.clock_ghz * 1e9
    }

    /// Bound on sample-steps per second per core with `pairs` pair tests per step.
    pub fn sample_steps_per_s(&self, kernel: Kernel, pairs: f64, h: usize, proposal: Proposal) -> f64 {
        self.lane_ops_per_s(kernel) / self.ops.per_sample_step_total(pairs, h, proposal)
    }

    /// Bound on the wall time (s) of `sample_steps` with `pairs` pair tests per step on
    /// `threads` cores.
    pub fn seconds(&self, kernel: Kernel, pairs: f64, h: usize, sample_steps: f64, threads: usize) -> f64 {
        sample_steps / (threads.max(1) as f64 * self.sample_steps_per_s(kernel, pairs, h, Proposal::Prior))
    }

    /// How the bound was derived, in lines.
    pub fn describe(&self) -> String {
        let peaks: Vec<String> = self
            .fma_peak
            .iter()
            .map(|(k, p)| match p {
                Some(p) => format!("{k} {p:.2e}"),
                None => format!("{k} not run"),
            })
            .collect();
        format!(
            "core: {} ({}); {} / {} / {} f32 lane-ops per cycle at 128 / 256 / 512 bits\n\
             clock: {:.3} GHz {} (/proc/cpuinfo says {})\n\
             measured FMA peak, lane-ops/s per core: {}\n\
             kernel ops (counted from the code): {:.1} per pair-step, {:.1} per sample-step, {:.0} per sample (prior) / {:.0} (adaptive); {:.0} % FMAs at 6 agents, H = 20",
            self.core.name,
            self.core.how,
            self.core.lanes_per_cycle_128,
            self.core.lanes_per_cycle_256,
            self.core.lanes_per_cycle_512,
            self.clock_ghz,
            self.clock_source,
            self.cpuinfo_ghz.map_or("?".into(), |g| format!("{g:.3} GHz")),
            peaks.join(", "),
            self.ops.per_pair_step,
            self.ops.per_sample_step,
            self.ops.per_sample_prior,
            self.ops.per_sample_adaptive,
            100.0 * self.ops.fma_share_6_agents
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operation_counts_come_from_the_kernel() {
        let ops = OpCounts::count().unwrap();
        // the pair test: three fused multiply-adds, a compare and the count
        // (± the rescales of the running maximum, which differ a little between the runs)
        assert!((ops.per_pair_step - 5.0).abs() < 0.25, "{ops:?}");
        // rollout 3, |e|^2 3, sqrt + sum 2, floor 2
        assert!((ops.per_sample_step - 10.0).abs() < 0.25, "{ops:?}");
        assert!(ops.per_sample_prior > 50.0 && ops.per_sample_prior < 250.0, "{ops:?}");
        assert!(ops.per_sample_adaptive > ops.per_sample_prior, "{ops:?}");
    }
}
