//! `[coordinator]`: the control cycle and its budgets.

use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::check::{at_least_one, num, positive};

/// `[coordinator]`: how often the swarm replans and how long IBR may take.
///
/// The budgets follow the rate unless set: the cycle budget is
/// [`BUDGET_FRACTION`] of the cycle period, the round deadline a third of the budget.
///
/// # Example
/// ```
/// let c = brswarm_config::CoordinatorConfig::default();
/// assert_eq!(c.cycle_hz, 10.0);
/// assert_eq!(c.cycle_budget_ms, None);
/// assert_eq!(c.budget_ms(), 90.0); // 0.9 × 100 ms
/// assert_eq!(c.deadline_ms(), 30.0); // a third of it
/// assert_eq!(c.dead_after, 3);
/// let fast = brswarm_config::CoordinatorConfig { cycle_hz: 20.0, ..c };
/// assert_eq!((fast.budget_ms(), fast.deadline_ms()), (45.0, 15.0));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoordinatorConfig {
    /// `coordinator.cycle_hz`: control cycles per second (Hz), > 0. Default 10.0.
    pub cycle_hz: f64,
    /// `coordinator.cycle_budget_ms`: time IBR may take per cycle (ms), > 0, at most the
    /// cycle period 1000 / `cycle_hz`. Default (unset): [`BUDGET_FRACTION`] of the period,
    /// 90 ms at 10 Hz, 45 ms at 20 Hz (the rest publishes the plan and absorbs jitter).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle_budget_ms: Option<f64>,
    /// `coordinator.iteration_deadline_ms`: time a planner has to answer an IBR round,
    /// from the round's publication (ms), > 0, at most the cycle budget; the coordinator
    /// also caps it by what is left of the cycle budget. A Jacobi round is a whole
    /// iteration; a Gauss-Seidel round is one agent's turn. Default (unset): a third of
    /// the cycle budget, 30 ms at 10 Hz (a planner that misses it is late, not dead).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iteration_deadline_ms: Option<f64>,
    /// `coordinator.dead_after`: consecutive cycles without an answer after which a
    /// planner counts as dead (cycles), ≥ 1. Default 3.
    pub dead_after: usize,
}

/// Share of the cycle period the default cycle budget takes: 0.9.
pub const BUDGET_FRACTION: f64 = 0.9;

impl CoordinatorConfig {
    /// The cycle period, ms.
    pub fn period_ms(&self) -> f64 {
        1000.0 / self.cycle_hz
    }

    /// The cycle budget in effect (ms): `cycle_budget_ms`, or [`BUDGET_FRACTION`] of the
    /// period.
    pub fn budget_ms(&self) -> f64 {
        self.cycle_budget_ms.unwrap_or(BUDGET_FRACTION * self.period_ms())
    }

    /// The round deadline in effect (ms): `iteration_deadline_ms`, or a third of
    /// [`budget_ms`](Self::budget_ms).
    pub fn deadline_ms(&self) -> f64 {
        self.iteration_deadline_ms.unwrap_or(self.budget_ms() / 3.0)
    }

    /// Checks the section's keys, naming the key, its value and why: the rate, the
    /// budget within the period, the deadline within the budget, `dead_after`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("coordinator.cycle_hz", self.cycle_hz)?;
        let period_ms = self.period_ms();
        if let Some(budget) = self.cycle_budget_ms {
            positive("coordinator.cycle_budget_ms", budget)?;
            if budget > period_ms {
                return Err(ConfigError::invalid(
                    "coordinator.cycle_budget_ms",
                    num(budget),
                    format!(
                        "exceeds the cycle period of {period_ms:?} ms at coordinator.cycle_hz = {:?}",
                        self.cycle_hz
                    ),
                ));
            }
        }
        if let Some(deadline) = self.iteration_deadline_ms {
            positive("coordinator.iteration_deadline_ms", deadline)?;
            if deadline > self.budget_ms() {
                let what = match self.cycle_budget_ms {
                    Some(b) => format!("coordinator.cycle_budget_ms = {b:?}"),
                    None => format!(
                        "the cycle budget of {:?} ms (0.9 × the period at coordinator.cycle_hz = {:?})",
                        self.budget_ms(),
                        self.cycle_hz
                    ),
                };
                return Err(ConfigError::invalid(
                    "coordinator.iteration_deadline_ms",
                    num(deadline),
                    format!("exceeds {what}"),
                ));
            }
        }
        at_least_one("coordinator.dead_after", self.dead_after, "cycles")
    }
}

impl Default for CoordinatorConfig {
    fn default() -> Self {
        Self { cycle_hz: 10.0, cycle_budget_ms: None, iteration_deadline_ms: None, dead_after: 3 }
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::rejects;

    #[test]
    fn rate_budget_and_deadline() {
        for key in ["coordinator.cycle_hz", "coordinator.cycle_budget_ms", "coordinator.iteration_deadline_ms"] {
            rejects(&[&format!("{key}=0")], key);
            rejects(&[&format!("{key}=-1")], key);
        }
        // the budgets follow the rate: 20 Hz alone is a valid config (45 ms, 15 ms)
        let fast = RunConfig::from_toml_str("[coordinator]\ncycle_hz = 20\n", "ok").expect("20 Hz alone");
        assert_eq!((fast.coordinator.budget_ms(), fast.coordinator.deadline_ms()), (45.0, 15.0));
        rejects(&["coordinator.cycle_hz=20", "coordinator.cycle_budget_ms=90"], "coordinator.cycle_budget_ms");
        assert!(RunConfig::from_toml_str("[coordinator]\ncycle_hz = 20\ncycle_budget_ms = 45\n", "ok").is_ok());
        rejects(&["coordinator.iteration_deadline_ms=95"], "coordinator.iteration_deadline_ms");
        rejects(
            &["coordinator.cycle_hz=20", "coordinator.iteration_deadline_ms=50"],
            "coordinator.iteration_deadline_ms",
        );
        rejects(&["coordinator.dead_after=0"], "coordinator.dead_after");
    }
}
