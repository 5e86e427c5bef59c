//! `brswarm bench`: best-response and IBR throughput figures.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use brswarm_game::{BestResponseInput, Game, GameParams, IbrOrder, Profile, Scenario, StreamKey};
use serde::Serialize;

/// Options of `brswarm bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Samples per best response.
    #[arg(long, default_value_t = 100_000)]
    pub samples: usize,
    /// Planning horizon H (steps).
    #[arg(long, default_value_t = 10)]
    pub horizon: usize,
    /// Repetitions per figure (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Write the figures as JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// One best-response throughput figure.
#[derive(Debug, Clone, Serialize)]
pub struct ThroughputFigure {
    /// Agents in the swap (the best response sees `agents − 1` others).
    pub agents: usize,
    /// Threads used.
    pub threads: usize,
    /// Median wall time of one best response (ms).
    pub best_response_ms: f64,
    /// Sample-steps per second (samples × H / time).
    pub sample_steps_per_s: f64,
    /// Sample-steps per second per thread.
    pub sample_steps_per_s_per_core: f64,
    /// Pair-steps per second (sample-steps × other agents / time).
    pub pair_steps_per_s: f64,
}

/// One IBR cycle figure.
#[derive(Debug, Clone, Serialize)]
pub struct CycleFigure {
    /// Agents.
    pub agents: usize,
    /// Update order.
    pub order: String,
    /// IBR iterations (forced: no early convergence).
    pub iterations: usize,
    /// Samples per best response.
    pub samples: usize,
    /// Median wall time of the whole cycle (ms).
    pub cycle_ms: f64,
}

/// All figures of a bench run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Samples per best response.
    pub samples: usize,
    /// Horizon H.
    pub horizon: usize,
    /// Threads of the rayon pool (all cores).
    pub threads: usize,
    /// Best-response throughput.
    pub throughput: Vec<ThroughputFigure>,
    /// IBR cycle times.
    pub cycles: Vec<CycleFigure>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn swap_game(n: usize, samples: usize, horizon: usize) -> anyhow::Result<Game> {
    let params = GameParams { horizon, ..GameParams::default() };
    Game::new(Scenario::swap(n, 6.0, 0.3, 0.1, samples), params).context("bench game")
}

/// Measures and prints the figures.
pub fn run(args: &BenchArgs) -> anyhow::Result<BenchReport> {
    let threads = rayon::current_num_threads();
    let reps = args.reps.max(1);
    let mut throughput = Vec::new();
    for n in [4usize, 6, 10] {
        let game = swap_game(n, args.samples, args.horizon)?;
        let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
        let profile = Profile::straight_to_goals(&starts, &goals, args.horizon, game.params.dt_s, 1.0);
        let others = profile.others(0);
        let input = BestResponseInput {
            start: starts[0],
            goal: goals[0],
            beta: 0.1,
            samples: args.samples,
            others: &others,
            key: StreamKey { seed: 1, agent: 0, cycle: 0, iteration: 0 },
        };
        for parallel in [false, true] {
            let times: Vec<f64> = (0..reps)
                .map(|_| {
                    let t = Instant::now();
                    let s = if parallel {
                        game.sampler().best_response(&input)
                    } else {
                        game.sampler().best_response_serial(&input)
                    };
                    std::hint::black_box(s);
                    t.elapsed().as_secs_f64()
                })
                .collect();
            let t = median(times);
            let used = if parallel { threads } else { 1 };
            let ss = (args.samples * args.horizon) as f64 / t;
            throughput.push(ThroughputFigure {
                agents: n,
                threads: used,
                best_response_ms: t * 1e3,
                sample_steps_per_s: ss,
                sample_steps_per_s_per_core: ss / used as f64,
                pair_steps_per_s: ss * (n - 1) as f64,
            });
        }
    }
    let mut cycles = Vec::new();
    for order in [IbrOrder::GaussSeidel, IbrOrder::Jacobi] {
        let mut game = swap_game(6, args.samples, args.horizon)?;
        game.params.ibr.order = order;
        game.params.ibr.convergence_tol_m = 0.0;
        let game = Game::new(game.scenario.clone(), game.params.clone())?;
        let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
        let profile = Profile::straight_to_goals(&starts, &goals, args.horizon, game.params.dt_s, 1.0);
        let times: Vec<f64> = (0..reps.min(3))
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(game.ibr(&starts, profile.clone(), 0, 1));
                t.elapsed().as_secs_f64()
            })
            .collect();
        cycles.push(CycleFigure {
            agents: 6,
            order: order.as_str().to_string(),
            iterations: game.params.ibr.iterations,
            samples: args.samples,
            cycle_ms: median(times) * 1e3,
        });
    }
    let report = BenchReport { samples: args.samples, horizon: args.horizon, threads, throughput, cycles };
    print!("{}", report.table());
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(report)
}

impl BenchReport {
    /// The figures as a text table.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "best response: K = {} samples, H = {}, hold = H", self.samples, self.horizon);
        let _ = writeln!(
            s,
            "{:>6} {:>7} {:>9} {:>16} {:>20} {:>16}",
            "agents", "threads", "BR ms", "sample-steps/s", "sample-steps/s/core", "pair-steps/s"
        );
        for f in &self.throughput {
            let _ = writeln!(
                s,
                "{:>6} {:>7} {:>9.2} {:>16.3e} {:>20.3e} {:>16.3e}",
                f.agents,
                f.threads,
                f.best_response_ms,
                f.sample_steps_per_s,
                f.sample_steps_per_s_per_core,
                f.pair_steps_per_s
            );
        }
        let _ = writeln!(s, "IBR cycle on {} threads:", self.threads);
        for c in &self.cycles {
            let _ = writeln!(
                s,
                "  {} agents, {:<12} {} iterations x {} samples: {:.1} ms",
                c.agents, c.order, c.iterations, c.samples, c.cycle_ms
            );
        }
        s
    }
}
