//! The estimator's error against N: RMSE of the expected action sequence of one best
//! response against a high-sample prior reference, per estimator (sampling scheme ×
//! proposal).

use anyhow::Context;
use brswarm_game::{
    BestResponseInput, Game, GameParams, Profile, Proposal, ProposalParams, Sampling, Scenario, StreamKey,
};
use nalgebra::Vector3;
use serde::Serialize;

/// One estimator of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Estimator {
    /// Prior proposal, a sampling scheme.
    Prior(#[serde(serialize_with = "ser_sampling")] Sampling),
    /// Adaptive proposal centred on the previous iteration's strategy: an adaptive best
    /// response at the same N (another seed), itself centred on the straight line.
    Adaptive,
    /// Adaptive proposal centred on the straight line to the goal (what the first
    /// iteration of the first cycle sees).
    AdaptiveCold,
}

fn ser_sampling<S: serde::Serializer>(s: &Sampling, ser: S) -> Result<S::Ok, S::Error> {
    ser.serialize_str(s.as_str())
}

impl Estimator {
    /// Every estimator of the study.
    pub const ALL: [Estimator; 5] = [
        Estimator::Prior(Sampling::Iid),
        Estimator::Prior(Sampling::Antithetic),
        Estimator::Prior(Sampling::Rqmc),
        Estimator::Adaptive,
        Estimator::AdaptiveCold,
    ];

    /// Table name.
    pub fn name(&self) -> String {
        match self {
            Self::Prior(Sampling::Iid) => "prior".into(),
            Self::Prior(s) => format!("prior-{}", s.as_str()),
            Self::Adaptive => "adaptive".into(),
            Self::AdaptiveCold => "adaptive-cold".into(),
        }
    }
}

/// RMSE of one estimator at one N.
#[derive(Debug, Clone, Serialize)]
pub struct VarianceRow {
    /// Estimator (`prior`, `prior-antithetic`, `prior-rqmc`, `adaptive`, `adaptive-cold`).
    pub estimator: String,
    /// Samples per best response.
    pub samples: usize,
    /// √(mean over repetitions of (1/H)·Σ_k ‖â_k − a_k‖²) against the reference (m/s).
    pub rmse_mps: f64,
    /// Mean effective sample size.
    pub ess: f64,
}

/// RMSE ≈ c/√N fitted per estimator, and the samples that reach given accuracies.
#[derive(Debug, Clone, Serialize)]
pub struct VarianceFit {
    /// Estimator.
    pub estimator: String,
    /// c in RMSE ≈ c/√N (m/s), geometric mean of RMSE·√N over the rows.
    pub c_mps: f64,
    /// (accuracy in m/s, samples needed = (c/accuracy)²), derived from the fit.
    pub samples_for: Vec<(f64, f64)>,
}

/// The whole variance study at one β.
#[derive(Debug, Clone, Serialize)]
pub struct VarianceReport {
    /// Rationality of the studied agent.
    pub beta: f64,
    /// What was estimated.
    pub setting: String,
    /// Samples of the reference (prior, iid).
    pub reference_samples: usize,
    /// Repetitions (seeds) per point.
    pub reps: usize,
    /// Every measured point.
    pub rows: Vec<VarianceRow>,
    /// The fits.
    pub fits: Vec<VarianceFit>,
}

impl VarianceReport {
    /// The measured RMSE of `estimator` at `samples`, if measured.
    pub fn rmse(&self, estimator: Estimator, samples: usize) -> Option<f64> {
        let name = estimator.name();
        self.rows.iter().find(|r| r.estimator == name && r.samples == samples).map(|r| r.rmse_mps)
    }

    /// The fitted c of `estimator`.
    pub fn c(&self, estimator: Estimator) -> Option<f64> {
        let name = estimator.name();
        self.fits.iter().find(|f| f.estimator == name).map(|f| f.c_mps)
    }
}

/// The fixed part of the studied best response.
struct Setup<'a> {
    start: Vector3<f64>,
    goal: Vector3<f64>,
    beta: f64,
    others: &'a [&'a [Vector3<f64>]],
}

impl<'a> Setup<'a> {
    fn input<'b>(&'b self, samples: usize, seed: u64, previous: &'b [Vector3<f64>]) -> BestResponseInput<'b> {
        BestResponseInput {
            start: self.start,
            goal: self.goal,
            beta: self.beta,
            samples,
            others: self.others,
            key: StreamKey { seed, agent: 0, cycle: 0, iteration: 0 },
            previous,
            kl_bits: None,
        }
    }
}

/// Accuracies for which the needed samples are reported (m/s).
pub const ACCURACIES_MPS: [f64; 3] = [0.05, 0.02, 0.01];

/// Measures RMSE at every N of `ns` with `reps` seeds against a `reference_samples`
/// prior reference, for every estimator: agent 0 of the default 6-agent swap
/// (rationality `beta`, H = 10) against the others' straight-line plans of cycle 0 (the
/// penalty is active).
pub fn run(beta: f64, reference_samples: usize, ns: &[usize], reps: usize) -> anyhow::Result<VarianceReport> {
    let base = Game::new(Scenario::swap(6, 6.0, 0.3, 0.1, 1), GameParams::default()).context("variance game")?;
    let starts: Vec<_> = base.scenario.agents.iter().map(|a| a.start).collect();
    let goals: Vec<_> = base.scenario.agents.iter().map(|a| a.goal).collect();
    let h = base.params.horizon;
    let profile = Profile::straight_to_goals(&starts, &goals, h, base.params.dt_s, 1.0);
    let others = profile.others(0);
    let straight = profile.actions[0].clone();
    let setup = Setup { start: starts[0], goal: goals[0], beta, others: &others };
    let game_with = |sampling: Sampling, proposal: Proposal| {
        let mut params = GameParams { sampling, ..base.params.clone() };
        params.proposal = ProposalParams { kind: proposal, ..ProposalParams::default() };
        Game::new(base.scenario.clone(), params).context("variance game")
    };
    let reference = game_with(Sampling::Iid, Proposal::Prior)?
        .sampler()
        .best_response(&setup.input(reference_samples, 0xC0FFEE, &[]))
        .actions;
    let err2 =
        |a: &[Vector3<f64>]| a.iter().zip(&reference).map(|(x, y)| (x - y).norm_squared()).sum::<f64>() / h as f64;
    let mut rows = Vec::new();
    let mut fits = Vec::new();
    for est in Estimator::ALL {
        let game = match est {
            Estimator::Prior(s) => game_with(s, Proposal::Prior)?,
            Estimator::Adaptive | Estimator::AdaptiveCold => game_with(Sampling::Iid, Proposal::Adaptive)?,
        };
        let mut log_c = Vec::new();
        for &n in ns {
            let (mut se, mut ess) = (0.0, 0.0);
            for r in 0..reps as u64 {
                let previous = match est {
                    Estimator::Adaptive => {
                        game.sampler().best_response(&setup.input(n, 500_000 + r, &straight)).actions
                    }
                    Estimator::AdaptiveCold => straight.clone(),
                    Estimator::Prior(_) => Vec::new(),
                };
                let s = game.sampler().best_response(&setup.input(n, 1000 + r, &previous));
                se += err2(&s.actions);
                ess += s.ess;
            }
            let rmse = (se / reps as f64).sqrt();
            log_c.push((rmse * (n as f64).sqrt()).ln());
            rows.push(VarianceRow { estimator: est.name(), samples: n, rmse_mps: rmse, ess: ess / reps as f64 });
        }
        let c = (log_c.iter().sum::<f64>() / log_c.len().max(1) as f64).exp();
        fits.push(VarianceFit {
            estimator: est.name(),
            c_mps: c,
            samples_for: ACCURACIES_MPS.iter().map(|&e| (e, (c / e).powi(2))).collect(),
        });
    }
    Ok(VarianceReport {
        beta,
        setting: format!("agent 0 of the 6-agent swap, beta {beta}, H = {h}, others' straight lines (cycle 0)"),
        reference_samples,
        reps,
        rows,
        fits,
    })
}

impl VarianceReport {
    /// The study as a text table: one row per N, RMSE and ESS per estimator.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "estimator error at beta {} (RMSE m/s of the expected action sequence vs a {:.0e}-sample prior reference, {} seeds; {}):",
            self.beta, self.reference_samples as f64, self.reps, self.setting
        );
        let names: Vec<String> = Estimator::ALL.iter().map(Estimator::name).collect();
        let _ = write!(s, "{:>9}", "N");
        for n in &names {
            let _ = write!(s, " {:>16} {:>7}", format!("{n} RMSE"), "ESS");
        }
        let _ = writeln!(s);
        let mut ns: Vec<usize> = self.rows.iter().map(|r| r.samples).collect();
        ns.sort_unstable();
        ns.dedup();
        for n in ns {
            let _ = write!(s, "{:>9.0e}", n as f64);
            for name in &names {
                match self.rows.iter().find(|r| &r.estimator == name && r.samples == n) {
                    Some(r) => {
                        let _ = write!(s, " {:>16.5} {:>7.1}", r.rmse_mps, r.ess);
                    }
                    None => {
                        let _ = write!(s, " {:>16} {:>7}", "-", "-");
                    }
                }
            }
            let _ = writeln!(s);
        }
        for f in &self.fits {
            let need: Vec<String> = f.samples_for.iter().map(|(e, n)| format!("{e} m/s: N = {n:.1e}")).collect();
            let _ = writeln!(s, "  {:>16}: RMSE = {:.3}/sqrt(N) m/s (fit); {}", f.estimator, f.c_mps, need.join(", "));
        }
        s
    }
}
