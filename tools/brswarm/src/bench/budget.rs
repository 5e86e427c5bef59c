//! What an information budget costs: one best response on K bits (utilities recorded, β
//! solved, the same samples re-weighted) against the same best response at a fixed β, on
//! one thread (`brswarm_game::kl_budget`, `docs/sampler.md`, "Information budget").

use brswarm_game::BestResponseInput;
use serde::{Deserialize, Serialize};

use super::clock::best_of;

/// One budget's cost and result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BudgetFigure {
    /// Agents of the swap (the answering agent is agent 0).
    pub agents: usize,
    /// Horizon H (steps).
    pub horizon: usize,
    /// Samples N.
    pub samples: usize,
    /// The budget K (bits).
    pub kl_bits: f64,
    /// The β it implied.
    pub beta: f64,
    /// KL reached (bits).
    pub kl_reached_bits: f64,
    /// One best response at that fixed β, thread CPU ms (best of the reps).
    pub fixed_ms: f64,
    /// The same on the budget, thread CPU ms (best of the reps).
    pub budget_ms: f64,
}

/// Measures budgets `bits` for agent 0 of an `agents`-agent swap, H = `horizon`, N =
/// `samples`, best of `reps`.
pub fn run(
    agents: usize,
    horizon: usize,
    samples: usize,
    bits: &[f64],
    reps: usize,
) -> anyhow::Result<Vec<BudgetFigure>> {
    let game = super::swap_game(agents, samples, horizon, brswarm_game::Sampling::Iid)?;
    let profile = super::straight_profile(&game, horizon);
    let others = profile.others(0);
    let sampler = game.sampler();
    let mut out = Vec::new();
    for &k in bits {
        let budget = BestResponseInput { kl_bits: Some(k), ..super::agent0_input(&game, &profile, &others, samples) };
        let s = sampler.best_response_serial(&budget);
        let fixed = BestResponseInput { beta: s.beta, kl_bits: None, ..budget };
        let t_budget = best_of(reps, || {
            std::hint::black_box(sampler.best_response_serial(&budget));
        });
        let t_fixed = best_of(reps, || {
            std::hint::black_box(sampler.best_response_serial(&fixed));
        });
        out.push(BudgetFigure {
            agents,
            horizon,
            samples,
            kl_bits: k,
            beta: s.beta,
            kl_reached_bits: s.kl_bits,
            fixed_ms: t_fixed.thread_cpu_s * 1e3,
            budget_ms: t_budget.thread_cpu_s * 1e3,
        });
    }
    Ok(out)
}

/// The figures as text.
pub fn table(rows: &[BudgetFigure]) -> String {
    use std::fmt::Write;
    let mut s = String::from(
        "information budget (one best response on one thread, thread CPU ms, best of the reps; measured):\n",
    );
    let _ = writeln!(
        s,
        "{:>6} {:>3} {:>8} {:>6} {:>10} {:>10} {:>10} {:>10} {:>7}",
        "agents", "H", "N", "K bits", "β implied", "KL bits", "fixed ms", "budget ms", "ratio"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:>6} {:>3} {:>8} {:>6} {:>10.4} {:>10.4} {:>10.3} {:>10.3} {:>7.2}",
            r.agents,
            r.horizon,
            r.samples,
            r.kl_bits,
            r.beta,
            r.kl_reached_bits,
            r.fixed_ms,
            r.budget_ms,
            r.budget_ms / r.fixed_ms.max(1e-9)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_budget_is_met_and_timed() {
        let rows = run(4, 10, 4096, &[2.0], 1).expect("runs");
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert!((r.kl_reached_bits - 2.0).abs() < 0.01, "{r:?}");
        assert!(r.beta > 0.0 && r.fixed_ms > 0.0 && r.budget_ms > 0.0, "{r:?}");
        assert!(table(&rows).contains("β implied"));
    }
}
