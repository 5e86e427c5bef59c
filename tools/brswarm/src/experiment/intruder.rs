//! `intruder` (issue #13, beyond the paper): an uncontrolled body crossing a swap.
//!
//! A 4-agent swap on a 4 m circle at 0.3 m; an intruder nobody plans for
//! (`[[uncontrolled]]`) flies straight through the centre at 0.9 m/s from (−1.6, −1.6) to
//! (3, 3) at the agents' height, at the centre 2.5 s into the flight, when the agents,
//! left to themselves, crowd there. Three ways of predicting it
//! (`uncontrolled.<n>.model`): `ignored` (the planners do not know it is there),
//! `constant-velocity`, `bounded-rational` (goal among the four diagonal corners and β
//! inferred from its motion, `brswarm_game::body_prediction`). Reported per model, as mean
//! ± sample std over seeds 1..=S: the smallest agent↔intruder distance of the episode
//! (and the smallest over all seeds), the (step, agent) pairs below the safety distance
//! (0.25 m), the agents' smallest separation, the mean travelled distance and time to
//! goal and the agents that arrived. The figure has the agents' nearest distance to the
//! intruder against time, per model, and the travelled distance per model.
//!
//! Full setting: 2e4 samples, 20 seeds. Quick: 4096 samples, 2 seeds (seconds).
//!
//! # Example
//! ```
//! use brswarm::experiment::intruder::Settings;
//! use brswarm_game::UncontrolledModel;
//! let s = Settings::quick();
//! let jobs = s.jobs();
//! assert_eq!(jobs.len(), 3 * 2);
//! assert_eq!(jobs[0].0, UncontrolledModel::Ignored);
//! assert_eq!(jobs[0].1.scenario.uncontrolled[0].model, UncontrolledModel::Ignored);
//! assert_eq!(jobs[5].1.scenario.uncontrolled[0].model, UncontrolledModel::BoundedRational);
//! ```

use brswarm_game::{EpisodeResult, ScriptedPath, UncontrolledModel, UncontrolledSpec};
use nalgebra::Vector3;

use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd};
use super::swap::Swap;
use super::sweep::Job;
use super::table::Table;
use crate::format::{num, sci};
use crate::plot::{self, Chart, HLine, Point, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "intruder";

/// What to compare.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Agents on the circle.
    pub agents: usize,
    /// Rationality of every agent.
    pub beta: f64,
    /// Samples per best response (every agent).
    pub samples: usize,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// The models compared, in order.
    pub models: Vec<UncontrolledModel>,
    /// The intruder's script.
    pub path: ScriptedPath,
    /// The goals a bounded-rational intruder may head for (m).
    pub candidate_goals_m: Vec<Vector3<f64>>,
    /// The circle and the game parameters (60 steps of 0.2 s).
    pub swap: Swap,
}

impl Settings {
    /// The full setting: 4 agents at β = 0.1 on a 4 m circle, 2e4 samples, 20 seeds.
    pub fn full() -> Self {
        let mut swap = Swap { diameter_m: 4.0, ..Swap::default() };
        swap.params.steps = 60;
        let z = swap.altitude_m;
        Self {
            agents: 4,
            beta: 0.1,
            samples: 20_000,
            seeds: 20,
            models: UncontrolledModel::ALL.to_vec(),
            path: ScriptedPath {
                waypoints_m: vec![Vector3::new(-1.6, -1.6, z), Vector3::new(3.0, 3.0, z)],
                speed_mps: 0.9,
                start_s: 0.0,
            },
            candidate_goals_m: [(3.0, 3.0), (-3.0, 3.0), (3.0, -3.0), (-3.0, -3.0)]
                .iter()
                .map(|&(x, y)| Vector3::new(x, y, z))
                .collect(),
            swap,
        }
    }

    /// The quick setting: 4096 samples, 2 seeds.
    pub fn quick() -> Self {
        Self { samples: 4096, seeds: 2, ..Self::full() }
    }

    /// The episodes with their model, ordered by model, then seed.
    pub fn jobs(&self) -> Vec<(UncontrolledModel, Job)> {
        let mut jobs = Vec::new();
        for &model in &self.models {
            let mut scenario = self.swap.scenario(self.agents, self.beta, self.samples);
            scenario.uncontrolled.push(UncontrolledSpec {
                name: "intruder".into(),
                model,
                candidate_goals_m: self.candidate_goals_m.clone(),
                path: Some(self.path.clone()),
            });
            jobs.extend(self.swap.jobs(&scenario, self.seeds).map(|j| (model, j)));
        }
        jobs
    }
}

/// Per step, the smallest distance of any agent to any uncontrolled body (m).
pub fn nearest_per_step(result: &EpisodeResult) -> Vec<f64> {
    result
        .states
        .iter()
        .zip(&result.uncontrolled_states)
        .map(|(s, b)| stats::min(s.iter().flat_map(|p| b.iter().map(move |q| (p - q).norm()))))
        .collect()
}

/// One episode's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// How the intruder was predicted.
    pub model: UncontrolledModel,
    /// Seed.
    pub seed: u64,
    /// Smallest agent↔intruder distance (m).
    pub min_intruder_m: f64,
    /// (step, agent) pairs closer to the intruder than the safety distance.
    pub violations: usize,
    /// Smallest distance between two agents (m).
    pub min_separation_m: f64,
    /// Mean travelled distance over the agents (m).
    pub travelled_m: f64,
    /// Mean time to goal over the agents that reached it (s; NaN when none did).
    pub time_to_goal_s: f64,
    /// Agents that reached their goal.
    pub reached: usize,
    /// Agents.
    pub agents: usize,
    /// Per step, the agents' nearest distance to the intruder (m).
    pub nearest_per_step: Vec<f64>,
}

impl EpisodeRow {
    /// The figures of `result`, an episode of `job` with the intruder predicted by `model`.
    pub fn of(model: UncontrolledModel, job: &Job, result: &EpisodeResult) -> Self {
        let m = &result.metrics;
        let reached: Vec<f64> = m.agents.iter().filter_map(|a| a.time_to_goal_s).collect();
        Self {
            model,
            seed: job.seed,
            min_intruder_m: m.min_separation_uncontrolled_m.unwrap_or(f64::NAN),
            violations: m.uncontrolled_violations,
            min_separation_m: m.min_separation_m,
            travelled_m: stats::mean(m.agents.iter().map(|a| a.travelled_m)),
            time_to_goal_s: if reached.is_empty() { f64::NAN } else { stats::mean(reached.iter().copied()) },
            reached: m.agents.iter().filter(|a| a.reached_goal).count(),
            agents: m.agents.len(),
            nearest_per_step: nearest_per_step(result),
        }
    }
}

/// One model over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// How the intruder was predicted.
    pub model: UncontrolledModel,
    /// Smallest agent↔intruder distance per episode (m).
    pub min_intruder: MeanStd,
    /// The smallest over all seeds (m).
    pub min_intruder_worst_m: f64,
    /// (step, agent) pairs below the safety distance, summed over seeds.
    pub violations: usize,
    /// Episodes with at least one.
    pub violating_episodes: usize,
    /// Smallest separation between agents over all seeds (m).
    pub min_separation_m: f64,
    /// Mean travelled distance (m).
    pub travelled: MeanStd,
    /// Mean time to goal of the agents that reached it (s).
    pub time_to_goal: MeanStd,
    /// Agents that reached their goal, summed over seeds.
    pub reached: usize,
    /// Agent-episodes.
    pub agent_episodes: usize,
    /// Per step, the mean over seeds of the agents' nearest distance to the intruder (m).
    pub nearest_mean_per_step: Vec<f64>,
}

/// Groups episode rows by model in first-seen order.
pub fn aggregate(episodes: &[EpisodeRow]) -> Vec<Row> {
    stats::distinct(episodes.iter().map(|e| e.model))
        .into_iter()
        .map(|model| {
            let g: Vec<&EpisodeRow> = episodes.iter().filter(|e| e.model == model).collect();
            let of = |f: &dyn Fn(&EpisodeRow) -> f64| {
                MeanStd::of(&g.iter().map(|e| f(e)).filter(|x| x.is_finite()).collect::<Vec<_>>())
            };
            let steps = g.iter().map(|e| e.nearest_per_step.len()).min().unwrap_or(0);
            Row {
                model,
                min_intruder: of(&|e| e.min_intruder_m),
                min_intruder_worst_m: stats::min(g.iter().map(|e| e.min_intruder_m)),
                violations: g.iter().map(|e| e.violations).sum(),
                violating_episodes: g.iter().filter(|e| e.violations > 0).count(),
                min_separation_m: stats::min(g.iter().map(|e| e.min_separation_m)),
                travelled: of(&|e| e.travelled_m),
                time_to_goal: of(&|e| e.time_to_goal_s),
                reached: g.iter().map(|e| e.reached).sum(),
                agent_episodes: g.iter().map(|e| e.agents).sum(),
                nearest_mean_per_step: (0..steps)
                    .map(|t| stats::mean(g.iter().map(|e| e.nearest_per_step[t])))
                    .collect(),
            }
        })
        .collect()
}

/// The markdown/terminal table.
pub fn table(rows: &[Row]) -> Table {
    let mut t = Table::new([
        "intruder model",
        "min distance to it (m)",
        "worst (m)",
        "below 0.25 m (step·agent)",
        "episodes below",
        "min sep agents (m)",
        "travelled (m)",
        "time to goal (s)",
        "reached",
    ]);
    for r in rows {
        t.push([
            r.model.as_str().to_string(),
            format!("{:.3}", r.min_intruder),
            format!("{:.3}", r.min_intruder_worst_m),
            r.violations.to_string(),
            format!("{}/{}", r.violating_episodes, r.min_intruder.n),
            format!("{:.3}", r.min_separation_m),
            r.travelled.to_string(),
            if r.time_to_goal.n == 0 { "– (none reached)".into() } else { r.time_to_goal.to_string() },
            format!("{}/{}", r.reached, r.agent_episodes),
        ]);
    }
    t
}

/// The figure's data as CSV: per model and step, the mean nearest distance to the intruder.
pub fn csv(rows: &[Row], dt_s: f64) -> Table {
    let mut t = Table::new(["model", "t_s", "nearest_intruder_mean_m"]);
    for r in rows {
        for (k, d) in r.nearest_mean_per_step.iter().enumerate() {
            t.push([r.model.as_str().to_string(), num(k as f64 * dt_s, 2), num(*d, 4)]);
        }
    }
    t
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t = Table::new([
        "model",
        "seed",
        "min_intruder_m",
        "violations",
        "min_separation_m",
        "travelled_m",
        "time_to_goal_s",
        "reached",
    ]);
    for e in episodes {
        t.push([
            e.model.as_str().to_string(),
            e.seed.to_string(),
            num(e.min_intruder_m, 4),
            e.violations.to_string(),
            num(e.min_separation_m, 4),
            num(e.travelled_m, 4),
            num(e.time_to_goal_s, 4),
            e.reached.to_string(),
        ]);
    }
    t
}

/// Findings, as measured: which models kept the safety distance and what it cost.
pub fn checks(rows: &[Row], safety_distance_m: f64) -> Vec<String> {
    rows.iter()
        .map(|r| {
            let kept = if r.violations == 0 {
                format!("no agent came within {safety_distance_m} m of the intruder in any seed")
            } else {
                format!(
                    "agents came within {safety_distance_m} m of the intruder in {} of {} seeds ({} step·agent pairs)",
                    r.violating_episodes, r.min_intruder.n, r.violations
                )
            };
            format!(
                "`{}`: {kept}; nearest {:.3} m (worst {:.3} m); {}/{} agents reached their goals, travelling {:.2} m.",
                r.model.as_str(),
                r.min_intruder.mean,
                r.min_intruder_worst_m,
                r.reached,
                r.agent_episodes,
                r.travelled.mean
            )
        })
        .collect()
}

fn figure(rows: &[Row], settings: &Settings) -> Vec<Chart> {
    let dt = settings.swap.params.dt_s;
    let safety = settings.swap.params.safety_distance_m;
    let mut near = Chart::new(
        format!("{} agents, N = {}: nearest agent to the intruder", settings.agents, sci(settings.samples as f64)),
        "t (s)",
        "distance (m), mean over seeds",
    );
    for (k, r) in rows.iter().enumerate() {
        near.series.push(
            Series::line(r.model.as_str(), plot::color(k))
                .with_points(r.nearest_mean_per_step.iter().enumerate().map(|(t, d)| Point::new(t as f64 * dt, *d))),
        );
    }
    near.hlines.push(HLine {
        y: safety,
        label: format!("safety distance {safety} m"),
        color: plot::color(7),
        dashed: true,
    });
    let mut travel = Chart::new("travelled per model", "model (0 ignored, 1 const-vel, 2 bounded-rational)", "m");
    travel.series.push(Series::line("mean travelled ± std", plot::color(0)).with_points(rows.iter().map(|r| {
        let x = UncontrolledModel::ALL.iter().position(|m| *m == r.model).unwrap_or(0) as f64;
        Point::with_err(x, r.travelled.mean, r.travelled.std)
    })));
    vec![near, travel]
}

impl Experiment for Settings {
    setting_items!(full, seeds);
    type Label = UncontrolledModel;

    fn samples_mut(&mut self) -> Option<&mut usize> {
        Some(&mut self.samples)
    }

    fn plan(&self) -> anyhow::Result<Vec<(UncontrolledModel, Job)>> {
        Ok(self.jobs())
    }

    /// The table by model, the checks, the figure and `intruder-episodes.csv`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<UncontrolledModel>) -> anyhow::Result<Analysis> {
        let episodes: Vec<EpisodeRow> = outcome.map(|m, j, r, _| EpisodeRow::of(*m, j, r));
        let rows = aggregate(&episodes);
        let p = &self.path;
        let at = |k: usize| p.waypoints_m.get(k).map_or_else(String::new, |w| format!("({}, {}, {})", w.x, w.y, w.z));
        Ok(Analysis {
            title: "intruder: an uncontrolled body crossing a swap (issue #13)".into(),
            intro: vec![
                format!(
                    "Setting `{}`: swap on a {} m circle at {} m altitude, {} agents at β = {}, N = {} samples per \
                     best response, seeds 1..={}; an intruder nobody plans for flies straight from {} to {} at {} \
                     m/s from t = {} s. {}.",
                    ctx.setting,
                    self.swap.diameter_m,
                    self.swap.altitude_m,
                    self.agents,
                    self.beta,
                    sci(self.samples as f64),
                    self.seeds,
                    at(0),
                    at(p.waypoints_m.len().saturating_sub(1)),
                    p.speed_mps,
                    p.start_s,
                    describe_params(&self.swap.params)
                ),
                "Models (`uncontrolled.<n>.model`): `ignored` (not predicted: the planners do not know it is \
                 there), `constant-velocity` (its velocity over the last step held for the horizon), \
                 `bounded-rational` (a best response toward the most probable of the four diagonal corners at \
                 the β its motion implies, from a joint goal × β posterior updated every cycle). `min distance \
                 to it` is each episode's smallest agent↔intruder centre distance, mean ± std over seeds; \
                 `worst` the smallest over all seeds; `below 0.25 m` the (step, agent) pairs under the safety \
                 distance, summed over seeds; `travelled` the mean over agents, ± std over seeds; `time to \
                 goal` over the agents that reached it."
                    .into(),
            ],
            table_markdown: table(&rows).to_markdown(),
            notes_heading: "Findings (as measured)".into(),
            notes: checks(&rows, self.swap.params.safety_distance_m),
            timing_note: None,
            csv: csv(&rows, self.swap.params.dt_s),
            figure: Figure::new(
                figure(&rows, self),
                2,
                (640, 480),
                "the agents' nearest distance to the intruder against time, and the travelled distance, per model",
            ),
            extras: vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::{Context, RunContext};

    #[test]
    fn the_quick_setting_runs_in_seconds_and_prediction_keeps_the_safety_distance() {
        let dir = tempfile::tempdir().expect("tempdir");
        let ctx = Context { out_dir: dir.path().into(), run: RunContext::default(), setting: "quick".into() };
        let started = std::time::Instant::now();
        let report = Settings::quick().run(&ctx).expect("the experiment runs");
        assert!(started.elapsed().as_secs_f64() < 60.0, "{:?}", started.elapsed());
        assert!(report.csv_path.exists() && report.plot_path.exists() && report.markdown_path.exists());
        let md = std::fs::read_to_string(&report.markdown_path).expect("markdown");
        for model in UncontrolledModel::ALL {
            assert!(md.contains(&format!("| {}", model.as_str())), "{md}");
        }
        // the figures behind the table: predicted, nobody comes within 0.25 m and all arrive
        let episodes = std::fs::read_to_string(dir.path().join("intruder-episodes.csv")).expect("episodes csv");
        let mut ignored_min = f64::INFINITY;
        for line in episodes.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let (model, d, violations, reached) = (f[0], f[2].parse::<f64>().expect("distance"), f[3], f[7]);
            if model == "ignored" {
                ignored_min = ignored_min.min(d);
            } else {
                assert!(d > 0.25 && violations == "0", "{line}");
                assert_eq!(reached, "4", "{line}");
            }
        }
        assert!(ignored_min < 0.6, "the ignored intruder should cross the swap: nearest {ignored_min}");
    }

    #[test]
    fn aggregates_by_model() {
        let ep = |model, seed, d: f64, v| EpisodeRow {
            model,
            seed,
            min_intruder_m: d,
            violations: v,
            min_separation_m: 1.0,
            travelled_m: 4.5,
            time_to_goal_s: 7.0,
            reached: 4,
            agents: 4,
            nearest_per_step: vec![3.0, d],
        };
        let rows = aggregate(&[
            ep(UncontrolledModel::Ignored, 1, 0.1, 2),
            ep(UncontrolledModel::Ignored, 2, 0.3, 0),
            ep(UncontrolledModel::ConstantVelocity, 1, 1.0, 0),
        ]);
        assert_eq!(rows.len(), 2);
        assert_eq!((rows[0].violations, rows[0].violating_episodes), (2, 1));
        assert!((rows[0].min_intruder.mean - 0.2).abs() < 1e-12 && rows[0].min_intruder_worst_m == 0.1);
        assert_eq!(rows[0].nearest_mean_per_step, vec![3.0, 0.2]);
        let notes = checks(&rows, 0.25);
        assert!(notes[0].contains("in 1 of 2 seeds") && notes[1].contains("no agent came within"), "{notes:?}");
    }
}
