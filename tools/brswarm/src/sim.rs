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
    /// `bridge.max_speed_mps` / `bridge.max_accel_mps2` (when one is too fast, *every*
    /// trajectory is slowed down by the largest factor needed, and said so), check the
    /// plan's safety as `brswarm fly` flies it (separation, geofence, obstacles, the
    /// go_to to the starts; an unsafe plan is refused, nothing written) and write
    /// Crazyswarm trajectory CSVs `DIR/<agent name>.csv` for `brswarm fly`.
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
    summary.set_rationality(&result.rationality);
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

/// Fits, checks and writes one trajectory CSV per agent (`brswarm sim --trajectory-csv`).
///
/// Every agent is fitted on one common time scale (the largest factor any agent needs
/// for `bridge.max_speed_mps` / `max_accel_mps2`), then the plan is checked as `brswarm
/// fly` will fly it: the trajectories against each other (`game.safety_distance_m`), the
/// geofence and the obstacles, and the `go_to` from the take-off points
/// (`bridge.crazyflies_yaml`, else under the starts) to the trajectories' first points.
/// An unsafe plan is refused before any file is written.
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
    let dt = game.params.dt_s;
    let (vmax, amax) = (config.bridge.max_speed_mps, config.bridge.max_accel_mps2);
    let names: Vec<String> = game.scenario.agents.iter().map(|a| a.name.clone()).collect();
    let paths: Vec<Vec<nalgebra::Vector3<f64>>> =
        (0..names.len()).map(|i| states.iter().map(|s| s[i]).collect()).collect();
    let plan = brswarm_bridge::fit_plan(&names, &paths, dt, piece_s, vmax, amax)
        .context("fitting the trajectories (use a longer --piece-s for too many pieces)")?;
    if plan.stretch > 1.0 {
        let (worst, _) = plan.needed.iter().enumerate().fold((0, 0.0), |b, (i, n)| if *n > b.1 { (i, *n) } else { b });
        println!(
            "all trajectories slowed down {:.2}x (what {} needs) to respect bridge.max_speed_mps / max_accel_mps2, on one time scale",
            plan.stretch, names[worst]
        );
    }
    let check = brswarm_bridge::PlanCheck::from_config(config);
    check.check_trajectories(&names, &plan.trajectories).context("no trajectory CSV written")?;
    let takeoff = crate::fly::takeoff_points(config, &names)?;
    let firsts: Vec<nalgebra::Vector3<f64>> = plan.trajectories.iter().map(|t| t.position(0.0)).collect();
    let go_to = check
        .plan_go_to(&names, &takeoff, &firsts, brswarm_bridge::GO_TO_SPEED_MPS)
        .context("checking the go_to from the take-off points to the trajectories; no trajectory CSV written")?;
    if go_to.groups.len() > 1 {
        println!(
            "go_to to the starts: in {} groups, one after the other (brswarm fly does the same)",
            go_to.groups.len()
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, traj) in names.iter().zip(&plan.trajectories) {
        let peaks = traj.peaks(brswarm_bridge::PEAK_SAMPLES_PER_PIECE);
        let file = dir.join(format!("{name}.csv"));
        brswarm_bridge::write_trajectory_csv(traj, &file)?;
        println!(
            "{name}: {} pieces, {:.1} s, peak {:.2} m/s, {:.2} m/s² -> {}",
            traj.pieces.len(),
            traj.duration_s(),
            peaks.speed_mps.0,
            peaks.accel_mps2.0,
            file.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    const TWO: &str = "[scenario]\nkind = \"explicit\"\nagent_size_m = 0.5\n[game]\nsafety_distance_m = 0.5\n\
        [workspace]\nmin_m = [-2.1, -2.7, 0.0]\nmax_m = [2.1, 2.7, 2.0]\n\
        [agent.0]\nname = \"cf1\"\nstart_m = [-1.0, 0.0, 0.5]\ngoal_m = [1.0, 0.0, 0.5]\n\
        [agent.1]\nname = \"cf2\"\nstart_m = [1.0, 0.0, 0.5]\ngoal_m = [-1.0, 0.0, 0.5]\n\
        [bridge]\ntakeoff_height_m = 0.5\n";

    /// States every 0.2 s: both fly straight to their goals in `steps` steps.
    fn head_on(config: &RunConfig, steps: usize) -> Vec<Vec<Vector3<f64>>> {
        let s = config.scenario();
        (0..=steps)
            .map(|k| {
                let f = k as f64 / steps as f64;
                s.agents.iter().map(|a| a.start + (a.goal - a.start) * f).collect()
            })
            .collect()
    }

    #[test]
    fn an_unsafe_plan_writes_no_csv_and_a_safe_one_does() {
        let config = RunConfig::from_toml_str(TWO, "two.toml").unwrap();
        let game = config.game().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("traj");
        let e = export_trajectories(&config, &game, &head_on(&config, 20), &out, 0.6).unwrap_err();
        let text = format!("{e:#}");
        // They meet halfway: at 2 s of the plan, stretched by the common time scale.
        assert!(text.contains("cf1 and cf2") && text.contains("of the trajectories"), "{text}");
        assert!(!out.exists(), "no CSV written for an unsafe plan");
        // The same swap with cf2 0.6 m to the side all the way (its go_to from under its
        // configured start to there is checked too): written.
        let mut safe = head_on(&config, 20);
        for s in &mut safe {
            s[1].y += 0.6;
        }
        export_trajectories(&config, &game, &safe, &out, 0.6).unwrap();
        assert!(out.join("cf1.csv").exists() && out.join("cf2.csv").exists());
    }
}
