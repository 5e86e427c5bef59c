//! `samples-tradeoff` (R3, paper Fig. 3a): performance against computation for
//! several rationality levels.
//!
//! A 6-agent swap (6 m circle, 0.3 m altitude), every agent with the same β and the
//! same sample budget K. Reported per (β, K): the group's mean travelled distance,
//! mean ± sample std over seeds. The reference of `docs/architecture.md`, "Results the defaults reproduce": at K = 1e2 a larger β
//! travels farther, at K = 1e5 less (the curves cross near K = 1e4).
//!
//! Paper setting: K ∈ {1e2, 1e3, 1e4, 1e5, 5e5}, β ∈ {0.01, 0.05, 0.1}, 50 runs.
//! Quick: K ∈ {1e2, 1e3, 1e4}, β ∈ {0.05, 0.1}, 3 seeds.
//!
//! # Example
//! ```
//! use brswarm::experiment::samples_tradeoff::Settings;
//! let s = Settings::quick();
//! assert_eq!(s.samples, vec![100, 1000, 10_000]);
//! assert_eq!(s.jobs().len(), 2 * 3 * 3);
//! ```

use brswarm_game::EpisodeResult;

use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd, clearly_nonzero};
use super::swap::Swap;
use super::sweep::Job;
use super::table::Table;
use crate::format::{num, sci};
use crate::plot::{self, Chart, Point, Scale, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "samples-tradeoff";

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Agents in the swap.
    pub agents: usize,
    /// Rationality levels (all agents alike).
    pub betas: Vec<f64>,
    /// Sample budgets K per best response, ascending.
    pub samples: Vec<usize>,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// The circle and the game parameters.
    pub swap: Swap,
}

impl Settings {
    /// The paper's setting (K up to 5e5, 50 runs).
    pub fn paper() -> Self {
        Self {
            agents: 6,
            betas: vec![0.01, 0.05, 0.1],
            samples: vec![100, 1_000, 10_000, 100_000, 500_000],
            seeds: 50,
            swap: Swap::default(),
        }
    }

    /// The quick setting.
    pub fn quick() -> Self {
        Self { betas: vec![0.05, 0.1], samples: vec![100, 1_000, 10_000], seeds: 3, ..Self::paper() }
    }

    /// The episodes, ordered by β, K, seed.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for &beta in &self.betas {
            for &k in &self.samples {
                jobs.extend(self.swap.jobs(&self.swap.scenario(self.agents, beta, k), self.seeds));
            }
        }
        jobs
    }
}

/// One episode's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// β of every agent.
    pub beta: f64,
    /// K of every agent.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// Mean travelled distance over agents (m).
    pub group_travelled_m: f64,
    /// Smallest separation (m).
    pub min_separation_m: f64,
    /// (step, pair) below the safety distance.
    pub collisions: usize,
    /// Agents that reached their goal.
    pub reached: usize,
    /// Agents.
    pub agents: usize,
}

impl EpisodeRow {
    /// The figures of `result`, an episode of `job`.
    pub fn of(job: &Job, result: &EpisodeResult) -> Self {
        let m = &result.metrics;
        Self {
            beta: job.scenario.agents[0].beta,
            samples: job.scenario.agents[0].samples,
            seed: job.seed,
            group_travelled_m: stats::mean(m.agents.iter().map(|a| a.travelled_m)),
            min_separation_m: m.min_separation_m,
            collisions: m.collisions,
            reached: m.agents.iter().filter(|a| a.reached_goal).count(),
            agents: m.agents.len(),
        }
    }
}

/// One (β, K) over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// β.
    pub beta: f64,
    /// K.
    pub samples: usize,
    /// Group mean travelled distance (m).
    pub group_travelled: MeanStd,
    /// Smallest separation over seeds (m).
    pub min_separation_m: f64,
    /// Collisions summed over seeds.
    pub collisions: usize,
    /// Agents that reached their goal, summed over seeds.
    pub reached: usize,
    /// Agent-episodes.
    pub agent_episodes: usize,
}

/// Groups episode rows by (β, K) in first-seen order.
pub fn aggregate(episodes: &[EpisodeRow]) -> Vec<Row> {
    stats::distinct(episodes.iter().map(|e| (e.beta, e.samples)))
        .into_iter()
        .map(|(beta, samples)| {
            let g: Vec<&EpisodeRow> = episodes.iter().filter(|e| (e.beta, e.samples) == (beta, samples)).collect();
            Row {
                beta,
                samples,
                group_travelled: MeanStd::of(&g.iter().map(|e| e.group_travelled_m).collect::<Vec<_>>()),
                min_separation_m: stats::min(g.iter().map(|e| e.min_separation_m)),
                collisions: g.iter().map(|e| e.collisions).sum(),
                reached: g.iter().map(|e| e.reached).sum(),
                agent_episodes: g.iter().map(|e| e.agents).sum(),
            }
        })
        .collect()
}

/// The long table: one row per (β, K).
pub fn table(rows: &[Row]) -> Table {
    let mut t = Table::new(["β", "K", "group travelled (m)", "min sep (m)", "collisions", "reached"]);
    for r in rows {
        t.push([
            sci(r.beta),
            sci(r.samples as f64),
            r.group_travelled.to_string(),
            format!("{:.3}", r.min_separation_m),
            r.collisions.to_string(),
            format!("{}/{}", r.reached, r.agent_episodes),
        ]);
    }
    t
}

/// The comparison table: one row per K, the mean for every β and the difference
/// largest β − smallest β, paired per seed.
pub fn comparison(episodes: &[EpisodeRow], settings: &Settings) -> Table {
    let (Some(&lo), Some(&hi)) = (settings.betas.first(), settings.betas.last()) else { return Table::default() };
    let mut headers: Vec<String> = vec!["K".into()];
    headers.extend(settings.betas.iter().map(|b| format!("β = {}", sci(*b))));
    headers.push(format!("β {} − β {} (m)", sci(hi), sci(lo)));
    let mut t = Table::new(headers);
    for &k in &settings.samples {
        let value = |beta: f64, seed: u64| {
            episodes.iter().find(|e| e.beta == beta && e.samples == k && e.seed == seed).map(|e| e.group_travelled_m)
        };
        let mut row = vec![sci(k as f64)];
        for &b in &settings.betas {
            let v: Vec<f64> = (1..=settings.seeds as u64).filter_map(|s| value(b, s)).collect();
            row.push(format!("{:.2}", stats::mean(v)));
        }
        let d: Vec<f64> = (1..=settings.seeds as u64).filter_map(|s| Some(value(hi, s)? - value(lo, s)?)).collect();
        row.push(MeanStd::of(&d).to_string());
        t.push(row);
    }
    t
}

/// Checks against R3 (`docs/architecture.md`, "Results the defaults reproduce"), as measured.
pub fn checks(episodes: &[EpisodeRow], settings: &Settings) -> Vec<String> {
    let (Some(&lo), Some(&hi)) = (settings.betas.first(), settings.betas.last()) else { return Vec::new() };
    if settings.betas.len() < 2 {
        return Vec::new();
    }
    let diff = |k: usize| {
        let value = |beta: f64, seed: u64| {
            episodes.iter().find(|e| e.beta == beta && e.samples == k && e.seed == seed).map(|e| e.group_travelled_m)
        };
        MeanStd::of(
            &(1..=settings.seeds as u64).filter_map(|s| Some(value(hi, s)? - value(lo, s)?)).collect::<Vec<_>>(),
        )
    };
    let verdict = |d: &MeanStd, want_positive: bool| {
        let right = (d.mean > 0.0) == want_positive;
        match (right, clearly_nonzero(d.mean, d.std, d.n)) {
            (true, true) => "yes",
            (true, false) => "same sign, not significant at 95 %",
            (false, true) => "no (opposite, clearly)",
            (false, false) => "no (opposite sign, not significant at 95 %)",
        }
    };
    let mut notes = Vec::new();
    if let (Some(&k0), Some(&k1)) = (settings.samples.first(), settings.samples.last()) {
        let d0 = diff(k0);
        notes.push(format!(
            "K = {}: β {} − β {} = {d0:.2} m: a larger β travels farther with few samples: {}.",
            sci(k0 as f64),
            sci(hi),
            sci(lo),
            verdict(&d0, true)
        ));
        let d1 = diff(k1);
        notes.push(format!(
            "K = {}: β {} − β {} = {d1:.2} m: a larger β travels less with many samples: {}.",
            sci(k1 as f64),
            sci(hi),
            sci(lo),
            verdict(&d1, false)
        ));
        let signs: Vec<String> =
            settings.samples.iter().map(|&k| format!("{}: {:+.2}", sci(k as f64), diff(k).mean)).collect();
        notes.push(format!("Difference by K: {}.", signs.join(", ")));
    }
    notes
}

fn figure(rows: &[Row], settings: &Settings) -> Chart {
    let mut c = Chart::new(
        format!("{} agents: group travelled distance vs samples", settings.agents),
        "samples K per best response",
        "group mean travelled distance (m)",
    );
    c.x_scale = Scale::Log;
    for (i, &b) in settings.betas.iter().enumerate() {
        let pts = rows
            .iter()
            .filter(|r| r.beta == b)
            .map(|r| Point::with_err(r.samples as f64, r.group_travelled.mean, r.group_travelled.std));
        c.series.push(Series::line(format!("β = {}", sci(b)), plot::color(i)).with_points(pts));
    }
    c
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t =
        Table::new(["beta", "samples", "seed", "group_travelled_m", "min_separation_m", "collisions", "reached"]);
    for e in episodes {
        t.push([
            e.beta.to_string(),
            e.samples.to_string(),
            e.seed.to_string(),
            num(e.group_travelled_m, 4),
            num(e.min_separation_m, 4),
            e.collisions.to_string(),
            e.reached.to_string(),
        ]);
    }
    t
}

fn csv(rows: &[Row], settings: &Settings) -> Table {
    let mut t = Table::new([
        "agents",
        "beta",
        "samples",
        "seeds",
        "group_travelled_mean_m",
        "group_travelled_std_m",
        "min_separation_m",
        "collisions",
        "reached_fraction",
    ]);
    for r in rows {
        t.push([
            settings.agents.to_string(),
            r.beta.to_string(),
            r.samples.to_string(),
            r.group_travelled.n.to_string(),
            num(r.group_travelled.mean, 4),
            num(r.group_travelled.std, 4),
            num(r.min_separation_m, 4),
            r.collisions.to_string(),
            num(r.reached as f64 / r.agent_episodes.max(1) as f64, 4),
        ]);
    }
    t
}

impl Experiment for Settings {
    setting_items!(swap paper);

    /// The tables by (β, K) and by K, the R3 checks, the figure and
    /// `samples-tradeoff-episodes.csv`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<()>) -> anyhow::Result<Analysis> {
        let episodes: Vec<EpisodeRow> = outcome.map(|_, j, r, _| EpisodeRow::of(j, r));
        let rows = aggregate(&episodes);
        Ok(Analysis {
            title: "samples-tradeoff: performance against computation (R3, paper Fig. 3a)".into(),
            intro: vec![
                format!(
                    "Setting `{}`: {}-agent swap on a {} m circle at {} m altitude, every agent with the same β ∈ \
                     {{{}}} and K ∈ {{{}}} samples per best response; seeds 1..={}. {}.",
                    ctx.setting,
                    self.agents,
                    self.swap.diameter_m,
                    self.swap.altitude_m,
                    self.betas.iter().map(|b| sci(*b)).collect::<Vec<_>>().join(", "),
                    self.samples.iter().map(|k| sci(*k as f64)).collect::<Vec<_>>().join(", "),
                    self.seeds,
                    describe_params(&self.swap.params)
                ),
                "`group travelled` is the agents' mean travelled distance per episode, then mean ± sample std over \
                 seeds. The second table compares the βs per K; the difference is paired per seed."
                    .into(),
            ],
            table_markdown: format!("{}\n{}", table(&rows).to_markdown(), comparison(&episodes, self).to_markdown()),
            notes_heading: "Checks (R3, as measured)".into(),
            notes: checks(&episodes, self),
            timing_note: None,
            csv: csv(&rows, self),
            figure: Figure::new(
                vec![figure(&rows, self)],
                1,
                (800, 560),
                "group travelled distance against samples, one line per β",
            ),
            extras: vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(beta: f64, samples: usize, seed: u64, d: f64) -> EpisodeRow {
        EpisodeRow {
            beta,
            samples,
            seed,
            group_travelled_m: d,
            min_separation_m: 1.0,
            collisions: 0,
            reached: 6,
            agents: 6,
        }
    }

    #[test]
    fn comparison_pairs_seeds_and_checks_the_crossing() {
        let settings = Settings { betas: vec![0.05, 0.1], samples: vec![100, 10_000], seeds: 2, ..Settings::quick() };
        let eps = vec![
            ep(0.05, 100, 1, 6.8),
            ep(0.05, 100, 2, 6.9),
            ep(0.05, 10_000, 1, 6.3),
            ep(0.05, 10_000, 2, 6.3),
            ep(0.1, 100, 1, 7.3),
            ep(0.1, 100, 2, 7.4),
            ep(0.1, 10_000, 1, 6.2),
            ep(0.1, 10_000, 2, 6.2),
        ];
        let t = comparison(&eps, &settings);
        assert_eq!(t.headers, vec!["K", "β = 0.05", "β = 0.1", "β 0.1 − β 0.05 (m)"]);
        assert_eq!(t.rows[0], vec!["1e2", "6.85", "7.35", "0.50 ± 0.00"]);
        let notes = checks(&eps, &settings);
        assert!(notes[0].contains("farther with few samples: yes"), "{notes:?}");
        assert!(notes[1].contains("less with many samples: yes"), "{notes:?}");
        let rows = aggregate(&eps);
        assert_eq!(rows.len(), 4);
        assert!((rows[0].group_travelled.mean - 6.85).abs() < 1e-12);
    }
}
