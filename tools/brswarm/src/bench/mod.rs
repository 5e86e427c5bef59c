//! `brswarm bench`: best-response kernel, IBR and offline-episode figures against the
//! targets of the real-time sampler, each also as a fraction of the core's arithmetic
//! bound, and the estimator's error against N ([`variance`]).
//!
//! Per-core figures are measured with the thread's CPU clock (what the core actually
//! spent, robust to other processes on a shared machine) and with the wall clock; every
//! figure is the best of `--reps` runs.
//!
//! `--stack CONFIG` measures the multi-process stack against the same IBR in one process
//! instead ([`stack`]), and nothing else.

pub mod bound;
pub mod budget;
pub mod clock;
pub mod core_model;
pub mod effects;
pub mod probe;
pub mod stack;
pub mod variance;

use std::path::PathBuf;

use anyhow::Context;
use brswarm_game::{
    BestResponseInput, Game, GameParams, IbrOrder, Kernel, Profile, Proposal, Sampling, Scenario, StreamKey,
};
use serde::Serialize;

use bound::{Bound, OpCounts};
use clock::{Timing, best_of, time};
use core_model::CoreModel;

/// Options of `brswarm bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Samples per best response of the throughput figures.
    #[arg(long, default_value_t = 200_000)]
    pub samples: usize,
    /// Planning horizon H (steps) of the throughput figures.
    #[arg(long, default_value_t = 20)]
    pub horizon: usize,
    /// Samples per agent per IBR iteration of the cycle figure.
    #[arg(long, default_value_t = 100_000)]
    pub cycle_samples: usize,
    /// Timed repetitions per figure at least (the best is reported), after one untimed
    /// warm-up run; runs repeat until they fill 0.3 s of wall time.
    #[arg(long, default_value_t = 7)]
    pub reps: usize,
    /// Skip the paper's full offline episode (≈ 2 min on 2 cores) and shorten the variance study.
    #[arg(long)]
    pub quick: bool,
    /// Core clock for the arithmetic bound (GHz); default: measured (a chain of
    /// dependent integer adds, per CPU-second of the thread).
    #[arg(long)]
    pub clock_ghz: Option<f64>,
    /// The core for the arithmetic bound (`zen1`, `zen2`, `zen3`, `zen4`, `zen5`,
    /// `intel-server-avx512`, `intel-client`, `intel-client-avx512`); default: detected
    /// from CPUID.
    #[arg(long, value_parser = parse_core)]
    pub core: Option<CoreModel>,
    /// Write the figures as JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Stack benchmark only: run this config (TOML) through the stack (`brswarm launch`,
    /// simulation) and the same cycles' IBR in one process, on the same cores, and print
    /// the per-iteration ratio, exchange latency and coordinator overhead (see `bench::stack`).
    #[arg(long, value_name = "CONFIG")]
    pub stack: Option<PathBuf>,
    /// Samples per best response of the stack benchmark (`game.samples`), one stack run
    /// each, comma-separated (`2e4` works).
    #[arg(long, value_delimiter = ',', default_value = "20000,100000", value_parser = stack::parse_samples, requires = "stack")]
    pub stack_samples: Vec<usize>,
    /// Stack benchmark: override a config key by its dotted path, as `brswarm launch --set`
    /// (repeatable; `game.samples` comes from `--stack-samples`).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "stack")]
    pub set: Vec<String>,
}

fn parse_core(s: &str) -> Result<CoreModel, String> {
    CoreModel::named(s)
}

/// One best-response throughput figure.
#[derive(Debug, Clone, Serialize)]
pub struct ThroughputFigure {
    /// Agents in the swap (the best response sees `agents − 1` others).
    pub agents: usize,
    /// Kernel.
    pub kernel: String,
    /// Sampling scheme.
    pub sampling: String,
    /// Proposal.
    pub proposal: String,
    /// True: the game's sampler, which leaves out pairs no sample can reach; false: every
    /// pair tested (the kernel's figure).
    pub culled: bool,
    /// Pair tests per sample-step actually made.
    pub pairs_per_step: f64,
    /// Samples per best response.
    pub samples: usize,
    /// Horizon H.
    pub horizon: usize,
    /// One thread: sample-steps per CPU-second of the thread.
    pub sample_steps_per_cpu_s: f64,
    /// One thread: sample-steps per wall second.
    pub sample_steps_per_s_1_thread: f64,
    /// One thread: pair-steps per CPU-second (pair tests made).
    pub pair_steps_per_cpu_s: f64,
    /// All threads: sample-steps per wall second (equal to the one-thread figure when
    /// only one thread was measured).
    pub sample_steps_per_s_all_threads: f64,
    /// Wall-time speed-up of all threads over one (1 when not measured).
    pub thread_scaling: f64,
    /// Threads × (CPU time of one thread / CPU time of all threads for the same best
    /// response): the speed-up the parallel split allows when the cores are free.
    pub cpu_scaling: f64,
    /// The bound on sample-steps per second per core for this figure's operations.
    pub bound_sample_steps_per_s: f64,
    /// Per-core figure as a fraction of that bound.
    pub fraction_of_bound: f64,
}

/// One throughput measurement's setting.
#[derive(Debug, Clone, Copy)]
struct Setting {
    agents: usize,
    kernel: Kernel,
    sampling: Sampling,
    proposal: Proposal,
    culled: bool,
    parallel: bool,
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
    /// Samples per agent per iteration.
    pub samples: usize,
    /// Horizon H.
    pub horizon: usize,
    /// Wall time on one thread (ms).
    pub ms_1_thread: f64,
    /// Wall time on all threads (ms).
    pub ms_all_threads: f64,
    /// Implied wall time on 6 and on 16 cores (ms), see [`implied_ms`].
    pub implied_ms_6_cores: f64,
    /// See `implied_ms_6_cores`.
    pub implied_ms_16_cores: f64,
}

/// The paper's full offline episode.
#[derive(Debug, Clone, Serialize)]
pub struct EpisodeFigure {
    /// Agents.
    pub agents: usize,
    /// Samples per best response.
    pub samples: usize,
    /// IBR iterations per cycle (forced).
    pub iterations: usize,
    /// Executed steps T.
    pub steps: usize,
    /// Horizon H.
    pub horizon: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// CPU time of all threads (s).
    pub cpu_s: f64,
    /// Sample-steps of the episode.
    pub sample_steps: f64,
}

/// A target of the issue, measured.
#[derive(Debug, Clone, Serialize)]
pub struct Target {
    /// What is measured.
    pub name: String,
    /// The measured figure.
    pub measured: f64,
    /// The target (None: report only).
    pub target: Option<f64>,
    /// Whether the target is met.
    pub met: Option<bool>,
    /// Measured / arithmetic bound, where one applies.
    pub fraction_of_bound: Option<f64>,
    /// Unit and how it was measured.
    pub note: String,
}

/// All figures of a bench run.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// CPU model.
    pub cpu: String,
    /// Kernel chosen at run time.
    pub kernel: String,
    /// Threads of the rayon pool (all cores).
    pub threads: usize,
    /// 1-minute load average before the run (other processes on the machine).
    pub load_average: Option<f64>,
    /// The arithmetic bound used.
    pub bound: Bound,
    /// The targets.
    pub targets: Vec<Target>,
    /// Best-response throughput.
    pub throughput: Vec<ThroughputFigure>,
    /// IBR cycle times.
    pub cycles: Vec<CycleFigure>,
    /// The full offline episode (None with `--quick`).
    pub episode: Option<EpisodeFigure>,
    /// Estimator error against N, at β = 0.1 (the default), 0.05 and 0.01.
    pub variance: Vec<variance::VarianceReport>,
    /// End-to-end effects of the proposal at β = 0.01, 0.05, 0.1.
    pub effects: Vec<effects::EffectRow>,
    /// What an information budget costs against a fixed β (6 agents).
    #[serde(default)]
    pub budget: Vec<budget::BudgetFigure>,
}

fn swap_game(n: usize, samples: usize, horizon: usize, sampling: Sampling) -> anyhow::Result<Game> {
    let params = GameParams { horizon, sampling, ..GameParams::default() };
    Game::new(Scenario::swap(n, 6.0, 0.3, 0.1, samples), params).context("bench game")
}

/// The profile the bench's best responses answer: every agent of `game` straight to its
/// goal at 1 m/s over `horizon` steps (cycle 0 of the swap).
fn straight_profile(game: &Game, horizon: usize) -> Profile {
    let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
    let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
    Profile::straight_to_goals(&starts, &goals, horizon, game.params.dt_s, 1.0)
}

/// Agent 0's best response at β = 0.1 with `samples` samples against `others` (the other
/// agents of `profile`), stream (seed 1, agent 0, cycle 0, iteration 0).
fn agent0_input<'a>(
    game: &Game,
    profile: &'a Profile,
    others: &'a [&'a [nalgebra::Vector3<f64>]],
    samples: usize,
) -> BestResponseInput<'a> {
    let agent = &game.scenario.agents[0];
    BestResponseInput {
        start: agent.start,
        goal: agent.goal,
        beta: 0.1,
        samples,
        others,
        key: StreamKey { seed: 1, agent: 0, cycle: 0, iteration: 0 },
        previous: &profile.actions[0],
        kl_bits: None,
    }
}

/// Implied wall time on `cores` cores of work that takes `t1` on one thread and `t2` on
/// two: the measured two-core efficiency e = t1 / (2·t2) applied to the chunk-limited
/// parallelism min(cores, chunks)-style c_eff = chunks / ceil(chunks / cores) of one
/// best response (IBR runs its best responses one after another in Gauss-Seidel order).
pub fn implied_ms(t1_ms: f64, t2_ms: f64, chunks: usize, cores: usize) -> f64 {
    let e = (t1_ms / (2.0 * t2_ms)).min(1.0);
    let c_eff = chunks as f64 / chunks.div_ceil(cores.max(1)) as f64;
    t1_ms / (c_eff * e)
}

fn throughput(
    st: Setting,
    samples: usize,
    horizon: usize,
    reps: usize,
    bound: &Bound,
) -> anyhow::Result<ThroughputFigure> {
    let mut game = swap_game(st.agents, samples, horizon, st.sampling)?;
    game.params.proposal.kind = st.proposal;
    let game = Game::new(game.scenario.clone(), game.params.clone())?;
    let sampler = game.sampler().with_kernel(st.kernel).context("kernel not available on this CPU")?;
    let sampler = if st.culled { sampler } else { sampler.without_culling() };
    let profile = straight_profile(&game, horizon);
    let others = profile.others(0);
    let input = agent0_input(&game, &profile, &others, samples);
    let one: Timing = best_of(reps, || {
        std::hint::black_box(sampler.best_response_serial(&input));
    });
    let all = if st.parallel {
        best_of(reps, || {
            std::hint::black_box(sampler.best_response(&input));
        })
    } else {
        one
    };
    let pairs = sampler.pair_steps_per_sample(&input) as f64 / horizon as f64;
    let ss = (samples * horizon) as f64;
    let per_cpu = ss / one.thread_cpu_s.max(1e-12);
    let bound_ss = bound.sample_steps_per_s(st.kernel, pairs, horizon, st.proposal);
    Ok(ThroughputFigure {
        agents: st.agents,
        kernel: st.kernel.as_str().into(),
        sampling: st.sampling.as_str().into(),
        proposal: st.proposal.as_str().into(),
        culled: st.culled,
        pairs_per_step: pairs,
        samples,
        horizon,
        sample_steps_per_cpu_s: per_cpu,
        sample_steps_per_s_1_thread: ss / one.wall_s,
        pair_steps_per_cpu_s: per_cpu * pairs,
        sample_steps_per_s_all_threads: ss / all.wall_s,
        thread_scaling: one.wall_s / all.wall_s,
        cpu_scaling: if st.parallel {
            rayon::current_num_threads() as f64 * one.thread_cpu_s / all.process_cpu_s.max(1e-12)
        } else {
            1.0
        },
        bound_sample_steps_per_s: bound_ss,
        fraction_of_bound: per_cpu / bound_ss,
    })
}

fn cycle(order: IbrOrder, samples: usize, reps: usize) -> anyhow::Result<CycleFigure> {
    let mut game = swap_game(6, samples, GameParams::default().horizon, Sampling::Iid)?;
    game.params.ibr.order = order;
    game.params.ibr.convergence_tol_m = 0.0;
    let game = Game::new(game.scenario.clone(), game.params.clone())?;
    let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
    let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
    let profile = Profile::straight_to_goals(&starts, &goals, game.params.horizon, game.params.dt_s, 1.0);
    let run = || {
        std::hint::black_box(game.ibr(&starts, profile.clone(), 0, 1));
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().context("one-thread pool")?;
    let one = pool.install(|| best_of(reps.min(3), run));
    let all = best_of(reps.min(3), run);
    let chunks = samples.div_ceil(brswarm_game::CHUNK_SAMPLES);
    let (t1, t2) = (one.wall_s * 1e3, all.wall_s * 1e3);
    Ok(CycleFigure {
        agents: 6,
        order: order.as_str().into(),
        iterations: game.params.ibr.iterations,
        samples,
        horizon: game.params.horizon,
        ms_1_thread: t1,
        ms_all_threads: t2,
        implied_ms_6_cores: implied_ms(t1, t2, chunks, 6),
        implied_ms_16_cores: implied_ms(t1, t2, chunks, 16),
    })
}

fn episode() -> anyhow::Result<EpisodeFigure> {
    let (agents, samples) = (10, 500_000);
    let mut params = GameParams::default();
    params.ibr.convergence_tol_m = 0.0;
    let game = Game::new(Scenario::swap(agents, 6.0, 0.3, 0.1, samples), params).context("episode game")?;
    let (_, t) = time(|| std::hint::black_box(game.run_episode(1, |_| {})));
    let p = &game.params;
    Ok(EpisodeFigure {
        agents,
        samples,
        iterations: p.ibr.iterations,
        steps: p.steps,
        horizon: p.horizon,
        wall_s: t.wall_s,
        cpu_s: t.process_cpu_s,
        sample_steps: (agents * samples * p.ibr.iterations * p.steps * p.horizon) as f64,
    })
}

/// Measures and prints the figures.
pub fn run(args: &BenchArgs) -> anyhow::Result<BenchReport> {
    if args.samples == 0 || args.cycle_samples == 0 || args.horizon == 0 {
        anyhow::bail!("--samples, --cycle-samples and --horizon must be >= 1");
    }
    if let Some(c) = args.clock_ghz
        && !(c.is_finite() && c > 0.0)
    {
        anyhow::bail!("--clock-ghz must be > 0, got {c}");
    }
    let threads = rayon::current_num_threads();
    let kernel = Kernel::detect();
    let load_average = clock::load_average();
    let reps = args.reps.max(1);
    let core = args.core.clone().unwrap_or_else(CoreModel::detect);
    let (clock_ghz, clock_source) = match args.clock_ghz {
        Some(c) => (c, "given (--clock-ghz)".to_string()),
        None => match probe::measured_clock_ghz(reps) {
            Some(c) => (c, "measured (dependent-add chain, per thread CPU-second)".into()),
            None => (clock::cpu_clock_ghz().unwrap_or(2.0), "from /proc/cpuinfo (not measured)".into()),
        },
    };
    let bound = Bound {
        core,
        clock_ghz,
        clock_source,
        cpuinfo_ghz: clock::cpu_clock_ghz(),
        ops: OpCounts::count()?,
        fma_peak: Kernel::ALL.iter().map(|&k| (k.as_str().to_string(), probe::fma_peak_lane_ops(k, reps))).collect(),
    };
    let (h, n) = (args.horizon, args.samples);
    let base = Setting {
        agents: 6,
        kernel,
        sampling: Sampling::Iid,
        proposal: Proposal::Prior,
        culled: false,
        parallel: false,
    };
    let mut tp = Vec::new();
    for agents in [4usize, 6, 10] {
        tp.push(throughput(Setting { agents, parallel: true, ..base }, n, h, reps, &bound)?);
    }
    tp.push(throughput(Setting { culled: true, ..base }, n, h, reps, &bound)?);
    for k in Kernel::ALL.into_iter().filter(|&k| k != kernel && k.is_available()) {
        let r = if k == Kernel::Scalar { reps.min(2) } else { reps };
        tp.push(throughput(Setting { kernel: k, ..base }, n, h, r, &bound)?);
    }
    tp.push(throughput(Setting { proposal: Proposal::Adaptive, ..base }, n, h, reps, &bound)?);
    for sampling in [Sampling::Antithetic, Sampling::Rqmc] {
        tp.push(throughput(Setting { sampling, ..base }, n, h, reps, &bound)?);
    }
    let cycles = vec![
        cycle(IbrOrder::GaussSeidel, args.cycle_samples, reps)?,
        cycle(IbrOrder::Jacobi, args.cycle_samples, reps)?,
    ];
    let episode = if args.quick { None } else { Some(episode()?) };
    let (ns, vreps): (&[usize], usize) = if args.quick {
        (&[1_000, 20_000, 100_000], 8)
    } else {
        (&[1_000, 3_000, 10_000, 20_000, 100_000, 500_000], 32)
    };
    let reference = if args.quick { 1_000_000 } else { 10_000_000 };
    let mut variance = Vec::new();
    for beta in [0.1, 0.05, 0.01] {
        variance.push(variance::run(beta, reference, ns, vreps)?);
    }
    let effects = effects::run(&[0.01, 0.05, 0.1], 20_000, if args.quick { 2 } else { 8 })?;
    let budget = budget::run(6, h, n, &[1.0, 4.0, 8.0], reps)?;
    let targets = targets(&tp, &cycles, episode.as_ref(), &variance, &bound, threads, load_average, kernel);
    let report = BenchReport {
        cpu: clock::cpu_model().unwrap_or_else(|| "unknown".into()),
        kernel: kernel.as_str().into(),
        threads,
        load_average,
        bound,
        targets,
        throughput: tp,
        cycles,
        episode,
        variance,
        effects,
        budget,
    };
    print!("{}", report.table());
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(report)
}

#[allow(clippy::too_many_arguments)]
fn targets(
    tp: &[ThroughputFigure],
    cycles: &[CycleFigure],
    episode: Option<&EpisodeFigure>,
    variance: &[variance::VarianceReport],
    bound: &Bound,
    threads: usize,
    load_average: Option<f64>,
    kernel: Kernel,
) -> Vec<Target> {
    let mut out = Vec::new();
    for f in
        tp.iter().filter(|f| !f.culled && f.kernel == kernel.as_str() && f.proposal == "prior" && f.sampling == "iid")
    {
        let six = f.agents == 6;
        out.push(Target {
            name: format!("sample-steps/s per core, {} agents, H = {}, every pair tested", f.agents, f.horizon),
            measured: f.sample_steps_per_cpu_s,
            target: six.then_some(1e9),
            met: six.then_some(f.sample_steps_per_cpu_s >= 1e9),
            fraction_of_bound: Some(f.fraction_of_bound),
            note: format!(
                "one thread, {} kernel, per CPU-second of the thread; bound {:.2e} ({:.1} lane-ops per sample-step)",
                f.kernel,
                f.bound_sample_steps_per_s,
                bound.ops.per_sample_step_total(f.pairs_per_step, f.horizon, Proposal::Prior)
            ),
        });
    }
    if let Some(c) = tp.iter().find(|f| f.culled) {
        out.push(Target {
            name: format!("same, 6 agents, the game's sampler ({:.2} of 5 pairs per step tested)", c.pairs_per_step),
            measured: c.sample_steps_per_cpu_s,
            target: None,
            met: None,
            fraction_of_bound: Some(c.fraction_of_bound),
            note: "unreachable pairs left out per step (bit-identical); the bound counts the pairs tested".into(),
        });
    }
    if let Some(six) = tp.iter().find(|f| f.agents == 6 && f.cpu_scaling != 1.0) {
        out.push(Target {
            name: format!("thread scaling of one best response on {threads} cores"),
            measured: six.thread_scaling,
            target: (threads == 2).then_some(1.8),
            met: (threads == 2).then_some(six.thread_scaling >= 1.8),
            fraction_of_bound: Some(six.thread_scaling / threads as f64),
            note: format!(
                "wall time, 1 thread / all threads; CPU-time scaling {:.2} (what free cores allow); load average {}",
                six.cpu_scaling,
                load_average.map_or("?".into(), |l| format!("{l:.1}"))
            ),
        });
    }
    if let Some(gs) = cycles.first() {
        let seconds = bound.seconds(
            kernel,
            5.0,
            gs.horizon,
            (gs.agents * gs.samples * gs.iterations * gs.horizon) as f64,
            threads,
        );
        out.push(Target {
            name: format!(
                "6-agent cycle, {} IBR iterations x {:.0e} samples, {threads} cores (ms)",
                gs.iterations, gs.samples as f64
            ),
            measured: gs.ms_all_threads,
            target: None,
            met: None,
            fraction_of_bound: Some(1e3 * seconds / gs.ms_all_threads),
            note: format!(
                "Gauss-Seidel, H = {}; implied {:.1} ms on 6 cores, {:.1} ms on 16",
                gs.horizon, gs.implied_ms_6_cores, gs.implied_ms_16_cores
            ),
        });
    }
    if let Some(e) = episode {
        out.push(Target {
            name: format!(
                "paper's offline episode: {} agents, {:.0e} samples, {} iterations, T = {} (s)",
                e.agents, e.samples as f64, e.iterations, e.steps
            ),
            measured: e.wall_s,
            target: Some(300.0),
            met: Some(e.wall_s <= 300.0),
            fraction_of_bound: Some(bound.seconds(kernel, 9.0, e.horizon, e.sample_steps, threads) / e.wall_s),
            note: format!(
                "wall time on {threads} cores, H = {}, goal: a few minutes (bound: every pair tested)",
                e.horizon
            ),
        });
    }
    if let Some(v) = variance.iter().find(|v| v.beta == 0.1) {
        let prior_5e5 = v.rmse(variance::Estimator::Prior(Sampling::Iid), 500_000);
        let (prior_ref, how) = match (prior_5e5, v.c(variance::Estimator::Prior(Sampling::Iid))) {
            (Some(r), _) => (r, "measured at 5e5"),
            (None, Some(c)) => (c / 500_000f64.sqrt(), "derived from the fit c/sqrt(5e5) (--quick)"),
            (None, None) => (f64::NAN, "not measured"),
        };
        if let Some(adaptive) = v.rmse(variance::Estimator::Adaptive, 20_000) {
            out.push(Target {
                name: "beta 0.1: adaptive RMSE at 2e4 samples vs the prior's at 5e5 (m/s)".into(),
                measured: adaptive,
                target: Some(prior_ref),
                met: Some(adaptive <= prior_ref),
                fraction_of_bound: None,
                note: format!("prior at 5e5: {prior_ref:.4} m/s, {how}; adaptive centred on the previous iteration"),
            });
        }
    }
    out
}

impl BenchReport {
    /// The figures as text: the targets with ✔ / ✘, then every measured table.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let load = self.load_average.map_or("?".into(), |l| format!("{l:.2}"));
        let _ = writeln!(
            s,
            "cpu: {} | kernel: {} | threads: {} | load average before: {load}",
            self.cpu, self.kernel, self.threads
        );
        let _ = writeln!(s, "{}", self.bound.describe());
        let _ = writeln!(s, "\ntargets (measured; ✔ met, ✘ missed, - report only):");
        let _ = writeln!(s, "{:<80} {:>11} {:>11} {:>3} {:>9}", "figure", "measured", "target", "", "of bound");
        for t in &self.targets {
            let target = t.target.map_or("-".into(), |x| format!("{x:.3e}"));
            let met = t.met.map_or("-", |m| if m { "✔" } else { "✘" });
            let frac = t.fraction_of_bound.map_or("-".into(), |f| format!("{:.0}%", f * 100.0));
            let _ = writeln!(s, "{:<80} {:>11.3e} {:>11} {:>3} {:>9}", t.name, t.measured, target, met, frac);
            let _ = writeln!(s, "    {}", t.note);
        }
        let _ = writeln!(s, "\nbest response throughput (best of runs; per core = per CPU-second of the thread):");
        let _ = writeln!(
            s,
            "{:>6} {:>7} {:>10} {:>9} {:>6} {:>6} {:>8} {:>3} {:>14} {:>14} {:>14} {:>14} {:>8} {:>8} {:>12} {:>8}",
            "agents",
            "kernel",
            "sampling",
            "proposal",
            "culled",
            "pairs",
            "N",
            "H",
            "ss/s/core",
            "ss/s 1thr wall",
            "pair-s/s/core",
            "ss/s all thr",
            "scaling",
            "cpu scal",
            "bound ss/s",
            "of bound"
        );
        for f in &self.throughput {
            let _ = writeln!(
                s,
                "{:>6} {:>7} {:>10} {:>9} {:>6} {:>6.2} {:>8.0e} {:>3} {:>14.3e} {:>14.3e} {:>14.3e} {:>14.3e} {:>8.2} {:>8.2} {:>12.3e} {:>7.0}%",
                f.agents,
                f.kernel,
                f.sampling,
                f.proposal,
                if f.culled { "yes" } else { "no" },
                f.pairs_per_step,
                f.samples as f64,
                f.horizon,
                f.sample_steps_per_cpu_s,
                f.sample_steps_per_s_1_thread,
                f.pair_steps_per_cpu_s,
                f.sample_steps_per_s_all_threads,
                f.thread_scaling,
                f.cpu_scaling,
                f.bound_sample_steps_per_s,
                f.fraction_of_bound * 100.0
            );
        }
        let _ = writeln!(s, "\nIBR cycle (forced iterations, no early stop):");
        for c in &self.cycles {
            let _ = writeln!(
                s,
                "  {} agents, {:<12} {} it x {:.0e} samples, H = {}: {:.1} ms on 1 thread, {:.1} ms on {}; implied {:.1} ms on 6 cores, {:.1} ms on 16",
                c.agents,
                c.order,
                c.iterations,
                c.samples as f64,
                c.horizon,
                c.ms_1_thread,
                c.ms_all_threads,
                self.threads,
                c.implied_ms_6_cores,
                c.implied_ms_16_cores
            );
        }
        match &self.episode {
            Some(e) => {
                let _ = writeln!(
                    s,
                    "\noffline episode: {} agents, {:.0e} samples, {} iterations (forced), T = {}, H = {}: {:.1} s wall, {:.1} s CPU, {:.2e} sample-steps ({:.2e}/s)",
                    e.agents,
                    e.samples as f64,
                    e.iterations,
                    e.steps,
                    e.horizon,
                    e.wall_s,
                    e.cpu_s,
                    e.sample_steps,
                    e.sample_steps / e.wall_s
                );
            }
            None => {
                let _ = writeln!(s, "\noffline episode: skipped (--quick)");
            }
        }
        for v in &self.variance {
            let _ = writeln!(s);
            s.push_str(&v.table());
        }
        let _ = writeln!(s);
        s.push_str(&effects::table(&self.effects));
        let _ = writeln!(s);
        s.push_str(&budget::table(&self.budget));
        s
    }
}
