//! End-to-end effects of the proposal: the 6-agent swap played offline with the prior
//! and with the adaptive proposal at several β, over seeds.

use anyhow::Context;
use brswarm_game::{Game, GameParams, Proposal, Scenario};
use serde::Serialize;

/// One (β, proposal) setting over seeds.
#[derive(Debug, Clone, Serialize)]
pub struct EffectRow {
    /// β of every agent.
    pub beta: f64,
    /// `prior` or `adaptive`.
    pub proposal: String,
    /// Samples per best response.
    pub samples: usize,
    /// Seeds played.
    pub seeds: usize,
    /// Mean travelled distance per agent (m).
    pub travelled_m: f64,
    /// Standard deviation of the per-episode mean travelled distance over seeds (m).
    pub travelled_sd_m: f64,
    /// Smallest centre distance of any pair in any episode (m).
    pub min_separation_m: f64,
    /// Episodes in which every agent reached its goal.
    pub all_reached: usize,
    /// Mean IBR iterations per cycle.
    pub ibr_iterations: f64,
    /// Share of cycles whose IBR converged.
    pub converged: f64,
}

/// Plays the 6-agent swap (defaults, `samples` per best response) for every β and
/// proposal, seeds 1..=`seeds`.
pub fn run(betas: &[f64], samples: usize, seeds: usize) -> anyhow::Result<Vec<EffectRow>> {
    let mut rows = Vec::new();
    for &beta in betas {
        for proposal in Proposal::ALL {
            let mut params = GameParams::default();
            params.proposal.kind = proposal;
            let game = Game::new(Scenario::swap(6, 6.0, 0.3, beta, samples), params).context("effects game")?;
            let (mut means, mut min_sep, mut reached, mut its, mut conv, mut cycles) =
                (Vec::new(), f64::INFINITY, 0, 0.0, 0.0, 0.0);
            for seed in 1..=seeds as u64 {
                let r = game.run_episode(seed, |_| {});
                let m = &r.metrics;
                means.push(m.agents.iter().map(|a| a.travelled_m).sum::<f64>() / m.agents.len() as f64);
                min_sep = min_sep.min(m.min_separation_m);
                reached += usize::from(m.agents.iter().all(|a| a.reached_goal));
                its += r.ibr_iterations.iter().sum::<usize>() as f64;
                conv += r.ibr_converged.iter().filter(|&&c| c).count() as f64;
                cycles += r.ibr_iterations.len() as f64;
            }
            let mean = means.iter().sum::<f64>() / means.len() as f64;
            let sd = (means.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (means.len().max(2) - 1) as f64).sqrt();
            rows.push(EffectRow {
                beta,
                proposal: proposal.as_str().into(),
                samples,
                seeds,
                travelled_m: mean,
                travelled_sd_m: sd,
                min_separation_m: min_sep,
                all_reached: reached,
                ibr_iterations: its / cycles.max(1.0),
                converged: conv / cycles.max(1.0),
            });
        }
    }
    Ok(rows)
}

/// The rows as a text table.
pub fn table(rows: &[EffectRow]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    if let Some(r) = rows.first() {
        let _ =
            writeln!(s, "end-to-end effects (6-agent swap, {} samples, seeds 1..={}, offline):", r.samples, r.seeds);
    }
    let _ = writeln!(
        s,
        "{:>6} {:>9} {:>17} {:>11} {:>12} {:>10} {:>10}",
        "beta", "proposal", "travelled m", "min sep m", "all reached", "IBR its", "converged"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:>6} {:>9} {:>10.3} ± {:<5.3} {:>11.3} {:>8}/{:<3} {:>10.2} {:>9.0}%",
            r.beta,
            r.proposal,
            r.travelled_m,
            r.travelled_sd_m,
            r.min_separation_m,
            r.all_reached,
            r.seeds,
            r.ibr_iterations,
            100.0 * r.converged
        );
    }
    s
}
