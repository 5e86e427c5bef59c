//! `[coordinator]`: the control cycle and its budgets.

use serde::{Deserialize, Serialize};

/// `[coordinator]`: how often the swarm replans and how long IBR may take.
///
/// # Example
/// ```
/// let c = brswarm_config::CoordinatorConfig::default();
/// assert_eq!(c.cycle_hz, 10.0);
/// assert_eq!(c.cycle_budget_ms, 90.0);
/// assert_eq!(c.iteration_deadline_ms, 8.0);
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
    /// `coordinator.iteration_deadline_ms`: time the planners have for one IBR iteration
    /// (ms), > 0, at most `cycle_budget_ms`. Default 8.0.
    pub iteration_deadline_ms: f64,
    /// `coordinator.dead_after`: consecutive cycles without an answer after which a
    /// planner counts as dead (cycles), ≥ 1. Default 3.
    pub dead_after: usize,
}

impl Default for CoordinatorConfig {
    fn default() -> Self {
        Self { cycle_hz: 10.0, cycle_budget_ms: 90.0, iteration_deadline_ms: 8.0, dead_after: 3 }
    }
}
