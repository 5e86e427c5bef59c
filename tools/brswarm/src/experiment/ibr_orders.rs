//! `ibr-orders`: the IBR update orders on the swaps and the lab configs — Gauss-Seidel,
//! wavefront (Gauss-Seidel's order, agents out of each other's reach in one round),
//! damped Jacobi (damping 0.5) and plain Jacobi.
//!
//! Per (config, order) over seeds: IBR iterations per second of wall time, the wall time
//! per cycle, rounds per iteration, iterations per cycle, the converged fraction of
//! cycles, the mean travelled distance per agent, the smallest separation (minimum over
//! seeds and mean ± std), agents at their goal, and for wavefront whether its episodes
//! equal Gauss-Seidel's of the same seed exactly ([`same_result`]; by construction they
//! must: see `brswarm_game::ibr_schedule::wavefront_rounds`).
//!
//! **Timing.** Episodes play one after the other, each on the whole rayon pool (the
//! best response's sample chunks, and the agents of a Jacobi or wavefront round, in
//! parallel); every executed step is timed in process ([`super::sweep::StepTiming`]).
//! Iterations per second = Σ iterations / Σ step wall time over the seeds. These
//! figures depend on the machine, its load and the pool size; everything else is a
//! pure function of the seed.
//!
//! The configs are read as they are (TOML, through [`brswarm_config::RunConfig`]; paths
//! relative to the working directory) with `game.ibr_order` and `game.ibr_damping`
//! overridden (and `game.steps` when set); only their scenario and game parts are used
//! (offline episodes). Seeds 1..=S.
//!
//! Full setting: configs `swap6`, `swap10`, `lab-6cf-swap`, `lab-4cf-obstacles` at their
//! K = 2e4, 5 seeds, their 80 steps. Quick: 2 seeds, 30 steps.
//!
//! # Example
//! ```
//! use brswarm::experiment::ibr_orders::{EpisodeRow, same_result};
//! let e = |order: &str, travelled: f64| EpisodeRow {
//!     config: "swap6".into(),
//!     agents: 6,
//!     order: order.into(),
//!     seed: 1,
//!     cycles: 2,
//!     converged_cycles: 2,
//!     iterations: 4,
//!     rounds: 24,
//!     ibr_wall_s: 0.1,
//!     travelled_per_agent_m: vec![travelled; 6],
//!     min_separation_m: 1.0,
//!     reached: 6,
//!     collisions: 0,
//! };
//! assert_eq!(same_result(&[e("gauss-seidel", 6.0), e("wavefront", 6.0)], "swap6", "gauss-seidel", "wavefront"), (1, 1));
//! assert_eq!(same_result(&[e("gauss-seidel", 6.0), e("wavefront", 6.1)], "swap6", "gauss-seidel", "wavefront"), (0, 1));
//! ```

use brswarm_game::{EpisodeResult, IbrOrder};

use super::config_runs::ConfigRuns;
use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd, clearly_different, ratio};
use super::sweep::{Job, StepTiming};
use super::table::Table;
use crate::format::{fixed, num, percent, plain};
use crate::plot::{self, Chart, Point, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "ibr-orders";

/// The label of the Gauss-Seidel variant, the reference of [`same_result`].
pub const GAUSS_SEIDEL: &str = "gauss-seidel";
/// The label of the wavefront variant.
pub const WAVEFRONT: &str = "wavefront";

/// One IBR variant: an order and a damping.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Label in tables (`gauss-seidel`, `wavefront`, `jacobi-d0.5`, `jacobi`).
    pub label: String,
    /// `game.ibr_order`.
    pub order: IbrOrder,
    /// `game.ibr_damping`, in [0, 1).
    pub damping: f64,
}

impl Variant {
    /// An undamped order labelled by its config spelling.
    pub fn plain(order: IbrOrder) -> Self {
        Self { label: order.as_str().into(), order, damping: 0.0 }
    }

    /// The overrides of this variant.
    pub fn sets(&self) -> Vec<String> {
        vec![format!("game.ibr_order={}", self.order.as_str()), format!("game.ibr_damping={}", self.damping)]
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The configs, seeds, steps and overrides.
    pub runs: ConfigRuns,
    /// The variants compared.
    pub variants: Vec<Variant>,
}

impl Settings {
    /// The full setting: swap6, swap10, lab-6cf-swap, lab-4cf-obstacles; Gauss-Seidel,
    /// wavefront, Jacobi with damping 0.5 and plain Jacobi; 5 seeds; the configs' steps.
    pub fn full() -> Self {
        Self {
            runs: ConfigRuns::full(&["swap6", "swap10", "lab-6cf-swap", "lab-4cf-obstacles"]),
            variants: vec![
                Variant::plain(IbrOrder::GaussSeidel),
                Variant::plain(IbrOrder::Wavefront),
                Variant { label: "jacobi-d0.5".into(), order: IbrOrder::Jacobi, damping: 0.5 },
                Variant::plain(IbrOrder::Jacobi),
            ],
        }
    }

    /// The quick setting: 2 seeds, 30 steps.
    pub fn quick() -> Self {
        let full = Self::full();
        Self { runs: full.runs.quick(), ..full }
    }

    /// The overrides of `variant`, in the order they are applied.
    pub fn sets(&self, variant: &Variant) -> Vec<String> {
        self.runs.sets(variant.sets())
    }

    /// The episodes, ordered by config, variant, seed, each with its config and variant label.
    pub fn jobs(&self) -> anyhow::Result<Vec<(String, String, Job)>> {
        self.runs.jobs(&self.variants, Variant::sets, |v| v.label.clone())
    }
}

/// One episode's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// Config label (file stem).
    pub config: String,
    /// Agents.
    pub agents: usize,
    /// Variant label.
    pub order: String,
    /// Seed.
    pub seed: u64,
    /// IBR cycles (executed steps).
    pub cycles: usize,
    /// Cycles whose IBR stopped converged.
    pub converged_cycles: usize,
    /// IBR iterations, summed over cycles.
    pub iterations: usize,
    /// IBR rounds, summed over cycles.
    pub rounds: usize,
    /// Wall time of the steps, summed (s; in process, machine- and load-dependent).
    pub ibr_wall_s: f64,
    /// Every agent's travelled distance, in id order (m).
    pub travelled_per_agent_m: Vec<f64>,
    /// Smallest separation of any two agents at any step (m).
    pub min_separation_m: f64,
    /// Agents at their goal at the end.
    pub reached: usize,
    /// Collisions ((step, pair) below the safety distance).
    pub collisions: usize,
}

impl EpisodeRow {
    /// The figures of `result`, an episode of `job`, timed per step as `steps`.
    pub fn of(config: &str, order: &str, job: &Job, result: &EpisodeResult, steps: &[StepTiming]) -> Self {
        let m = &result.metrics;
        Self {
            config: config.to_string(),
            agents: job.scenario.len(),
            order: order.to_string(),
            seed: job.seed,
            cycles: result.ibr_iterations.len(),
            converged_cycles: result.ibr_converged.iter().filter(|c| **c).count(),
            iterations: result.ibr_iterations.iter().sum(),
            rounds: steps.iter().map(|s| s.rounds).sum(),
            ibr_wall_s: steps.iter().map(|s| s.wall_s).sum(),
            travelled_per_agent_m: m.agents.iter().map(|a| a.travelled_m).collect(),
            min_separation_m: m.min_separation_m,
            reached: m.agents.iter().filter(|a| a.reached_goal).count(),
            collisions: m.collisions,
        }
    }
}

/// Seeds of `config` where variant `other` gave exactly (`==`, bit for bit) the travelled
/// distance of every agent, the smallest separation and the iteration count of variant
/// `reference`, and the seeds compared (both present).
pub fn same_result<'a>(
    episodes: &'a [EpisodeRow],
    config: &'a str,
    reference: &'a str,
    other: &'a str,
) -> (usize, usize) {
    let of = |label: &'a str| episodes.iter().filter(move |e| e.config == config && e.order == label);
    let mut equal = 0;
    let mut compared = 0;
    for r in of(reference) {
        let Some(o) = of(other).find(|o| o.seed == r.seed) else { continue };
        compared += 1;
        if o.travelled_per_agent_m == r.travelled_per_agent_m
            && o.min_separation_m == r.min_separation_m
            && o.iterations == r.iterations
        {
            equal += 1;
        }
    }
    (equal, compared)
}

/// One (config, variant) over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Config label.
    pub config: String,
    /// Agents.
    pub agents: usize,
    /// Variant label.
    pub order: String,
    /// Episodes (seeds).
    pub seeds: usize,
    /// Σ iterations / Σ step wall time (1/s).
    pub iterations_per_s: f64,
    /// Σ step wall time / Σ cycles (ms).
    pub ms_per_cycle: f64,
    /// Σ rounds / Σ iterations.
    pub rounds_per_iteration: f64,
    /// Σ iterations / Σ cycles.
    pub iterations_per_cycle: f64,
    /// Converged cycles / cycles.
    pub converged_fraction: f64,
    /// Every episode's mean travelled distance over agents, over seeds (m).
    pub travelled_m: MeanStd,
    /// Smallest separation over all seeds (m).
    pub min_separation_min_m: f64,
    /// Every episode's smallest separation, over seeds (m).
    pub min_separation_m: MeanStd,
    /// Agents at their goal / agent-episodes.
    pub at_goal_fraction: f64,
    /// Collisions, summed over seeds.
    pub collisions: usize,
    /// For wavefront: [`same_result`] against Gauss-Seidel (equal, compared); else `None`.
    pub same_as_gauss_seidel: Option<(usize, usize)>,
}

/// One row per (config, variant), in order of first appearance in `episodes`; the
/// wavefront rows carry their comparison with Gauss-Seidel.
pub fn rows(episodes: &[EpisodeRow]) -> Vec<Row> {
    stats::distinct(episodes.iter().map(|e| (e.config.as_str(), e.order.as_str())))
        .into_iter()
        .map(|(config, order)| {
            let g: Vec<&EpisodeRow> = episodes.iter().filter(|e| e.config == config && e.order == order).collect();
            let sum = |f: fn(&EpisodeRow) -> usize| g.iter().map(|e| f(e)).sum::<usize>() as f64;
            let wall: f64 = g.iter().map(|e| e.ibr_wall_s).sum();
            let seps: Vec<f64> = g.iter().map(|e| e.min_separation_m).collect();
            Row {
                config: config.to_string(),
                agents: g[0].agents,
                order: order.to_string(),
                seeds: g.len(),
                iterations_per_s: ratio(sum(|e| e.iterations), wall),
                ms_per_cycle: ratio(1e3 * wall, sum(|e| e.cycles)),
                rounds_per_iteration: ratio(sum(|e| e.rounds), sum(|e| e.iterations)),
                iterations_per_cycle: ratio(sum(|e| e.iterations), sum(|e| e.cycles)),
                converged_fraction: ratio(sum(|e| e.converged_cycles), sum(|e| e.cycles)),
                travelled_m: MeanStd::of(
                    &g.iter().map(|e| stats::mean(e.travelled_per_agent_m.iter().copied())).collect::<Vec<_>>(),
                ),
                min_separation_min_m: stats::min(seps.iter().copied()),
                min_separation_m: MeanStd::of(&seps),
                at_goal_fraction: ratio(sum(|e| e.reached), sum(|e| e.agents)),
                collisions: sum(|e| e.collisions) as usize,
                same_as_gauss_seidel: (order == WAVEFRONT)
                    .then(|| same_result(episodes, config, GAUSS_SEIDEL, WAVEFRONT))
                    .filter(|(_, n)| *n > 0),
            }
        })
        .collect()
}

fn same_cell(r: &Row) -> String {
    match r.same_as_gauss_seidel {
        Some((e, n)) if e == n => format!("yes, {e}/{n} seeds"),
        Some((e, n)) => format!("NO: {e}/{n} seeds"),
        None => "–".into(),
    }
}

/// The table: one row per (config, variant).
pub fn table(rows: &[Row]) -> Table {
    let mut t = Table::new([
        "config",
        "agents",
        "order",
        "seeds",
        "IBR it/s",
        "ms / cycle",
        "rounds / it",
        "it / cycle",
        "converged",
        "travelled / agent (m)",
        "min sep, min (m)",
        "min sep, mean ± std (m)",
        "at goal",
        "collisions",
        "= Gauss-Seidel",
    ]);
    for r in rows {
        t.push([
            r.config.clone(),
            r.agents.to_string(),
            r.order.clone(),
            r.seeds.to_string(),
            fixed(r.iterations_per_s, 1),
            fixed(r.ms_per_cycle, 2),
            fixed(r.rounds_per_iteration, 2),
            fixed(r.iterations_per_cycle, 2),
            percent(r.converged_fraction),
            r.travelled_m.format(3),
            fixed(r.min_separation_min_m, 3),
            r.min_separation_m.format(3),
            percent(r.at_goal_fraction),
            r.collisions.to_string(),
            same_cell(r),
        ]);
    }
    t
}

/// Findings, one sentence each: the wavefront check (loudly when it fails) and its rounds.
pub fn checks(rows: &[Row]) -> Vec<String> {
    let mut notes = Vec::new();
    for r in rows.iter().filter(|r| r.order == WAVEFRONT) {
        let gs = rows.iter().find(|g| g.config == r.config && g.order == GAUSS_SEIDEL);
        match r.same_as_gauss_seidel {
            Some((e, n)) if e == n => notes.push(format!(
                "{}: wavefront = Gauss-Seidel exactly (every agent's travelled distance, the smallest separation and \
                 the iterations) on {e}/{n} seeds; {} rounds per iteration against {}{}.",
                r.config,
                fixed(r.rounds_per_iteration, 2),
                gs.map_or_else(|| "–".into(), |g| fixed(g.rounds_per_iteration, 2)),
                if r.rounds_per_iteration < r.agents as f64 { "" } else { " (no agents out of reach here)" }
            )),
            Some((e, n)) => notes.push(format!(
                "**BUG** {}: wavefront differs from Gauss-Seidel on {} of {n} seeds (it must equal it by construction).",
                r.config,
                n - e
            )),
            None => notes.push(format!("{}: no Gauss-Seidel episodes to compare wavefront with.", r.config)),
        }
    }
    for gs in rows.iter().filter(|r| r.order == GAUSS_SEIDEL) {
        let others: Vec<String> = rows
            .iter()
            .filter(|r| r.config == gs.config && r.order != GAUSS_SEIDEL && r.order != WAVEFRONT)
            .map(|r| {
                let (d, se, clear) = clearly_different(&r.travelled_m, &gs.travelled_m);
                format!(
                    "{} {:+.3} ± {} m ({}), {} collisions",
                    r.order,
                    d,
                    fixed(se, 3),
                    if clear { "clear at 95 %" } else { "not clear" },
                    r.collisions
                )
            })
            .collect();
        if !others.is_empty() {
            notes.push(format!(
                "{}: travelled per agent against Gauss-Seidel ({} m, {} collisions): {}.",
                gs.config,
                gs.travelled_m.format(3),
                gs.collisions,
                others.join("; ")
            ));
        }
    }
    notes
}

fn figure(rows: &[Row], configs: &[String]) -> [Chart; 3] {
    let x_label = format!(
        "config ({})",
        configs.iter().enumerate().map(|(i, c)| format!("{} {c}", i + 1)).collect::<Vec<_>>().join(", ")
    );
    let mut speed = Chart::new("IBR iterations per second (in process)", x_label.clone(), "iterations / s");
    let mut rounds = Chart::new("rounds per IBR iteration", x_label.clone(), "rounds / iteration");
    let mut its = Chart::new("IBR iterations per cycle", x_label, "iterations / cycle");
    for c in [&mut speed, &mut rounds, &mut its] {
        c.x_range = Some((0.5, configs.len() as f64 + 0.5));
    }
    for (i, o) in stats::distinct(rows.iter().map(|r| r.order.as_str())).into_iter().enumerate() {
        let series = |f: fn(&Row) -> f64| {
            let pts = configs.iter().enumerate().filter_map(|(k, c)| {
                rows.iter().find(|r| r.order == o && &r.config == c).map(|r| Point::new(k as f64 + 1.0, f(r)))
            });
            let mut s = Series::line(o, plot::color(i)).with_points(pts);
            s.dashed = o == WAVEFRONT;
            s
        };
        speed.series.push(series(|r| r.iterations_per_s));
        rounds.series.push(series(|r| r.rounds_per_iteration));
        its.series.push(series(|r| r.iterations_per_cycle));
    }
    [speed, rounds, its]
}

fn csv(rows: &[Row]) -> Table {
    let mut t = Table::new([
        "config",
        "agents",
        "order",
        "seeds",
        "iterations_per_s",
        "ms_per_cycle",
        "rounds_per_iteration",
        "iterations_per_cycle",
        "converged_fraction",
        "travelled_per_agent_mean_m",
        "travelled_per_agent_std_m",
        "min_separation_min_m",
        "min_separation_mean_m",
        "min_separation_std_m",
        "at_goal_fraction",
        "collisions",
        "same_as_gauss_seidel_seeds",
        "compared_seeds",
    ]);
    for r in rows {
        t.push([
            r.config.clone(),
            r.agents.to_string(),
            r.order.clone(),
            r.seeds.to_string(),
            num(r.iterations_per_s, 2),
            num(r.ms_per_cycle, 3),
            num(r.rounds_per_iteration, 4),
            num(r.iterations_per_cycle, 4),
            num(r.converged_fraction, 4),
            num(r.travelled_m.mean, 4),
            num(r.travelled_m.std, 4),
            num(r.min_separation_min_m, 4),
            num(r.min_separation_m.mean, 4),
            num(r.min_separation_m.std, 4),
            num(r.at_goal_fraction, 4),
            r.collisions.to_string(),
            r.same_as_gauss_seidel.map(|(e, _)| e.to_string()).unwrap_or_default(),
            r.same_as_gauss_seidel.map(|(_, n)| n.to_string()).unwrap_or_default(),
        ]);
    }
    t
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t = Table::new([
        "config",
        "agents",
        "order",
        "seed",
        "cycles",
        "converged_cycles",
        "iterations",
        "rounds",
        "ibr_wall_s",
        "travelled_per_agent_m",
        "min_separation_m",
        "reached",
        "collisions",
    ]);
    for e in episodes {
        t.push([
            e.config.clone(),
            e.agents.to_string(),
            e.order.clone(),
            e.seed.to_string(),
            e.cycles.to_string(),
            e.converged_cycles.to_string(),
            e.iterations.to_string(),
            e.rounds.to_string(),
            num(e.ibr_wall_s, 4),
            num(stats::mean(e.travelled_per_agent_m.iter().copied()), 6),
            num(e.min_separation_m, 6),
            e.reached.to_string(),
            e.collisions.to_string(),
        ]);
    }
    t
}

/// Whether the executed states of the wavefront and Gauss-Seidel episodes of every
/// (config, seed) are bit-identical: (identical, compared).
fn states_identical(outcome: &Outcome<(String, String)>) -> (usize, usize) {
    let (planned, results) = (outcome.labels.iter().zip(&outcome.jobs), outcome.results());
    let mut identical = 0;
    let mut compared = 0;
    for (k, ((c, o), j)) in planned.clone().enumerate() {
        if o != WAVEFRONT {
            continue;
        }
        let reference = planned.clone().position(|((c2, o2), j2)| c2 == c && o2 == GAUSS_SEIDEL && j2.seed == j.seed);
        if let Some(g) = reference {
            compared += 1;
            if results[g].states == results[k].states {
                identical += 1;
            }
        }
    }
    (identical, compared)
}

impl Experiment for Settings {
    setting_items!(full, runs.seeds);
    const TIMED: bool = true;
    type Label = (String, String);

    fn plan(&self) -> anyhow::Result<Vec<((String, String), Job)>> {
        ConfigRuns::plan(self.jobs()?, &format!("{NAME}: no configs, variants or seeds"))
    }

    /// The table by (config, variant), the findings (the wavefront checks, the
    /// machine's load and CPU time), the three-panel figure and `ibr-orders-episodes.csv`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<(String, String)>) -> anyhow::Result<Analysis> {
        let threads = ctx.run.thread_count()?;
        let episodes: Vec<EpisodeRow> = outcome.map(|(c, o), j, r, s| EpisodeRow::of(c, o, j, r, s));
        let rows = rows(&episodes);
        let mut notes = checks(&rows);
        let (identical, compared) = states_identical(outcome);
        notes.push(if identical == compared {
            format!(
                "Executed states of wavefront and Gauss-Seidel bit-identical in {identical}/{compared} episode pairs."
            )
        } else {
            format!(
                "**BUG**: executed states of wavefront and Gauss-Seidel differ in {} of {compared} episode pairs.",
                compared - identical
            )
        });
        notes.push(format!(
            "Wall-time figures: in process, on this machine, on a rayon pool of {threads} thread{}; they depend on \
             the load (the other columns do not). {}",
            if threads == 1 { "" } else { "s" },
            outcome.load_note(true)
        ));
        let configs = self.runs.labels();
        let first = outcome.jobs.first().map(|j| &j.params);
        Ok(Analysis {
            title: "ibr-orders: Gauss-Seidel, wavefront and (damped) Jacobi".into(),
            intro: vec![
                format!(
                    "Setting `{}`: configs {} (read from the files; scenario and game parts only, offline \
                     episodes), variants {}, seeds 1..={}{}. Parameters of the first config: {}.",
                    ctx.setting,
                    self.runs.list(),
                    self.variants
                        .iter()
                        .map(|v| format!("`{}` ({}, damping {})", v.label, v.order.as_str(), plain(v.damping)))
                        .collect::<Vec<_>>()
                        .join(", "),
                    self.runs.seeds,
                    self.runs.steps_note(),
                    first.map(describe_params).unwrap_or_default()
                ),
                format!(
                    "**Definitions.** Episodes play one after the other on a rayon pool of {threads} thread(s); \
                     every executed step is timed in process (IBR is nearly all of it). *IBR it/s*: Σ iterations / \
                     Σ step wall time over the seeds; *ms / cycle*: Σ step wall time / Σ cycles. *Rounds / it*: Σ \
                     rounds / Σ iterations (Gauss-Seidel: one per agent; Jacobi: 1; wavefront: fewer than the \
                     agents when some are out of each other's reach, {} m here). *Converged*: cycles whose IBR \
                     stopped converged, over all cycles. *Travelled / agent*, *min sep*, *at goal*: as in \
                     `ibr-streams`. *= Gauss-Seidel*: seeds where wavefront's travelled distance of every agent, \
                     smallest separation and iterations equal Gauss-Seidel's bit for bit.",
                    first
                        .map(|p| {
                            plain(brswarm_game::ibr_schedule::interaction_distance_m(
                                p.speed_max_mps,
                                p.horizon,
                                p.dt_s,
                                p.reward.collision_radius_m,
                            ))
                        })
                        .unwrap_or_default()
                ),
            ],
            table_markdown: table(&rows).to_markdown(),
            notes_heading: "Findings (as measured)".into(),
            notes,
            timing_note: None,
            csv: csv(&rows),
            figure: Figure::new(
                figure(&rows, &configs).into(),
                3,
                (640, 480),
                "iterations per second, rounds per iteration and iterations per cycle per config",
            ),
            extras: vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(config: &str, order: &str, seed: u64, travelled: [f64; 2], sep: f64) -> EpisodeRow {
        EpisodeRow {
            config: config.into(),
            agents: 2,
            order: order.into(),
            seed,
            cycles: 4,
            converged_cycles: seed as usize + 1,
            iterations: 10,
            rounds: if order == "jacobi" { 10 } else { 16 },
            ibr_wall_s: 0.25 * seed as f64,
            travelled_per_agent_m: travelled.to_vec(),
            min_separation_m: sep,
            reached: seed as usize,
            collisions: 0,
        }
    }

    #[test]
    fn rows_pool_seeds_and_time() {
        let eps = [
            ep("swap6", GAUSS_SEIDEL, 1, [6.0, 7.0], 1.0),
            ep("swap6", GAUSS_SEIDEL, 2, [6.5, 6.5], 0.5),
            ep("swap6", "jacobi", 1, [6.0, 6.0], 0.75),
        ];
        let r = rows(&eps);
        assert_eq!(r.len(), 2);
        let gs = &r[0];
        assert_eq!((gs.order.as_str(), gs.seeds, gs.agents), (GAUSS_SEIDEL, 2, 2));
        // 20 iterations in 0.25 + 0.5 s, 8 cycles
        assert_eq!(gs.iterations_per_s, 20.0 / 0.75);
        assert_eq!(gs.ms_per_cycle, 1e3 * 0.75 / 8.0);
        assert_eq!(gs.rounds_per_iteration, 32.0 / 20.0);
        assert_eq!(gs.iterations_per_cycle, 20.0 / 8.0);
        assert_eq!(gs.converged_fraction, 5.0 / 8.0);
        assert_eq!(gs.travelled_m.mean, 6.5);
        assert_eq!(gs.travelled_m.std, 0.0);
        assert_eq!((gs.min_separation_min_m, gs.min_separation_m.mean), (0.5, 0.75));
        assert_eq!(gs.at_goal_fraction, 3.0 / 4.0);
        assert_eq!(gs.same_as_gauss_seidel, None);
        assert_eq!(r[1].rounds_per_iteration, 1.0);
        // jacobi's one seed against Gauss-Seidel's two: no claim
        assert_eq!(
            checks(&r),
            ["swap6: travelled per agent against Gauss-Seidel (6.500 ± 0.000 m, 0 collisions): jacobi -0.500 ± – m \
                 (not clear), 0 collisions."]
        );
        let t = table(&r);
        assert_eq!(
            t.rows[0],
            [
                "swap6",
                "2",
                "gauss-seidel",
                "2",
                "26.7",
                "93.75",
                "1.60",
                "2.50",
                "62.5 %",
                "6.500 ± 0.000",
                "0.500",
                "0.750 ± 0.354",
                "75.0 %",
                "0",
                "–"
            ]
        );
    }

    #[test]
    fn wavefront_is_compared_with_gauss_seidel_per_seed() {
        let mut eps = vec![
            ep("swap6", GAUSS_SEIDEL, 1, [6.0, 7.0], 1.0),
            ep("swap6", GAUSS_SEIDEL, 2, [6.5, 6.5], 0.5),
            ep("swap6", WAVEFRONT, 1, [6.0, 7.0], 1.0),
            ep("swap6", WAVEFRONT, 2, [6.5, 6.5], 0.5),
            ep("lab", GAUSS_SEIDEL, 1, [3.0, 3.0], 1.0),
            ep("lab", WAVEFRONT, 1, [3.0, 3.0 + 1e-12], 1.0),
        ];
        let r = rows(&eps);
        assert_eq!(r[1].same_as_gauss_seidel, Some((2, 2)));
        assert_eq!(r[3].same_as_gauss_seidel, Some((0, 1)));
        let t = table(&r);
        assert_eq!(t.rows[1][14], "yes, 2/2 seeds");
        assert_eq!(t.rows[3][14], "NO: 0/1 seeds");
        let notes = checks(&r);
        assert!(notes[0].starts_with("swap6: wavefront = Gauss-Seidel exactly"), "{}", notes[0]);
        assert!(notes[0].contains("1.60 rounds per iteration against 1.60."), "{}", notes[0]);
        assert!(
            notes[1].starts_with("**BUG** lab: wavefront differs from Gauss-Seidel on 1 of 1 seeds"),
            "{}",
            notes[1]
        );
        assert_eq!(notes.len(), 2, "{notes:?}");
        // a different iteration count alone is a difference
        eps[3].iterations += 1;
        assert_eq!(same_result(&eps, "swap6", GAUSS_SEIDEL, WAVEFRONT), (1, 2));
        // a missing partner is not compared
        assert_eq!(same_result(&eps[..3], "swap6", GAUSS_SEIDEL, WAVEFRONT), (1, 1));
    }

    #[test]
    fn settings_override_order_damping_and_steps() {
        let s = Settings::quick();
        assert_eq!((s.runs.seeds, s.runs.configs.len(), s.variants.len()), (2, 4, 4));
        assert_eq!(s.sets(&s.variants[2]), ["game.ibr_order=jacobi", "game.ibr_damping=0.5", "game.steps=30"]);
        assert_eq!(
            Settings::full().sets(&Variant::plain(IbrOrder::Wavefront)),
            ["game.ibr_order=wavefront", "game.ibr_damping=0"]
        );
    }
}
