//! `brswarm experiment NAME [--quick]`: the paper's simulated experiments (§5), each
//! a table, a CSV and a figure shaped like the paper's.
//!
//! | name | paper | what |
//! |---|---|---|
//! | `ego-beta` | R1, Fig. 2a | ego's β swept against others at β = 0.05, 6 and 8 agents |
//! | `samples-tradeoff` | R3, Fig. 3a | group travelled distance against samples K, per β |
//! | `convergence` | Fig. 3b | samples needed to converge against β, 4/6/8 agents |
//! | `min-distance` | R2, Figs. 4, 5 | per-step nearest-other distance at β = 0.1, 4/6/10 agents |
//! | `ibr-streams` | – | common random numbers vs a fresh stream per IBR iteration, swap4–10 |
//! | `ibr-orders` | – | Gauss-Seidel, wavefront, (damped) Jacobi on swaps and lab configs |
//! | `kl-budget` | – | every agent on an information budget of K bits: outcome and implied β against K |
//! | `r1-study` | R1, Fig. 2a | does a high-β ego travel less? 95 % CIs, 40 seeds, swap and crossing |
//! | `beta-estimate` | – | an ego estimating another agent's β online: error against time, ego's outcome |
//! | `intruder` | – | an uncontrolled body crossing a 4-agent swap: ignored, constant-velocity, bounded-rational |
//!
//! The two `ibr-*` experiments are not the paper's: their full setting (not `--quick`)
//! reads `configs/*.toml` from the working directory and runs in minutes. `r1-study`
//! is a study within a budget (K = 1e5, 40 seeds, under an hour; `docs/science.md`).
//!
//! Without `--quick` the setting follows the paper (K = 5e5 samples per best response,
//! 50 runs) — days of CPU on 2 cores; the expected wall time is printed before the
//! start. `--quick` runs in minutes. Parameters are otherwise `GameParams::default()`
//! (`docs/architecture.md`, "Defaults"); seeds are 1..=S. Every experiment writes `<out_dir>/<name>.md`
//! (settings, definitions, tables, checks against the paper, timing), `<name>.csv`
//! (the figure's data), `<name>.png`, and `<name>-episodes.csv` (one row per episode).
//! Results do not depend on the number of threads ([`sweep`]).
//!
//! Every experiment is an [`Experiment`]: its settings, jobs and analysis; the
//! [`pipeline`] owns the output folder, the sweep and the files.
//!
//! # Example
//! ```
//! use brswarm::experiment::{Context, Experiment, RunContext, samples_tradeoff};
//! // A tiny configuration: 2 agents, 50 samples, 3 steps, 1 seed.
//! let mut s = samples_tradeoff::Settings::quick();
//! s.agents = 2;
//! s.samples = vec![50];
//! s.seeds = 1;
//! s.swap.params.steps = 3;
//! let dir = tempfile::tempdir().unwrap();
//! let ctx = Context { out_dir: dir.path().into(), run: RunContext::default(), setting: "doc".into() };
//! let report = s.run(&ctx).unwrap();
//! assert!(report.table_markdown.contains("| 0.05"));
//! assert!(report.csv_path.exists() && report.plot_path.exists() && report.markdown_path.exists());
//! ```

pub mod beta_estimate;
pub mod ci;
pub mod config_runs;
pub mod convergence;
pub mod ego_beta;
pub mod ibr_orders;
pub mod ibr_streams;
pub mod intruder;
pub mod kl_budget;
pub mod min_distance;
pub mod pipeline;
pub mod r1_study;
pub mod report;
pub mod samples_tradeoff;
pub mod stats;
pub mod swap;
pub mod sweep;
pub mod table;

use std::path::PathBuf;

pub use pipeline::Experiment;
pub use report::{Context, ExperimentReport};
pub use sweep::RunContext;

/// The experiments, by their command-line names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
#[value(rename_all = "kebab-case")]
pub enum ExperimentName {
    /// R1, Fig. 2a: the ego's β against a crowd at β = 0.05.
    EgoBeta,
    /// R3, Fig. 3a: travelled distance against samples, per β.
    SamplesTradeoff,
    /// Fig. 3b: samples needed to converge against β.
    Convergence,
    /// R2, Figs. 4 and 5: per-step minimum distances and trajectories.
    MinDistance,
    /// Common random numbers against a fresh sample stream per IBR iteration.
    IbrStreams,
    /// The IBR orders: Gauss-Seidel, wavefront, damped and plain Jacobi.
    IbrOrders,
    /// Rationality as an information budget: outcome and implied β against K bits.
    KlBudget,
    /// R1 settled: does a high-β ego travel less than the others? 95 % CIs, two geometries.
    R1Study,
    /// Estimating another agent's β online, and planning against the estimate.
    BetaEstimate,
    /// An uncontrolled intruder crossing a 4-agent swap: ignored, constant-velocity and
    /// bounded-rational prediction.
    Intruder,
}

impl ExperimentName {
    /// The command-line name, also the output file stem.
    pub fn as_str(&self) -> &'static str {
        struct Name;
        impl Visit for Name {
            type Out = &'static str;
            fn visit<E: Experiment>(self) -> &'static str {
                E::NAME
            }
        }
        self.visit(Name)
    }

    /// `v` called with this experiment's [`Experiment`] type: the one table from names
    /// to experiments.
    fn visit<V: Visit>(&self, v: V) -> V::Out {
        match self {
            Self::EgoBeta => v.visit::<ego_beta::Settings>(),
            Self::SamplesTradeoff => v.visit::<samples_tradeoff::Settings>(),
            Self::Convergence => v.visit::<convergence::Settings>(),
            Self::MinDistance => v.visit::<min_distance::Settings>(),
            Self::IbrStreams => v.visit::<ibr_streams::Settings>(),
            Self::IbrOrders => v.visit::<ibr_orders::Settings>(),
            Self::KlBudget => v.visit::<kl_budget::Settings>(),
            Self::R1Study => v.visit::<r1_study::Settings>(),
            Self::BetaEstimate => v.visit::<beta_estimate::Settings>(),
            Self::Intruder => v.visit::<intruder::Settings>(),
        }
    }
}

/// Something to do with an experiment type ([`ExperimentName::visit`]).
trait Visit {
    /// What it gives.
    type Out;
    /// Does it with experiment `E`.
    fn visit<E: Experiment>(self) -> Self::Out;
}

/// How to run an experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentOptions {
    /// The quick setting (minutes on 2 cores) instead of the paper's.
    pub quick: bool,
    /// Output directory (created if absent).
    pub out_dir: PathBuf,
    /// Seeds 1..=S instead of the setting's (quick: 2–3, paper: 50).
    pub seeds: Option<usize>,
    /// Threads (default: one per core). Results do not depend on it.
    pub threads: Option<usize>,
    /// Samples K per best response instead of the setting's, for the experiments with a
    /// single K ([`Experiment::samples_mut`]: `ego-beta`, `r1-study`, `beta-estimate`); an error for the others.
    pub samples: Option<usize>,
}

/// Runs experiment `name` with a progress bar and the expected wall time on the
/// terminal, writes its files and returns the report; the caller prints
/// [`ExperimentReport::printable`] (tables and checks).
pub fn run(name: ExperimentName, opts: &ExperimentOptions) -> anyhow::Result<ExperimentReport> {
    if opts.seeds == Some(0) {
        anyhow::bail!("--seeds must be at least 1");
    }
    if opts.threads == Some(0) {
        anyhow::bail!("--threads must be at least 1");
    }
    if opts.samples == Some(0) {
        anyhow::bail!("--samples must be at least 1");
    }
    name.visit(Runner(opts))
}

/// Runs an experiment at the setting of the options, with progress on.
struct Runner<'a>(&'a ExperimentOptions);

impl Visit for Runner<'_> {
    type Out = anyhow::Result<ExperimentReport>;
    fn visit<E: Experiment>(self) -> Self::Out {
        let opts = self.0;
        let ctx = Context {
            out_dir: opts.out_dir.clone(),
            run: RunContext { threads: opts.threads, progress: true },
            setting: if opts.quick { "quick" } else { E::LONG_SETTING }.into(),
        };
        let mut e = pipeline::setting::<E>(opts.quick, opts.seeds);
        if let Some(k) = opts.samples {
            match e.samples_mut() {
                Some(s) => *s = k,
                None => anyhow::bail!("{} has no single sample budget: --samples is not for it", E::NAME),
            }
        }
        e.run(&ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use brswarm_game::GameParams;
    use config_runs::ConfigRuns;
    use swap::Swap;

    fn tiny_swap() -> Swap {
        let mut params = GameParams { steps: 4, ..GameParams::default() };
        params.ibr.iterations = 2;
        Swap { params, ..Swap::default() }
    }

    fn ctx(dir: &std::path::Path) -> Context {
        Context {
            out_dir: dir.join("out"),
            run: RunContext { threads: Some(2), progress: false },
            setting: "test".into(),
        }
    }

    fn assert_files(r: &ExperimentReport, extras: usize) {
        for p in [&r.markdown_path, &r.csv_path, &r.plot_path].into_iter().chain(&r.extra_paths) {
            let len = std::fs::metadata(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).len();
            assert!(len > 0, "{} is empty", p.display());
        }
        assert_eq!(r.extra_paths.len(), extras, "{:?}", r.extra_paths);
        let md = std::fs::read_to_string(&r.markdown_path).expect("markdown");
        assert!(md.contains(&r.table_markdown), "the document holds the table");
        assert!(md.contains(&format!("({})", r.plot_path.file_name().and_then(|f| f.to_str()).unwrap_or("?"))));
    }

    #[test]
    fn tiny_ego_beta_end_to_end() {
        let dir = tempfile::tempdir().expect("temp dir");
        let s = ego_beta::Settings {
            agents: vec![2, 3],
            ego_betas: vec![0.01, 0.1],
            samples: 64,
            seeds: 2,
            swap: tiny_swap(),
            ..ego_beta::Settings::quick()
        };
        let r = s.run(&ctx(dir.path())).expect("runs");
        assert_eq!(r.episodes, 8);
        assert_files(&r, 2);
        let csv = std::fs::read_to_string(&r.csv_path).expect("csv");
        assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
        assert!(csv.starts_with("agents,ego_beta,others_beta,samples,seeds,ego_travelled_mean_m"));
        assert_eq!(r.table_markdown.lines().count(), 2 + 4);
    }

    #[test]
    fn tiny_samples_tradeoff_end_to_end() {
        let dir = tempfile::tempdir().expect("temp dir");
        let s = samples_tradeoff::Settings {
            agents: 2,
            samples: vec![16, 64],
            seeds: 2,
            swap: tiny_swap(),
            ..samples_tradeoff::Settings::quick()
        };
        let r = s.run(&ctx(dir.path())).expect("runs");
        assert_eq!(r.episodes, 2 * 2 * 2);
        assert_files(&r, 1);
        assert_eq!(r.notes.len(), 3, "{:?}", r.notes);
    }

    #[test]
    fn tiny_convergence_end_to_end() {
        let dir = tempfile::tempdir().expect("temp dir");
        let s = convergence::Settings {
            agents: vec![2, 3],
            betas: vec![0.05],
            samples: vec![16, 64],
            seeds: 1,
            swap: tiny_swap(),
            ..convergence::Settings::quick()
        };
        let r = s.run(&ctx(dir.path())).expect("runs");
        assert_eq!(r.episodes, 4);
        assert_files(&r, 2);
        assert!(std::fs::read_to_string(&r.markdown_path).expect("md").contains("**Definition.**"));
    }

    #[test]
    fn tiny_min_distance_end_to_end() {
        let dir = tempfile::tempdir().expect("temp dir");
        let s = min_distance::Settings {
            agents: vec![2, 3],
            samples: 64,
            seeds: 1,
            snapshots: vec![2, 4],
            tail_steps: 2,
            swap: tiny_swap(),
            ..min_distance::Settings::quick()
        };
        let r = s.run(&ctx(dir.path())).expect("runs");
        assert_files(&r, 2);
        // one CSV row per (agents, step, agent): (2 + 3) agents × 5 states
        let csv = std::fs::read_to_string(&r.csv_path).expect("csv");
        assert_eq!(csv.lines().count(), 1 + 5 * 5);
    }

    /// A config of the repository, by its file stem (tests run in `tools/brswarm`).
    fn repo_config(stem: &str) -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs").join(format!("{stem}.toml"))
    }

    #[test]
    fn tiny_ibr_streams_end_to_end() {
        let dir = tempfile::tempdir().expect("temp dir");
        let s = ibr_streams::Settings {
            runs: ConfigRuns { configs: vec![repo_config("swap4")], seeds: 2, steps: Some(3), sets: Vec::new() },
            samples: 300,
            ..ibr_streams::Settings::quick()
        };
        let r = s.run(&ctx(dir.path())).expect("runs");
        assert_eq!(r.episodes, 2 * 2);
        assert_files(&r, 1);
        let csv = std::fs::read_to_string(&r.csv_path).expect("csv");
        assert_eq!(csv.lines().count(), 1 + 2, "{csv}");
        assert!(csv.starts_with("config,agents,streams,seeds,converged_fraction"));
        assert!(r.table_markdown.contains("| swap4 "));
        // deterministic by seed
        let again = s.run(&ctx(&dir.path().join("again"))).expect("runs");
        assert_eq!(std::fs::read_to_string(&again.csv_path).expect("csv"), csv);
    }

    #[test]
    fn tiny_ibr_orders_end_to_end() {
        let dir = tempfile::tempdir().expect("temp dir");
        let s = ibr_orders::Settings {
            runs: ConfigRuns {
                configs: vec![repo_config("swap4"), repo_config("lab-4cf-obstacles")],
                seeds: 1,
                steps: Some(3),
                sets: vec!["game.samples=300".into()],
            },
            ..ibr_orders::Settings::quick()
        };
        let r = s.run(&ctx(dir.path())).expect("runs");
        assert_eq!(r.episodes, 2 * 4);
        assert_files(&r, 1);
        assert_eq!(r.table_markdown.lines().count(), 2 + 2 * 4);
        assert!(r.notes.iter().all(|n| !n.contains("BUG")), "{:?}", r.notes);
        assert!(r.table_markdown.contains("yes, 1/1 seeds"), "{}", r.table_markdown);
    }

    #[test]
    fn a_missing_config_names_its_path() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut s = ibr_streams::Settings::quick();
        s.runs.configs = vec!["no/such.toml".into()];
        let err = s.run(&ctx(dir.path())).expect_err("no file");
        assert!(format!("{err:#}").contains("no/such.toml"), "{err:#}");
    }

    #[test]
    fn names_are_kebab_case() {
        use clap::ValueEnum;
        let names: Vec<String> = ExperimentName::value_variants()
            .iter()
            .map(|v| v.to_possible_value().expect("visible").get_name().to_string())
            .collect();
        assert_eq!(
            names,
            [
                "ego-beta",
                "samples-tradeoff",
                "convergence",
                "min-distance",
                "ibr-streams",
                "ibr-orders",
                "kl-budget",
                "r1-study",
                "beta-estimate",
                "intruder"
            ]
        );
        for v in ExperimentName::value_variants() {
            assert_eq!(v.to_possible_value().expect("visible").get_name(), v.as_str());
        }
    }

    #[test]
    fn zero_seeds_is_an_error() {
        let opts = ExperimentOptions {
            quick: true,
            out_dir: std::env::temp_dir(),
            seeds: Some(0),
            threads: None,
            samples: None,
        };
        let err = run(ExperimentName::EgoBeta, &opts).expect_err("0 seeds");
        assert!(err.to_string().contains("--seeds"));
    }

    #[test]
    fn samples_only_for_a_single_budget() {
        let opts = ExperimentOptions {
            quick: true,
            out_dir: std::env::temp_dir(),
            seeds: Some(1),
            threads: None,
            samples: Some(100),
        };
        let err = run(ExperimentName::SamplesTradeoff, &opts).expect_err("sweeps K");
        assert!(err.to_string().contains("--samples is not for it"), "{err}");
        let zero = ExperimentOptions { samples: Some(0), ..opts };
        assert!(run(ExperimentName::R1Study, &zero).expect_err("0").to_string().contains("--samples"));
        let mut s: r1_study::Settings = pipeline::setting(true, None);
        *s.samples_mut().expect("one K") = 100_000;
        assert_eq!(s.samples, 100_000);
    }

    #[test]
    fn tiny_r1_study_end_to_end() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut params = GameParams { steps: 3, ..GameParams::default() };
        params.ibr.iterations = 2;
        let s = r1_study::Settings {
            agents: vec![2],
            ego_betas: vec![0.05, 0.13],
            samples: 50,
            seeds: 1,
            swap: Swap { params, ..Swap::default() },
            ..r1_study::Settings::quick()
        };
        let r = s.run(&ctx(dir.path())).expect("runs");
        assert_eq!(r.episodes, 2 * 2);
        assert_files(&r, 1);
        let csv = std::fs::read_to_string(&r.csv_path).expect("csv");
        assert_eq!(csv.lines().count(), 1 + 2 * 2, "{csv}");
        assert!(csv.starts_with("variant,agents,ego_beta,others_beta,samples,seeds,ego_travelled_mean_m"));
        // one seed: no interval, so no verdict either way
        assert_eq!(r.notes.len(), 2, "{:?}", r.notes);
        assert!(r.notes.iter().all(|n| n.contains("not shown")), "{:?}", r.notes);
        assert!(r.table_markdown.contains("| crossing | 2 "), "{}", r.table_markdown);
        let episodes = std::fs::read_to_string(&r.extra_paths[0]).expect("episodes csv");
        assert_eq!(episodes.lines().count(), 1 + 4);
    }
}
