//! The `brswarm experiment NAME [--quick]` arguments, over [`crate::experiment::run`].

use std::path::PathBuf;

use crate::experiment::{ExperimentName, ExperimentOptions};

/// Options of `brswarm experiment`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExperimentArgs {
    /// Which experiment.
    #[arg(value_enum)]
    pub name: ExperimentName,
    /// The short setting (seconds on 2 cores; README) instead of the paper's (5e5 samples, 50 runs).
    #[arg(long)]
    pub quick: bool,
    /// Where the table (.md, .csv) and the plot (.png) go.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Seeds per setting (default: the experiment's own).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Samples K per best response instead of the setting's (ego-beta, r1-study, beta-estimate, intruder).
    #[arg(long)]
    pub samples: Option<usize>,
}

/// Runs the experiment and prints where its files went.
pub fn run(args: &ExperimentArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    let opts = ExperimentOptions {
        quick: args.quick,
        out_dir: args.out.clone(),
        seeds: args.seeds,
        threads: args.threads,
        samples: args.samples,
    };
    let report = crate::experiment::run(args.name, &opts)?;
    println!("{}", report.printable());
    println!("table: {}", report.markdown_path.display());
    println!("csv:   {}", report.csv_path.display());
    println!("plot:  {}", report.plot_path.display());
    for p in &report.extra_paths {
        println!("also:  {}", p.display());
    }
    Ok(())
}
