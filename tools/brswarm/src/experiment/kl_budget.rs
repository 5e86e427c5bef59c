//! `kl-budget` (beyond the paper): rationality given as an information budget.
//!
//! Every agent of a swap on a 6 m circle plays an information budget of K bits instead of
//! a β (`game.kl_bits`; `brswarm_game::kl_budget`): each best response plays the β at
//! which KL(π̂ ‖ q) of its own samples is K. Swept over K; reported per K, as mean ± sample
//! std over seeds 1..=S: the group's mean travelled distance, the mean time to goal of
//! the agents that reached it, the smallest separation over all seeds, the β each K
//! implied (mean over every agent and cycle, with its range) and the KL reached (which
//! must be K). The figure has travelled distance and the implied β against K.
//!
//! Full setting: 6 agents, K ∈ {0.5, 1, 2, 4, 6, 8} bits, 2e4 samples, 10 seeds. Quick:
//! K ∈ {0.5, 2, 8}, 5e3 samples, 2 seeds.
//!
//! # Example
//! ```
//! use brswarm::experiment::kl_budget::Settings;
//! let s = Settings::quick();
//! assert_eq!(s.jobs().len(), 3 * 2);
//! let first = &s.jobs()[0];
//! assert_eq!(first.scenario.agents[0].kl_bits, Some(0.5));
//! assert!(first.scenario.agents.iter().all(|a| a.kl_bits == Some(0.5)));
//! ```

use brswarm_game::EpisodeResult;

use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd};
use super::swap::Swap;
use super::sweep::Job;
use super::table::Table;
use crate::format::{num, sci};
use crate::plot::{self, Chart, Point, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "kl-budget";

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Agents on the circle.
    pub agents: usize,
    /// The budgets K (bits), every agent the same.
    pub budgets_bits: Vec<f64>,
    /// Samples per best response (every agent); at most log₂ of it in bits is reachable.
    pub samples: usize,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// The circle and the game parameters.
    pub swap: Swap,
}

impl Settings {
    /// The full setting: 6 agents, K ∈ {0.5, 1, 2, 4, 6, 8} bits, 2e4 samples, 10 seeds.
    pub fn full() -> Self {
        Self {
            agents: 6,
            budgets_bits: vec![0.5, 1.0, 2.0, 4.0, 6.0, 8.0],
            samples: 20_000,
            seeds: 10,
            swap: Swap::default(),
        }
    }

    /// The quick setting: K ∈ {0.5, 2, 8}, 5e3 samples, 2 seeds.
    pub fn quick() -> Self {
        Self { budgets_bits: vec![0.5, 2.0, 8.0], samples: 5_000, seeds: 2, ..Self::full() }
    }

    /// The episodes, ordered by K, then seed.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for &k in &self.budgets_bits {
            let mut scenario = self.swap.scenario(self.agents, 0.0, self.samples);
            for a in &mut scenario.agents {
                a.kl_bits = Some(k);
            }
            jobs.extend(self.swap.jobs(&scenario, self.seeds));
        }
        jobs
    }
}

/// One episode's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// The budget K (bits).
    pub kl_bits: f64,
    /// Seed.
    pub seed: u64,
    /// Mean travelled distance over the agents (m).
    pub travelled_m: f64,
    /// Mean time to goal over the agents that reached it (s; NaN when none did).
    pub time_to_goal_s: f64,
    /// Smallest centre distance between any two agents (m).
    pub min_separation_m: f64,
    /// Agents that reached their goal.
    pub reached: usize,
    /// Agents.
    pub agents: usize,
    /// The β played, mean over every agent and cycle.
    pub beta_mean: f64,
    /// The smallest β played by any agent in any cycle.
    pub beta_min: f64,
    /// The largest β played.
    pub beta_max: f64,
    /// KL reached (bits), mean over every agent and cycle.
    pub kl_reached_bits: f64,
    /// The largest |KL reached − K| / K of any best response committed.
    pub kl_worst_error: f64,
}

impl EpisodeRow {
    /// The figures of `result`, an episode of `job`.
    pub fn of(job: &Job, result: &EpisodeResult) -> Self {
        let m = &result.metrics;
        let k = job.scenario.agents[0].kl_bits.unwrap_or(0.0);
        let played: Vec<[f64; 2]> = result.rationality.iter().flatten().copied().collect();
        let reached: Vec<f64> = m.agents.iter().filter_map(|a| a.time_to_goal_s).collect();
        Self {
            kl_bits: k,
            seed: job.seed,
            travelled_m: stats::mean(m.agents.iter().map(|a| a.travelled_m)),
            time_to_goal_s: if reached.is_empty() { f64::NAN } else { stats::mean(reached.iter().copied()) },
            min_separation_m: m.min_separation_m,
            reached: m.agents.iter().filter(|a| a.reached_goal).count(),
            agents: m.agents.len(),
            beta_mean: stats::mean(played.iter().map(|r| r[0])),
            beta_min: stats::min(played.iter().map(|r| r[0])),
            beta_max: stats::max(played.iter().map(|r| r[0])),
            kl_reached_bits: stats::mean(played.iter().map(|r| r[1])),
            kl_worst_error: stats::max(played.iter().map(|r| (r[1] - k).abs() / k.max(1e-12))),
        }
    }
}

/// One K over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The budget K (bits).
    pub kl_bits: f64,
    /// Mean travelled distance (m).
    pub travelled: MeanStd,
    /// Mean time to goal of the agents that reached it (s).
    pub time_to_goal: MeanStd,
    /// Smallest separation over all seeds (m).
    pub min_separation_m: f64,
    /// The β implied, mean over seeds of the episode means.
    pub beta: MeanStd,
    /// The smallest and largest β played in any cycle of any seed.
    pub beta_range: (f64, f64),
    /// KL reached (bits), mean over seeds.
    pub kl_reached_bits: f64,
    /// The largest relative KL error of any committed best response.
    pub kl_worst_error: f64,
    /// Agents that reached their goal, summed over seeds.
    pub reached: usize,
    /// Agent-episodes.
    pub agent_episodes: usize,
}

/// Groups episode rows by K in first-seen order.
pub fn aggregate(episodes: &[EpisodeRow]) -> Vec<Row> {
    stats::distinct(episodes.iter().map(|e| e.kl_bits))
        .into_iter()
        .map(|k| {
            let g: Vec<&EpisodeRow> = episodes.iter().filter(|e| e.kl_bits == k).collect();
            let of = |f: &dyn Fn(&EpisodeRow) -> f64| {
                MeanStd::of(&g.iter().map(|e| f(e)).filter(|x| x.is_finite()).collect::<Vec<_>>())
            };
            Row {
                kl_bits: k,
                travelled: of(&|e| e.travelled_m),
                time_to_goal: of(&|e| e.time_to_goal_s),
                min_separation_m: stats::min(g.iter().map(|e| e.min_separation_m)),
                beta: of(&|e| e.beta_mean),
                beta_range: (stats::min(g.iter().map(|e| e.beta_min)), stats::max(g.iter().map(|e| e.beta_max))),
                kl_reached_bits: stats::mean(g.iter().map(|e| e.kl_reached_bits)),
                kl_worst_error: stats::max(g.iter().map(|e| e.kl_worst_error)),
                reached: g.iter().map(|e| e.reached).sum(),
                agent_episodes: g.iter().map(|e| e.agents).sum(),
            }
        })
        .collect()
}

/// The markdown/terminal table.
pub fn table(rows: &[Row]) -> Table {
    let mut t = Table::new([
        "K (bits)",
        "β implied",
        "β range",
        "KL reached (bits)",
        "worst KL error",
        "travelled (m)",
        "time to goal (s)",
        "min sep (m)",
        "reached",
    ]);
    for r in rows {
        t.push([
            num(r.kl_bits, 2),
            format!("{} ± {}", sci(r.beta.mean), sci(r.beta.std)),
            format!("{} … {}", sci(r.beta_range.0), sci(r.beta_range.1)),
            format!("{:.3}", r.kl_reached_bits),
            format!("{:.2} %", 100.0 * r.kl_worst_error),
            r.travelled.to_string(),
            if r.time_to_goal.n == 0 { "– (none reached)".into() } else { r.time_to_goal.to_string() },
            format!("{:.3}", r.min_separation_m),
            format!("{}/{}", r.reached, r.agent_episodes),
        ]);
    }
    t
}

/// The figure's data as CSV columns.
pub fn csv(rows: &[Row], settings: &Settings) -> Table {
    let mut t = Table::new([
        "kl_bits",
        "agents",
        "samples",
        "seeds",
        "beta_mean",
        "beta_std",
        "beta_min",
        "beta_max",
        "kl_reached_bits",
        "kl_worst_error",
        "travelled_mean_m",
        "travelled_std_m",
        "time_to_goal_mean_s",
        "time_to_goal_std_s",
        "min_separation_m",
        "reached_fraction",
    ]);
    for r in rows {
        t.push([
            r.kl_bits.to_string(),
            settings.agents.to_string(),
            settings.samples.to_string(),
            r.travelled.n.to_string(),
            num(r.beta.mean, 6),
            num(r.beta.std, 6),
            num(r.beta_range.0, 6),
            num(r.beta_range.1, 6),
            num(r.kl_reached_bits, 4),
            num(r.kl_worst_error, 6),
            num(r.travelled.mean, 4),
            num(r.travelled.std, 4),
            num(r.time_to_goal.mean, 4),
            num(r.time_to_goal.std, 4),
            num(r.min_separation_m, 4),
            num(r.reached as f64 / r.agent_episodes.max(1) as f64, 4),
        ]);
    }
    t
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t = Table::new([
        "kl_bits",
        "seed",
        "beta_mean",
        "beta_min",
        "beta_max",
        "kl_reached_bits",
        "kl_worst_error",
        "travelled_m",
        "time_to_goal_s",
        "min_separation_m",
        "reached",
    ]);
    for e in episodes {
        t.push([
            e.kl_bits.to_string(),
            e.seed.to_string(),
            num(e.beta_mean, 6),
            num(e.beta_min, 6),
            num(e.beta_max, 6),
            num(e.kl_reached_bits, 4),
            num(e.kl_worst_error, 6),
            num(e.travelled_m, 4),
            num(e.time_to_goal_s, 4),
            num(e.min_separation_m, 4),
            e.reached.to_string(),
        ]);
    }
    t
}

/// Findings, as measured: whether every budget was met, and how β and the outcome move with K.
pub fn checks(rows: &[Row], settings: &Settings) -> Vec<String> {
    let mut notes = Vec::new();
    let reachable = (settings.samples as f64).log2();
    let worst = stats::max(rows.iter().filter(|r| r.kl_bits < reachable).map(|r| r.kl_worst_error));
    notes.push(format!(
        "Every committed best response met its budget within {:.2} % (K < log₂ N = {reachable:.1} bits).",
        100.0 * worst
    ));
    let rising = rows.windows(2).all(|w| w[1].beta.mean > w[0].beta.mean);
    if let (Some(lo), Some(hi)) = (rows.first(), rows.last()) {
        notes.push(format!(
            "β implied {} from {} at K = {} bits to {} at K = {} bits; travelled {:.2} → {:.2} m, \
             min separation {:.3} → {:.3} m.",
            if rising { "rises with K" } else { "does not rise monotonically with K" },
            sci(lo.beta.mean),
            num(lo.kl_bits, 2),
            sci(hi.beta.mean),
            num(hi.kl_bits, 2),
            lo.travelled.mean,
            hi.travelled.mean,
            lo.min_separation_m,
            hi.min_separation_m
        ));
    }
    notes
}

fn figure(rows: &[Row], settings: &Settings) -> Vec<Chart> {
    let title = format!("{} agents, N = {}", settings.agents, sci(settings.samples as f64));
    let mut travel = Chart::new(format!("{title}: travelled"), "K (bits)", "mean travelled distance (m)");
    travel.series.push(
        Series::line("travelled", plot::color(0))
            .with_points(rows.iter().map(|r| Point::with_err(r.kl_bits, r.travelled.mean, r.travelled.std))),
    );
    let mut beta = Chart::new(format!("{title}: β implied"), "K (bits)", "β (mean ± std over seeds)");
    beta.series.push(
        Series::line("β implied", plot::color(1))
            .with_points(rows.iter().map(|r| Point::with_err(r.kl_bits, r.beta.mean, r.beta.std))),
    );
    vec![travel, beta]
}

impl Experiment for Settings {
    setting_items!(full, seeds);
    type Label = ();

    fn plan(&self) -> anyhow::Result<Vec<((), Job)>> {
        Ok(self.jobs().into_iter().map(|j| ((), j)).collect())
    }

    /// The table by K, the checks, the figure and `kl-budget-episodes.csv`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<()>) -> anyhow::Result<Analysis> {
        let episodes: Vec<EpisodeRow> = outcome.map(|_, j, r, _| EpisodeRow::of(j, r));
        let rows = aggregate(&episodes);
        Ok(Analysis {
            title: "kl-budget: rationality as an information budget (beyond the paper)".into(),
            intro: vec![
                format!(
                    "Setting `{}`: swap on a {} m circle at {} m altitude, {} agents, every one on an information \
                     budget K ∈ {{{}}} bits instead of a β (`game.kl_bits`); N = {} samples per best response; \
                     seeds 1..={}. {}.",
                    ctx.setting,
                    self.swap.diameter_m,
                    self.swap.altitude_m,
                    self.agents,
                    self.budgets_bits.iter().map(|k| num(*k, 2)).collect::<Vec<_>>().join(", "),
                    sci(self.samples as f64),
                    self.seeds,
                    describe_params(&self.swap.params)
                ),
                "Each best response plays the β at which KL(π̂ ‖ q) of its own samples is K. `β implied` is the \
                 mean over seeds of each episode's mean β (every agent, every cycle's committed strategy), ± std \
                 over seeds; `β range` the smallest and largest β any committed strategy played; `worst KL \
                 error` the largest |KL − K| / K of any committed strategy; `travelled` the mean over agents, ± \
                 std over seeds; `time to goal` over the agents that reached it; `min sep` the smallest centre \
                 distance over all seeds."
                    .into(),
            ],
            table_markdown: table(&rows).to_markdown(),
            notes_heading: "Findings (as measured)".into(),
            notes: checks(&rows, self),
            timing_note: None,
            csv: csv(&rows, self),
            figure: Figure::new(
                figure(&rows, self),
                2,
                (640, 480),
                "mean travelled distance and the β each budget implied, against K",
            ),
            extras: vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(kl_bits: f64, seed: u64, beta: f64, travelled: f64) -> EpisodeRow {
        EpisodeRow {
            kl_bits,
            seed,
            travelled_m: travelled,
            time_to_goal_s: 9.0,
            min_separation_m: 0.5 + seed as f64,
            reached: 6,
            agents: 6,
            beta_mean: beta,
            beta_min: beta / 2.0,
            beta_max: beta * 2.0,
            kl_reached_bits: kl_bits,
            kl_worst_error: 1e-4,
        }
    }

    #[test]
    fn aggregates_by_budget_and_says_whether_beta_rises() {
        let eps = vec![ep(1.0, 1, 0.02, 7.0), ep(1.0, 2, 0.04, 7.2), ep(4.0, 1, 0.1, 6.5), ep(4.0, 2, 0.1, 6.5)];
        let rows = aggregate(&eps);
        assert_eq!(rows.len(), 2);
        assert!((rows[0].beta.mean - 0.03).abs() < 1e-12);
        assert_eq!(rows[0].beta_range, (0.01, 0.08));
        assert_eq!((rows[0].min_separation_m, rows[0].reached, rows[0].agent_episodes), (1.5, 12, 12));
        let notes = checks(&rows, &Settings::quick());
        assert!(notes[0].contains("within 0.01 %"), "{notes:?}");
        assert!(notes[1].contains("rises with K"), "{notes:?}");
        let t = table(&rows).to_markdown();
        assert!(t.contains("| 1.00"), "{t}");
    }

    #[test]
    fn an_episode_row_reads_the_beta_played_from_the_result() {
        let s = Settings { agents: 2, budgets_bits: vec![2.0], samples: 3000, seeds: 1, ..Settings::quick() };
        let mut job = s.jobs().remove(0);
        job.params.steps = 3;
        let game = brswarm_game::Game::new(job.scenario.clone(), job.params.clone()).expect("valid game");
        let result = game.run_episode(job.seed, |_| {});
        let e = EpisodeRow::of(&job, &result);
        assert_eq!(result.rationality.len(), 3);
        assert!(e.beta_min > 0.0 && e.beta_min <= e.beta_mean && e.beta_mean <= e.beta_max, "{e:?}");
        assert!((e.kl_reached_bits - 2.0).abs() < 0.01, "{e:?}");
        assert!(e.kl_worst_error < 5e-3, "{e:?}");
    }
}
