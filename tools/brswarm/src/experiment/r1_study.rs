//! `r1-study` (issue #13): does a high-β ego travel less than the others? The half of
//! R1 (paper Fig. 2a) the paper asserts, settled with confidence intervals.
//!
//! Every agent has β = 0.05 except the ego (agent 0), whose β is swept over
//! {0.01, 0.03, 0.05, 0.09, 0.13}, for 6 and 8 agents, in two geometries
//! ([`Variant`]): the paper's swap, and a crossing where only the ego's straight path
//! runs through the centre. Per (variant, agents, ego β) it reports, with two-sided
//! 95 % t-intervals over seeds ([`Ci95`]): the ego's travelled distance, the others'
//! mean travelled distance and the paired ego − others difference of *detours*
//! (travelled minus straight-line distance; in the swap every straight line is the
//! diameter, so this is the travelled difference). Per (variant, agents) a [`Verdict`]
//! answers the paper's claim "a high-β ego travels less than the others" from the
//! paired difference at the highest ego β, with the slope of the ego's travelled
//! distance over ego β ≥ the others' β (least squares over every episode) beside it,
//! whatever the answer.
//!
//! **Why a new experiment and not a setting of `ego-beta`.** `ego-beta` reproduces the
//! paper's figure in the paper's setting (K = 5e5, 50 runs, days of CPU) and reports
//! mean ± std. This study asks a yes/no question within a compute budget: it needs
//! intervals rather than spreads, a verdict rather than checks, a second geometry as
//! a job label, and its own budget (K, seeds) — a different table, CSV and figure, so
//! one concept, one file. It shares the swap ([`Swap`]) and the statistics.
//!
//! Full setting: K = [`FULL_SAMPLES`] samples per best response (`--samples` to change
//! it), [`FULL_SEEDS`] seeds, both variants: 800 episodes, about 40 minutes on the
//! shared 2-core machine (`docs/science.md`). Quick: K = 3e4, 3 seeds (under a minute).
//!
//! # Example
//! ```
//! use brswarm::experiment::r1_study::{Settings, Variant};
//! let s = Settings::quick();
//! assert_eq!((s.samples, s.seeds), (30_000, 3));
//! let jobs = s.jobs();
//! assert_eq!(jobs.len(), 2 * 2 * 5 * 3);
//! // ordered by variant, agent count, ego β, seed; the ego is agent 0
//! let (variant, first) = &jobs[0];
//! assert_eq!((*variant, first.scenario.len(), first.seed), (Variant::Swap, 6, 1));
//! assert_eq!((first.scenario.agents[0].beta, first.scenario.agents[1].beta), (0.01, 0.05));
//! assert_eq!((jobs[29].0, jobs[30].0), (Variant::Swap, Variant::Crossing));
//! ```

use std::f64::consts::PI;

use brswarm_game::{EpisodeResult, Scenario};

use super::ci::{Ci95, Side};
use super::pipeline::{Analysis, Experiment, Extra, Figure, Outcome, setting_items};
use super::report::{Context, describe_params};
use super::stats::{self, MeanStd};
use super::swap::Swap;
use super::sweep::Job;
use super::table::Table;
use crate::format::{num, sci};
use crate::plot::{self, Chart, Point, Series};

/// The experiment's name (file stem).
pub const NAME: &str = "r1-study";

/// Samples K per best response of the full setting: 1e5, the most the issue asks for.
/// One 6-agent episode at 1e5 took 1.0 s of wall time (2.0 s CPU) on the 2-core study
/// machine (IBR converges in 2–3 iterations per cycle), so K is not what limits the study.
pub const FULL_SAMPLES: usize = 100_000;

/// Seeds of the full setting: 40, twice the issue's minimum of 20, which the 1e5-sample
/// episodes leave room for within the study's 50-minute budget (`docs/science.md`).
pub const FULL_SEEDS: usize = 40;

/// The geometry the agents play.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// The paper's swap: every agent flies to the diametrically opposite point, so every
    /// straight path crosses the centre; ego and others have the same geometry.
    Swap,
    /// The ego flies the diameter through the centre; every other agent's goal is turned
    /// by half the angular spacing (π/n, counter-clockwise) from its swap goal, so the
    /// others' straight paths are chords that miss the centre by r · sin(π/2n) (0.78 m
    /// for 6 agents, 0.59 m for 8 on the 6 m circle) and circle it like a roundabout,
    /// each goal halfway between two swap goals (≥ 1.17 m from the ego's start and goal).
    /// Only the ego meets the whole crowd head-on; the others can make room by bending
    /// their chords, which is the room a high-β ego could exploit.
    Crossing,
}

impl Variant {
    /// Both, in table order.
    pub const ALL: [Variant; 2] = [Variant::Swap, Variant::Crossing];

    /// The name in tables and CSVs.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Swap => "swap",
            Self::Crossing => "crossing",
        }
    }

    /// `agents` agents on the circle of `swap`, all at `others_beta` but the ego
    /// (agent 0) at `ego_beta`, every one with `samples` samples per best response.
    ///
    /// # Example
    /// ```
    /// use brswarm::experiment::{r1_study::Variant, swap::Swap};
    /// let s = Variant::Crossing.scenario(&Swap::default(), 6, 0.13, 0.05, 1000);
    /// let line = |i: usize| (s.agents[i].goal - s.agents[i].start).norm();
    /// // the ego flies the 6 m diameter, the others 6 · cos(π/12) = 5.80 m chords
    /// assert!((line(0) - 6.0).abs() < 1e-9 && (line(1) - 5.796).abs() < 1e-3);
    /// assert_eq!((s.agents[0].beta, s.agents[5].beta), (0.13, 0.05));
    /// ```
    pub fn scenario(self, swap: &Swap, agents: usize, ego_beta: f64, others_beta: f64, samples: usize) -> Scenario {
        let mut s = swap.scenario(agents, others_beta, samples);
        if let Some(ego) = s.agents.first_mut() {
            ego.beta = ego_beta;
        }
        if self == Self::Crossing {
            let (sin, cos) = (PI / agents.max(1) as f64).sin_cos();
            for a in s.agents.iter_mut().skip(1) {
                let (x, y) = (a.goal.x, a.goal.y);
                a.goal.x = x * cos - y * sin;
                a.goal.y = x * sin + y * cos;
            }
        }
        s
    }
}

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Agent counts; the first is solid in the figure, the second dashed.
    pub agents: Vec<usize>,
    /// The ego's (agent 0's) rationality levels, ascending; the verdict is at the last.
    pub ego_betas: Vec<f64>,
    /// Every other agent's β.
    pub others_beta: f64,
    /// Samples K per best response (every agent).
    pub samples: usize,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// The geometries.
    pub variants: Vec<Variant>,
    /// The circle and the game parameters.
    pub swap: Swap,
}

impl Settings {
    /// The study: K = [`FULL_SAMPLES`], [`FULL_SEEDS`] seeds, 6 and 8 agents, both variants.
    pub fn full() -> Self {
        Self {
            agents: vec![6, 8],
            ego_betas: vec![0.01, 0.03, 0.05, 0.09, 0.13],
            others_beta: 0.05,
            samples: FULL_SAMPLES,
            seeds: FULL_SEEDS,
            variants: Variant::ALL.to_vec(),
            swap: Swap::default(),
        }
    }

    /// The quick setting: K = 3e4, 3 seeds (60 episodes, under a minute on 2 cores).
    pub fn quick() -> Self {
        Self { samples: 30_000, seeds: 3, ..Self::full() }
    }

    /// The episodes with their variant, ordered by variant, agent count, ego β, seed.
    pub fn jobs(&self) -> Vec<(Variant, Job)> {
        let mut jobs = Vec::new();
        for &v in &self.variants {
            for &n in &self.agents {
                for &ego in &self.ego_betas {
                    let scenario = v.scenario(&self.swap, n, ego, self.others_beta, self.samples);
                    jobs.extend(self.swap.jobs(&scenario, self.seeds).map(|j| (v, j)));
                }
            }
        }
        jobs
    }
}

/// One episode's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRow {
    /// Geometry.
    pub variant: Variant,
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
    /// Ego's straight start–goal distance (m).
    pub ego_straight_m: f64,
    /// Mean straight start–goal distance of the others (m).
    pub others_straight_m: f64,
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
    /// The figures of `result`, an episode of `job` in geometry `variant`.
    pub fn of(variant: Variant, job: &Job, result: &EpisodeResult) -> Self {
        let m = &result.metrics;
        let straight = |i: usize| (job.scenario.agents[i].goal - job.scenario.agents[i].start).norm();
        let n = job.scenario.len();
        Self {
            variant,
            agents: n,
            ego_beta: job.scenario.agents[0].beta,
            seed: job.seed,
            ego_travelled_m: m.agents[0].travelled_m,
            others_travelled_m: stats::mean(m.agents[1..].iter().map(|a| a.travelled_m)),
            ego_straight_m: straight(0),
            others_straight_m: stats::mean((1..n).map(straight)),
            ego_max_z_m: stats::max(result.states.iter().map(|s| s[0].z)),
            min_separation_m: m.min_separation_m,
            collisions: m.collisions,
            reached: m.agents.iter().filter(|a| a.reached_goal).count(),
        }
    }

    /// Ego's detour minus the others' mean detour (m); detour = travelled − straight.
    pub fn difference_m(&self) -> f64 {
        (self.ego_travelled_m - self.ego_straight_m) - (self.others_travelled_m - self.others_straight_m)
    }

    fn key(&self) -> (Variant, usize, f64) {
        (self.variant, self.agents, self.ego_beta)
    }
}

/// One (variant, agents, ego β) configuration over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Geometry.
    pub variant: Variant,
    /// Agents.
    pub agents: usize,
    /// Ego β.
    pub ego_beta: f64,
    /// Ego travelled distance (m).
    pub ego_travelled: MeanStd,
    /// Others' mean travelled distance (m).
    pub others_travelled: MeanStd,
    /// Ego detour minus others' mean detour, paired per seed (m).
    pub difference: MeanStd,
    /// Ego's straight-line distance (m), mean over seeds (the same for every seed).
    pub ego_straight_m: f64,
    /// Others' mean straight-line distance (m).
    pub others_straight_m: f64,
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

impl Row {
    /// 95 % interval of the ego's travelled distance (m).
    pub fn ego_ci(&self) -> Ci95 {
        Ci95::of_mean(&self.ego_travelled)
    }

    /// 95 % interval of the others' mean travelled distance (m).
    pub fn others_ci(&self) -> Ci95 {
        Ci95::of_mean(&self.others_travelled)
    }

    /// 95 % interval of the paired ego − others detour difference (m).
    pub fn difference_ci(&self) -> Ci95 {
        Ci95::of_mean(&self.difference)
    }
}

/// Groups episode rows by (variant, agents, ego β) in first-seen order.
pub fn aggregate(episodes: &[EpisodeRow]) -> Vec<Row> {
    stats::distinct(episodes.iter().map(EpisodeRow::key))
        .into_iter()
        .map(|(variant, agents, ego_beta)| {
            let g: Vec<&EpisodeRow> = episodes.iter().filter(|e| e.key() == (variant, agents, ego_beta)).collect();
            let of = |f: &dyn Fn(&EpisodeRow) -> f64| MeanStd::of(&g.iter().map(|e| f(e)).collect::<Vec<_>>());
            Row {
                variant,
                agents,
                ego_beta,
                ego_travelled: of(&|e| e.ego_travelled_m),
                others_travelled: of(&|e| e.others_travelled_m),
                difference: of(&EpisodeRow::difference_m),
                ego_straight_m: stats::mean(g.iter().map(|e| e.ego_straight_m)),
                others_straight_m: stats::mean(g.iter().map(|e| e.others_straight_m)),
                ego_max_z: of(&|e| e.ego_max_z_m),
                min_separation_m: stats::min(g.iter().map(|e| e.min_separation_m)),
                collisions: g.iter().map(|e| e.collisions).sum(),
                reached: g.iter().map(|e| e.reached).sum(),
                agent_episodes: g.iter().map(|e| e.agents).sum(),
            }
        })
        .collect()
}

/// The answer to "a high-β ego travels less than the others" for one (variant, agents).
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Geometry.
    pub variant: Variant,
    /// Agents.
    pub agents: usize,
    /// The highest ego β, where the claim is judged.
    pub ego_beta: f64,
    /// Ego − others detour at the highest ego β, paired per seed (m).
    pub difference: Ci95,
    /// Ego − others detour at equal β (ego β = others' β), if swept (m).
    pub at_equal: Option<Ci95>,
    /// Difference at the highest ego β minus the difference at equal β, paired per seed
    /// (m): what the ego gains by out-thinking the crowd, net of the geometry.
    pub gain: Option<Ci95>,
    /// Least-squares slope of the ego's travelled distance over ego β ≥ the others' β,
    /// every episode a point (m per unit β).
    pub slope_high: Ci95,
    /// The same over every ego β (m per unit β).
    pub slope_all: Ci95,
}

impl Verdict {
    /// The answer in a few words, from the paired difference at the highest ego β.
    pub fn answer(&self) -> &'static str {
        match self.difference.side() {
            Side::Below => "yes: the high-β ego travels less",
            Side::Above => "no: the high-β ego travels more",
            Side::Straddles => "not shown: ego ≈ others within the CI",
        }
    }

    /// Whether the ego's travelled distance falls as its β rises above the others'.
    pub fn falls(&self) -> &'static str {
        match self.slope_high.side() {
            Side::Below => "falls",
            Side::Above => "rises",
            Side::Straddles => "no clear trend",
        }
    }
}

/// The verdict of every (variant, agents) of `episodes`, judged at the highest ego β.
pub fn verdicts(episodes: &[EpisodeRow], others_beta: f64) -> Vec<Verdict> {
    stats::distinct(episodes.iter().map(|e| (e.variant, e.agents)))
        .into_iter()
        .filter_map(|(variant, agents)| {
            let g: Vec<&EpisodeRow> = episodes.iter().filter(|e| (e.variant, e.agents) == (variant, agents)).collect();
            let hi = stats::max(g.iter().map(|e| e.ego_beta));
            let at = |beta: f64| -> Vec<&EpisodeRow> {
                g.iter().copied().filter(|e| (e.ego_beta - beta).abs() < 1e-12).collect()
            };
            let top = at(hi);
            if top.is_empty() {
                return None;
            }
            let ci = |v: Vec<f64>| Ci95::of_mean(&MeanStd::of(&v));
            let equal = at(others_beta);
            let gain: Vec<f64> = top
                .iter()
                .filter_map(|t| equal.iter().find(|e| e.seed == t.seed).map(|e| t.difference_m() - e.difference_m()))
                .collect();
            let slope = |from: f64| {
                Ci95::of_slope(
                    &g.iter()
                        .filter(|e| e.ego_beta >= from - 1e-12)
                        .map(|e| (e.ego_beta, e.ego_travelled_m))
                        .collect::<Vec<_>>(),
                )
            };
            Some(Verdict {
                variant,
                agents,
                ego_beta: hi,
                difference: ci(top.iter().map(|e| e.difference_m()).collect()),
                at_equal: (!equal.is_empty()).then(|| ci(equal.iter().map(|e| e.difference_m()).collect())),
                gain: (hi > others_beta + 1e-12 && !gain.is_empty()).then(|| ci(gain)),
                slope_high: slope(others_beta),
                slope_all: slope(f64::NEG_INFINITY),
            })
        })
        .collect()
}

/// The table by (variant, agents, ego β), values as `mean [95 % CI]`.
pub fn table(rows: &[Row]) -> Table {
    let mut t = Table::new([
        "variant",
        "agents",
        "ego β",
        "ego travelled (m)",
        "others travelled (m)",
        "ego − others detour (m)",
        "ego max z (m)",
        "min sep (m)",
        "collisions",
        "reached",
    ]);
    for r in rows {
        t.push([
            r.variant.as_str().to_string(),
            r.agents.to_string(),
            sci(r.ego_beta),
            r.ego_ci().to_string(),
            r.others_ci().to_string(),
            r.difference_ci().to_string(),
            format!("{:.2}", r.ego_max_z.mean),
            format!("{:.3}", r.min_separation_m),
            r.collisions.to_string(),
            format!("{}/{}", r.reached, r.agent_episodes),
        ]);
    }
    t
}

/// The verdict table: one row per (variant, agents). Slopes are per 0.1 of β.
pub fn verdict_table(verdicts: &[Verdict], others_beta: f64) -> Table {
    let hi = verdicts.first().map_or(f64::NAN, |v| v.ego_beta);
    let per_tenth = |c: Ci95| Ci95 { estimate: c.estimate / 10.0, lo: c.lo / 10.0, hi: c.hi / 10.0, n: c.n };
    let opt = |c: Option<Ci95>| c.map_or_else(|| "–".to_string(), |c| c.to_string());
    let mut t = Table::new([
        "variant".to_string(),
        "agents".to_string(),
        format!("ego − others at ego β = {} (m)", sci(hi)),
        format!("… at equal β = {} (m)", sci(others_beta)),
        "gain over equal β (m)".to_string(),
        format!("slope of ego travelled, β ≥ {} (m per 0.1 β)", sci(others_beta)),
        "slope, all β (m per 0.1 β)".to_string(),
        "high-β ego travels less?".to_string(),
    ]);
    for v in verdicts {
        t.push([
            v.variant.as_str().to_string(),
            v.agents.to_string(),
            v.difference.to_string(),
            opt(v.at_equal),
            opt(v.gain),
            per_tenth(v.slope_high).to_string(),
            per_tenth(v.slope_all).to_string(),
            v.answer().to_string(),
        ]);
    }
    t
}

/// One sentence per verdict, as measured.
pub fn notes(verdicts: &[Verdict]) -> Vec<String> {
    verdicts
        .iter()
        .map(|v| {
            let d = &v.difference;
            let bound = match d.side() {
                Side::Straddles if d.lo < 0.0 && d.lo.is_finite() => {
                    format!("; any advantage of the ego is under {:.2} m (the CI's lower end)", -d.lo)
                }
                _ => String::new(),
            };
            format!(
                "{}, {} agents, ego β = {}: ego − others detour = {d} m over {} seeds: {}{bound}. Ego travelled \
                 over β ≥ the others' β: {} (slope {:.2} [{:.2}, {:.2}] m per 0.1 β).",
                v.variant.as_str(),
                v.agents,
                sci(v.ego_beta),
                d.n,
                v.answer(),
                v.falls(),
                v.slope_high.estimate / 10.0,
                v.slope_high.lo / 10.0,
                v.slope_high.hi / 10.0,
            )
        })
        .collect()
}

/// The figure's data as CSV columns.
pub fn csv(rows: &[Row], settings: &Settings) -> Table {
    let mut t = Table::new([
        "variant",
        "agents",
        "ego_beta",
        "others_beta",
        "samples",
        "seeds",
        "ego_travelled_mean_m",
        "ego_travelled_ci_lo_m",
        "ego_travelled_ci_hi_m",
        "others_travelled_mean_m",
        "others_travelled_ci_lo_m",
        "others_travelled_ci_hi_m",
        "difference_mean_m",
        "difference_ci_lo_m",
        "difference_ci_hi_m",
        "ego_straight_m",
        "others_straight_m",
        "ego_max_z_mean_m",
        "min_separation_m",
        "collisions",
        "reached_fraction",
    ]);
    for r in rows {
        let mut row = vec![
            r.variant.as_str().to_string(),
            r.agents.to_string(),
            r.ego_beta.to_string(),
            settings.others_beta.to_string(),
            settings.samples.to_string(),
            r.ego_travelled.n.to_string(),
        ];
        for c in [r.ego_ci(), r.others_ci(), r.difference_ci()] {
            row.extend([num(c.estimate, 4), num(c.lo, 4), num(c.hi, 4)]);
        }
        row.extend([
            num(r.ego_straight_m, 4),
            num(r.others_straight_m, 4),
            num(r.ego_max_z.mean, 4),
            num(r.min_separation_m, 4),
            r.collisions.to_string(),
            num(r.reached as f64 / r.agent_episodes.max(1) as f64, 4),
        ]);
        t.push(row);
    }
    t
}

fn episodes_csv(episodes: &[EpisodeRow]) -> Table {
    let mut t = Table::new([
        "variant",
        "agents",
        "ego_beta",
        "seed",
        "ego_travelled_m",
        "others_travelled_m",
        "ego_straight_m",
        "others_straight_m",
        "difference_m",
        "ego_max_z_m",
        "min_separation_m",
        "collisions",
        "reached",
    ]);
    for e in episodes {
        t.push([
            e.variant.as_str().to_string(),
            e.agents.to_string(),
            e.ego_beta.to_string(),
            e.seed.to_string(),
            num(e.ego_travelled_m, 4),
            num(e.others_travelled_m, 4),
            num(e.ego_straight_m, 4),
            num(e.others_straight_m, 4),
            num(e.difference_m(), 4),
            num(e.ego_max_z_m, 4),
            num(e.min_separation_m, 4),
            e.collisions.to_string(),
            e.reached.to_string(),
        ]);
    }
    t
}

/// One panel per variant: ego (red) and others' mean (green) detour against ego β,
/// solid for the first agent count and dashed for the second, with 95 % CI bars.
fn figure(rows: &[Row], settings: &Settings) -> Vec<Chart> {
    settings
        .variants
        .iter()
        .map(|&v| {
            let mut c = Chart::new(
                format!(
                    "{}: others β = {}, K = {}",
                    v.as_str(),
                    sci(settings.others_beta),
                    sci(settings.samples as f64)
                ),
                "ego β",
                "travelled − straight line (m)",
            );
            for (k, &n) in settings.agents.iter().enumerate() {
                let g: Vec<&Row> = rows.iter().filter(|r| r.variant == v && r.agents == n).collect();
                for (who, color, ego) in [("ego", plot::EGO_RED, true), ("others", plot::OTHERS_GREEN, false)] {
                    let mut s = Series::line(format!("{who}, {n} agents"), color).with_points(g.iter().map(|r| {
                        let (ci, straight) =
                            if ego { (r.ego_ci(), r.ego_straight_m) } else { (r.others_ci(), r.others_straight_m) };
                        let err = if ci.half_width().is_finite() { ci.half_width() } else { 0.0 };
                        Point::with_err(r.ego_beta, ci.estimate - straight, err)
                    }));
                    s.dashed = k % 2 == 1;
                    c.series.push(s);
                }
            }
            c
        })
        .collect()
}

impl Experiment for Settings {
    setting_items!(full, seeds);
    type Label = Variant;

    fn plan(&self) -> anyhow::Result<Vec<(Variant, Job)>> {
        Ok(self.jobs())
    }

    fn samples_mut(&mut self) -> Option<&mut usize> {
        Some(&mut self.samples)
    }

    /// The table by (variant, agents, ego β), the verdict table, the verdicts, the
    /// figure and `r1-study-episodes.csv`.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<Variant>) -> anyhow::Result<Analysis> {
        let episodes: Vec<EpisodeRow> = outcome.map(|v, j, r, _| EpisodeRow::of(*v, j, r));
        let rows = aggregate(&episodes);
        let verdicts = verdicts(&episodes, self.others_beta);
        let straight = stats::distinct(rows.iter().map(|r| {
            format!(
                "{} {}: ego {:.2} m, others {:.2} m",
                r.variant.as_str(),
                r.agents,
                r.ego_straight_m,
                r.others_straight_m
            )
        }));
        Ok(Analysis {
            title: "r1-study: does a high-β ego travel less than the others? (R1, paper Fig. 2a)".into(),
            intro: vec![
                format!(
                    "Setting `{}`: {} on a {} m circle at {} m altitude, {} agents; others β = {}, ego (agent 0) \
                     β ∈ {{{}}}; K = {} samples per best response; seeds 1..={}. {}.",
                    ctx.setting,
                    self.variants.iter().map(|v| v.as_str()).collect::<Vec<_>>().join(" and "),
                    self.swap.diameter_m,
                    self.swap.altitude_m,
                    self.agents.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" and "),
                    sci(self.others_beta),
                    self.ego_betas.iter().map(|b| sci(*b)).collect::<Vec<_>>().join(", "),
                    sci(self.samples as f64),
                    self.seeds,
                    describe_params(&self.swap.params)
                ),
                "`swap`: every agent flies to the opposite point through the centre. `crossing`: the ego flies \
                 the diameter; every other goal is turned by π/n, so the others' straight paths miss the centre. \
                 Values are `mean [95 % CI]` over seeds (Student's t). `ego − others detour` is paired per seed, \
                 detour = travelled − straight-line distance (in `swap` the travelled difference). `min sep` is \
                 the smallest centre distance over all seeds; `collisions` counts (step, pair) below the safety \
                 distance, summed over seeds; `reached` counts agent-episodes that ended at their goal."
                    .into(),
                format!("Straight-line distances: {}.", straight.join("; ")),
            ],
            table_markdown: format!(
                "{}\n{}",
                table(&rows).to_markdown(),
                verdict_table(&verdicts, self.others_beta).to_markdown()
            ),
            notes_heading: "Verdict (R1, as measured)".into(),
            notes: notes(&verdicts),
            timing_note: Some(outcome.load_note(true)),
            csv: csv(&rows, self),
            figure: Figure::new(
                figure(&rows, self),
                self.variants.len().max(1),
                (640, 520),
                "ego detour (red) and others' mean detour (green) against ego β, 95 % CI bars",
            ),
            extras: vec![Extra::Csv { suffix: "-episodes.csv", table: episodes_csv(&episodes) }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(variant: Variant, ego_beta: f64, seed: u64, ego: f64, others: f64) -> EpisodeRow {
        EpisodeRow {
            variant,
            agents: 6,
            ego_beta,
            seed,
            ego_travelled_m: ego,
            others_travelled_m: others,
            ego_straight_m: 6.0,
            others_straight_m: if variant == Variant::Swap { 6.0 } else { 5.8 },
            ego_max_z_m: 0.3,
            min_separation_m: 0.5 + seed as f64,
            collisions: 1,
            reached: 6,
        }
    }

    /// Three seeds per β; the ego's excess over the others is `ego − 6.3` each seed
    /// plus ±0.1 seed noise (mean 0).
    fn sweep(variant: Variant, ego_at: &[(f64, f64)]) -> Vec<EpisodeRow> {
        let mut eps = Vec::new();
        for &(beta, ego) in ego_at {
            for (seed, noise) in [(1, -0.1), (2, 0.0), (3, 0.1)] {
                eps.push(ep(variant, beta, seed, ego + noise, 6.3));
            }
        }
        eps
    }

    #[test]
    fn aggregates_with_intervals_and_paired_detours() {
        let eps = sweep(Variant::Crossing, &[(0.05, 6.5), (0.13, 6.1)]);
        let rows = aggregate(&eps);
        assert_eq!(rows.len(), 2);
        let r = &rows[1];
        assert_eq!((r.variant, r.ego_beta, r.ego_travelled.n), (Variant::Crossing, 0.13, 3));
        // detours: ego 6.1 − 6.0 = 0.1, others 6.3 − 5.8 = 0.5 → −0.4; std 0.1 over 3 seeds
        let d = r.difference_ci();
        let half = 4.303 * 0.1 / 3f64.sqrt();
        assert!((d.estimate + 0.4).abs() < 1e-12 && (d.hi - (-0.4 + half)).abs() < 1e-12, "{d:?}");
        assert_eq!(r.ego_ci().to_string(), format!("6.10 [{:.2}, {:.2}]", 6.1 - half, 6.1 + half));
        assert_eq!((r.min_separation_m, r.collisions, r.reached, r.agent_episodes), (1.5, 3, 18, 18));
        let t = table(&rows).to_markdown();
        assert!(t.contains("| crossing | 6      | 0.13  | 6.10 [5.85, 6.35]"), "{t}");
    }

    #[test]
    fn verdicts_yes_no_and_not_shown() {
        // yes: ego 6.0 vs others 6.3 at β = 0.13: −0.3 ± 4.303 · 0.1 / √3, below 0
        let mut eps = sweep(Variant::Swap, &[(0.01, 6.8), (0.05, 6.3), (0.09, 6.2), (0.13, 6.0)]);
        let v = &verdicts(&eps, 0.05)[0];
        assert_eq!((v.variant, v.agents, v.ego_beta), (Variant::Swap, 6, 0.13));
        assert!((v.difference.estimate + 0.3).abs() < 1e-12);
        assert_eq!(v.answer(), "yes: the high-β ego travels less");
        let eq = v.at_equal.expect("equal β swept");
        assert_eq!(eq.side(), Side::Straddles);
        // the seed noise is the same at every β, so the paired gain has no spread: −0.3 exactly
        let gain = v.gain.expect("gain");
        assert!((gain.estimate + 0.3).abs() < 1e-12 && gain.half_width().abs() < 1e-12, "{gain:?}");
        // slope over β ≥ 0.05: means 6.3, 6.2, 6.0 at 0.05, 0.09, 0.13 → −3.75 m per unit β
        assert!((v.slope_high.estimate + 3.75).abs() < 1e-9, "{:?}", v.slope_high);
        assert_eq!(v.falls(), "falls");
        assert!(v.slope_all.estimate < v.slope_high.estimate);

        // no: the ego travels more at β = 0.13
        eps = sweep(Variant::Swap, &[(0.05, 6.3), (0.13, 6.8)]);
        let v = &verdicts(&eps, 0.05)[0];
        assert_eq!((v.answer(), v.falls()), ("no: the high-β ego travels more", "rises"));

        // not shown: within the seed noise
        eps = sweep(Variant::Swap, &[(0.05, 6.3), (0.13, 6.25)]);
        let v = &verdicts(&eps, 0.05)[0];
        assert_eq!(v.answer(), "not shown: ego ≈ others within the CI");
        let n = notes(std::slice::from_ref(v));
        assert!(n[0].contains("any advantage of the ego is under 0.30 m"), "{n:?}");
        // slope −0.625 m per unit β, SE = √(0.04 / 4 / 0.0096) ≈ 1.02: not resolved
        assert_eq!(v.falls(), "no clear trend");
        assert!((v.slope_high.estimate + 0.625).abs() < 1e-9, "{:?}", v.slope_high);
    }

    #[test]
    fn verdicts_per_variant_and_agents_and_the_table() {
        let mut eps = sweep(Variant::Swap, &[(0.05, 6.3), (0.13, 6.0)]);
        eps.extend(sweep(Variant::Crossing, &[(0.05, 6.9), (0.13, 6.9)]));
        let vs = verdicts(&eps, 0.05);
        assert_eq!(vs.iter().map(|v| v.variant).collect::<Vec<_>>(), Variant::ALL);
        // crossing: ego detour 0.9 vs others 0.5 at both β: more, and no gain
        assert_eq!(vs[1].answer(), "no: the high-β ego travels more");
        assert!((vs[1].difference.estimate - 0.4).abs() < 1e-12);
        assert!(vs[1].gain.expect("gain").estimate.abs() < 1e-12);
        let t = verdict_table(&vs, 0.05).to_markdown();
        assert!(t.contains("ego − others at ego β = 0.13 (m)"), "{t}");
        assert!(t.contains("| swap     | 6      | -0.30 [-0.55, -0.05]"), "{t}");
        assert!(t.contains("yes: the high-β ego travels less |"), "{t}");
    }

    #[test]
    fn crossing_turns_only_the_others_goals() {
        let swap = Swap::default();
        for n in [6, 8] {
            let plain = Variant::Swap.scenario(&swap, n, 0.13, 0.05, 100);
            let cross = Variant::Crossing.scenario(&swap, n, 0.13, 0.05, 100);
            assert_eq!(plain.agents[0], cross.agents[0]);
            for (p, c) in plain.agents.iter().zip(&cross.agents).skip(1) {
                assert_eq!(p.start, c.start);
                // the chord misses the centre by r · sin(π/2n)
                let (a, b) = (c.start, c.goal);
                let miss = (a.x * b.y - a.y * b.x).abs() / (b - a).norm();
                assert!((miss - 3.0 * (PI / (2.0 * n as f64)).sin()).abs() < 1e-9, "{n}: {miss}");
                // every goal stays clear of the ego's start and goal
                for ego_end in [cross.agents[0].start, cross.agents[0].goal] {
                    assert!((c.goal - ego_end).norm() > 1.1, "{n}");
                }
            }
        }
    }

    #[test]
    fn full_setting_is_the_study() {
        let s = Settings::full();
        assert_eq!((s.agents.clone(), s.seeds, s.samples), (vec![6, 8], 40, 100_000));
        assert_eq!(s.jobs().len(), 2 * 2 * 5 * 40);
        assert!(s.samples <= 100_000 && s.seeds >= 20);
    }
}
