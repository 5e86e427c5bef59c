//! `brswarm analyze RUN.mcap`: the post-mortem of a recorded run (`docs/architecture.md`, "CLI").
//!
//! - the summary JSON (`docs/architecture.md`, "Summary JSON") recomputed from the file: for a `launch` recording from
//!   its `plan` channel ([`stack_summary`], exactly what `launch` printed), for a
//!   `sim --mcap` recording from `sim/truth` and `plan` (what `sim` printed);
//! - `--csv DIR`: per-step states, plans, strategies per iteration, timings ([`csv_export`]);
//! - `--plot DIR`: PNGs like the paper's figures ([`plots`]);
//! - `--resim CYCLE:ITER:AGENT`: recomputes one best response from the recorded round and
//!   seed and compares it bit for bit with the recorded strategy ([`resim`]);
//! - `--recover`: finalizes a recording cut short (SIGKILL, power loss) into
//!   `<name>.recovered.mcap` first, then analyzes that.

pub mod csv_export;
pub mod plots;
pub mod resim;
pub mod run_file;

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use brswarm_game::EpisodeMetrics;
use nalgebra::Vector3;

pub use run_file::{RunFile, RunSource, Timed};

use crate::launch::{PlanLog, stack_summary};
use crate::summary::Summary;

/// Options of `brswarm analyze`.
#[derive(Debug, Clone, clap::Args)]
pub struct AnalyzeArgs {
    /// The recording, e.g. `runs/<id>/run.mcap`.
    pub mcap: PathBuf,
    /// Write the summary JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write CSV exports (states, plans, strategies, timings) into this folder.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Write the plots (PNG) into this folder.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Recompute the best response of agent AGENT in round ITER of cycle CYCLE and check it is
    /// bit-identical to the recorded one (repeatable).
    #[arg(long, value_name = "CYCLE:ITER:AGENT")]
    pub resim: Vec<String>,
    /// The file was cut short (recorder killed): recover it into `<stem>.recovered.mcap`
    /// beside it first (up to its last complete chunk), then analyze the recovered file.
    #[arg(long)]
    pub recover: bool,
}

/// The summary of a recorded run (`docs/architecture.md`, "Summary JSON"), equal to what `launch` / `sim` printed.
pub fn summary(run: &RunFile) -> anyhow::Result<Summary> {
    match run.source {
        RunSource::Launch => {
            let mut log = PlanLog::default();
            for p in &run.plans {
                log.push(&p.value);
            }
            for r in run.load::<brswarm_msgs::SafetyReport>(brswarm_msgs::TopicId::BridgeSafety)? {
                log.push_safety(&r.value);
            }
            for t in &run.truth {
                log.push_truth(&t.value);
            }
            stack_summary(&run.config_label, &run.config, &log)
        }
        RunSource::Sim => {
            let game = run.config.game()?;
            let truth = run.truth_steps();
            let states: Vec<Vec<Vector3<f64>>> = truth
                .iter()
                .map(|t| t.value.position_m[..t.value.agent_count()].iter().map(|p| Vector3::from(*p)).collect())
                .collect();
            if states.is_empty() {
                bail!("{}: no sim/truth messages: the sim recording is empty", run.config_label);
            }
            let plans: Vec<&brswarm_msgs::Plan> = run.cycle_plans().into_iter().map(|p| &p.value).collect();
            let iterations: Vec<usize> = plans.iter().map(|p| p.iterations as usize).collect();
            let converged: Vec<bool> =
                plans.iter().map(|p| p.stop_reason() == Ok(brswarm_msgs::StopReason::Converged)).collect();
            let p = &game.params;
            let bodies: Vec<Vec<Vector3<f64>>> = run
                .load::<brswarm_msgs::MocapState>(brswarm_msgs::TopicId::MocapState)?
                .iter()
                .map(|m| {
                    let m = &m.value;
                    (0..m.uncontrolled_count())
                        .filter(|&b| m.uncontrolled_valid[b])
                        .map(|b| Vector3::from(m.uncontrolled_position_m[b]))
                        .collect()
                })
                .collect();
            let metrics =
                EpisodeMetrics::compute(&game.scenario, &states, p.dt_s, p.safety_distance_m, p.goal_tolerance_m)
                    .with_uncontrolled(&states, &bodies, p.safety_distance_m);
            let mut s =
                Summary::new(&run.config_label, run.config.seed(), &game, &metrics, &iterations, &converged, None);
            s.shield_interventions = run.shield_interventions;
            let n = game.scenario.len().min(brswarm_msgs::MAX_AGENTS);
            let rationality: Vec<Vec<[f64; 2]>> =
                plans.iter().map(|p| (0..n).map(|i| [p.beta[i], p.kl_bits[i]]).collect()).collect();
            s.set_rationality(&rationality);
            let stops: Vec<_> = plans.iter().map(|p| p.stop_reason().ok()).collect();
            s.ibr.cut_by_budget_fraction = crate::summary::IbrSummary::cut_fraction(&stops);
            Ok(s)
        }
    }
}

/// The recovered copy's path: `<stem>.recovered.mcap` beside `path`.
pub fn recovered_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}.recovered.mcap"))
}

/// Runs `brswarm analyze` and returns the summary.
pub fn run(args: &AnalyzeArgs) -> anyhow::Result<Summary> {
    // Argument errors before any work: a bad --resim is reported before recovering,
    // reading or summarising anything.
    let resim_keys = args.resim.iter().map(|s| resim::ResimKey::parse(s)).collect::<anyhow::Result<Vec<_>>>()?;
    let mut path = args.mcap.clone();
    if args.recover {
        let out = recovered_path(&path);
        let report = brswarm_record::recover(&path, &out)
            .with_context(|| format!("recovering {} into {}", path.display(), out.display()))?;
        println!(
            "recovered {} messages in {} chunks ({} of {} bytes intact, end: {:?}) into {}",
            report.messages,
            report.chunks,
            report.intact_bytes,
            report.input_bytes,
            report.end,
            out.display()
        );
        path = out;
    }
    let run = RunFile::open(&path)?;
    let summary = summary(&run)?;
    print!("{}", summary.table());
    if let Some(p) = &args.json {
        summary.write_json(p)?;
        println!("summary written to {}", p.display());
    }
    if let Some(dir) = &args.csv {
        let files = csv_export::export(&run, dir)?;
        println!("csv: {}", files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    if let Some(dir) = &args.plot {
        let files = plots::plot(&run, &summary, dir)?;
        println!("plots: {}", files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    let mut mismatches = 0;
    for key in resim_keys {
        let report = resim::resim(&run, key)?;
        print!("{}", report.table());
        mismatches += usize::from(!report.identical());
    }
    if mismatches > 0 {
        bail!("{mismatches} re-simulated best response(s) differ from the recording");
    }
    Ok(summary)
}
