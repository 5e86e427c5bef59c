//! `brswarm sim`: the whole game in one process (perfect single integrator, as the paper).

use std::cell::RefCell;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use brswarm_config::RunConfig;
use indicatif::{ProgressBar, ProgressStyle};

use crate::sim_recording::SimRecording;
use crate::summary::Summary;

/// Options of `brswarm sim`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimArgs {
    /// The run config (TOML), e.g. `configs/swap6.toml`.
    pub config: PathBuf,
    /// Override a config key by its dotted path, e.g. `--set game.beta=0.05` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Run seed (default: `game.seed` of the config).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Write the summary JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also record the episode to this MCAP file (the stack's channels and the Foxglove view;
    /// the file must not exist).
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `brswarm sim` and returns its summary.
pub fn run(args: &SimArgs) -> anyhow::Result<Summary> {
    let mut sets = args.set.clone();
    if let Some(seed) = args.seed {
        sets.push(format!("game.seed={seed}"));
    }
    let config = RunConfig::load(&args.config, &sets)?;
    let game = config.game()?;
    let seed = config.seed();
    let steps = game.params.steps as u64;
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(steps) };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps ({eta} left) {msg}")
            .context("progress bar template")?,
    );
    let started = Instant::now();
    let mut min_sep = f64::INFINITY;
    let label = args.config.display().to_string();
    let recording = match &args.mcap {
        Some(path) => Some(RefCell::new(SimRecording::create(path, &config, &label, &args.set)?)),
        None => None,
    };
    let last = game.params.steps.saturating_sub(1);
    let mut on_response = |step: usize, e: &brswarm_game::ResponseEvent<'_>| {
        if let Some(r) = &recording {
            r.borrow_mut().response(step, e);
        }
    };
    let result = game.run_episode_observed(seed, &mut on_response, |step| {
        if let Some(r) = &recording {
            r.borrow_mut().step(step, step.step == last);
        }
        for (i, p) in step.next_positions.iter().enumerate() {
            for q in &step.next_positions[i + 1..] {
                min_sep = min_sep.min((p - q).norm());
            }
        }
        bar.set_message(format!("IBR {} it, min sep {:.2} m", step.ibr.iterations, min_sep));
        bar.inc(1);
    });
    bar.finish_and_clear();
    if let (Some(r), Some(path)) = (recording, &args.mcap) {
        r.into_inner().finish(result.shield_interventions)?;
        println!("recording: {}", path.display());
    }
    let mut summary =
        Summary::new(&label, seed, &game, &result.metrics, &result.ibr_iterations, &result.ibr_converged, None);
    summary.shield_interventions = result.shield_interventions;
    print!("{}", summary.table());
    println!("{} steps in {:.1} s", steps, started.elapsed().as_secs_f64());
    if let Some(path) = &args.json {
        summary.write_json(path)?;
        println!("summary written to {}", path.display());
    }
    Ok(summary)
}
