//! `--csv DIR`: the recording as flat tables (one row per agent per record; times in seconds
//! from the first message, positions in metres, velocities and actions in m/s).
//!
//! | file | one row per | columns |
//! |---|---|---|
//! | `states.csv` | mocap frame × agent | `t_s, frame, cycle, agent, name, x_m, y_m, z_m, vx_m_s, vy_m_s, vz_m_s, valid, stale` |
//! | `plans.csv` | cycle × agent | `t_s, cycle, agent, name, x_m, y_m, z_m, status, iterations, stop_reason, finished, late_rounds, compute_ms` |
//! | `plan_trajectories.csv` | cycle × agent × step | `cycle, agent, k, x_m, y_m, z_m, ax_m_s, ay_m_s, az_m_s` |
//! | `strategies.csv` | best response (cycle × iteration × agent) | `t_s, cycle, iteration, agent, samples, beta, ess, kl_bits, log_z, compute_ms, a0x_m_s, a0y_m_s, a0z_m_s, end_x_m, end_y_m, end_z_m` |
//! | `timings.csv` | cycle | `t_s, cycle, cycle_ms, budget_ms, iterations, rounds, stop_reason, late_rounds, max_compute_ms` |

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::RunFile;

fn writer(dir: &Path, name: &str, files: &mut Vec<PathBuf>) -> anyhow::Result<csv::Writer<std::fs::File>> {
    let path = dir.join(name);
    files.push(path.clone());
    csv::Writer::from_path(&path).with_context(|| format!("creating {}", path.display()))
}

/// Writes the CSV files into `dir` (created if missing) and returns their paths.
pub fn export(run: &RunFile, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let t0 = run.start_ns();
    let secs = |ns: u64| ns.saturating_sub(t0) as f64 / 1e9;
    let names: Vec<String> = run.config.game()?.scenario.agents.iter().map(|a| a.name.clone()).collect();
    let name = |i: usize| names.get(i).cloned().unwrap_or_else(|| format!("agent{i}"));
    let mut files = Vec::new();

    let mut w = writer(dir, "states.csv", &mut files)?;
    w.write_record([
        "t_s", "frame", "cycle", "agent", "name", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "valid", "stale",
    ])?;
    for m in &run.mocap {
        let s = &m.value;
        for i in 0..s.agent_count() {
            let (p, v) = (s.position_m[i], s.velocity_m_s[i]);
            w.serialize((
                secs(m.log_time_ns),
                s.frame,
                s.header.cycle,
                i,
                name(i),
                p[0],
                p[1],
                p[2],
                v[0],
                v[1],
                v[2],
                s.valid[i],
                s.stale[i],
            ))?;
        }
    }
    w.flush()?;

    let mut w = writer(dir, "plans.csv", &mut files)?;
    let mut wt = writer(dir, "plan_trajectories.csv", &mut files)?;
    w.write_record([
        "t_s",
        "cycle",
        "agent",
        "name",
        "x_m",
        "y_m",
        "z_m",
        "status",
        "iterations",
        "stop_reason",
        "finished",
        "late_rounds",
        "compute_ms",
    ])?;
    wt.write_record(["cycle", "agent", "k", "x_m", "y_m", "z_m", "ax_m_s", "ay_m_s", "az_m_s"])?;
    let mut wtim = writer(dir, "timings.csv", &mut files)?;
    wtim.write_record([
        "t_s",
        "cycle",
        "cycle_ms",
        "budget_ms",
        "iterations",
        "rounds",
        "stop_reason",
        "late_rounds",
        "max_compute_ms",
    ])?;
    for pl in &run.plans {
        let p = &pl.value;
        let n = p.agent_count();
        let stop = p.stop_reason().map_or("unknown", |s| s.as_str());
        for i in 0..n {
            let x = p.position_m[i];
            let status = p.status(i).map_or("unknown", |s| s.as_str());
            w.serialize((
                secs(pl.log_time_ns),
                p.header.cycle,
                i,
                name(i),
                x[0],
                x[1],
                x[2],
                status,
                p.iterations,
                stop,
                p.finished,
                p.late_rounds[i],
                f64::from(p.compute_us[i]) / 1e3,
            ))?;
            for k in 0..p.horizon_steps() {
                let (q, a) = (p.trajectories[i].points[k], p.actions[i].actions[k]);
                wt.serialize((p.header.cycle, i, k, q[0], q[1], q[2], a[0], a[1], a[2]))?;
            }
        }
        wtim.serialize((
            secs(pl.log_time_ns),
            p.header.cycle,
            f64::from(p.cycle_elapsed_us) / 1e3,
            f64::from(p.budget_us) / 1e3,
            p.iterations,
            p.rounds,
            stop,
            p.late_rounds[..n].iter().map(|&l| u64::from(l)).sum::<u64>(),
            p.compute_us[..n].iter().copied().max().map_or(0.0, |c| f64::from(c) / 1e3),
        ))?;
    }
    w.flush()?;
    wt.flush()?;
    wtim.flush()?;

    let mut w = writer(dir, "strategies.csv", &mut files)?;
    w.write_record([
        "t_s",
        "cycle",
        "iteration",
        "agent",
        "samples",
        "beta",
        "ess",
        "kl_bits",
        "log_z",
        "compute_ms",
        "a0x_m_s",
        "a0y_m_s",
        "a0z_m_s",
        "end_x_m",
        "end_y_m",
        "end_z_m",
    ])?;
    run.strategies(|st| {
        let s = &st.value;
        let h = s.horizon_steps();
        let a0 = s.actions.actions[0];
        let end = if h > 0 { s.trajectory.points[h - 1] } else { [f64::NAN; 3] };
        w.serialize((
            secs(st.log_time_ns),
            s.header.cycle,
            s.iteration,
            s.agent,
            s.samples,
            s.beta,
            s.ess,
            s.kl_bits,
            s.log_z,
            f64::from(s.compute_us) / 1e3,
            a0[0],
            a0[1],
            a0[2],
            end[0],
            end[1],
            end[2],
        ))?;
        Ok(true)
    })?;
    w.flush()?;
    Ok(files)
}
