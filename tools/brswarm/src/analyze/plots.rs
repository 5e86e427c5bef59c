//! `--plot DIR`: PNG figures of a recorded run, in the paper's style.
//!
//! - `trajectories.png`: top (x–y) and side (x–z) views of every agent's executed path,
//!   the last 10 steps drawn bold, starts as rings and goals as crosses;
//! - `min_distance.png`: per agent, the distance to its nearest other agent over time, with
//!   the safety distance (`game.safety_distance_m`, 0.25 m by default);
//! - `cycle_time.png`: histogram of the cycle time with the budget line (stack runs);
//! - `ibr.png`: IBR iterations per cycle and whether IBR converged.

use std::path::{Path, PathBuf};

use anyhow::Context;
use nalgebra::Vector3;
use plotters::style::RGBColor;

use super::{RunFile, RunSource};
use crate::plot::{Chart, HLine, Mark, MarkShape, Point, Series, color, save_charts};
use crate::summary::Summary;

/// Steps drawn bold at the end of each path.
const HIGHLIGHT_STEPS: usize = 10;

/// Executed states of the run: `(t_s, positions)` per step (sim: `sim/truth`; stack: the
/// snapshot of every committed plan).
pub fn executed_states(run: &RunFile) -> Vec<(f64, Vec<Vector3<f64>>)> {
    let t0 = run.start_ns();
    match run.source {
        RunSource::Sim => {
            let dt = run.config.game.dt_s;
            run.truth_steps()
                .iter()
                .map(|t| &t.value)
                .map(|t| {
                    (t.step as f64 * dt, t.position_m[..t.agent_count()].iter().map(|p| Vector3::from(*p)).collect())
                })
                .collect()
        }
        RunSource::Launch => run
            .cycle_plans()
            .iter()
            .map(|p| {
                let v = &p.value;
                (
                    p.log_time_ns.saturating_sub(t0) as f64 / 1e9,
                    v.position_m[..v.agent_count()].iter().map(|q| Vector3::from(*q)).collect(),
                )
            })
            .collect(),
    }
}

fn path_chart(
    title: &str,
    y_label: &str,
    states: &[(f64, Vec<Vector3<f64>>)],
    starts: &[Vector3<f64>],
    goals: &[Vector3<f64>],
    names: &[String],
    axis: usize,
) -> Chart {
    let mut c = Chart::new(title, "x (m)", y_label);
    let n = names.len();
    let split = states.len().saturating_sub(HIGHLIGHT_STEPS + 1);
    for i in 0..n {
        let pts = |range: &[(f64, Vec<Vector3<f64>>)]| -> Vec<Point> {
            range.iter().filter_map(|(_, s)| s.get(i)).map(|p| Point::new(p.x, p[axis])).collect()
        };
        let mut early =
            Series::line("", color(i)).with_points(pts(&states[..=split.min(states.len().saturating_sub(1))]));
        early.width = 1;
        early.markers = false;
        let mut late = Series::line(names[i].clone(), color(i)).with_points(pts(&states[split..]));
        late.width = 3;
        late.markers = false;
        c.series.push(early);
        c.series.push(late);
        c.marks.push(Mark { x: starts[i].x, y: starts[i][axis], color: color(i), shape: MarkShape::Ring, size: 5 });
        c.marks.push(Mark { x: goals[i].x, y: goals[i][axis], color: color(i), shape: MarkShape::Cross, size: 6 });
    }
    c
}

/// Writes the figures into `dir` (created if missing) and returns their paths.
pub fn plot(run: &RunFile, summary: &Summary, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let game = run.config.game()?;
    let names: Vec<String> = game.scenario.agents.iter().map(|a| a.name.clone()).collect();
    let starts: Vec<Vector3<f64>> = game.scenario.agents.iter().map(|a| a.start).collect();
    let goals: Vec<Vector3<f64>> = game.scenario.agents.iter().map(|a| a.goal).collect();
    let states = executed_states(run);
    let mut files = Vec::new();
    let title = format!("{} · seed {} · {} agents", summary.config, summary.seed, names.len());

    let path = dir.join("trajectories.png");
    let top = path_chart("top view (last 10 steps bold)", "y (m)", &states, &starts, &goals, &names, 1);
    let side = path_chart("side view", "z (m)", &states, &starts, &goals, &names, 2);
    save_charts(&path, &[top, side], 2, (700, 600), Some(&title))?;
    files.push(path);

    let path = dir.join("min_distance.png");
    let mut c = Chart::new("distance to the nearest other agent", "time (s)", "distance (m)");
    for (i, name) in names.iter().enumerate() {
        let pts = states.iter().filter_map(|(t, s)| {
            let p = s.get(i)?;
            let d = s
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, q)| (p - q).norm())
                .fold(f64::INFINITY, f64::min);
            d.is_finite().then(|| Point::new(*t, d))
        });
        let mut s = Series::line(name.clone(), color(i)).with_points(pts);
        s.markers = false;
        c.series.push(s);
    }
    c.hlines.push(HLine {
        y: game.params.safety_distance_m,
        label: format!("safety {:.2} m", game.params.safety_distance_m),
        color: RGBColor(200, 0, 0),
        dashed: true,
    });
    save_charts(&path, &[c], 1, (900, 500), Some(&title))?;
    files.push(path);

    let cycle_ms: Vec<f64> = run.plans.iter().map(|p| f64::from(p.value.cycle_elapsed_us) / 1e3).collect();
    if run.source == RunSource::Launch && !cycle_ms.is_empty() {
        let path = dir.join("cycle_time.png");
        let budget = run.config.coordinator.budget_ms();
        let hi = cycle_ms.iter().copied().fold(budget, f64::max) * 1.05;
        let bins = 40usize;
        let width = hi / bins as f64;
        let mut counts = vec![0usize; bins];
        for v in &cycle_ms {
            counts[((v / width) as usize).min(bins - 1)] += 1;
        }
        let mut outline = Vec::with_capacity(2 * bins + 2);
        outline.push(Point::new(0.0, 0.0));
        for (k, &n) in counts.iter().enumerate() {
            outline.push(Point::new(k as f64 * width, n as f64));
            outline.push(Point::new((k + 1) as f64 * width, n as f64));
        }
        outline.push(Point::new(hi, 0.0));
        let mut c = Chart::new(
            format!(
                "cycle time: p50 {:.1} ms, p99 {:.1} ms, {} cycles",
                summary.timing.as_ref().map_or(0.0, |t| t.cycle_ms_p50),
                summary.timing.as_ref().map_or(0.0, |t| t.cycle_ms_p99),
                cycle_ms.len()
            ),
            "cycle time (ms)",
            "cycles",
        );
        let mut hist = Series::line("cycles", color(0)).with_points(outline);
        hist.markers = false;
        c.series.push(hist);
        let top = counts.iter().copied().max().unwrap_or(1) as f64;
        let mut line = Series::line(format!("budget {budget:.0} ms"), RGBColor(200, 0, 0))
            .with_points([Point::new(budget, 0.0), Point::new(budget, top)])
            .dashed();
        line.markers = false;
        c.series.push(line);
        save_charts(&path, &[c], 1, (900, 500), Some(&title))?;
        files.push(path);
    }

    let path = dir.join("ibr.png");
    let plans: Vec<_> = run.cycle_plans().into_iter().map(|p| &p.value).collect();
    let mut it = Chart::new("IBR iterations per cycle (dots: converged)", "cycle", "iterations");
    let mut s = Series::line("iterations", color(0))
        .with_points(plans.iter().map(|p| Point::new(p.header.cycle as f64, f64::from(p.iterations))));
    s.markers = false;
    it.series.push(s);
    for p in plans.iter().filter(|p| p.stop_reason() == Ok(brswarm_msgs::StopReason::Converged)) {
        it.marks.push(Mark {
            x: p.header.cycle as f64,
            y: f64::from(p.iterations),
            color: color(2),
            shape: MarkShape::Dot,
            size: 3,
        });
    }
    it.hlines.push(HLine {
        y: run.config.game.ibr_iterations as f64,
        label: "iteration limit".into(),
        color: RGBColor(120, 120, 120),
        dashed: true,
    });
    let mut conv = Chart::new("largest trajectory change in the last iteration", "cycle", "max change (m)");
    let mut s = Series::line("max change", color(1))
        .with_points(plans.iter().map(|p| Point::new(p.header.cycle as f64, p.max_move_m)));
    s.markers = false;
    conv.series.push(s);
    conv.hlines.push(HLine {
        y: run.config.game_params().ibr.convergence_tol_m,
        label: "convergence tolerance".into(),
        color: RGBColor(200, 0, 0),
        dashed: true,
    });
    save_charts(&path, &[it, conv], 2, (700, 500), Some(&title))?;
    files.push(path);
    Ok(files)
}
