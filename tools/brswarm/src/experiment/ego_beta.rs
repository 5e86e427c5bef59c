//! `ego-beta` (R1, paper Fig. 2a): one agent's rationality against a fixed crowd.
//!
//! A swap on a 6 m circle at 0.3 m altitude; every agent has β = 0.05 except the ego
//! (agent 0), whose β is swept over {0.01, 0.03, 0.05, 0.09, 0.13}, for 6 and 8
//! agents. Reported per (agents, ego β), as mean ± sample std over seeds 1..=S: the
//! ego's travelled distance, the others' mean travelled distance, their paired
//! difference, and the ego's maximum altitude (the paper: a low-β ego climbs over the
//! crowd). The figure has the ego in red and the others in green, solid for the first
//! agent count and dashed for the second, with ± std error bars;
//! `ego-beta-trajectories.png` shows seed 1 of the first agent count at the lowest
//! and highest ego β (top view and altitude over time).
//!
//! Paper setting: K = 5e5 samples per best response, 50 runs. Quick: K = 1e4, 3 seeds.
//!
//! # Example
//! ```
//! use brswarm::experiment::ego_beta::Settings;
//! let s = Settings::quick();
//! assert_eq!(s.samples, 10_000);
//! assert_eq!(s.jobs().len(), 2 * 5 * 3);
//! // jobs are ordered by agent count, then ego β, then seed; the ego is agent 0
//! let first = &s.jobs()[0];
//! assert_eq!((first.scenario.len(), first.seed), (6, 1));
//! assert_eq!(first.scenario.agents[0].beta, 0.01);
//! assert_eq!(first.scenario.agents[1].beta, 0.05);
//! ```

use brswarm_game::EpisodeResult;

use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd, clearly_nonzero};
use super::swap::Swap;
use super::sweep::Job;
use super::table::Table;
use crate::format::{num, sci};
use crate::plot::{self, Chart, MarkShape, Point, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "ego-beta";

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Swap sizes; the first is solid in the figure, the second dashed.
    pub agents: Vec<usize>,
    /// The ego's (agent 0's) rationality levels.
    pub ego_betas: Vec<f64>,
    /// Every other agent's β.
    pub others_beta: f64,
    /// Samples K per best response (every agent).
    pub samples: usize,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// The circle and the game parameters.
    pub swap: Swap,
}

impl Settings {
    /// The paper's setting: K = 5e5, 50 runs.
    pub fn paper() -> Self {
        Self {
            agents: vec![6, 8],
            ego_betas: vec![0.01, 0.03, 0.05, 0.09, 0.13],
            others_beta: 0.05,
            samples: 500_000,
            seeds: 50,
            swap: Swap::default(),
        }
    }

    /// The quick setting: K = 1e4, 3 seeds.
    pub fn quick() -> Self {
        Self { samples: 10_000, seeds: 3, ..Self::paper() }
    }

    /// The episodes, ordered by agent count, ego β, seed.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for &n in &self.agents {
            for &ego in &self.ego_betas {
                let mut scenario = self.swap.scenario(n, self.others_beta, self.samples);
                scenario.agents[0].beta = ego;
                jobs.extend(self.swap.jobs(&scenario, self.seeds));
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
    /// Ego β.
    pub ego_beta: f64,
    /// Seed.
    pub seed: u64,
    /// Ego travelled distance (m).
    pub ego_travelled_m: f64,
    /// Mean travelled distance of the others (m).
    pub others_travelled_m: f64,
    /// Ego's highest altitude (m).
    pub ego_max_z_m: f64,
    /// Smallest centre distance between any two agents (m).
    pub min_separation_m: f64,
    /// (step, pair) below the safety distance.
    pub collisions: usize,
    /// Agents that reached their goal.
    pub reached: usize,
}

impl EpisodeRow {
    /// The figures of `result`, an episode of `job`.
    pub fn of(job: &Job, result: &EpisodeResult) -> Self {
        let m = &result.metrics;
        Self {
            agents: job.scenario.len(),
            ego_beta: job.scenario.agents[0].beta,
            seed: job.seed,
            ego_travelled_m: m.agents[0].travelled_m,
            others_travelled_m: stats::mean(m.agents[1..].iter().map(|a| a.travelled_m)),
            ego_max_z_m: stats::max(result.states.iter().map(|s| s[0].z)),
            min_separation_m: m.min_separation_m,
            collisions: m.collisions,
            reached: m.agents.iter().filter(|a| a.reached_goal).count(),
        }
    }
}

/// One (agents, ego β) configuration over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Agents.
    pub agents: usize,
    /// Ego β.
    pub ego_beta: f64,
    /// Ego travelled distance (m).
    pub ego_travelled: MeanStd,
    /// Others' mean travelled distance (m).
    pub others_travelled: MeanStd,
    /// Ego minus others, paired per seed (m).
    pub difference: MeanStd,
    /// Ego's highest altitude (m).
    pub ego_max_z: MeanStd,
    /// Smallest separation over all seeds (m).
    pub min_separation_m: f64,
    /// Collisions summed over seeds.
    pub collisions: usize,
    /// Agents that reached their goal, summed over seeds.
    pub reached: usize,
    /// Agent-episodes.
    pub agent_episodes: usize,
}

/// Groups episode rows by (agents, ego β) in first-seen order.
pub fn aggregate(episodes: &[EpisodeRow]) -> Vec<Row> {
    stats::distinct(episodes.iter().map(|e| (e.agents, e.ego_beta)))
        .into_iter()
        .map(|(agents, ego_beta)| {
            let g: Vec<&EpisodeRow> =
                episodes.iter().filter(|e| (e.agents, e.ego_beta) == (agents, ego_beta)).collect();
            let of = |f: &dyn Fn(&EpisodeRow) -> f64| MeanStd::of(&g.iter().map(|e| f(e)).collect::<Vec<_>>());
            Row {
                agents,
                ego_beta,
                ego_travelled: of(&|e| e.ego_travelled_m),
                others_travelled: of(&|e| e.others_travelled_m),
                difference: of(&|e| e.ego_travelled_m - e.others_travelled_m),
                ego_max_z: of(&|e| e.ego_max_z_m),
                min_separation_m: stats::min(g.iter().map(|e| e.min_separation_m)),
                collisions: g.iter().map(|e| e.collisions).sum(),
                reached: g.iter().map(|e| e.reached).sum(),
                agent_episodes: g.iter().map(|e| e.agents).sum(),
            }
        })
        .collect()
}

/// The markdown/terminal table.
pub fn table(rows: &[Row]) -> Table {
    let mut t = Table::new([
        "agents",
        "ego β",
        "ego travelled (m)",
        "others travelled (m)",
        "ego − others (m)",
        "ego max z (m)",
        "min sep (m)",
        "collisions",
        "reached",
    ]);
    for r in rows {
        t.push([
            r.agents.to_string(),
            sci(r.ego_beta),
            r.ego_travelled.to_string(),
            r.others_travelled.to_string(),
            r.difference.to_string(),
            r.ego_max_z.to_string(),
            format!("{:.3}", r.min_separation_m),
            r.collisions.to_string(),
            format!("{}/{}", r.reached, r.agent_episodes),
        ]);
    }
    t
}

/// The figure's data as CSV columns.
pub fn csv(rows: &[Row], settings: &Settings) -> Table {
    let mut t = Table::new([
        "agents",
        "ego_beta",
        "others_beta",
        "samples",
        "seeds",
        "ego_travelled_mean_m",
        "ego_travelled_std_m",
        "others_travelled_mean_m",
        "others_travelled_std_m",
        "difference_mean_m",
        "difference_std_m",
        "ego_max_z_mean_m",
        "ego_max_z_std_m",
        "min_separation_m",
        "collisions",
        "reached_fraction",
    ]);
    for r in rows {
        t.push([
            r.agents.to_string(),
            r.ego_beta.to_string(),
            settings.others_beta.to_string(),
            settings.samples.to_string(),
            r.ego_travelled.n.to_string(),
            num(r.ego_travelled.mean, 4),
            num(r.ego_travelled.std, 4),
            num(r.others_travelled.mean, 4),
            num(r.others_travelled.std, 4),
            num(r.difference.mean, 4),
            num(r.difference.std, 4),
            num(r.ego_max_z.mean, 4),
            num(r.ego_max_z.std, 4),
            num(r.min_separation_m, 4),
            r.collisions.to_string(),
            num(r.reached as f64 / r.agent_episodes.max(1) as f64, 4),
        ]);
    }
    t
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t = Table::new([
        "agents",
        "ego_beta",
        "seed",
        "ego_travelled_m",
        "others_travelled_m",
        "ego_max_z_m",
        "min_separation_m",
        "collisions",
        "reached",
    ]);
    for e in episodes {
        t.push([
            e.agents.to_string(),
            e.ego_beta.to_string(),
            e.seed.to_string(),
            num(e.ego_travelled_m, 4),
            num(e.others_travelled_m, 4),
            num(e.ego_max_z_m, 4),
            num(e.min_separation_m, 4),
            e.collisions.to_string(),
            e.reached.to_string(),
        ]);
    }
    t
}

/// Checks against R1 (`docs/architecture.md`, "Results the defaults reproduce"), as measured.
pub fn checks(rows: &[Row], settings: &Settings) -> Vec<String> {
    let mut notes = Vec::new();
    for &n in &settings.agents {
        let g: Vec<&Row> = rows.iter().filter(|r| r.agents == n).collect();
        let (Some(lo), Some(hi)) = (g.first(), g.last()) else { continue };
        let d = &lo.difference;
        notes.push(format!(
            "{n} agents, ego β = {}: ego − others = {d:.2} m ({}); ego max z {:.2} m vs {:.2} m at β = {}.",
            sci(lo.ego_beta),
            if d.mean > 0.0 && clearly_nonzero(d.mean, d.std, d.n) {
                "the low-β ego detours: yes"
            } else if d.mean > 0.0 {
                "longer, but not significant at 95 %"
            } else {
                "the low-β ego detours: no"
            },
            lo.ego_max_z.mean,
            hi.ego_max_z.mean,
            sci(hi.ego_beta)
        ));
        if let Some(eq) = g.iter().find(|r| (r.ego_beta - settings.others_beta).abs() < 1e-12) {
            let d = &eq.difference;
            notes.push(format!(
                "{n} agents, equal β = {}: ego − others = {d:.2} m ({}).",
                sci(eq.ego_beta),
                if clearly_nonzero(d.mean, d.std, d.n) { "ego ≠ others" } else { "ego ≈ others" }
            ));
        }
        let falls = g.windows(2).filter(|w| w[1].ego_travelled.mean < w[0].ego_travelled.mean).count();
        notes.push(format!(
            "{n} agents: ego travelled {:.2} → {:.2} m from β = {} to {}; falls in {falls} of {} steps of β \
             (seed spread ≈ {:.2} m).",
            lo.ego_travelled.mean,
            hi.ego_travelled.mean,
            sci(lo.ego_beta),
            sci(hi.ego_beta),
            g.len().saturating_sub(1),
            stats::mean(g.iter().map(|r| r.ego_travelled.std))
        ));
    }
    notes
}

fn figure(rows: &[Row], settings: &Settings) -> Chart {
    let mut c = Chart::new(
        format!("ego sweep: others β = {}, K = {}", sci(settings.others_beta), sci(settings.samples as f64)),
        "ego β",
        "travelled distance (m)",
    );
    for (k, &n) in settings.agents.iter().enumerate() {
        let g: Vec<&Row> = rows.iter().filter(|r| r.agents == n).collect();
        for (who, color, pick) in [
            ("ego", plot::EGO_RED, (|r: &Row| r.ego_travelled) as fn(&Row) -> MeanStd),
            ("others", plot::OTHERS_GREEN, |r: &Row| r.others_travelled),
        ] {
            let mut s = Series::line(format!("{who}, {n} agents"), color)
                .with_points(g.iter().map(|r| Point::with_err(r.ego_beta, pick(r).mean, pick(r).std)));
            s.dashed = k % 2 == 1;
            c.series.push(s);
        }
    }
    c
}

/// Seed-1 trajectories of the first agent count at the lowest and highest ego β: top
/// view and altitude over time, ego in red.
fn trajectory_figure(settings: &Settings, jobs: &[Job], results: &[EpisodeResult]) -> Vec<Chart> {
    let Some(&n) = settings.agents.first() else { return Vec::new() };
    let mut betas: Vec<f64> = settings.ego_betas.iter().take(1).copied().collect();
    if let Some(&last) = settings.ego_betas.last()
        && settings.ego_betas.len() > 1
    {
        betas.push(last);
    }
    let r = settings.swap.diameter_m / 2.0 + 0.5;
    let mut charts = Vec::new();
    for beta in betas {
        let Some(idx) =
            jobs.iter().position(|j| j.scenario.len() == n && j.scenario.agents[0].beta == beta && j.seed == 1)
        else {
            continue;
        };
        let res = &results[idx];
        let color =
            |i: usize| if i == 0 { plot::EGO_RED } else { plot::color([0, 1, 4, 5, 6, 7, 8, 9, 10, 11][(i - 1) % 10]) };
        let mut top = Chart::new(format!("{n} agents, ego β = {}: top view", sci(beta)), "x (m)", "y (m)");
        top.x_range = Some((-r, r));
        top.y_range = Some((-r, r));
        top.legend = None;
        let mut side = Chart::new(format!("{n} agents, ego β = {}: altitude", sci(beta)), "t (s)", "z (m)");
        side.legend = None;
        side.y_range = Some((0.0, stats::max(res.states.iter().flat_map(|s| s.iter().map(|p| p.z))).max(1.0) + 0.2));
        let dt = jobs[idx].params.dt_s;
        for i in (0..n).rev() {
            let mut s = Series::line("", color(i));
            s.markers = false;
            s.width = if i == 0 { 3 } else { 2 };
            let mut z = s.clone();
            s.points = res.states.iter().map(|st| Point::new(st[i].x, st[i].y)).collect();
            z.points = res.states.iter().enumerate().map(|(t, st)| Point::new(t as f64 * dt, st[i].z)).collect();
            top.series.push(s);
            side.series.push(z);
            let goal = jobs[idx].scenario.agents[i].goal;
            top.marks.push(plot::Mark { x: goal.x, y: goal.y, color: color(i), shape: MarkShape::Cross, size: 6 });
        }
        if let Some(ego) = side.series.last_mut() {
            ego.label = "ego".into();
        }
        side.legend = Some(plotters::chart::SeriesLabelPosition::UpperRight);
        charts.push(top);
        charts.push(side);
    }
    charts
}

impl Experiment for Settings {
    setting_items!(swap paper);

    fn samples_mut(&mut self) -> Option<&mut usize> {
        Some(&mut self.samples)
    }

    /// The table by (agents, ego β), the R1 checks, the figure, `ego-beta-episodes.csv`
    /// and `ego-beta-trajectories.png`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<()>) -> anyhow::Result<Analysis> {
        let episodes: Vec<EpisodeRow> = outcome.map(|_, j, r, _| EpisodeRow::of(j, r));
        let rows = aggregate(&episodes);
        let mut extras = vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) }];
        let traj = trajectory_figure(self, &outcome.jobs, outcome.results());
        if !traj.is_empty() {
            let figure = Figure::new(traj, 2, (520, 460), "trajectories at the lowest and highest ego β")
                .titled("seed 1 (ego in red, goals ×)");
            extras.push(Extra::Figure { suffix: "-trajectories.png", figure });
        }
        Ok(Analysis {
            title: "ego-beta: the ego's rationality against a fixed crowd (R1, paper Fig. 2a)".into(),
            intro: vec![
                format!(
                    "Setting `{}`: swap on a {} m circle at {} m altitude, {} agents; others β = {}, ego (agent 0) \
                     β ∈ {{{}}}; K = {} samples per best response; seeds 1..={}. {}.",
                    ctx.setting,
                    self.swap.diameter_m,
                    self.swap.altitude_m,
                    self.agents.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" and "),
                    sci(self.others_beta),
                    self.ego_betas.iter().map(|b| sci(*b)).collect::<Vec<_>>().join(", "),
                    sci(self.samples as f64),
                    self.seeds,
                    describe_params(&self.swap.params)
                ),
                "Values are mean ± sample std over seeds; `ego − others` is paired per seed; `min sep` is the \
                 smallest centre distance over all seeds; `collisions` counts (step, pair) below the safety \
                 distance, summed over seeds; `reached` counts agent-episodes that ended at their goal."
                    .into(),
            ],
            table_markdown: table(&rows).to_markdown(),
            notes_heading: "Checks (R1, as measured)".into(),
            notes: checks(&rows, self),
            timing_note: None,
            csv: csv(&rows, self),
            figure: Figure::new(
                vec![figure(&rows, self)],
                1,
                (800, 560),
                "ego travelled distance (red) and others' mean (green) against ego β",
            ),
            extras,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(agents: usize, ego_beta: f64, seed: u64, ego: f64, others: f64) -> EpisodeRow {
        EpisodeRow {
            agents,
            ego_beta,
            seed,
            ego_travelled_m: ego,
            others_travelled_m: others,
            ego_max_z_m: 0.3,
            min_separation_m: 0.5 + seed as f64,
            collisions: 1,
            reached: agents,
        }
    }

    #[test]
    fn aggregates_by_configuration_with_paired_difference() {
        let eps = vec![ep(6, 0.01, 1, 7.0, 6.3), ep(6, 0.01, 2, 6.8, 6.3), ep(6, 0.05, 1, 6.3, 6.3)];
        let rows = aggregate(&eps);
        assert_eq!(rows.len(), 2);
        assert!((rows[0].difference.mean - 0.6).abs() < 1e-12);
        assert_eq!(rows[0].ego_travelled.n, 2);
        assert_eq!(rows[0].min_separation_m, 1.5);
        assert_eq!((rows[0].collisions, rows[0].reached, rows[0].agent_episodes), (2, 12, 12));
        let t = table(&rows).to_markdown();
        assert!(t.contains("| 6      | 0.01  | 6.90 ± 0.14"), "{t}");
    }

    #[test]
    fn checks_name_the_detour() {
        let eps = vec![
            ep(6, 0.01, 1, 7.0, 6.3),
            ep(6, 0.01, 2, 6.9, 6.3),
            ep(6, 0.01, 3, 7.1, 6.3),
            ep(6, 0.05, 1, 6.3, 6.3),
            ep(6, 0.05, 2, 6.4, 6.3),
            ep(6, 0.05, 3, 6.2, 6.3),
        ];
        let settings = Settings { agents: vec![6], ego_betas: vec![0.01, 0.05], ..Settings::quick() };
        let notes = checks(&aggregate(&eps), &settings);
        assert!(notes[0].contains("detours: yes"), "{notes:?}");
        assert!(notes[1].contains("ego ≈ others"), "{notes:?}");
        assert!(notes[2].contains("falls in 1 of 1"), "{notes:?}");
    }
}
