//! `--resim CYCLE:ITER:AGENT`: recompute one recorded best response and compare bit for bit.
//!
//! A planner's answer depends only on the round (snapshot and profile) and the stream key
//! (run seed, agent, cycle, iteration), and is identical for any thread count. So the
//! recorded round and the recorded config and seed give back the recorded strategy exactly,
//! through the planner's own code ([`brswarm_planner::Planner::respond`]).

use std::fmt::Write as _;

use anyhow::{Context, bail};
use brswarm_msgs::{IbrRound, IbrStrategy};
use brswarm_planner::{Planner, PlannerOptions};

use super::RunFile;

/// Which best response to recompute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ResimKey {
    /// Cycle (plan) index.
    pub cycle: u64,
    /// IBR iteration within the cycle.
    pub iteration: u32,
    /// Responding agent (0-based).
    pub agent: u32,
}

impl ResimKey {
    /// Parses `CYCLE:ITER:AGENT`, e.g. `12:0:3`.
    ///
    /// ```
    /// use brswarm::analyze::resim::ResimKey;
    /// assert_eq!(ResimKey::parse("12:0:3").unwrap(), ResimKey { cycle: 12, iteration: 0, agent: 3 });
    /// assert!(ResimKey::parse("12:0").is_err());
    /// ```
    pub fn parse(s: &str) -> anyhow::Result<Self> {
        let parts: Vec<&str> = s.split(':').collect();
        let [c, i, a] = parts.as_slice() else {
            bail!("--resim {s:?}: expected CYCLE:ITER:AGENT, e.g. 12:0:3");
        };
        let field = |v: &str, what: &str| -> anyhow::Result<u64> {
            v.trim().parse().with_context(|| format!("--resim {s:?}: {what} {v:?} is not a non-negative integer"))
        };
        Ok(Self {
            cycle: field(c, "CYCLE")?,
            iteration: u32::try_from(field(i, "ITER")?).context("ITER too large")?,
            agent: u32::try_from(field(a, "AGENT")?).context("AGENT too large")?,
        })
    }
}

/// One compared quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// What (e.g. `actions`).
    pub what: &'static str,
    /// Values compared.
    pub values: usize,
    /// Values whose bits differ.
    pub differing: usize,
    /// Largest absolute difference.
    pub max_abs_diff: f64,
}

/// The outcome of one re-simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct ResimReport {
    /// The key.
    pub key: ResimKey,
    /// Per quantity.
    pub comparisons: Vec<Comparison>,
    /// Wall time of the recomputation, ms.
    pub compute_ms: f64,
    /// The β (1/utility units) the recorded reply predicted each other agent at, per agent
    /// id (`agent.<i>.others_beta`; NaN: at its budget), or empty when it took the others'
    /// plans as announced.
    pub others_beta: Vec<f64>,
}

impl ResimReport {
    /// True when every value is bit-identical.
    pub fn identical(&self) -> bool {
        self.comparisons.iter().all(|c| c.differing == 0)
    }

    /// A printable table.
    pub fn table(&self) -> String {
        let k = self.key;
        let mut s = format!(
            "resim cycle {} iteration {} agent {}: {} ({:.1} ms)\n",
            k.cycle,
            k.iteration,
            k.agent,
            if self.identical() { "bit-identical" } else { "DIFFERENT" },
            self.compute_ms
        );
        if !self.others_beta.is_empty() {
            let b: Vec<String> = self.others_beta.iter().map(|b| format!("{b:.4}")).collect();
            let _ = writeln!(s, "  predicted the others at β = [{}]", b.join(", "));
        }
        for c in &self.comparisons {
            let _ = writeln!(
                s,
                "  {:<10} {:>4} values, {:>4} differ, max |Δ| {:.3e}",
                c.what, c.values, c.differing, c.max_abs_diff
            );
        }
        s
    }
}

fn compare(what: &'static str, a: &[f64], b: &[f64]) -> Comparison {
    let differing = a.iter().zip(b).filter(|(x, y)| x.to_bits() != y.to_bits()).count() + a.len().abs_diff(b.len());
    let max_abs_diff = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    Comparison { what, values: a.len().max(b.len()), differing, max_abs_diff }
}

/// Recomputes the best response `key` of `run` and compares it with the recorded one.
pub fn resim(run: &RunFile, key: ResimKey) -> anyhow::Result<ResimReport> {
    let mut found: Option<IbrStrategy> = None;
    let mut seen = 0usize;
    run.strategies(|t| {
        seen += 1;
        let s = t.value;
        if s.header.cycle == key.cycle && s.iteration == key.iteration && s.agent == key.agent {
            found = Some(s);
            return Ok(false);
        }
        Ok(true)
    })?;
    let recorded = found.with_context(|| {
        format!(
            "no recorded ibr/strategy of agent {} for cycle {} iteration {} ({seen} strategies recorded)",
            key.agent, key.cycle, key.iteration
        )
    })?;
    let mut round: Option<IbrRound> = None;
    run.rounds(|r| {
        let v = r.value;
        if v.header.cycle == key.cycle && v.iteration == key.iteration && v.should_respond(key.agent as usize) {
            round = Some(v);
            return Ok(false);
        }
        Ok(true)
    })?;
    let round = round.with_context(|| {
        format!("no recorded ibr/round asking agent {} in cycle {} iteration {}", key.agent, key.cycle, key.iteration)
    })?;
    let game = run.config.game()?;
    let planner = Planner::from_game(game, run.config.seed(), key.agent as usize, PlannerOptions::default())?;
    let started = std::time::Instant::now();
    // an agent that predicted the others did so at the β its reply recorded
    let assumed = planner.assumed_in(&recorded);
    let again = planner.respond_assuming(&round, assumed.as_deref())?;
    let compute_ms = started.elapsed().as_secs_f64() * 1e3;
    let h = recorded.horizon_steps();
    let flat = |x: &[[f64; 3]]| x.iter().flatten().copied().collect::<Vec<f64>>();
    let comparisons = vec![
        compare(
            "actions",
            &flat(&recorded.actions.actions[..h]),
            &flat(&again.actions.actions[..again.horizon_steps()]),
        ),
        compare(
            "trajectory",
            &flat(&recorded.trajectory.points[..h]),
            &flat(&again.trajectory.points[..again.horizon_steps()]),
        ),
        compare("ess", &[recorded.ess], &[again.ess]),
        compare("kl_bits", &[recorded.kl_bits], &[again.kl_bits]),
        compare("log_z", &[recorded.log_z], &[again.log_z]),
        compare("samples", &[recorded.samples as f64], &[again.samples as f64]),
        compare("beta", &[recorded.beta], &[again.beta]),
        compare("others_beta", &recorded.others_beta, &again.others_beta),
    ];
    let n = run.config.agent_count().min(recorded.others_beta.len());
    let others_beta = if assumed.is_some() { recorded.others_beta[..n].to_vec() } else { Vec::new() };
    Ok(ResimReport { key, comparisons, compute_ms, others_beta })
}
