//! The one way every experiment runs: plan the jobs, create the output folder, play the
//! sweep, let the experiment analyse it, then write `<name>.csv`, `<name>.png`, the
//! extras and `<name>.md`, and hand back the [`ExperimentReport`].
//!
//! An experiment ([`Experiment`]) holds its settings, its jobs ([`Experiment::plan`])
//! and its analysis ([`Experiment::analyse`], which returns an [`Analysis`]: tables,
//! checks, figures and the document's text); everything around them is here.
//!
//! # Example
//! ```
//! use brswarm::experiment::{Experiment, pipeline, samples_tradeoff};
//! // `brswarm experiment samples-tradeoff --quick --seeds 1` runs this setting
//! let s: samples_tradeoff::Settings = pipeline::setting(true, Some(1));
//! assert_eq!(s, samples_tradeoff::Settings { seeds: 1, ..samples_tradeoff::Settings::quick() });
//! assert_eq!(s.plan().unwrap().len(), s.betas.len() * s.samples.len());
//! assert_eq!(<samples_tradeoff::Settings as Experiment>::LONG_SETTING, "paper");
//! ```

use brswarm_game::EpisodeResult;

use super::report::{Context, ExperimentReport, Markdown, Sweep, load_note};
use super::sweep::{Job, StepTiming};
use super::table::Table;
use crate::bench::clock::{load_average, process_cpu_s};
use crate::plot::{self, Chart};

/// One experiment: its settings, jobs and analysis. [`Experiment::run`] runs it through
/// the pipeline ([`run`]).
pub trait Experiment: Sized {
    /// The command-line name, also the output file stem (`ego-beta`, ...).
    const NAME: &'static str;
    /// The name of the long (not `--quick`) setting in the report: `paper` or `full`.
    const LONG_SETTING: &'static str;
    /// Whether the episodes play one after the other with every step timed
    /// ([`Context::sweep_timed`]) instead of in parallel ([`Context::sweep`]).
    const TIMED: bool = false;
    /// What the analysis needs to know of a job beyond the job itself (a config label,
    /// a variant); `()` when the job says it all.
    type Label;

    /// The quick setting (`quick`) or the long one.
    fn setting(quick: bool) -> Self;
    /// The seeds 1..=S of the setting, to override.
    fn seeds_mut(&mut self) -> &mut usize;
    /// The samples K per best response of the setting, to override (`--samples`);
    /// `None` (the default) when the experiment has no single K (it sweeps K, or takes
    /// it from configs).
    fn samples_mut(&mut self) -> Option<&mut usize> {
        None
    }
    /// The episodes to play, in the order the analysis expects them, each with its label.
    fn plan(&self) -> anyhow::Result<Vec<(Self::Label, Job)>>;
    /// Tables, checks, figures and text of the played sweep.
    fn analyse(&self, ctx: &Context, outcome: &Outcome<Self::Label>) -> anyhow::Result<Analysis>;

    /// Runs the experiment through the pipeline ([`run`]).
    fn run(&self, ctx: &Context) -> anyhow::Result<ExperimentReport> {
        run(self, ctx)
    }
}

/// The [`Experiment`] items every experiment spells alike, inside its `impl`: `NAME` (the
/// module's constant), `LONG_SETTING` (`paper` or `full`), [`Experiment::setting`]
/// (`Self::quick()` or `Self::paper()` / `Self::full()`) and [`Experiment::seeds_mut`]
/// (`setting_items!(full, runs.seeds)`: the field `self.runs.seeds`).
/// `setting_items!(swap paper)` is `setting_items!(paper, seeds)` with, for the swap
/// experiments, no labels and `Self::jobs()` as the plan.
macro_rules! setting_items {
    (swap $long:ident) => {
        $crate::experiment::pipeline::setting_items!($long, seeds);
        type Label = ();

        fn plan(&self) -> anyhow::Result<Vec<((), Job)>> {
            Ok(self.jobs().into_iter().map(|j| ((), j)).collect())
        }
    };
    ($long:ident, $($seeds:ident).+) => {
        const NAME: &'static str = NAME;
        const LONG_SETTING: &'static str = stringify!($long);

        fn setting(quick: bool) -> Self {
            if quick { Self::quick() } else { Self::$long() }
        }

        fn seeds_mut(&mut self) -> &mut usize {
            &mut self.$($seeds).+
        }
    };
}
pub(crate) use setting_items;

/// A played sweep, as the analysis sees it.
#[derive(Debug, Clone)]
pub struct Outcome<L> {
    /// Every job's label, in job order.
    pub labels: Vec<L>,
    /// The jobs, in job order.
    pub jobs: Vec<Job>,
    /// The episodes (in job order) and the sweep's timing.
    pub sweep: Sweep,
    /// Per job, every executed step's timing when [`Experiment::TIMED`]; empty otherwise.
    pub steps: Vec<Vec<StepTiming>>,
    /// 1-minute load average before the sweep (`None` when unreadable).
    pub load_before: Option<f64>,
    /// 1-minute load average after the sweep.
    pub load_after: Option<f64>,
    /// Process CPU time spent in the sweep (s).
    pub cpu_s: Option<f64>,
}

impl<L> Outcome<L> {
    /// The episodes, in job order.
    pub fn results(&self) -> &[EpisodeResult] {
        &self.sweep.run.results
    }

    /// `f(label, job, result, step timings)` of every job, in job order (the timings are
    /// empty unless [`Experiment::TIMED`]).
    pub fn map<T>(&self, mut f: impl FnMut(&L, &Job, &EpisodeResult, &[StepTiming]) -> T) -> Vec<T> {
        let steps = |k: usize| self.steps.get(k).map_or(&[][..], Vec::as_slice);
        self.labels
            .iter()
            .zip(&self.jobs)
            .zip(self.results())
            .enumerate()
            .map(|(k, ((l, j), r))| f(l, j, r, steps(k)))
            .collect()
    }

    /// The machine's load around the sweep in one sentence ([`load_note`]), with the
    /// process CPU time over the wall time when `with_cpu`.
    pub fn load_note(&self, with_cpu: bool) -> String {
        let cpu = if with_cpu { self.cpu_s.map(|c| (c, self.sweep.run.wall_s)) } else { None };
        load_note(self.load_before, self.load_after, cpu)
    }
}

/// A figure file: panels on a grid.
///
/// # Example
/// ```
/// use brswarm::experiment::pipeline::Figure;
/// let f = Figure::new(Vec::new(), 2, (640, 480), "two panels").titled("seed 1");
/// assert_eq!((f.columns, f.title.as_deref()), (2, Some("seed 1")));
/// ```
#[derive(Debug, Clone)]
pub struct Figure {
    /// The panels, row by row.
    pub charts: Vec<Chart>,
    /// Panels per row.
    pub columns: usize,
    /// Size of one panel (px).
    pub panel_px: (u32, u32),
    /// A title over the whole figure, if any.
    pub title: Option<String>,
    /// The image's alternative text in the document.
    pub alt: String,
}

impl Figure {
    /// `charts` on `columns` columns of `panel_px` panels, without a title; `alt` is the
    /// image's text in the document.
    pub fn new(charts: Vec<Chart>, columns: usize, panel_px: (u32, u32), alt: impl Into<String>) -> Self {
        Self { charts, columns, panel_px, title: None, alt: alt.into() }
    }

    /// With `title` over the whole figure.
    pub fn titled(self, title: impl Into<String>) -> Self {
        Self { title: Some(title.into()), ..self }
    }
}

/// A further file of the experiment, `<out_dir>/<name><suffix>`.
#[derive(Debug, Clone)]
pub enum Extra {
    /// A CSV table (`-episodes.csv`, ...).
    Csv {
        /// File name suffix after the experiment's name, e.g. `-episodes.csv`.
        suffix: &'static str,
        /// The table.
        table: Table,
    },
    /// A figure (`-trajectories.png`), linked in the document after the main one.
    Figure {
        /// File name suffix after the experiment's name, e.g. `-trajectories.png`.
        suffix: &'static str,
        /// The figure.
        figure: Figure,
    },
}

/// What an experiment's analysis hands to the pipeline.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The document's `# title`.
    pub title: String,
    /// The paragraphs before the tables (setting, definitions).
    pub intro: Vec<String>,
    /// The result table(s) in markdown, as printed.
    pub table_markdown: String,
    /// The `## heading` of the checks, e.g. `Checks (R1, as measured)`.
    pub notes_heading: String,
    /// Checks or findings, one sentence each.
    pub notes: Vec<String>,
    /// Appended to the timing paragraph (a load note), if any.
    pub timing_note: Option<String>,
    /// `<name>.csv`: the figure's data.
    pub csv: Table,
    /// `<name>.png`.
    pub figure: Figure,
    /// Further files, in the order of [`ExperimentReport::extra_paths`].
    pub extras: Vec<Extra>,
}

/// The long or the quick setting of `E` with the seeds overridden when given.
pub fn setting<E: Experiment>(quick: bool, seeds: Option<usize>) -> E {
    let mut s = E::setting(quick);
    if let Some(n) = seeds {
        *s.seeds_mut() = n;
    }
    s
}

/// Runs experiment `e`: plans, creates the output folder, plays the sweep (with the
/// machine's load and the process CPU time around it), analyses it and writes
/// `<name>.csv`, `<name>.png`, the extras and `<name>.md`.
pub fn run<E: Experiment>(e: &E, ctx: &Context) -> anyhow::Result<ExperimentReport> {
    let (labels, jobs): (Vec<E::Label>, Vec<Job>) = e.plan()?.into_iter().unzip();
    ctx.create_out_dir()?;
    let load_before = load_average();
    let cpu_before = process_cpu_s();
    let (sweep, steps) =
        if E::TIMED { ctx.sweep_timed(E::NAME, &jobs)? } else { (ctx.sweep(E::NAME, &jobs)?, Vec::new()) };
    let cpu_s = cpu_before.zip(process_cpu_s()).map(|(a, b)| b - a);
    let outcome = Outcome { labels, jobs, sweep, steps, load_before, load_after: load_average(), cpu_s };
    let a = e.analyse(ctx, &outcome)?;

    let csv_path = ctx.path(E::NAME, ".csv");
    a.csv.write_csv(&csv_path)?;
    let plot_path = ctx.path(E::NAME, ".png");
    save(&plot_path, &a.figure)?;
    let mut extra_paths = Vec::new();
    let mut extra_images = Vec::new();
    for x in &a.extras {
        match x {
            Extra::Csv { suffix, table } => {
                let path = ctx.path(E::NAME, suffix);
                table.write_csv(&path)?;
                extra_paths.push(path);
            }
            Extra::Figure { suffix, figure } => {
                let path = ctx.path(E::NAME, suffix);
                save(&path, figure)?;
                extra_images.push((figure.alt.as_str(), path.clone()));
                extra_paths.push(path);
            }
        }
    }

    let timing = match &a.timing_note {
        Some(note) => format!("{} {note}", outcome.sweep.timing_line()),
        None => outcome.sweep.timing_line(),
    };
    let mut md = Markdown::new(&a.title);
    for p in &a.intro {
        md.para(p);
    }
    md.raw(&a.table_markdown)
        .heading(&a.notes_heading)
        .bullets(&a.notes)
        .para(&timing)
        .image(&a.figure.alt, &plot_path);
    for (alt, path) in &extra_images {
        md.image(alt, path);
    }
    let markdown_path = ctx.path(E::NAME, ".md");
    md.write(&markdown_path)?;
    Ok(ExperimentReport {
        name: E::NAME.into(),
        table_markdown: a.table_markdown,
        notes: a.notes,
        markdown_path,
        csv_path,
        plot_path,
        extra_paths,
        episodes: outcome.jobs.len(),
        wall_s: outcome.sweep.run.wall_s,
        estimated_wall_s: outcome.sweep.estimate_s,
    })
}

fn save(path: &std::path::Path, f: &Figure) -> anyhow::Result<()> {
    plot::save_charts(path, &f.charts, f.columns, f.panel_px, f.title.as_deref())
}
