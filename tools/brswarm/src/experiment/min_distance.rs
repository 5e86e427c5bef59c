//! `min-distance` (R2, paper Figs. 4 and 5): every agent keeps a safe distance.
//!
//! Swaps of 4, 6 and 10 agents (6 m circle, 0.3 m altitude), every agent at β = 0.1.
//! For every executed step t and agent i, the distance to its nearest other agent
//! (`EpisodeMetrics::min_distance_per_step`). The figure has one panel per agent
//! count, one line per agent (its mean over seeds) and a dashed grey line at the
//! 0.25 m safety distance; the table reports the smallest distance over all steps,
//! agents and seeds and whether it stays above 0.25 m. `min-distance-trajectories.png`
//! shows seed 1 from above at t = 20, 60, 80, with only the last 10 steps of every
//! trajectory (as the paper's Fig. 5).
//!
//! Paper setting: K = 5e5 samples, 50 runs. Quick: K = 1e4, 2 seeds.
//!
//! # Example
//! ```
//! use brswarm::experiment::min_distance::Settings;
//! let s = Settings::quick();
//! assert_eq!((s.samples, s.seeds), (10_000, 2));
//! assert_eq!(s.jobs().len(), 3 * 2);
//! ```

use brswarm_game::EpisodeResult;

use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd};
use super::swap::Swap;
use super::sweep::Job;
use super::table::Table;
use crate::format::{num, sci};
use crate::plot::{self, Chart, HLine, Mark, MarkShape, Point, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "min-distance";

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Swap sizes, one panel each.
    pub agents: Vec<usize>,
    /// β of every agent.
    pub beta: f64,
    /// Samples K per best response.
    pub samples: usize,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// Snapshot steps of the trajectory figure.
    pub snapshots: Vec<usize>,
    /// Steps of trajectory shown before each snapshot.
    pub tail_steps: usize,
    /// The circle and the game parameters (the safety line is
    /// `swap.params.safety_distance_m`).
    pub swap: Swap,
}

impl Settings {
    /// The paper's setting: K = 5e5, 50 runs.
    pub fn paper() -> Self {
        Self {
            agents: vec![4, 6, 10],
            beta: 0.1,
            samples: 500_000,
            seeds: 50,
            snapshots: vec![20, 60, 80],
            tail_steps: 10,
            swap: Swap::default(),
        }
    }

    /// The quick setting: K = 1e4, 2 seeds.
    pub fn quick() -> Self {
        Self { samples: 10_000, seeds: 2, ..Self::paper() }
    }

    /// The episodes, ordered by agents, seed.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for &n in &self.agents {
            jobs.extend(self.swap.jobs(&self.swap.scenario(n, self.beta, self.samples), self.seeds));
        }
        jobs
    }
}

/// One agent count over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Agents.
    pub agents: usize,
    /// Smallest distance over steps, agents and seeds (m).
    pub min_distance_m: f64,
    /// Each episode's smallest separation, over seeds (m).
    pub episode_min: MeanStd,
    /// (seed, step, agent) whose nearest other is closer than the safety distance.
    pub agent_steps_below: usize,
    /// Collisions ((step, pair) below the safety distance), summed over seeds.
    pub collisions: usize,
    /// Agents that reached their goal, summed over seeds.
    pub reached: usize,
    /// Agent-episodes.
    pub agent_episodes: usize,
}

/// The rows of every agent count; `results` in job order of `settings.jobs()`.
pub fn rows(settings: &Settings, jobs: &[Job], results: &[EpisodeResult]) -> Vec<Row> {
    let safety = settings.swap.params.safety_distance_m;
    settings
        .agents
        .iter()
        .map(|&n| {
            let g: Vec<&EpisodeResult> =
                jobs.iter().zip(results).filter(|(j, _)| j.scenario.len() == n).map(|(_, r)| r).collect();
            let all = g.iter().flat_map(|r| r.metrics.min_distance_per_step.iter().flatten().copied());
            Row {
                agents: n,
                min_distance_m: stats::min(all.clone()),
                episode_min: MeanStd::of(&g.iter().map(|r| r.metrics.min_separation_m).collect::<Vec<_>>()),
                agent_steps_below: all.filter(|d| *d < safety).count(),
                collisions: g.iter().map(|r| r.metrics.collisions).sum(),
                reached: g.iter().map(|r| r.metrics.agents.iter().filter(|a| a.reached_goal).count()).sum(),
                agent_episodes: g.iter().map(|r| r.metrics.agents.len()).sum(),
            }
        })
        .collect()
}

/// The table.
pub fn table(rows: &[Row], safety_m: f64) -> Table {
    let mut t = Table::new([
        "agents".to_string(),
        "min distance (m)".into(),
        "episode min (m)".into(),
        format!("agent-steps < {safety_m} m"),
        "collisions".into(),
        format!("> {safety_m} m"),
        "reached".into(),
    ]);
    for r in rows {
        t.push([
            r.agents.to_string(),
            format!("{:.3}", r.min_distance_m),
            r.episode_min.format(3),
            r.agent_steps_below.to_string(),
            r.collisions.to_string(),
            if r.min_distance_m > safety_m { "yes".into() } else { "no".to_string() },
            format!("{}/{}", r.reached, r.agent_episodes),
        ]);
    }
    t
}

/// Per (agents, step, agent): mean and min over seeds of the nearest-other distance.
fn per_step(jobs: &[Job], results: &[EpisodeResult], n: usize) -> Vec<Vec<(f64, f64)>> {
    let g: Vec<&EpisodeResult> =
        jobs.iter().zip(results).filter(|(j, _)| j.scenario.len() == n).map(|(_, r)| r).collect();
    let steps = g.iter().map(|r| r.metrics.min_distance_per_step.len()).min().unwrap_or(0);
    (0..steps)
        .map(|t| {
            (0..n)
                .map(|i| {
                    let v: Vec<f64> = g.iter().map(|r| r.metrics.min_distance_per_step[t][i]).collect();
                    (stats::mean(v.iter().copied()), stats::min(v))
                })
                .collect()
        })
        .collect()
}

fn figure(settings: &Settings, jobs: &[Job], results: &[EpisodeResult]) -> Vec<Chart> {
    settings
        .agents
        .iter()
        .map(|&n| {
            let data = per_step(jobs, results, n);
            let mut c = Chart::new(
                format!(
                    "{n} agents (β = {}, K = {}, mean of {} seed{})",
                    sci(settings.beta),
                    sci(settings.samples as f64),
                    settings.seeds,
                    if settings.seeds == 1 { "" } else { "s" }
                ),
                "timestep",
                "min distance to others (m)",
            );
            for i in 0..n {
                let mut s = Series::line("", plot::color(i))
                    .with_points(data.iter().enumerate().map(|(t, row)| Point::new(t as f64, row[i].0)));
                s.markers = false;
                c.series.push(s);
            }
            c.hlines.push(HLine {
                y: settings.swap.params.safety_distance_m,
                label: format!("safety {} m", settings.swap.params.safety_distance_m),
                color: plot::REFERENCE_GREY,
                dashed: true,
            });
            let top = stats::max(data.iter().flat_map(|row| row.iter().map(|v| v.0)));
            c.y_range = Some((0.0, top.max(1.0) * 1.05));
            c.legend = Some(plotters::chart::SeriesLabelPosition::LowerRight);
            c
        })
        .collect()
}

/// Top views of seed 1 at the snapshot steps, last `tail_steps` of every trajectory.
fn trajectory_figure(settings: &Settings, jobs: &[Job], results: &[EpisodeResult]) -> Vec<Chart> {
    let r = settings.swap.diameter_m / 2.0 + 0.5;
    let mut charts = Vec::new();
    for &n in &settings.agents {
        let Some(idx) = jobs.iter().position(|j| j.scenario.len() == n && j.seed == 1) else { continue };
        let states = &results[idx].states;
        for &t in &settings.snapshots {
            let t = t.min(states.len().saturating_sub(1));
            let from = t.saturating_sub(settings.tail_steps);
            let mut c = Chart::new(format!("{n} agents, t = {t}"), "x (m)", "y (m)");
            c.x_range = Some((-r, r));
            c.y_range = Some((-r, r));
            c.legend = None;
            for i in 0..n {
                let color = plot::color(i);
                let mut s =
                    Series::line("", color).with_points(states[from..=t].iter().map(|st| Point::new(st[i].x, st[i].y)));
                s.markers = false;
                c.series.push(s);
                let goal = jobs[idx].scenario.agents[i].goal;
                c.marks.push(Mark { x: goal.x, y: goal.y, color, shape: MarkShape::Cross, size: 6 });
                let p = states[t][i];
                c.marks.push(Mark { x: p.x, y: p.y, color, shape: MarkShape::Dot, size: 5 });
            }
            charts.push(c);
        }
    }
    charts
}

fn csv(settings: &Settings, jobs: &[Job], results: &[EpisodeResult]) -> Table {
    let mut t = Table::new(["agents", "step", "time_s", "agent", "min_distance_mean_m", "min_distance_min_m", "seeds"]);
    for &n in &settings.agents {
        for (step, row) in per_step(jobs, results, n).iter().enumerate() {
            for (i, (mean, min)) in row.iter().enumerate() {
                t.push([
                    n.to_string(),
                    step.to_string(),
                    num(step as f64 * settings.swap.params.dt_s, 2),
                    i.to_string(),
                    num(*mean, 4),
                    num(*min, 4),
                    settings.seeds.to_string(),
                ]);
            }
        }
    }
    t
}

fn episodes_csv(jobs: &[Job], results: &[EpisodeResult]) -> Table {
    let mut t = Table::new(["agents", "seed", "min_separation_m", "collisions", "reached", "mean_travelled_m"]);
    for (j, r) in jobs.iter().zip(results) {
        let m = &r.metrics;
        t.push([
            j.scenario.len().to_string(),
            j.seed.to_string(),
            num(m.min_separation_m, 4),
            m.collisions.to_string(),
            m.agents.iter().filter(|a| a.reached_goal).count().to_string(),
            num(stats::mean(m.agents.iter().map(|a| a.travelled_m)), 4),
        ]);
    }
    t
}

impl Experiment for Settings {
    setting_items!(swap paper);

    /// The table by agent count, the R2 checks, one panel per agent count,
    /// `min-distance-episodes.csv` and `min-distance-trajectories.png`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<()>) -> anyhow::Result<Analysis> {
        let (jobs, results) = (&outcome.jobs, outcome.results());
        let safety = self.swap.params.safety_distance_m;
        let rows = rows(self, jobs, results);
        let notes: Vec<String> = rows
            .iter()
            .map(|r| {
                format!(
                    "{} agents: smallest distance {:.3} m over {} seed{}: {} {safety} m (R2: > {safety} m).",
                    r.agents,
                    r.min_distance_m,
                    r.episode_min.n,
                    if r.episode_min.n == 1 { "" } else { "s" },
                    if r.min_distance_m > safety { "stays above" } else { "falls below" }
                )
            })
            .collect();
        let panels = figure(self, jobs, results);
        let columns = panels.len();
        let mut extras = vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(jobs, results) }];
        let traj = trajectory_figure(self, jobs, results);
        if !traj.is_empty() {
            let figure =
                Figure::new(traj, self.snapshots.len().max(1), (400, 400), "top-view snapshots at t = 20, 60, 80")
                    .titled(format!("seed 1, top view: last {} steps, position •, goal ×", self.tail_steps));
            extras.push(Extra::Figure { suffix: "-trajectories.png", figure });
        }
        Ok(Analysis {
            title: "min-distance: every agent keeps a safe distance (R2, paper Figs. 4 and 5)".into(),
            intro: vec![
                format!(
                    "Setting `{}`: swaps of {} agents on a {} m circle at {} m altitude, every agent at β = {}, K = {} \
                     samples per best response; seeds 1..={}. {}.",
                    ctx.setting,
                    self.agents.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", "),
                    self.swap.diameter_m,
                    self.swap.altitude_m,
                    sci(self.beta),
                    sci(self.samples as f64),
                    self.seeds,
                    describe_params(&self.swap.params)
                ),
                format!(
                    "`min distance` is the smallest distance of any agent to its nearest other over every step and \
                     seed; `episode min` is each episode's smallest separation, mean ± sample std over seeds; \
                     `agent-steps < {safety} m` counts (seed, step, agent) whose nearest other is closer than the \
                     safety distance; `collisions` counts (seed, step, pair). The figure shows each agent's per-step \
                     distance averaged over seeds."
                ),
            ],
            table_markdown: table(&rows, safety).to_markdown(),
            notes_heading: "Checks (R2, as measured)".into(),
            notes,
            timing_note: None,
            csv: csv(self, jobs, results),
            figure: Figure::new(
                panels,
                columns,
                (560, 420),
                "per-step minimum distance of every agent, one panel per agent count",
            ),
            extras,
        })
    }
}
