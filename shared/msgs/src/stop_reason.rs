//! Why the coordinator stopped iterating best responses in a cycle.

use crate::u8_enum::u8_enum;

u8_enum! {
    /// Why IBR stopped in a cycle ([`Plan::stop_reason`](crate::Plan::stop_reason), a `u8`).
    pub enum StopReason {
        /// No agent's expected trajectory moved more than `convergence_tol_m`.
        Converged = 0 => "converged",
        /// `game.ibr_iterations` rounds were played.
        IterationLimit = 1 => "iteration-limit",
        /// The cycle budget (`cycle_budget_ms`) was spent before convergence.
        BudgetExhausted = 2 => "budget-exhausted",
        /// The cycle was abandoned (no valid state, every planner failed, shutdown).
        Aborted = 3 => "aborted",
    }
}
