//! The estimator's error against N: RMSE of the expected action sequence of one best
//! response against a high-sample reference, per sampling scheme.

use anyhow::Context;
use brswarm_game::{BestResponseInput, Game, GameParams, Profile, Sampling, Scenario, StreamKey};
use nalgebra::Vector3;
use serde::Serialize;

/// RMSE of one scheme at one N.
#[derive(Debug, Clone, Serialize)]
pub struct VarianceRow {
    /// Sampling scheme (`iid`, `antithetic`, `rqmc`).
    pub sampling: String,
    /// Samples per best response.
    pub samples: usize,
    /// √(mean over repetitions of (1/H)·Σ_k ‖â_k − a_k‖²) against the reference (m/s).
    pub rmse_mps: f64,
    /// Mean effective sample size.
    pub ess: f64,
}

/// RMSE ≈ c/√N fitted per scheme, and the samples that reach given accuracies.
#[derive(Debug, Clone, Serialize)]
pub struct VarianceFit {
    /// Sampling scheme.
    pub sampling: String,
    /// c in RMSE ≈ c/√N (m/s), geometric mean of RMSE·√N over the rows.
    pub c_mps: f64,
    /// (accuracy in m/s, samples needed = (c/accuracy)²).
    pub samples_for: Vec<(f64, f64)>,
}

/// The whole variance study.
#[derive(Debug, Clone, Serialize)]
pub struct VarianceReport {
    /// What was estimated.
    pub setting: String,
    /// Samples of the reference (iid).
    pub reference_samples: usize,
    /// Repetitions (seeds) per point.
    pub reps: usize,
    /// Every measured point.
    pub rows: Vec<VarianceRow>,
    /// The fits.
    pub fits: Vec<VarianceFit>,
}

/// Accuracies for which the needed samples are reported (m/s).
pub const ACCURACIES_MPS: [f64; 3] = [0.05, 0.02, 0.01];

/// Measures RMSE at every N of `ns` with `reps` seeds against a `reference_samples` iid
/// reference, for every sampling scheme: agent 0 of the default 6-agent swap (rationality
/// `beta`, H = 10) against the others' straight-line plans of cycle 0 (the penalty is active).
pub fn run(beta: f64, reference_samples: usize, ns: &[usize], reps: usize) -> anyhow::Result<VarianceReport> {
    let base = Game::new(Scenario::swap(6, 6.0, 0.3, 0.1, 1), GameParams::default()).context("variance game")?;
    let starts: Vec<_> = base.scenario.agents.iter().map(|a| a.start).collect();
    let goals: Vec<_> = base.scenario.agents.iter().map(|a| a.goal).collect();
    let h = base.params.horizon;
    let profile = Profile::straight_to_goals(&starts, &goals, h, base.params.dt_s, 1.0);
    let others = profile.others(0);
    let input = |samples: usize, seed: u64| BestResponseInput {
        start: starts[0],
        goal: goals[0],
        beta,
        samples,
        others: &others,
        key: StreamKey { seed, agent: 0, cycle: 0, iteration: 0 },
        previous: &[],
    };
    let game_with = |sampling: Sampling| {
        Game::new(base.scenario.clone(), GameParams { sampling, ..base.params.clone() }).context("variance game")
    };
    let reference = game_with(Sampling::Iid)?.sampler().best_response(&input(reference_samples, 0xC0FFEE)).actions;
    let err2 =
        |a: &[Vector3<f64>]| a.iter().zip(&reference).map(|(x, y)| (x - y).norm_squared()).sum::<f64>() / h as f64;
    let mut rows = Vec::new();
    let mut fits = Vec::new();
    for sampling in Sampling::ALL {
        let game = game_with(sampling)?;
        let mut log_c = Vec::new();
        for &n in ns {
            let (mut se, mut ess) = (0.0, 0.0);
            for r in 0..reps {
                let s = game.sampler().best_response(&input(n, 1000 + r as u64));
                se += err2(&s.actions);
                ess += s.ess;
            }
            let rmse = (se / reps as f64).sqrt();
            log_c.push((rmse * (n as f64).sqrt()).ln());
            rows.push(VarianceRow {
                sampling: sampling.as_str().into(),
                samples: n,
                rmse_mps: rmse,
                ess: ess / reps as f64,
            });
        }
        let c = (log_c.iter().sum::<f64>() / log_c.len().max(1) as f64).exp();
        fits.push(VarianceFit {
            sampling: sampling.as_str().into(),
            c_mps: c,
            samples_for: ACCURACIES_MPS.iter().map(|&e| (e, (c / e).powi(2))).collect(),
        });
    }
    Ok(VarianceReport {
        setting: format!("agent 0 of the 6-agent swap, beta {beta}, H = {h}, others' straight lines (cycle 0)"),
        reference_samples,
        reps,
        rows,
        fits,
    })
}

impl VarianceReport {
    /// The study as a text table.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "estimator error (RMSE of the expected action sequence vs a {:.0e}-sample iid reference, {} seeds; {}):",
            self.reference_samples as f64, self.reps, self.setting
        );
        let _ = writeln!(s, "{:>11} {:>9} {:>12} {:>10}", "sampling", "N", "RMSE m/s", "ESS");
        for r in &self.rows {
            let _ = writeln!(s, "{:>11} {:>9.0e} {:>12.5} {:>10.1}", r.sampling, r.samples as f64, r.rmse_mps, r.ess);
        }
        for f in &self.fits {
            let need: Vec<String> = f.samples_for.iter().map(|(e, n)| format!("{e} m/s: N = {:.1e}", n)).collect();
            let _ = writeln!(s, "  {:>10}: RMSE = {:.3}/sqrt(N) m/s; {}", f.sampling, f.c_mps, need.join(", "));
        }
        s
    }
}
