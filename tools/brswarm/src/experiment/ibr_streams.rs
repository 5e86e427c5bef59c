//! `ibr-streams`: common random numbers (`game.ibr_streams = "common"`) against a fresh
//! sample stream in every IBR iteration (`"per-iteration"`, the behaviour before
//! common random numbers), on the swaps of `configs/swap4.toml` … `swap10.toml`.
//!
//! With common random numbers each agent reuses its stream in every iteration of a
//! cycle, so its best response is a deterministic function of the others' plans and IBR
//! can stop on a fixed point; with a fresh stream every iteration each best response is
//! a new Monte-Carlo estimate whose noise alone can keep plans moving by more than the
//! convergence tolerance. Per (config, streams) over seeds: the fraction of cycles whose
//! IBR stopped converged (before the iteration limit), the same over the cycles *en
//! route* (some agent not yet within the goal tolerance of its goal when the cycle
//! plans; once all have arrived, IBR converges easily with either policy), the mean
//! iterations per cycle and per converged cycle, the mean travelled distance per agent, the smallest
//! separation (the minimum over seeds, and the mean ± std of every episode's minimum),
//! the fraction of agents at their goal at the end and the collisions.
//!
//! The configs are read as they are (TOML, through [`brswarm_config::RunConfig`]; paths
//! relative to the working directory) with `game.samples`, `game.ibr_streams` and, when
//! set, `game.steps` overridden; everything else (Gauss-Seidel, ≤ 10 iterations, 0.02 m
//! tolerance, β = 0.1, the 6 m circle) is the config's. Seeds 1..=S.
//!
//! Full setting: K = 2e4 samples, 5 seeds, the configs' 80 steps. Quick: 2 seeds, 30 steps.
//!
//! # Example
//! ```
//! use brswarm::experiment::ibr_streams::{EpisodeRow, rows};
//! use brswarm_game::IbrStreams;
//! let e = |seed, converged, travelled_m| EpisodeRow {
//!     config: "swap4".into(),
//!     agents: 4,
//!     streams: IbrStreams::Common,
//!     seed,
//!     cycles: 4,
//!     converged_cycles: converged,
//!     iterations: 12,
//!     converged_iterations: 2 * converged,
//!     en_route_cycles: 4,
//!     en_route_converged: converged,
//!     travelled_m,
//!     min_separation_m: 1.0,
//!     reached: 4,
//!     collisions: 0,
//! };
//! let r = rows(&[e(1, 3, 6.0), e(2, 1, 7.0)]);
//! assert_eq!(r.len(), 1);
//! assert_eq!(r[0].converged_fraction, 0.5); // 4 of 8 cycles
//! assert_eq!(r[0].iterations_per_cycle, 3.0); // 24 iterations in 8 cycles
//! assert_eq!(r[0].travelled_m.mean, 6.5);
//! ```

use brswarm_game::{EpisodeResult, IbrStreams};

use anyhow::Context as _;

use super::config_runs::ConfigRuns;
use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd, clearly_different, ratio};
use super::sweep::Job;
use super::table::Table;
use crate::format::{fixed, num, percent, plain, sci};
use crate::plot::{self, Chart, HLine, Point, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "ibr-streams";

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The configs, seeds, steps and overrides.
    pub runs: ConfigRuns,
    /// The stream policies compared.
    pub streams: Vec<IbrStreams>,
    /// Samples K per best response (`game.samples`).
    pub samples: usize,
}

impl Settings {
    /// The full setting: swap4, 6, 8, 10 at K = 2e4, 5 seeds, the configs' 80 steps.
    pub fn full() -> Self {
        Self {
            runs: ConfigRuns::full(&["swap4", "swap6", "swap8", "swap10"]),
            streams: vec![IbrStreams::PerIteration, IbrStreams::Common],
            samples: 20_000,
        }
    }

    /// The quick setting: 2 seeds, 30 steps.
    pub fn quick() -> Self {
        let full = Self::full();
        Self { runs: full.runs.quick(), ..full }
    }

    /// The overrides of one stream policy, in the order they are applied.
    pub fn sets(&self, streams: IbrStreams) -> Vec<String> {
        self.runs.sets(self.policy_sets(streams))
    }

    /// The overrides of one stream policy alone: the samples and the policy.
    fn policy_sets(&self, streams: IbrStreams) -> Vec<String> {
        vec![format!("game.samples={}", self.samples), format!("game.ibr_streams={}", streams.as_str())]
    }

    /// The episodes, ordered by config, streams, seed, each with its config label and
    /// stream policy.
    pub fn jobs(&self) -> anyhow::Result<Vec<(String, IbrStreams, Job)>> {
        self.runs.jobs(&self.streams, |&s| self.policy_sets(s), |&s| s)
    }
}

/// One episode's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// Config label (file stem).
    pub config: String,
    /// Agents.
    pub agents: usize,
    /// Stream policy.
    pub streams: IbrStreams,
    /// Seed.
    pub seed: u64,
    /// IBR cycles (executed steps).
    pub cycles: usize,
    /// Cycles whose IBR stopped converged.
    pub converged_cycles: usize,
    /// IBR iterations, summed over cycles.
    pub iterations: usize,
    /// IBR iterations, summed over the converged cycles.
    pub converged_iterations: usize,
    /// Cycles planned while some agent was farther than the goal tolerance from its goal.
    pub en_route_cycles: usize,
    /// Of those, the cycles whose IBR stopped converged.
    pub en_route_converged: usize,
    /// Mean travelled distance over agents (m).
    pub travelled_m: f64,
    /// Smallest separation of any two agents at any step (m).
    pub min_separation_m: f64,
    /// Agents at their goal at the end.
    pub reached: usize,
    /// Collisions ((step, pair) below the safety distance).
    pub collisions: usize,
}

impl EpisodeRow {
    /// The figures of `result`, an episode of `job` from config `config` with `streams`.
    pub fn of(config: &str, streams: IbrStreams, job: &Job, result: &EpisodeResult) -> Self {
        let m = &result.metrics;
        let converged = result.ibr_converged.iter().zip(&result.ibr_iterations).filter(|(c, _)| **c);
        let tol = job.params.goal_tolerance_m;
        let en_route: Vec<bool> = result
            .states
            .iter()
            .take(result.ibr_converged.len())
            .map(|s| s.iter().zip(&job.scenario.agents).any(|(p, a)| (p - a.goal).norm() > tol))
            .collect();
        Self {
            config: config.to_string(),
            agents: job.scenario.len(),
            streams,
            seed: job.seed,
            cycles: result.ibr_iterations.len(),
            converged_cycles: result.ibr_converged.iter().filter(|c| **c).count(),
            iterations: result.ibr_iterations.iter().sum(),
            converged_iterations: converged.map(|(_, it)| *it).sum(),
            en_route_cycles: en_route.iter().filter(|e| **e).count(),
            en_route_converged: en_route.iter().zip(&result.ibr_converged).filter(|(e, c)| **e && **c).count(),
            travelled_m: stats::mean(m.agents.iter().map(|a| a.travelled_m)),
            min_separation_m: m.min_separation_m,
            reached: m.agents.iter().filter(|a| a.reached_goal).count(),
            collisions: m.collisions,
        }
    }
}

/// One (config, streams) over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Config label.
    pub config: String,
    /// Agents.
    pub agents: usize,
    /// Stream policy.
    pub streams: IbrStreams,
    /// Episodes (seeds).
    pub seeds: usize,
    /// Converged cycles / cycles, over all seeds.
    pub converged_fraction: f64,
    /// Converged en-route cycles / en-route cycles, over all seeds.
    pub en_route_converged_fraction: f64,
    /// En-route cycles / cycles, over all seeds.
    pub en_route_fraction: f64,
    /// Iterations / cycles, over all seeds.
    pub iterations_per_cycle: f64,
    /// Iterations of converged cycles / converged cycles (NaN without any).
    pub iterations_per_converged_cycle: f64,
    /// Mean travelled distance per agent, over seeds (m).
    pub travelled_m: MeanStd,
    /// Smallest separation over all seeds (m).
    pub min_separation_min_m: f64,
    /// Every episode's smallest separation, over seeds (m).
    pub min_separation_m: MeanStd,
    /// Agents at their goal / agent-episodes.
    pub at_goal_fraction: f64,
    /// Collisions, summed over seeds.
    pub collisions: usize,
}

/// One row per (config, streams), in order of first appearance in `episodes`.
pub fn rows(episodes: &[EpisodeRow]) -> Vec<Row> {
    stats::distinct(episodes.iter().map(|e| (e.config.as_str(), e.streams)))
        .into_iter()
        .map(|(config, streams)| {
            let g: Vec<&EpisodeRow> = episodes.iter().filter(|e| e.config == config && e.streams == streams).collect();
            let sum = |f: fn(&EpisodeRow) -> usize| g.iter().map(|e| f(e)).sum::<usize>() as f64;
            let seps: Vec<f64> = g.iter().map(|e| e.min_separation_m).collect();
            Row {
                config: config.to_string(),
                agents: g[0].agents,
                streams,
                seeds: g.len(),
                converged_fraction: ratio(sum(|e| e.converged_cycles), sum(|e| e.cycles)),
                en_route_converged_fraction: ratio(sum(|e| e.en_route_converged), sum(|e| e.en_route_cycles)),
                en_route_fraction: ratio(sum(|e| e.en_route_cycles), sum(|e| e.cycles)),
                iterations_per_cycle: ratio(sum(|e| e.iterations), sum(|e| e.cycles)),
                iterations_per_converged_cycle: ratio(sum(|e| e.converged_iterations), sum(|e| e.converged_cycles)),
                travelled_m: MeanStd::of(&g.iter().map(|e| e.travelled_m).collect::<Vec<_>>()),
                min_separation_min_m: stats::min(seps.iter().copied()),
                min_separation_m: MeanStd::of(&seps),
                at_goal_fraction: ratio(sum(|e| e.reached), sum(|e| e.agents)),
                collisions: g.iter().map(|e| e.collisions).sum(),
            }
        })
        .collect()
}

/// The table: one row per (config, streams).
pub fn table(rows: &[Row]) -> Table {
    let mut t = Table::new([
        "config",
        "agents",
        "streams",
        "seeds",
        "converged cycles",
        "converged, en route",
        "iterations / cycle",
        "iterations / converged cycle",
        "travelled / agent (m)",
        "min sep, min (m)",
        "min sep, mean ± std (m)",
        "agents at goal",
        "collisions",
    ]);
    for r in rows {
        t.push([
            r.config.clone(),
            r.agents.to_string(),
            r.streams.as_str().to_string(),
            r.seeds.to_string(),
            percent(r.converged_fraction),
            format!("{} of {}", percent(r.en_route_converged_fraction), percent(r.en_route_fraction)),
            fixed(r.iterations_per_cycle, 2),
            fixed(r.iterations_per_converged_cycle, 2),
            r.travelled_m.format(3),
            fixed(r.min_separation_min_m, 3),
            r.min_separation_m.format(3),
            percent(r.at_goal_fraction),
            r.collisions.to_string(),
        ]);
    }
    t
}

/// The row of (`config`, `streams`), if measured.
fn find<'a>(rows: &'a [Row], config: &str, streams: IbrStreams) -> Option<&'a Row> {
    rows.iter().find(|r| r.config == config && r.streams == streams)
}

/// Findings, one sentence each, as measured: per config common against per-iteration,
/// and the issue's target (most cycles converge in the 6-agent swap).
pub fn checks(rows: &[Row], iteration_limit: usize) -> Vec<String> {
    let mut notes = Vec::new();
    for c in stats::distinct(rows.iter().map(|r| r.config.as_str())) {
        let (Some(per), Some(common)) = (find(rows, c, IbrStreams::PerIteration), find(rows, c, IbrStreams::Common))
        else {
            continue;
        };
        let (d, se, clear) = clearly_different(&common.travelled_m, &per.travelled_m);
        notes.push(format!(
            "{c} ({} agents): converged cycles {} (common) vs {} (per-iteration), en route {} vs {}; iterations \
             per cycle {} vs {}; travelled per agent {} vs {} m (common − per-iteration {:+.3} ± {} m SE, {} at \
             95 %); smallest separation {} vs {} m.",
            common.agents,
            percent(common.converged_fraction),
            percent(per.converged_fraction),
            percent(common.en_route_converged_fraction),
            percent(per.en_route_converged_fraction),
            fixed(common.iterations_per_cycle, 2),
            fixed(per.iterations_per_cycle, 2),
            common.travelled_m.format(3),
            per.travelled_m.format(3),
            d,
            fixed(se, 3),
            if clear { "clear" } else { "not clear" },
            fixed(common.min_separation_min_m, 3),
            fixed(per.min_separation_min_m, 3),
        ));
    }
    for r in rows.iter().filter(|r| r.agents == 6) {
        notes.push(format!(
            "Target (most cycles converge before the {iteration_limit}-iteration limit in the 6-agent swap): {} with {} \
             streams ({} of cycles converged; {} of the cycles en route).",
            if r.converged_fraction > 0.5 { "met" } else { "not met" },
            r.streams.as_str(),
            percent(r.converged_fraction),
            percent(r.en_route_converged_fraction)
        ));
    }
    notes
}

fn figure(rows: &[Row], iteration_limit: usize) -> [Chart; 2] {
    let mut conv = Chart::new("cycles whose IBR converged", "agents", "converged fraction of cycles");
    conv.y_range = Some((0.0, 1.05));
    conv.legend = Some(plotters::chart::SeriesLabelPosition::LowerLeft);
    let mut its = Chart::new("IBR iterations per cycle", "agents", "mean iterations per cycle");
    its.y_range = Some((0.0, iteration_limit as f64 * 1.1));
    its.legend = Some(plotters::chart::SeriesLabelPosition::LowerRight);
    its.hlines.push(HLine {
        y: iteration_limit as f64,
        label: format!("limit {iteration_limit}"),
        color: plot::REFERENCE_GREY,
        dashed: true,
    });
    for (i, s) in stats::distinct(rows.iter().map(|r| r.streams)).into_iter().enumerate() {
        let g: Vec<&Row> = rows.iter().filter(|r| r.streams == s).collect();
        let series = |f: fn(&Row) -> f64| {
            Series::line(s.as_str(), plot::color(i)).with_points(g.iter().map(|r| Point::new(r.agents as f64, f(r))))
        };
        conv.series.push(series(|r| r.converged_fraction));
        its.series.push(series(|r| r.iterations_per_cycle));
    }
    [conv, its]
}

fn csv(rows: &[Row]) -> Table {
    let mut t = Table::new([
        "config",
        "agents",
        "streams",
        "seeds",
        "converged_fraction",
        "en_route_converged_fraction",
        "en_route_fraction",
        "iterations_per_cycle",
        "iterations_per_converged_cycle",
        "travelled_per_agent_mean_m",
        "travelled_per_agent_std_m",
        "min_separation_min_m",
        "min_separation_mean_m",
        "min_separation_std_m",
        "at_goal_fraction",
        "collisions",
    ]);
    for r in rows {
        t.push([
            r.config.clone(),
            r.agents.to_string(),
            r.streams.as_str().to_string(),
            r.seeds.to_string(),
            num(r.converged_fraction, 4),
            num(r.en_route_converged_fraction, 4),
            num(r.en_route_fraction, 4),
            num(r.iterations_per_cycle, 4),
            num(r.iterations_per_converged_cycle, 4),
            num(r.travelled_m.mean, 4),
            num(r.travelled_m.std, 4),
            num(r.min_separation_min_m, 4),
            num(r.min_separation_m.mean, 4),
            num(r.min_separation_m.std, 4),
            num(r.at_goal_fraction, 4),
            r.collisions.to_string(),
        ]);
    }
    t
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t = Table::new([
        "config",
        "agents",
        "streams",
        "seed",
        "cycles",
        "converged_cycles",
        "iterations",
        "converged_iterations",
        "en_route_cycles",
        "en_route_converged",
        "travelled_per_agent_m",
        "min_separation_m",
        "reached",
        "collisions",
    ]);
    for e in episodes {
        t.push([
            e.config.clone(),
            e.agents.to_string(),
            e.streams.as_str().to_string(),
            e.seed.to_string(),
            e.cycles.to_string(),
            e.converged_cycles.to_string(),
            e.iterations.to_string(),
            e.converged_iterations.to_string(),
            e.en_route_cycles.to_string(),
            e.en_route_converged.to_string(),
            num(e.travelled_m, 4),
            num(e.min_separation_m, 4),
            e.reached.to_string(),
            e.collisions.to_string(),
        ]);
    }
    t
}

impl Experiment for Settings {
    setting_items!(full, runs.seeds);
    type Label = (String, IbrStreams);

    fn plan(&self) -> anyhow::Result<Vec<((String, IbrStreams), Job)>> {
        ConfigRuns::plan(self.jobs()?, &format!("{NAME}: no configs or no seeds"))
    }

    /// The table by (config, streams), the findings (with the machine's load), the
    /// two-panel figure and `ibr-streams-episodes.csv`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<(String, IbrStreams)>) -> anyhow::Result<Analysis> {
        let params = &outcome.jobs.first().context("no jobs")?.params;
        let episodes: Vec<EpisodeRow> = outcome.map(|(c, s), j, r, _| EpisodeRow::of(c, *s, j, r));
        let rows = rows(&episodes);
        let limit = params.ibr.iterations;
        Ok(Analysis {
            title: "ibr-streams: common random numbers against a fresh stream per IBR iteration".into(),
            intro: vec![
                format!(
                    "Setting `{}`: configs {} (read from the files, agents and circle as there), K = {} samples per \
                     best response, `game.ibr_streams` ∈ {{{}}}, seeds 1..={}{}. {} (the parameters of the first \
                     config; the swaps share them).",
                    ctx.setting,
                    self.runs.list(),
                    sci(self.samples as f64),
                    self.streams.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", "),
                    self.runs.seeds,
                    self.runs.steps_note(),
                    describe_params(params)
                ),
                format!(
                    "**Definitions.** A cycle is one executed step and its IBR. *Converged cycles*: cycles whose IBR \
                     stopped because no trajectory point moved more than {} m in an iteration (the others stopped at \
                     the {limit}-iteration limit), over all cycles of all seeds. *Converged, en route*: `x of y`: x \
                     converged among the cycles planned while some agent was farther than {} m from its goal, which \
                     are y of all cycles. *Iterations / cycle*: Σ iterations / Σ cycles; */ converged cycle*: the \
                     same over converged cycles only. *Travelled / agent*: every episode's mean path length over \
                     agents, mean ± sample std over seeds. *Min sep*: every episode's smallest distance between any \
                     two agents at any step; the minimum over seeds and mean ± std over seeds. *Agents at goal*: \
                     agents within {} m of their goal at the end (and from then on), over agent-episodes.",
                    plain(params.ibr.convergence_tol_m),
                    plain(params.goal_tolerance_m),
                    plain(params.goal_tolerance_m)
                ),
            ],
            table_markdown: table(&rows).to_markdown(),
            notes_heading: "Findings (as measured)".into(),
            notes: checks(&rows, limit),
            timing_note: Some(outcome.load_note(false)),
            csv: csv(&rows),
            figure: Figure::new(
                figure(&rows, limit).into(),
                2,
                (720, 540),
                "converged fraction of cycles and iterations per cycle against agents",
            ),
            extras: vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[allow(clippy::too_many_arguments)]
    fn ep(
        config: &str,
        streams: IbrStreams,
        seed: u64,
        cycles: usize,
        converged: usize,
        iterations: usize,
        converged_iterations: usize,
        travelled_m: f64,
        min_sep: f64,
        reached: usize,
    ) -> EpisodeRow {
        // the first 6 cycles en route, converged as far as there are converged cycles beyond the last 4
        let en_route_cycles = 6.min(cycles);
        EpisodeRow {
            config: config.into(),
            agents: 4,
            streams,
            seed,
            cycles,
            converged_cycles: converged,
            iterations,
            converged_iterations,
            en_route_cycles,
            en_route_converged: converged.saturating_sub(cycles - en_route_cycles),
            travelled_m,
            min_separation_m: min_sep,
            reached,
            collisions: seed as usize,
        }
    }

    #[test]
    fn rows_pool_cycles_over_seeds() {
        use IbrStreams::{Common, PerIteration};
        let eps = [
            ep("swap4", PerIteration, 1, 10, 2, 80, 6, 6.5, 1.0, 3),
            ep("swap4", PerIteration, 2, 10, 4, 70, 14, 6.7, 0.8, 4),
            ep("swap4", Common, 1, 10, 10, 25, 25, 6.4, 1.1, 4),
            ep("swap4", Common, 2, 10, 9, 30, 20, 6.6, 0.9, 4),
        ];
        let r = rows(&eps);
        assert_eq!(r.len(), 2);
        let (per, common) = (&r[0], &r[1]);
        assert_eq!((per.config.as_str(), per.streams, per.seeds, per.agents), ("swap4", PerIteration, 2, 4));
        assert_eq!(per.converged_fraction, 6.0 / 20.0);
        assert_eq!((per.en_route_converged_fraction, per.en_route_fraction), (0.0, 12.0 / 20.0));
        assert_eq!(per.iterations_per_cycle, 150.0 / 20.0);
        assert_eq!(per.iterations_per_converged_cycle, 20.0 / 6.0);
        assert_eq!(per.travelled_m.mean, (6.5 + 6.7) / 2.0);
        assert_eq!(per.min_separation_min_m, 0.8);
        assert_eq!(per.min_separation_m.mean, 0.9);
        assert_eq!(per.at_goal_fraction, 7.0 / 8.0);
        assert_eq!(per.collisions, 3);
        assert_eq!(common.converged_fraction, 19.0 / 20.0);
        assert_eq!(common.en_route_converged_fraction, 11.0 / 12.0);
        assert_eq!(common.iterations_per_cycle, 55.0 / 20.0);
        assert_eq!(common.iterations_per_converged_cycle, 45.0 / 19.0);
        assert_eq!(common.at_goal_fraction, 1.0);
        let t = table(&r);
        assert_eq!(
            t.rows[0],
            [
                "swap4",
                "4",
                "per-iteration",
                "2",
                "30.0 %",
                "0.0 % of 60.0 %",
                "7.50",
                "3.33",
                "6.600 ± 0.141",
                "0.800",
                "0.900 ± 0.141",
                "87.5 %",
                "3"
            ]
        );
        assert_eq!(t.rows[1][4..8], ["95.0 %", "91.7 % of 60.0 %", "2.75", "2.37"]);
    }

    #[test]
    fn episode_figures_count_cycles_en_route() {
        use brswarm_game::{EpisodeMetrics, GameParams, Scenario};
        let scenario = Scenario::swap(2, 2.0, 0.3, 0.1, 100);
        let (a, b) = (&scenario.agents[0], &scenario.agents[1]);
        let mid = (a.start + a.goal) / 2.0;
        // both meet in the middle (0 m apart) at t = 1, are at their goals from t = 2
        let states = vec![vec![a.start, b.start], vec![mid, mid], vec![a.goal, b.goal], vec![a.goal, b.goal]];
        let metrics = EpisodeMetrics::compute(&scenario, &states, 0.2, 0.25, 0.1);
        let result = EpisodeResult {
            states,
            ibr_iterations: vec![10, 3, 1],
            ibr_converged: vec![false, true, true],
            metrics,
            shield_interventions: 0,
            rationality: Vec::new(),
            others_beta: Vec::new(),
            uncontrolled_states: Vec::new(),
        };
        let job = Job { scenario, params: GameParams { steps: 3, ..GameParams::default() }, seed: 7 };
        let e = EpisodeRow::of("two", IbrStreams::Common, &job, &result);
        assert_eq!((e.agents, e.seed, e.cycles, e.converged_cycles), (2, 7, 3, 2));
        assert_eq!((e.iterations, e.converged_iterations), (14, 4));
        // cycles 0 and 1 plan en route, cycle 2 from the goals
        assert_eq!((e.en_route_cycles, e.en_route_converged), (2, 1));
        assert!((e.travelled_m - 2.0).abs() < 1e-12);
        assert_eq!((e.min_separation_m, e.reached, e.collisions), (0.0, 2, 1));
    }

    #[test]
    fn no_converged_cycle_gives_no_iteration_figure() {
        let r = rows(&[ep("swap6", IbrStreams::PerIteration, 1, 5, 0, 50, 0, 6.0, 1.0, 0)]);
        assert!(r[0].iterations_per_converged_cycle.is_nan());
        assert_eq!(r[0].converged_fraction, 0.0);
        assert_eq!(table(&r).rows[0][7], "–");
    }

    #[test]
    fn checks_compare_the_policies_and_the_target() {
        let mut eps = vec![
            ep("swap6", IbrStreams::PerIteration, 1, 10, 4, 80, 6, 6.5, 1.0, 6),
            ep("swap6", IbrStreams::Common, 1, 10, 9, 30, 20, 6.4, 1.0, 6),
        ];
        for e in &mut eps {
            e.agents = 6;
        }
        let notes = checks(&rows(&eps), 10);
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(notes[0].starts_with("swap6 (6 agents): converged cycles 90.0 % (common) vs 40.0 % (per-iteration)"));
        // one seed each: no spread, no claim
        assert!(notes[0].contains("(common − per-iteration -0.100 ± – m SE, not clear at 95 %)"), "{}", notes[0]);
        assert!(notes[1].contains("not met with per-iteration streams (40.0 %"), "{}", notes[1]);
        assert!(notes[2].contains("met with common streams (90.0 %"), "{}", notes[2]);
    }

    #[test]
    fn settings_override_streams_samples_and_steps() {
        let s = Settings::quick();
        assert_eq!((s.runs.seeds, s.samples, s.runs.configs.len()), (2, 20_000, 4));
        assert_eq!(s.sets(IbrStreams::Common), ["game.samples=20000", "game.ibr_streams=common", "game.steps=30"]);
        assert_eq!(
            Settings::full().sets(IbrStreams::PerIteration),
            ["game.samples=20000", "game.ibr_streams=per-iteration"]
        );
    }
}
