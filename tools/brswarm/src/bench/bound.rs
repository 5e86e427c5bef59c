//! The arithmetic bound of a core for the best-response kernel: lanes × ports × clock,
//! divided by the lane operations the kernel spends per unit of work.
//!
//! The operation counts are counted in `shared/game/src/kernel.rs` (IEEE f32/u32 lane
//! operations; loads, broadcasts and loop control not counted):
//! - per pair-step (one sample-step against one other agent): |p|² + (|o|² − r²) − 2p·o
//!   as 3 mul + 4 add, the compare and the integer count: **9**;
//! - per sample-step without others: position update 3, goal distance 3 sub + 3 mul +
//!   2 add + sqrt + sum, floor compare + count, |p|² 5: **20**;
//! - per sample (hold = H, one velocity block): 3 counter hashes (18 ops each) and their
//!   uniforms (3 each), the velocity with sin/cos (≈ 47), displacement 3, the final
//!   weighting of the counts 16, validity/maximum/log-weight/exp/sums ≈ 45: **≈ 175**.

use brswarm_game::Kernel;
use serde::Serialize;

/// Lane operations per pair-step.
pub const OPS_PER_PAIR_STEP: f64 = 9.0;
/// Lane operations per sample-step, besides the pairs.
pub const OPS_PER_SAMPLE_STEP: f64 = 20.0;
/// Lane operations per sample (hold = H), besides the steps.
pub const OPS_PER_SAMPLE: f64 = 175.0;

/// The bound of one core.
#[derive(Debug, Clone, Serialize)]
pub struct Bound {
    /// f32 lanes of the widest kernel register available.
    pub lanes: usize,
    /// Full-width FP operations issued per cycle.
    pub fp_ports: f64,
    /// Clock (GHz).
    pub clock_ghz: f64,
    /// lanes × ports × clock (lane operations per second per core).
    pub lane_ops_per_s: f64,
}

impl Bound {
    /// The bound at `clock_ghz` with `fp_ports` full-width operations per cycle, on the
    /// widest kernel this CPU runs.
    pub fn new(clock_ghz: f64, fp_ports: f64) -> Self {
        let lanes = Kernel::detect().register_lanes();
        Self { lanes, fp_ports, clock_ghz, lane_ops_per_s: lanes as f64 * fp_ports * clock_ghz * 1e9 }
    }

    /// Bound on sample-steps per second per core with `others` other agents and horizon `h`.
    pub fn sample_steps_per_s(&self, _kernel: Kernel, others: usize, h: usize) -> f64 {
        let ops = OPS_PER_SAMPLE_STEP + OPS_PER_PAIR_STEP * others as f64 + OPS_PER_SAMPLE / h.max(1) as f64;
        self.lane_ops_per_s / ops
    }

    /// Bound on pair-steps per second per core (pair operations only).
    pub fn pair_steps_per_s(&self, _kernel: Kernel) -> f64 {
        self.lane_ops_per_s / OPS_PER_PAIR_STEP
    }

    /// Bound on the wall time (s) of `sample_steps` with `others` others and horizon `h`
    /// on `threads` cores.
    pub fn seconds(&self, kernel: Kernel, others: usize, h: usize, sample_steps: f64, threads: usize) -> f64 {
        sample_steps / (threads.max(1) as f64 * self.sample_steps_per_s(kernel, others, h))
    }

    /// Bound on the wall time (ms) of an IBR cycle.
    pub fn cycle_ms(
        &self,
        kernel: Kernel,
        agents: usize,
        samples: usize,
        iterations: usize,
        h: usize,
        threads: usize,
    ) -> f64 {
        let ss = (agents * samples * iterations * h) as f64;
        1e3 * self.seconds(kernel, agents.saturating_sub(1), h, ss, threads)
    }

    /// One line saying how the bound was derived.
    pub fn describe(&self) -> String {
        format!(
            "{} f32 lanes x {} full-width FP ops/cycle x {:.2} GHz = {:.2e} lane-ops/s per core; kernel: {} lane-ops per pair-step, {} per sample-step, ~{} per sample",
            self.lanes,
            self.fp_ports,
            self.clock_ghz,
            self.lane_ops_per_s,
            OPS_PER_PAIR_STEP,
            OPS_PER_SAMPLE_STEP,
            OPS_PER_SAMPLE
        )
    }
}
