//! `beta-estimate` (beyond the paper): estimating another agent's β online, and what
//! planning against the estimate costs the ego.
//!
//! A swap on a 6 m circle: agent 1 (the target) plays a true β ∈ {0.01, 0.05, 0.13}, every
//! other agent β = 0.05. The ego (agent 0) predicts every other agent as a best response of
//! its own (`agent.0.others_beta`), at their true β (`known`) or at the β it estimates
//! online from the plans they announce (`estimated`; `brswarm_game::beta_estimate`);
//! `announced` (the paper's IBR: the others' own plans) is the reference. Reported: the
//! ego's estimate of the target against time (error |ln β̂ − ln β| and the estimate, mean
//! over seeds), and per mode the ego's travelled distance, time to goal and smallest
//! separation.
//!
//! Full setting: 6 agents, 2e4 samples, 4096 samples per prediction, 10 seeds. Quick: 4
//! agents, 2000 samples, 512 per prediction, 20 steps, truths {0.01, 0.13}, 1 seed.
//!
//! # Example
//! ```
//! use brswarm::experiment::beta_estimate::Settings;
//! use brswarm_game::OthersBeta;
//! let s = Settings::quick();
//! let jobs = s.jobs();
//! assert_eq!(jobs.len(), 2 * 3); // truths × modes × seeds
//! assert_eq!(jobs[0].0, (0.01, OthersBeta::Announced));
//! assert_eq!(jobs[0].1.scenario.agents[1].beta, 0.01);
//! assert_eq!(jobs[2].1.scenario.agents[0].others_beta, OthersBeta::Estimated);
//! ```

use brswarm_game::{EpisodeResult, OthersBeta};

use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd};
use super::swap::Swap;
use super::sweep::Job;
use super::table::Table;
use crate::format::{num, sci};
use crate::plot::{self, Chart, Point, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "beta-estimate";

/// The ego (agent 0) and the target (agent 1).
pub const EGO: usize = 0;
/// The agent whose β is varied and estimated.
pub const TARGET: usize = 1;

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Agents on the circle.
    pub agents: usize,
    /// The target's true β values.
    pub truths: Vec<f64>,
    /// β of every other agent (the ego too).
    pub others_beta: f64,
    /// How the ego models the others.
    pub modes: Vec<OthersBeta>,
    /// Samples per best response (every agent).
    pub samples: usize,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// The circle and the game parameters (`params.others` the ego's predictions).
    pub swap: Swap,
}

impl Settings {
    /// The full setting: 6 agents, truths {0.01, 0.05, 0.13}, 2e4 samples, 10 seeds.
    pub fn full() -> Self {
        Self {
            agents: 6,
            truths: vec![0.01, 0.05, 0.13],
            others_beta: 0.05,
            modes: OthersBeta::ALL.to_vec(),
            samples: 20_000,
            seeds: 10,
            swap: Swap::default(),
        }
    }

    /// The quick setting: 4 agents, truths {0.01, 0.13}, 2000 samples (512 per
    /// prediction), 20 steps, 1 seed.
    pub fn quick() -> Self {
        let mut swap = Swap::default();
        swap.params.steps = 20;
        swap.params.others.samples = 512;
        Self { agents: 4, truths: vec![0.01, 0.13], samples: 2000, seeds: 1, swap, ..Self::full() }
    }

    /// The episodes with their (truth, mode), ordered by truth, then mode, then seed.
    pub fn jobs(&self) -> Vec<((f64, OthersBeta), Job)> {
        let mut jobs = Vec::new();
        for &truth in &self.truths {
            for &mode in &self.modes {
                let mut scenario = self.swap.scenario(self.agents, self.others_beta, self.samples);
                scenario.agents[TARGET].beta = truth;
                scenario.agents[EGO].others_beta = mode;
                jobs.extend(self.swap.jobs(&scenario, self.seeds).map(|j| ((truth, mode), j)));
            }
        }
        jobs
    }
}

/// One episode's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// The target's true β.
    pub truth: f64,
    /// How the ego modelled the others.
    pub mode: OthersBeta,
    /// Seed.
    pub seed: u64,
    /// The ego's estimate of the target's β when it planned each cycle (empty unless
    /// estimating).
    pub estimates: Vec<f64>,
    /// The ego's travelled distance (m).
    pub ego_travelled_m: f64,
    /// The ego's time to goal (s; NaN when it did not arrive).
    pub ego_time_to_goal_s: f64,
    /// The ego's smallest distance to any other agent (m).
    pub ego_min_separation_m: f64,
    /// The smallest distance between any two agents (m).
    pub min_separation_m: f64,
    /// Agents that reached their goal.
    pub reached: usize,
    /// Agents.
    pub agents: usize,
}

impl EpisodeRow {
    /// The figures of `result`, an episode of `job` with label `(truth, mode)`.
    pub fn of(truth: f64, mode: OthersBeta, job: &Job, result: &EpisodeResult) -> Self {
        let m = &result.metrics;
        let ego = &m.agents[EGO];
        Self {
            truth,
            mode,
            seed: job.seed,
            estimates: result
                .others_beta
                .iter()
                .filter_map(|cycle| cycle.get(EGO).and_then(|e| e.get(TARGET)).copied())
                .filter(|_| mode == OthersBeta::Estimated)
                .collect(),
            ego_travelled_m: ego.travelled_m,
            ego_time_to_goal_s: ego.time_to_goal_s.unwrap_or(f64::NAN),
            ego_min_separation_m: ego.min_separation_m,
            min_separation_m: m.min_separation_m,
            reached: m.agents.iter().filter(|a| a.reached_goal).count(),
            agents: m.agents.len(),
        }
    }
}

/// The cycles the estimate-against-time table shows (those within the episode, and its last).
pub const SHOWN_CYCLES: [usize; 9] = [0, 1, 2, 5, 10, 20, 40, 60, 79];

/// The estimate of one truth against time, over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateRow {
    /// The target's true β.
    pub truth: f64,
    /// Per shown cycle: the cycle, |ln β̂ − ln β| over seeds, and the geometric mean
    /// estimate.
    pub at: Vec<(usize, MeanStd, f64)>,
}

/// The estimate tables, one row per truth (estimating episodes only).
pub fn estimates(episodes: &[EpisodeRow]) -> Vec<EstimateRow> {
    stats::distinct(episodes.iter().map(|e| e.truth))
        .into_iter()
        .filter_map(|truth| {
            let g: Vec<&EpisodeRow> = episodes
                .iter()
                .filter(|e| e.truth == truth && e.mode == OthersBeta::Estimated && !e.estimates.is_empty())
                .collect();
            let cycles = g.iter().map(|e| e.estimates.len()).min()?;
            let mut shown: Vec<usize> = SHOWN_CYCLES.iter().copied().filter(|&c| c < cycles).collect();
            if shown.last() != Some(&(cycles - 1)) {
                shown.push(cycles - 1);
            }
            let at = shown
                .into_iter()
                .map(|c| {
                    let errs: Vec<f64> = g.iter().map(|e| (e.estimates[c].ln() - truth.ln()).abs()).collect();
                    let geo = stats::mean(g.iter().map(|e| e.estimates[c].ln())).exp();
                    (c, MeanStd::of(&errs), geo)
                })
                .collect();
            Some(EstimateRow { truth, at })
        })
        .collect()
}

/// One (truth, mode) over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct OutcomeRow {
    /// The target's true β.
    pub truth: f64,
    /// How the ego modelled the others.
    pub mode: OthersBeta,
    /// The ego's travelled distance (m).
    pub ego_travelled: MeanStd,
    /// The ego's time to goal over the seeds it arrived (s).
    pub ego_time_to_goal: MeanStd,
    /// The ego's smallest separation over all seeds (m).
    pub ego_min_separation_m: f64,
    /// The smallest separation of any pair over all seeds (m).
    pub min_separation_m: f64,
    /// Agents that reached their goal, summed over seeds, and agent-episodes.
    pub reached: (usize, usize),
}

/// Groups episode rows by (truth, mode) in first-seen order.
pub fn outcomes(episodes: &[EpisodeRow]) -> Vec<OutcomeRow> {
    stats::distinct(episodes.iter().map(|e| (e.truth, e.mode)))
        .into_iter()
        .map(|(truth, mode)| {
            let g: Vec<&EpisodeRow> = episodes.iter().filter(|e| e.truth == truth && e.mode == mode).collect();
            let of = |f: &dyn Fn(&EpisodeRow) -> f64| {
                MeanStd::of(&g.iter().map(|e| f(e)).filter(|x| x.is_finite()).collect::<Vec<_>>())
            };
            OutcomeRow {
                truth,
                mode,
                ego_travelled: of(&|e| e.ego_travelled_m),
                ego_time_to_goal: of(&|e| e.ego_time_to_goal_s),
                ego_min_separation_m: stats::min(g.iter().map(|e| e.ego_min_separation_m)),
                min_separation_m: stats::min(g.iter().map(|e| e.min_separation_m)),
                reached: (g.iter().map(|e| e.reached).sum(), g.iter().map(|e| e.agents).sum()),
            }
        })
        .collect()
}

/// The estimate-against-time table.
pub fn estimate_table(rows: &[EstimateRow]) -> Table {
    let mut t = Table::new(["true β", "cycle", "time (s)", "β̂ (geometric mean)", "|ln β̂ − ln β|"]);
    for r in rows {
        for (c, err, geo) in &r.at {
            t.push([
                num(r.truth, 3),
                c.to_string(),
                format!("{:.1}", *c as f64 * 0.2),
                sci(*geo),
                format!("{:.2} ± {:.2}", err.mean, err.std),
            ]);
        }
    }
    t
}

/// The ego-outcome table.
pub fn outcome_table(rows: &[OutcomeRow]) -> Table {
    let mut t = Table::new([
        "true β",
        "ego's model",
        "ego travelled (m)",
        "ego time to goal (s)",
        "ego min sep (m)",
        "min sep (m)",
        "reached",
    ]);
    for r in rows {
        t.push([
            num(r.truth, 3),
            r.mode.as_str().to_string(),
            r.ego_travelled.to_string(),
            if r.ego_time_to_goal.n == 0 { "– (not reached)".into() } else { r.ego_time_to_goal.to_string() },
            format!("{:.3}", r.ego_min_separation_m),
            format!("{:.3}", r.min_separation_m),
            format!("{}/{}", r.reached.0, r.reached.1),
        ]);
    }
    t
}

fn csv(rows: &[EstimateRow]) -> Table {
    let mut t = Table::new(["true_beta", "cycle", "estimate_geomean", "log_error_mean", "log_error_std", "seeds"]);
    for r in rows {
        for (c, err, geo) in &r.at {
            t.push([
                r.truth.to_string(),
                c.to_string(),
                num(*geo, 6),
                num(err.mean, 4),
                num(err.std, 4),
                err.n.to_string(),
            ]);
        }
    }
    t
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t = Table::new([
        "true_beta",
        "mode",
        "seed",
        "final_estimate",
        "ego_travelled_m",
        "ego_time_to_goal_s",
        "ego_min_separation_m",
        "min_separation_m",
        "reached",
    ]);
    for e in episodes {
        t.push([
            e.truth.to_string(),
            e.mode.as_str().to_string(),
            e.seed.to_string(),
            e.estimates.last().map_or_else(String::new, |x| num(*x, 6)),
            num(e.ego_travelled_m, 4),
            num(e.ego_time_to_goal_s, 4),
            num(e.ego_min_separation_m, 4),
            num(e.min_separation_m, 4),
            e.reached.to_string(),
        ]);
    }
    t
}

/// Findings, as measured: the estimate's last error per truth, and estimated against known.
pub fn checks(est: &[EstimateRow], out: &[OutcomeRow]) -> Vec<String> {
    let mut notes = Vec::new();
    for r in est {
        if let (Some(first), Some(last)) = (r.at.first(), r.at.last()) {
            notes.push(format!(
                "True β {}: the estimate went from {} (cycle {}) to {} at cycle {} (|ln β̂ − ln β| {:.2} → {:.2}).",
                num(r.truth, 3),
                sci(first.2),
                first.0,
                sci(last.2),
                last.0,
                first.1.mean,
                last.1.mean
            ));
        }
    }
    for truth in stats::distinct(out.iter().map(|o| o.truth)) {
        let find = |m: OthersBeta| out.iter().find(|o| o.truth == truth && o.mode == m);
        if let (Some(k), Some(e)) = (find(OthersBeta::Known), find(OthersBeta::Estimated)) {
            notes.push(format!(
                "True β {}: planning against the estimate, the ego travelled {:.2} m against {:.2} m knowing β \
                 (difference {:+.2} m), smallest separation {:.3} against {:.3} m.",
                num(truth, 3),
                e.ego_travelled.mean,
                k.ego_travelled.mean,
                e.ego_travelled.mean - k.ego_travelled.mean,
                e.ego_min_separation_m,
                k.ego_min_separation_m
            ));
        }
    }
    notes
}

fn figure(rows: &[EstimateRow]) -> Vec<Chart> {
    let mut c = Chart::new("the ego's estimate of the target's β", "cycle", "|ln β̂ − ln β| (mean ± std over seeds)");
    for (k, r) in rows.iter().enumerate() {
        c.series.push(
            Series::line(format!("true β {}", num(r.truth, 3)), plot::color(k))
                .with_points(r.at.iter().map(|(cy, e, _)| Point::with_err(*cy as f64, e.mean, e.std))),
        );
    }
    vec![c]
}

impl Experiment for Settings {
    setting_items!(full, seeds);
    type Label = (f64, OthersBeta);

    fn samples_mut(&mut self) -> Option<&mut usize> {
        Some(&mut self.samples)
    }

    fn plan(&self) -> anyhow::Result<Vec<((f64, OthersBeta), Job)>> {
        Ok(self.jobs())
    }

    /// The estimate against time, the ego's outcome per mode, the figure and
    /// `beta-estimate-episodes.csv`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<(f64, OthersBeta)>) -> anyhow::Result<Analysis> {
        let episodes: Vec<EpisodeRow> = outcome.map(|&(truth, mode), j, r, _| EpisodeRow::of(truth, mode, j, r));
        let est = estimates(&episodes);
        let out = outcomes(&episodes);
        let p = &self.swap.params.others;
        Ok(Analysis {
            title: "beta-estimate: estimating another agent's β online (beyond the paper)".into(),
            intro: vec![
                format!(
                    "Setting `{}`: swap on a {} m circle at {} m altitude, {} agents; agent {TARGET} plays β ∈ {{{}}}, \
                     every other β = {}; N = {} samples per best response; seeds 1..={}. {}.",
                    ctx.setting,
                    self.swap.diameter_m,
                    self.swap.altitude_m,
                    self.agents,
                    self.truths.iter().map(|b| num(*b, 3)).collect::<Vec<_>>().join(", "),
                    num(self.others_beta, 3),
                    sci(self.samples as f64),
                    self.seeds,
                    describe_params(&self.swap.params)
                ),
                format!(
                    "The ego (agent {EGO}) plans with `agent.{EGO}.others_beta`: `announced` takes the others' own \
                     plans (the paper's IBR), `known` predicts each other as a best response of its own ({} samples) \
                     at its true β, `estimated` at the β it estimates from the plans the others commit, every cycle: \
                     a posterior over {} β values log-spaced from {} to {} (uniform in ln β), σ = {} m/s beyond both \
                     sides' Monte-Carlo error (`brswarm_game::beta_estimate`). β̂ is the posterior mean of ln β, as \
                     the ego planned with it at that cycle (cycle 0: the prior's). Errors are mean ± std over seeds; \
                     `ego min sep` and `min sep` the smallest over all seeds.",
                    p.samples,
                    p.grid.betas().len(),
                    sci(p.grid.betas()[0]),
                    sci(*p.grid.betas().last().unwrap_or(&0.0)),
                    p.sigma_mps
                ),
            ],
            table_markdown: format!("{}\n\n{}", estimate_table(&est).to_markdown(), outcome_table(&out).to_markdown()),
            notes_heading: "Findings (as measured)".into(),
            notes: checks(&est, &out),
            timing_note: None,
            csv: csv(&est),
            figure: Figure::new(
                figure(&est),
                1,
                (720, 480),
                "the ego's estimation error of the target's β against cycle",
            ),
            extras: vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(truth: f64, mode: OthersBeta, seed: u64, estimates: Vec<f64>, travelled: f64) -> EpisodeRow {
        EpisodeRow {
            truth,
            mode,
            seed,
            estimates,
            ego_travelled_m: travelled,
            ego_time_to_goal_s: 10.0,
            ego_min_separation_m: 0.6,
            min_separation_m: 0.5,
            reached: 4,
            agents: 4,
        }
    }

    #[test]
    fn the_estimate_table_follows_the_error_over_cycles() {
        let e = 0.01f64;
        let eps = vec![
            ep(e, OthersBeta::Estimated, 1, vec![0.03, e * 2.0, e], 6.0),
            ep(e, OthersBeta::Estimated, 2, vec![0.03, e / 2.0, e], 6.2),
            ep(e, OthersBeta::Known, 1, Vec::new(), 6.1),
        ];
        let rows = estimates(&eps);
        assert_eq!(rows.len(), 1);
        let at = &rows[0].at;
        assert_eq!(at.iter().map(|a| a.0).collect::<Vec<_>>(), [0, 1, 2]);
        assert!((at[1].1.mean - 2f64.ln()).abs() < 1e-12, "{at:?}");
        assert!((at[1].2 - e).abs() < 1e-12, "geometric mean of 2e and e/2");
        assert!(at[2].1.mean.abs() < 1e-12);
        let out = outcomes(&eps);
        assert_eq!(out.len(), 2);
        assert!((out[0].ego_travelled.mean - 6.1).abs() < 1e-12);
        let notes = checks(&rows, &out);
        assert!(notes[1].contains("travelled 6.10 m against 6.10 m"), "{notes:?}");
    }

    #[test]
    fn an_estimating_episode_records_the_estimate_every_cycle() {
        let mut s = Settings::quick();
        s.truths = vec![0.13];
        s.modes = vec![OthersBeta::Estimated];
        s.agents = 3;
        s.samples = 1000;
        let (label, mut job) = s.jobs().remove(0);
        job.params.steps = 3;
        let game = brswarm_game::Game::new(job.scenario.clone(), job.params.clone()).expect("valid game");
        let result = game.run_episode(job.seed, |_| {});
        let e = EpisodeRow::of(label.0, label.1, &job, &result);
        assert_eq!(e.estimates.len(), 3);
        // cycle 0 plans with the prior's middle (1e-3 … 1: 10^-1.5); later cycles have learnt
        assert!((e.estimates[0] - 10f64.powf(-1.5)).abs() < 1e-9, "{e:?}");
        assert_ne!(e.estimates[2], e.estimates[0]);
    }
}
