//! `convergence` (paper Fig. 3b): samples needed to converge against β, for 4, 6 and
//! 8 agents.
//!
//! The paper does not say how it measured convergence. Our definition: for every
//! (agents, β) sweep K over a log grid K_1 < … < K_m and take D(K), the group's mean
//! travelled distance averaged over seeds. The **samples needed to converge** are the
//! smallest K_j from which the curve stays within a relative tolerance (2 %) of its
//! value at the largest K: |D(K_l) − D(K_m)| ≤ 0.02 · D(K_m) for every l ≥ j
//! ([`samples_to_converge`]). When only K_m itself qualifies, the curve has not
//! visibly settled inside the grid and K_m is a lower bound (marked `≥`, hollow in the
//! figure).
//!
//! Paper setting: β ∈ {0.01, 0.05, 0.1}, K ∈ {1e2, 3e2, 1e3, 3e3, 1e4, 3e4, 1e5, 5e5},
//! 50 runs. Quick: β ∈ {0.05, 0.1}, K ∈ {1e2, 3e2, 1e3, 3e3, 1e4}, 2 seeds, full
//! episodes (T = 80).
//!
//! # Example
//! ```
//! use brswarm::experiment::convergence::samples_to_converge;
//! let k = [100, 300, 1000, 3000];
//! // 7.0 and 6.5 are more than 2 % from 6.30; 6.35 and 6.30 are within.
//! assert_eq!(samples_to_converge(&k, &[7.0, 6.5, 6.35, 6.30], 0.02), Some((1000, false)));
//! // only the last point qualifies: a lower bound
//! assert_eq!(samples_to_converge(&k, &[7.0, 6.5, 6.6, 6.30], 0.02), Some((3000, true)));
//! ```

use brswarm_game::EpisodeResult;

use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd};
use super::swap::Swap;
use super::sweep::Job;
use super::table::Table;
use crate::format::{num, sci};
use crate::plot::{self, Chart, Point, Scale, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "convergence";

/// The convergence rule: the smallest `samples[j]` from which every `values[l]`
/// (l ≥ j) lies within `tolerance` (relative) of the last value, and whether that is
/// only the last grid point (a lower bound). `None` for empty input or a non-finite
/// last value.
pub fn samples_to_converge(samples: &[usize], values: &[f64], tolerance: f64) -> Option<(usize, bool)> {
    let n = samples.len().min(values.len());
    let last = *values.get(n.checked_sub(1)?)?;
    if !last.is_finite() {
        return None;
    }
    let within = |v: f64| (v - last).abs() <= tolerance * last.abs();
    let mut j = n - 1;
    while j > 0 && within(values[j - 1]) {
        j -= 1;
    }
    Some((samples[j], j == n - 1 && n > 1))
}

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Swap sizes.
    pub agents: Vec<usize>,
    /// Rationality levels (all agents alike).
    pub betas: Vec<f64>,
    /// The K grid, ascending.
    pub samples: Vec<usize>,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// Relative tolerance of the convergence rule. Default 0.02.
    pub tolerance: f64,
    /// The circle and the game parameters.
    pub swap: Swap,
}

impl Settings {
    /// The paper's setting (our grid; the paper does not give one), 50 runs.
    pub fn paper() -> Self {
        Self {
            agents: vec![4, 6, 8],
            betas: vec![0.01, 0.05, 0.1],
            samples: vec![100, 300, 1_000, 3_000, 10_000, 30_000, 100_000, 500_000],
            seeds: 50,
            tolerance: 0.02,
            swap: Swap::default(),
        }
    }

    /// The quick setting.
    pub fn quick() -> Self {
        Self { betas: vec![0.05, 0.1], samples: vec![100, 300, 1_000, 3_000, 10_000], seeds: 2, ..Self::paper() }
    }

    /// The episodes, ordered by agents, β, K, seed.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for &n in &self.agents {
            for &beta in &self.betas {
                for &k in &self.samples {
                    jobs.extend(self.swap.jobs(&self.swap.scenario(n, beta, k), self.seeds));
                }
            }
        }
        jobs
    }
}

/// One episode's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// Agents.
    pub agents: usize,
    /// β.
    pub beta: f64,
    /// K.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// Mean travelled distance over agents (m).
    pub group_travelled_m: f64,
    /// Smallest separation (m).
    pub min_separation_m: f64,
}

impl EpisodeRow {
    /// The figures of `result`, an episode of `job`.
    pub fn of(job: &Job, result: &EpisodeResult) -> Self {
        let m = &result.metrics;
        Self {
            agents: job.scenario.len(),
            beta: job.scenario.agents[0].beta,
            samples: job.scenario.agents[0].samples,
            seed: job.seed,
            group_travelled_m: stats::mean(m.agents.iter().map(|a| a.travelled_m)),
            min_separation_m: m.min_separation_m,
        }
    }
}

/// One (agents, β) curve over the K grid and its convergence point.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Agents.
    pub agents: usize,
    /// β.
    pub beta: f64,
    /// D(K) per grid point, over seeds.
    pub values: Vec<MeanStd>,
    /// Samples needed to converge, and whether it is a lower bound (the largest K).
    pub converged: Option<(usize, bool)>,
}

/// The curves of every (agents, β), in settings order.
pub fn curves(episodes: &[EpisodeRow], settings: &Settings) -> Vec<Curve> {
    let mut out = Vec::new();
    for &agents in &settings.agents {
        for &beta in &settings.betas {
            let values: Vec<MeanStd> = settings
                .samples
                .iter()
                .map(|&k| {
                    let v: Vec<f64> = episodes
                        .iter()
                        .filter(|e| e.agents == agents && e.beta == beta && e.samples == k)
                        .map(|e| e.group_travelled_m)
                        .collect();
                    MeanStd::of(&v)
                })
                .collect();
            let means: Vec<f64> = values.iter().map(|m| m.mean).collect();
            let converged = samples_to_converge(&settings.samples, &means, settings.tolerance);
            out.push(Curve { agents, beta, values, converged });
        }
    }
    out
}

fn converged_cell(c: &Curve) -> String {
    match c.converged {
        Some((k, true)) => format!("≥ {}", sci(k as f64)),
        Some((k, false)) => sci(k as f64),
        None => "–".into(),
    }
}

/// The table: one row per (agents, β), D(K) for every K, and the convergence point.
pub fn table(curves: &[Curve], settings: &Settings) -> Table {
    let mut headers: Vec<String> = vec!["agents".into(), "β".into()];
    headers.extend(settings.samples.iter().map(|k| format!("D(K = {}) (m)", sci(*k as f64))));
    headers.push(format!("K to converge ({} %)", settings.tolerance * 100.0));
    let mut t = Table::new(headers);
    for c in curves {
        let mut row = vec![c.agents.to_string(), sci(c.beta)];
        row.extend(c.values.iter().map(|v| v.to_string()));
        row.push(converged_cell(c));
        t.push(row);
    }
    t
}

/// Checks against the paper's Fig. 3b claims, as measured.
pub fn checks(curves: &[Curve], settings: &Settings) -> Vec<String> {
    let k = |c: &Curve| c.converged.map_or(f64::NAN, |(k, _)| k as f64);
    let mut notes = Vec::new();
    let bounds = curves.iter().filter(|c| matches!(c.converged, Some((_, true)))).count();
    notes.push(format!(
        "{bounds} of {} curves converge only at the largest K (lower bounds): the grid or the seeds are too few \
         to resolve them.",
        curves.len()
    ));
    // (neighbours whose convergence point does not fall, neighbours), within groups
    let rising = |groups: Vec<Vec<&Curve>>| {
        let pairs: Vec<(f64, f64)> = groups.iter().flat_map(|g| g.windows(2).map(|w| (k(w[0]), k(w[1])))).collect();
        (pairs.iter().filter(|(a, b)| b >= a).count(), pairs.len())
    };
    let (beta_up, beta_pairs) =
        rising(settings.agents.iter().map(|&n| curves.iter().filter(|c| c.agents == n).collect()).collect());
    notes.push(format!(
        "Larger β needs at least as many samples: {beta_up} of {beta_pairs} neighbouring β pairs (paper: generally yes)."
    ));
    let (agents_up, agents_pairs) =
        rising(settings.betas.iter().map(|&b| curves.iter().filter(|c| c.beta == b).collect()).collect());
    notes.push(format!(
        "More agents need at least as many samples: {agents_up} of {agents_pairs} neighbouring agent-count pairs \
         (paper: yes)."
    ));
    notes
}

fn figures(curves: &[Curve], settings: &Settings) -> [Chart; 2] {
    let mut conv = Chart::new(
        format!(
            "samples to converge: D within {} % of D at K = {} (hollow: lower bound)",
            settings.tolerance * 100.0,
            sci(settings.samples.last().copied().unwrap_or(0) as f64)
        ),
        "β",
        "samples K",
    );
    conv.y_scale = Scale::Log;
    // room above the largest K for the legend
    let k_lo = settings.samples.first().copied().unwrap_or(1) as f64;
    let k_hi = settings.samples.last().copied().unwrap_or(1) as f64;
    conv.y_range = Some((k_lo / 1.5, k_hi * 6.0));
    conv.legend = Some(plotters::chart::SeriesLabelPosition::UpperLeft);
    let mut d = Chart::new("group travelled distance D(K)", "samples K per best response", "D (m)");
    d.x_scale = Scale::Log;
    for (i, &n) in settings.agents.iter().enumerate() {
        let g: Vec<&Curve> = curves.iter().filter(|c| c.agents == n).collect();
        let pts = g.iter().filter_map(|c| {
            let (k, bound) = c.converged?;
            Some(Point { x: c.beta, y: k as f64, err: 0.0, open: bound })
        });
        conv.series.push(Series::line(format!("{n} agents"), plot::color(i)).with_points(pts));
        for (j, c) in g.iter().enumerate() {
            let mut s = Series::line(format!("{n} agents, β = {}", sci(c.beta)), plot::color(i)).with_points(
                settings.samples.iter().zip(&c.values).map(|(&k, v)| Point::with_err(k as f64, v.mean, v.std)),
            );
            s.dashed = j % 2 == 1;
            d.series.push(s);
        }
    }
    [conv, d]
}

fn csv(curves: &[Curve], settings: &Settings) -> Table {
    let mut t = Table::new([
        "agents",
        "beta",
        "samples_to_converge",
        "lower_bound",
        "tolerance",
        "largest_samples",
        "travelled_at_largest_mean_m",
        "seeds",
    ]);
    for c in curves {
        let last = c.values.last().copied().unwrap_or(MeanStd { mean: f64::NAN, std: f64::NAN, n: 0 });
        t.push([
            c.agents.to_string(),
            c.beta.to_string(),
            c.converged.map(|(k, _)| k.to_string()).unwrap_or_default(),
            c.converged.map(|(_, b)| b.to_string()).unwrap_or_default(),
            settings.tolerance.to_string(),
            settings.samples.last().map(|k| k.to_string()).unwrap_or_default(),
            num(last.mean, 4),
            last.n.to_string(),
        ]);
    }
    t
}

fn curves_csv(curves: &[Curve], settings: &Settings) -> Table {
    let mut t = Table::new(["agents", "beta", "samples", "travelled_mean_m", "travelled_std_m", "seeds"]);
    for c in curves {
        for (k, v) in settings.samples.iter().zip(&c.values) {
            t.push([
                c.agents.to_string(),
                c.beta.to_string(),
                k.to_string(),
                num(v.mean, 4),
                num(v.std, 4),
                v.n.to_string(),
            ]);
        }
    }
    t
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t = Table::new(["agents", "beta", "samples", "seed", "group_travelled_m", "min_separation_m"]);
    for e in episodes {
        t.push([
            e.agents.to_string(),
            e.beta.to_string(),
            e.samples.to_string(),
            e.seed.to_string(),
            num(e.group_travelled_m, 4),
            num(e.min_separation_m, 4),
        ]);
    }
    t
}

impl Experiment for Settings {
    setting_items!(swap paper);

    /// The curves and their convergence points, the checks, the two-panel figure,
    /// `convergence-curves.csv` and `convergence-episodes.csv`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<()>) -> anyhow::Result<Analysis> {
        let episodes: Vec<EpisodeRow> = outcome.map(|_, j, r, _| EpisodeRow::of(j, r));
        let curves = curves(&episodes, self);
        Ok(Analysis {
            title: "convergence: samples needed to converge against β (paper Fig. 3b)".into(),
            intro: vec![
                format!(
                    "Setting `{}`: swap on a {} m circle at {} m altitude with {} agents; every agent with the same \
                     β ∈ {{{}}}; K ∈ {{{}}} samples per best response; seeds 1..={}. {}.",
                    ctx.setting,
                    self.swap.diameter_m,
                    self.swap.altitude_m,
                    self.agents.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", "),
                    self.betas.iter().map(|b| sci(*b)).collect::<Vec<_>>().join(", "),
                    self.samples.iter().map(|k| sci(*k as f64)).collect::<Vec<_>>().join(", "),
                    self.seeds,
                    describe_params(&self.swap.params)
                ),
                format!(
                    "**Definition.** D(K) is the group's mean travelled distance, averaged over seeds (cells: mean ± \
                     sample std). The samples needed to converge are the smallest K of the grid from which D stays \
                     within {} % of D at the largest K (|D(K') − D(K_max)| ≤ {} · D(K_max) for every K' ≥ K). \
                     `≥ K_max` means only the largest K qualifies: a lower bound. The rule compares seed means, so \
                     it is only as sharp as the seed spread allows.",
                    self.tolerance * 100.0,
                    self.tolerance
                ),
            ],
            table_markdown: table(&curves, self).to_markdown(),
            notes_heading: "Checks (as measured)".into(),
            notes: checks(&curves, self),
            timing_note: None,
            csv: csv(&curves, self),
            figure: Figure::new(
                figures(&curves, self).into(),
                2,
                (720, 540),
                "samples to converge against β, and the D(K) curves",
            ),
            extras: vec![
                Extra::Csv { suffix: "-curves.csv", table: curves_csv(&curves, self) },
                Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) },
            ],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_takes_the_first_point_of_the_settled_tail() {
        let k = [1, 2, 3, 4, 5];
        // within at 2, out at 3, within after: the tail starts at 4
        assert_eq!(samples_to_converge(&k, &[6.0, 6.31, 6.6, 6.29, 6.3], 0.02), Some((4, false)));
        // all within: the first K
        assert_eq!(samples_to_converge(&k, &[6.3; 5], 0.02), Some((1, false)));
        // the boundary counts as within
        assert_eq!(samples_to_converge(&[1, 2], &[102.0, 100.0], 0.02), Some((1, false)));
        assert_eq!(samples_to_converge(&[1, 2], &[102.1, 100.0], 0.02), Some((2, true)));
    }

    #[test]
    fn rule_edge_cases() {
        assert_eq!(samples_to_converge(&[], &[], 0.02), None);
        assert_eq!(samples_to_converge(&[1, 2], &[1.0, f64::NAN], 0.02), None);
        // a single grid point is its own convergence point, not a bound
        assert_eq!(samples_to_converge(&[7], &[6.0], 0.02), Some((7, false)));
    }

    #[test]
    fn curves_and_table() {
        let settings =
            Settings { agents: vec![4], betas: vec![0.1], samples: vec![100, 1000], seeds: 2, ..Settings::quick() };
        let eps: Vec<EpisodeRow> = [(100, 1, 7.0), (100, 2, 7.2), (1000, 1, 6.3), (1000, 2, 6.3)]
            .into_iter()
            .map(|(samples, seed, d)| EpisodeRow {
                agents: 4,
                beta: 0.1,
                samples,
                seed,
                group_travelled_m: d,
                min_separation_m: 1.0,
            })
            .collect();
        let c = curves(&eps, &settings);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].converged, Some((1000, true)));
        let t = table(&c, &settings);
        assert_eq!(t.rows[0], vec!["4", "0.1", "7.10 ± 0.14", "6.30 ± 0.00", "≥ 1e3"]);
        assert_eq!(t.headers.last().map(String::as_str), Some("K to converge (2 %)"));
    }
}
