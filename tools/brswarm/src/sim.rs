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
    /// Plan-then-fly: fit every agent's executed path with a minimum-snap piecewise
    /// polynomial (degree 7, pieces of `--piece-s`), check it against
    /// `bridge.max_speed_mps` / `bridge.max_accel_mps2` (a trajectory that is too fast is
    /// slowed down: time stretched by the factor the check reports, and said so), and
    /// write Crazyswarm trajectory CSVs `DIR/<agent name>.csv` for `brswarm fly`.
    #[arg(long, value_name = "DIR")]
    pub trajectory_csv: Option<PathBuf>,
    /// Piece length of the exported trajectories, s (whole steps of `game.dt_s`; a
    /// Crazyflie holds at most 31 pieces). Default 0.6.
    #[arg(long, default_value_t = 0.6)]
    pub piece_s: f64,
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
    if let Some(dir) = &args.trajectory_csv {
        export_trajectories(&config, &game, &result.states, dir, args.piece_s)?;
    }
    if let Some(path) = &args.json {
        summary.write_json(path)?;
        println!("summary written to {}", path.display());
    }
    Ok(summary)
}

/// Samples per piece when looking for a trajectory's speed and acceleration peaks.
const PEAK_SAMPLES_PER_PIECE: usize = 100;

/// Fits, checks and writes one trajectory CSV per agent (`brswarm sim --trajectory-csv`).
pub fn export_trajectories(
    config: &RunConfig,
    game: &brswarm_game::Game,
    states: &[Vec<nalgebra::Vector3<f64>>],
    dir: &std::path::Path,
    piece_s: f64,
) -> anyhow::Result<()> {
    if !(piece_s.is_finite() && piece_s > 0.0) {
        anyhow::bail!("--piece-s {piece_s}: must be a number of seconds > 0");
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let dt = game.params.dt_s;
    let (vmax, amax) = (config.bridge.max_speed_mps, config.bridge.max_accel_mps2);
    for (i, agent) in game.scenario.agents.iter().enumerate() {
        let path: Vec<nalgebra::Vector3<f64>> = states.iter().map(|s| s[i]).collect();
        let (waypoints, durations) = brswarm_bridge::thin_waypoints(&path, dt, piece_s);
        if durations.len() > brswarm_bridge::MAX_PIECES {
            anyhow::bail!(
                "agent {i} ({}): {} pieces exceed the Crazyflie's {} (use a longer --piece-s)",
                agent.name,
                durations.len(),
                brswarm_bridge::MAX_PIECES
            );
        }
        let mut traj = brswarm_bridge::min_snap(&waypoints, &durations)
            .with_context(|| format!("fitting agent {i} ({})", agent.name))?;
        if traj.check_limits(vmax, amax).is_err() {
            // Too fast for the drone: stretch time by the factor the limits need (1 % margin).
            let p = traj.peaks(PEAK_SAMPLES_PER_PIECE);
            let stretch = (p.speed_mps.0 / vmax).max((p.accel_mps2.0 / amax).sqrt()).max(1.0) * 1.01;
            let slower: Vec<f64> = durations.iter().map(|d| d * stretch).collect();
            traj = brswarm_bridge::min_snap(&waypoints, &slower)
                .with_context(|| format!("refitting agent {i} ({})", agent.name))?;
            println!("{}: slowed down {stretch:.2}x to respect bridge.max_speed_mps / max_accel_mps2", agent.name);
        }
        let peaks = traj.check_limits(vmax, amax).with_context(|| {
            format!("agent {i} ({}): trajectory against bridge.max_speed_mps / max_accel_mps2", agent.name)
        })?;
        let file = dir.join(format!("{}.csv", agent.name));
        brswarm_bridge::write_trajectory_csv(&traj, &file)?;
        println!(
            "{}: {} pieces, {:.1} s, peak {:.2} m/s, {:.2} m/s² -> {}",
            agent.name,
            traj.pieces.len(),
            traj.duration_s(),
            peaks.speed_mps.0,
            peaks.accel_mps2.0,
            file.display()
        );
    }
    Ok(())
}
