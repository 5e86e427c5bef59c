//! `[coordinator]`: the control cycle and its budgets.

use serde::{Deserialize, Serialize};

/// `[coordinator]`: how often the swarm replans and how long IBR may take.
///
/// # Example
/// ```
/// let c = brswarm_config::CoordinatorConfig::default();
/// assert_eq!(c.cycle_hz, 10.0);
/// assert_eq!(c.cycle_budget_ms, 90.0);
/// assert_eq!(c.iteration_deadline_ms, 30.0);
/// assert_eq!(c.dead_after, 3);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoordinatorConfig {
    /// `coordinator.cycle_hz`: control cycles per second (Hz), > 0. Default 10.0.
    pub cycle_hz: f64,
    /// `coordinator.cycle_budget_ms`: time IBR may take per cycle (ms), > 0, at most the
    /// cycle period 1000 / `cycle_hz`. Default 90.0.
    pub cycle_budget_ms: f64,
    /// `coordinator.iteration_deadline_ms`: time a planner has to answer an IBR round,
    /// from the round's publication (ms), > 0, at most `cycle_budget_ms`; the coordinator
    /// also caps it by what is left of the cycle budget. A Jacobi round is a whole
    /// iteration; a Gauss-Seidel round is one agent's turn. Default 30.0: on 2 cores a
    /// best response of 2e4 samples (H = 10) takes ≈ 5 ms, so a Jacobi iteration of 6
    /// planners ≈ 15 ms (10 planners ≈ 25 ms) and a Gauss-Seidel turn 2.5–5 ms; 8 ms
    /// made every Jacobi round late.
    pub iteration_deadline_ms: f64,
    /// `coordinator.dead_after`: consecutive cycles without an answer after which a
    /// planner counts as dead (cycles), ≥ 1. Default 3.
    pub dead_after: usize,
}

impl Default for CoordinatorConfig {
    fn default() -> Self {
        Self { cycle_hz: 10.0, cycle_budget_ms: 90.0, iteration_deadline_ms: 30.0, dead_after: 3 }
    }
}
