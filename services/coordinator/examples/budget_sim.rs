//! IBR orders under the stack's real-time budget, offline ([`brswarm_coordinator::offline`]):
//! min separation, collisions, travelled distance and IBR iterations per cycle for
//! Jacobi, damped Jacobi and Gauss-Seidel in position swaps, at the stack's 10 Hz with
//! its cycle budget and deadlines, on a cost model of this machine's planners.
//!
//! ```text
//! cargo run --release -p brswarm-coordinator --example budget_sim -- [AGENTS,..] [SEEDS] [SAMPLES] [--set K=V]...
//! ```
//! Default: 6,10 agents, seeds 1..=3, 20000 samples; cost model 4e7 sample-steps/s/core,
//! 2 cores, Jacobi planners 1 thread each, the Gauss-Seidel planner 2 threads.

use brswarm_config::RunConfig;
use brswarm_coordinator::offline::{CostModel, simulate};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (positional, sets): (Vec<&String>, Vec<&String>) = args.iter().partition(|a| !a.contains('='));
    let sets: Vec<String> = sets.into_iter().map(|s| s.trim_start_matches("--set").trim().to_string()).collect();
    let positional: Vec<&String> = positional.into_iter().filter(|a| *a != "--set").collect();
    let agents: Vec<usize> = positional
        .first()
        .map_or("6,10", |s| s.as_str())
        .split(',')
        .map(|s| s.parse().expect("AGENTS: comma-separated counts"))
        .collect();
    let seeds: u64 = positional.get(1).map_or(3, |s| s.parse().expect("SEEDS is a count"));
    let samples: usize = positional.get(2).map_or(20_000, |s| s.parse().expect("SAMPLES is a count"));
    let variants: [(&str, &str, f64, usize); 3] = [
        ("jacobi", "jacobi", 0.0, 1),
        ("jacobi-damped-0.5", "jacobi", 0.5, 1),
        ("gauss-seidel", "gauss-seidel", 0.0, 2),
    ];
    println!(
        "{:<6} {:<18} {:>4} {:>9} {:>5} {:>9} {:>8} {:>7} {:>6} {:>8} {:>5}",
        "agents", "order", "seed", "min_sep_m", "coll", "travel_m", "reached", "it/cyc", "conv", "ibr_ms", "late"
    );
    for &n in &agents {
        for (name, order, damping, threads) in variants {
            for seed in 1..=seeds {
                let mut all = vec![
                    format!("scenario.agents={n}"),
                    format!("game.samples={samples}"),
                    format!("game.ibr_order={order}"),
                    format!("game.ibr_damping={damping}"),
                    format!("game.seed={seed}"),
                ];
                all.extend(sets.iter().cloned());
                let config = RunConfig::from_toml_str_with_sets("", "budget_sim", &all).expect("valid config");
                let cost = CostModel { planner_threads: threads, ..CostModel::default() };
                let run = simulate(&config, &cost).expect("runs");
                let m = &run.metrics;
                let travelled = m.agents.iter().map(|a| a.travelled_m).sum::<f64>() / n as f64;
                let reached = m.agents.iter().filter(|a| a.reached_goal).count();
                let ibr_ms = run.ibr_time_s.iter().sum::<f64>() / run.ibr_time_s.len().max(1) as f64 * 1e3;
                println!(
                    "{n:<6} {name:<18} {seed:>4} {:>9.3} {:>5} {travelled:>9.2} {:>5}/{n:<2} {:>7.2} {:>6.2} {ibr_ms:>8.1} {:>5}",
                    m.min_separation_m,
                    m.collisions,
                    reached,
                    run.iterations_mean(),
                    run.converged_fraction(),
                    run.late_rounds
                );
            }
        }
    }
}
