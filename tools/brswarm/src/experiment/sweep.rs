//! Playing many episodes: a job list, a cost model for progress and wall-time
//! estimates, and a parallel runner whose results do not depend on the thread count.
//!
//! Episodes run in parallel on a rayon pool; inside every episode each best response
//! spreads its sample chunks over the same pool (work stealing balances the two).
//! Every episode is a pure function of its scenario, parameters and seed (the game
//! core's random streams are keyed, not shared), and results are collected in job
//! order, so the output is identical for any number of threads.
//!
//! # Example
//! ```
//! use brswarm::experiment::sweep::{Job, RunContext, run_jobs};
//! use brswarm_game::{GameParams, Scenario};
//! let mut params = GameParams::default();
//! params.steps = 2;
//! let jobs: Vec<Job> =
//!     (1..=2).map(|seed| Job { scenario: Scenario::swap(2, 2.0, 0.3, 0.1, 100), params: params.clone(), seed }).collect();
//! let run = run_jobs(&RunContext::default(), "doc", &jobs).unwrap();
//! assert_eq!(run.results.len(), 2);
//! assert_eq!(run.results[0].states.len(), 3);
//! ```

use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use brswarm_game::{EpisodeResult, Game, GameParams, Profile, Scenario, StreamKey};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::format::format_duration;

/// Per-best-response overhead in the cost model, in samples (drawing the order,
/// preparing the others' trajectories, merging chunks).
pub const OVERHEAD_SAMPLES: f64 = 64.0;
/// Cost of the static reward terms (goal, floor) relative to one other agent's
/// collision check, in the cost model.
pub const STATIC_TERMS_AS_OTHERS: f64 = 2.0;
/// Mean IBR iterations per cycle assumed by the wall-time estimate. Measured in the
/// quick runs (every run prints its own figure): 5.4 (`ego-beta`, K = 1e4) to 7.4
/// (`samples-tradeoff`, `convergence`: small K converges less often), so estimates
/// are good to about ±30 % on an unloaded machine.
pub const ASSUMED_IBR_ITERATIONS: f64 = 6.0;

/// One episode to play.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The scenario (agents with their β and sample budgets).
    pub scenario: Scenario,
    /// The game parameters.
    pub params: GameParams,
    /// The run seed.
    pub seed: u64,
}

impl Job {
    /// Work of one best-response round (every agent once) in cost units:
    /// Σ_i (K_i + overhead) · H · (others + static terms). One unit ≈ one
    /// (sample, step, other agent) check.
    pub fn round_cost(&self) -> f64 {
        let n = self.scenario.len() as f64;
        let h = self.params.horizon as f64;
        let others = (n - 1.0).max(0.0) + STATIC_TERMS_AS_OTHERS;
        self.scenario.agents.iter().map(|a| (a.samples as f64 + OVERHEAD_SAMPLES) * h * others).sum()
    }

    /// Expected work of the whole episode in cost units, at `ibr_iterations` per cycle.
    pub fn cost(&self, ibr_iterations: f64) -> f64 {
        self.round_cost() * ibr_iterations.min(self.params.ibr.iterations.max(1) as f64) * self.params.steps as f64
    }
}

/// The episodes of the run config at `path` with every `--set KEY=VALUE` of `sets`
/// applied ([`brswarm_config::RunConfig::load`]), one per seed 1..=`seeds`: only the
/// config's scenario and game parameters (an offline episode; `game.seed` is replaced
/// by the job's seed).
pub fn config_jobs(path: &Path, sets: &[String], seeds: usize) -> anyhow::Result<Vec<Job>> {
    let config = brswarm_config::RunConfig::load(path, sets)
        .with_context(|| format!("loading {} (paths are relative to the working directory)", path.display()))?;
    Ok(seeded_jobs(&config.scenario(), &config.game_params(), seeds).collect())
}

/// The episodes of `scenario` under `params`, one per seed 1..=`seeds`.
pub fn seeded_jobs<'a>(scenario: &'a Scenario, params: &'a GameParams, seeds: usize) -> impl Iterator<Item = Job> + 'a {
    (1..=seeds as u64).map(|seed| Job { scenario: scenario.clone(), params: params.clone(), seed })
}

/// A config file's label in tables: its file stem (`configs/swap6.toml` → `swap6`).
pub fn config_label(path: &Path) -> String {
    path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned())
}

/// How an experiment runs its episodes.
#[derive(Debug, Clone, Default)]
pub struct RunContext {
    /// Threads of the rayon pool (`None`: rayon's global pool, one thread per core).
    pub threads: Option<usize>,
    /// Show a progress bar (a terminal) or progress lines (otherwise) on stderr.
    pub progress: bool,
}

impl RunContext {
    /// Runs `f` on a pool of `self.threads` threads, or on the global pool.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> anyhow::Result<R> {
        match self.threads {
            Some(t) => {
                let pool =
                    rayon::ThreadPoolBuilder::new().num_threads(t).build().context("building the thread pool")?;
                Ok(pool.install(f))
            }
            None => Ok(f()),
        }
    }

    /// Threads that will run the episodes.
    pub fn thread_count(&self) -> anyhow::Result<usize> {
        self.install(rayon::current_num_threads)
    }
}

/// The episodes of a sweep, in job order, with what the run took.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// One result per job, in job order.
    pub results: Vec<EpisodeResult>,
    /// Wall time of the whole sweep (s).
    pub wall_s: f64,
    /// Mean IBR iterations per cycle over all episodes.
    pub mean_ibr_iterations: f64,
}

/// Every job's game, its progress units per step and their total over the sweep.
fn prepare(label: &str, jobs: &[Job]) -> anyhow::Result<(Vec<Game>, Vec<u64>, u64)> {
    let games: Vec<Game> = jobs
        .iter()
        .enumerate()
        .map(|(j, job)| {
            Game::new(job.scenario.clone(), job.params.clone())
                .with_context(|| format!("{label}: job {j} (seed {}) is not a valid game", job.seed))
        })
        .collect::<anyhow::Result<_>>()?;
    let units_per_step: Vec<u64> =
        jobs.iter().map(|j| (j.round_cost() * ASSUMED_IBR_ITERATIONS).max(1.0) as u64).collect();
    let total: u64 = jobs.iter().zip(&units_per_step).map(|(j, u)| u * j.params.steps as u64).sum();
    Ok((games, units_per_step, total))
}

/// Plays every job (in parallel, see the module docs) and returns the results in job order.
pub fn run_jobs(ctx: &RunContext, label: &str, jobs: &[Job]) -> anyhow::Result<SweepRun> {
    let (games, units_per_step, total) = prepare(label, jobs)?;
    let progress = Progress::new(ctx.progress, label, jobs.len(), total)?;
    let started = Instant::now();
    let results: Vec<EpisodeResult> = ctx.install(|| {
        games
            .par_iter()
            .zip(jobs)
            .zip(&units_per_step)
            .map(|((game, job), &units)| {
                let r = game.run_episode(job.seed, |_| progress.step(units));
                progress.episode_done();
                r
            })
            .collect()
    })?;
    progress.finish();
    Ok(summarise(results, started.elapsed().as_secs_f64()))
}

/// One executed step's IBR as an episode of [`run_jobs_timed`] played it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTiming {
    /// IBR iterations of the cycle.
    pub iterations: usize,
    /// IBR rounds of the cycle (one per agent and iteration for Gauss-Seidel, one per
    /// iteration for Jacobi).
    pub rounds: usize,
    /// Whether the cycle's IBR stopped converged.
    pub converged: bool,
    /// Wall time of the step in process (s): from the previous step's end (the episode's
    /// start for step 0) to this step's callback. IBR is nearly all of it; the step's
    /// dynamics, shield and profile shift are in it too.
    pub wall_s: f64,
}

/// Plays every job one after the other, each episode on the whole pool (its best
/// responses, and the agents of a parallel round, spread over it), and times every
/// step ([`StepTiming`]). The results are those of [`run_jobs`] (the same pure
/// functions of the jobs); only the wall times depend on the machine and its load.
pub fn run_jobs_timed(ctx: &RunContext, label: &str, jobs: &[Job]) -> anyhow::Result<(SweepRun, Vec<Vec<StepTiming>>)> {
    let (games, units_per_step, total) = prepare(label, jobs)?;
    let progress = Progress::new(ctx.progress, label, jobs.len(), total)?;
    let started = Instant::now();
    let (results, timings): (Vec<EpisodeResult>, Vec<Vec<StepTiming>>) = ctx.install(|| {
        games
            .iter()
            .zip(jobs)
            .zip(&units_per_step)
            .map(|((game, job), &units)| {
                let mut steps = Vec::with_capacity(job.params.steps);
                let mut last = Instant::now();
                let r = game.run_episode(job.seed, |s| {
                    let now = Instant::now();
                    steps.push(StepTiming {
                        iterations: s.ibr.iterations,
                        rounds: s.ibr.rounds,
                        converged: s.ibr.converged(),
                        wall_s: now.duration_since(last).as_secs_f64(),
                    });
                    progress.step(units);
                    last = Instant::now();
                });
                progress.episode_done();
                (r, steps)
            })
            .unzip()
    })?;
    progress.finish();
    let run = summarise(results, started.elapsed().as_secs_f64());
    Ok((run, timings))
}

fn summarise(results: Vec<EpisodeResult>, wall_s: f64) -> SweepRun {
    let cycles: usize = results.iter().map(|r| r.ibr_iterations.len()).sum();
    let iterations: usize = results.iter().map(|r| r.ibr_iterations.iter().sum::<usize>()).sum();
    let mean_ibr_iterations = if cycles == 0 { f64::NAN } else { iterations as f64 / cycles as f64 };
    SweepRun { results, wall_s, mean_ibr_iterations }
}

/// Progress of a sweep: an indicatif bar on a terminal, a line every 5 % otherwise.
struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    label: String,
    episodes: usize,
    done: AtomicUsize,
    started: Instant,
}

impl Progress {
    fn new(enabled: bool, label: &str, episodes: usize, total_units: u64) -> anyhow::Result<Self> {
        let terminal = std::io::stderr().is_terminal();
        let bar = if enabled && terminal {
            let style = ProgressStyle::with_template("{prefix} [{elapsed_precise}] {wide_bar} {msg}, ETA {eta}")
                .context("progress bar template")?;
            let bar = ProgressBar::hidden()
                .with_style(style)
                .with_prefix(label.to_string())
                .with_message(format!("0/{episodes} episodes"));
            bar.set_length(total_units);
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            Some(bar)
        } else {
            None
        };
        Ok(Self {
            bar,
            lines: enabled && !terminal,
            label: label.to_string(),
            episodes,
            done: AtomicUsize::new(0),
            started: Instant::now(),
        })
    }

    fn step(&self, units: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(units);
        }
    }

    fn episode_done(&self) {
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if let Some(bar) = &self.bar {
            bar.set_message(format!("{done}/{} episodes", self.episodes));
        }
        let every = self.episodes.div_ceil(20).max(1);
        if self.lines && (done.is_multiple_of(every) || done == self.episodes) {
            eprintln!(
                "{}: {done}/{} episodes, {} elapsed",
                self.label,
                self.episodes,
                format_duration(self.started.elapsed().as_secs_f64())
            );
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Measured best-response throughput of this machine, for wall-time estimates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Throughput {
    /// Cost units (see [`Job::round_cost`]) per second on the calibration pool.
    pub units_per_s: f64,
    /// Threads of the calibration pool.
    pub threads: usize,
}

impl Throughput {
    /// Times best responses of a 6-agent swap at K = 2e4 (≈ 0.2 s) on the run's pool.
    pub fn calibrate(ctx: &RunContext) -> anyhow::Result<Self> {
        let scenario = Scenario::swap(6, 6.0, 0.3, 0.05, 20_000);
        let params = GameParams::default();
        let game = Game::new(scenario, params.clone()).context("calibration game")?;
        let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
        let profile = Profile::straight_to_goals(&starts, &goals, params.horizon, params.dt_s, params.speed_max_mps);
        let job = Job { scenario: game.scenario.clone(), params, seed: 0 };
        let per_response = job.round_cost() / job.scenario.len() as f64;
        let (elapsed, responses, threads) = ctx.install(|| {
            let started = Instant::now();
            let mut responses = 0usize;
            while responses < 4 || started.elapsed() < Duration::from_millis(200) {
                let i = responses % starts.len();
                let key = StreamKey { seed: 0, agent: i as u32, cycle: 0, iteration: responses as u32 };
                std::hint::black_box(game.best_response(i, starts[i], &profile, key));
                responses += 1;
            }
            (started.elapsed().as_secs_f64(), responses, rayon::current_num_threads())
        })?;
        Ok(Self { units_per_s: per_response * responses as f64 / elapsed, threads })
    }

    /// Expected wall time of `jobs` (s) at [`ASSUMED_IBR_ITERATIONS`] per cycle.
    pub fn estimate_s(&self, jobs: &[Job]) -> f64 {
        jobs.iter().map(|j| j.cost(ASSUMED_IBR_ITERATIONS)).sum::<f64>() / self.units_per_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_scales_with_samples_agents_and_steps() {
        let params = GameParams { steps: 10, ..GameParams::default() };
        let job = |n, k| Job { scenario: Scenario::swap(n, 6.0, 0.3, 0.1, k), params: params.clone(), seed: 1 };
        let a = job(6, 10_000).cost(5.0);
        assert!((job(6, 20_000).cost(5.0) / a - 2.0).abs() < 0.02);
        // 8 agents: 8/6 best responses, each checking 9/7 as much (others + static terms)
        assert!((job(8, 10_000).cost(5.0) / a - (8.0 * 9.0) / (6.0 * 7.0)).abs() < 1e-9);
        // iterations are capped at the IBR limit
        assert_eq!(job(6, 10_000).cost(50.0), job(6, 10_000).cost(10.0));
    }

    #[test]
    fn results_do_not_depend_on_thread_count() {
        let params = GameParams { steps: 3, ..GameParams::default() };
        let jobs: Vec<Job> = (1..=3)
            .map(|seed| Job { scenario: Scenario::swap(3, 4.0, 0.3, 0.1, 3000), params: params.clone(), seed })
            .collect();
        let one = run_jobs(&RunContext { threads: Some(1), progress: false }, "t1", &jobs).expect("runs");
        let two = run_jobs(&RunContext { threads: Some(2), progress: false }, "t2", &jobs).expect("runs");
        assert_eq!(one.results, two.results);
        assert!(one.mean_ibr_iterations >= 1.0);
    }

    #[test]
    fn timed_runs_give_the_same_results_and_one_timing_per_step() {
        let params = GameParams { steps: 3, ..GameParams::default() };
        let jobs: Vec<Job> = (1..=2)
            .map(|seed| Job { scenario: Scenario::swap(3, 4.0, 0.3, 0.1, 2000), params: params.clone(), seed })
            .collect();
        let ctx = RunContext { threads: Some(2), progress: false };
        let plain = run_jobs(&ctx, "plain", &jobs).expect("runs");
        let (timed, steps) = run_jobs_timed(&ctx, "timed", &jobs).expect("runs");
        assert_eq!(plain.results, timed.results);
        assert_eq!(plain.mean_ibr_iterations, timed.mean_ibr_iterations);
        assert_eq!(steps.len(), 2);
        for (r, s) in timed.results.iter().zip(&steps) {
            assert_eq!(s.iter().map(|t| t.iterations).collect::<Vec<_>>(), r.ibr_iterations);
            assert_eq!(s.iter().map(|t| t.converged).collect::<Vec<_>>(), r.ibr_converged);
            // Gauss-Seidel: one round per agent and iteration
            assert!(s.iter().all(|t| t.rounds == 3 * t.iterations && t.wall_s >= 0.0));
        }
    }

    #[test]
    fn invalid_jobs_are_reported_with_their_index() {
        let jobs = vec![Job { scenario: Scenario::swap(0, 6.0, 0.3, 0.1, 10), params: GameParams::default(), seed: 4 }];
        let err = run_jobs(&RunContext::default(), "bad", &jobs).expect_err("no agents");
        assert!(format!("{err:#}").contains("bad: job 0 (seed 4)"), "{err:#}");
    }
}
