//! `brswarm bench --stack CONFIG`: the same config once through the multi-process stack
//! and once in one process, on the same cores, in one run (issue #10).
//!
//! For each sample count S of `--stack-samples` (default 2e4 and 1e5):
//!
//! 1. **Stack run.** `CONFIG` runs through the real stack in simulation exactly as
//!    `brswarm launch CONFIG --set game.samples=S` (plus the bench's `--set` overrides)
//!    does: [`launch::launch`] in this process, the service binaries beside this
//!    executable, the run under `launch.run_dir` (`runs/`) as `runs/<run-id>/run.mcap`.
//! 2. **Recording.** The run's `run.mcap` is read with [`RunFile`]: `ibr/round`,
//!    `ibr/strategy` and `plan` (the final `finished` plan is not a cycle). Every stamp
//!    below is a message's `header.mono_ns`, `CLOCK_MONOTONIC` in ns, taken by its
//!    publisher just before publishing (the coordinator stamps a round before it writes
//!    the round's profile into the message; a planner re-stamps its reply after computing
//!    it), so stamps of different processes compare directly.
//! 3. **Stack figures** ([`stack_timings`]):
//!    - *stack IBR time of a cycle* (ns, printed as ms per iteration) = the cycle's `plan`
//!      stamp − the stamp of the cycle's first `ibr/round` (its earliest). It covers every
//!      round, reply and the commit; not the cycle's start-up before the first round (mocap
//!      snapshot, initial profile).
//!    - *exchange latency* (µs) per reply matched to its round (same cycle and iteration,
//!      the agent in the round's `respond_mask`; the first reply of an agent per round,
//!      on time or late) = reply stamp − round stamp − the reply's `compute_us`: the
//!      coordinator's publish of the ≈ 50 KB round, the planner's wake-up and copy, its
//!      reply message and publish (everything but the best response itself, which
//!      `compute_us` measures from the round's decoding on). The reply's delivery back
//!      to the coordinator is not in it (the reply stamp is taken before publishing): it
//!      is in the coordinator overhead.
//!    - *coordinator overhead per round* (µs) = the next round's stamp − the stamp of the
//!      last accepted reply of the previous round, for consecutive rounds of one cycle
//!      where every agent the previous round asked replied on time (stamp ≤ the round's
//!      `deadline_mono_ns`; after a late agent the next round waits for the deadline,
//!      which is not overhead): the reply's delivery and the coordinator's wake-up,
//!      the profile update, the convergence check and the next round's message.
//!
//!    - *compute* per reply (µs): the `compute_us` of the same replies. The means of the
//!      three (printed under the table) show where a stack round's time goes: compute +
//!      exchange + coordinator ≈ the stack's time per round.
//!
//!    p50 and p99 are nearest-rank percentiles ([`percentile`]), means arithmetic.
//! 4. **In-process figures** on the same inputs: for each recorded cycle, its first round's
//!    snapshot positions and profile ([`profile_wire::round_profile`]) go through
//!    `Game::ibr(&positions, initial, cycle, seed)` — the same orders, random streams,
//!    damping and convergence test as the coordinator — with the game and seed of the
//!    recorded config, timed with the wall clock (ns), on a rayon pool with one thread per
//!    core the stack's planners were pinned to ([`launch::placement::launch_cores`]: `launch.cores`,
//!    empty = every online core), each thread pinned to its core
//!    ([`affinity::pin_current_thread`]). A cycle is *identical* when the plan's committed
//!    trajectories and actions are bit-identical to the in-process profile and the plan's
//!    iteration count equals the in-process one: a correctness cross-check, expected in
//!    every clean cycle (below), reported, never failed on.
//! 5. **Ratio** = (Σ stack IBR time / Σ stack iterations) / (Σ in-process time /
//!    Σ in-process iterations), dimensionless, over the *clean* cycles: IBR stopped by
//!    convergence or the iteration limit (not the budget, not aborted) and no round late
//!    (`plan.late_rounds` all 0); stack iterations are `plan.iterations` there. Target
//!    ≤ [`TARGET_RATIO`]. The *all-cycles ratio* takes every replayed cycle; a cycle the
//!    budget cut short counts the IBR work its replies carried, accepted replies ÷ agents
//!    asked (equal to `plan.iterations` in a clean cycle), so an iteration begun but not
//!    finished is not counted as a whole one.
//! 6. **Table** (one row per S) and machine facts: CPU model, cores used, 1-minute load
//!    average before the stack run and before the in-process run. `--json FILE` writes
//!    [`StackBenchReport`].
//!
//! Figures only: nothing here asserts a speed.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use brswarm_config::RunConfig;
use brswarm_game::{Game, IbrOutcome, Profile};
use brswarm_msgs::{IbrRound, IbrStrategy, Plan, StopReason};
use brswarm_service::Shutdown;
use brswarm_service::affinity;
use brswarm_wire::profile_wire;
use nalgebra::Vector3;
use serde::Serialize;

use super::{BenchArgs, clock};
use crate::analyze::RunFile;
use crate::launch::{self, LaunchArgs};

/// The target for the stack / in-process ratio per IBR iteration (≤).
pub const TARGET_RATIO: f64 = 1.25;

/// A recorded `ibr/round`, as the figures need it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RoundStamp {
    /// Cycle (`header.cycle`).
    pub cycle: u64,
    /// IBR iteration within the cycle.
    pub iteration: u32,
    /// Agents asked (`respond_mask`).
    pub respond_mask: u32,
    /// Publication stamp (`header.mono_ns`), `CLOCK_MONOTONIC` ns.
    pub published_ns: u64,
    /// Replies stamped after this (`deadline_mono_ns`, `CLOCK_MONOTONIC` ns) are late.
    pub deadline_ns: u64,
}

impl From<&IbrRound> for RoundStamp {
    fn from(r: &IbrRound) -> Self {
        Self {
            cycle: r.header.cycle,
            iteration: r.iteration,
            respond_mask: r.respond_mask,
            published_ns: r.header.mono_ns,
            deadline_ns: r.deadline_mono_ns,
        }
    }
}

/// A recorded `ibr/strategy`, as the figures need it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplyStamp {
    /// Cycle of the round answered.
    pub cycle: u64,
    /// Iteration of the round answered.
    pub iteration: u32,
    /// The responding agent.
    pub agent: u32,
    /// Publication stamp (`header.mono_ns`), `CLOCK_MONOTONIC` ns.
    pub published_ns: u64,
    /// Best-response compute time reported by the planner, µs.
    pub compute_us: u32,
}

impl From<&IbrStrategy> for ReplyStamp {
    fn from(s: &IbrStrategy) -> Self {
        Self {
            cycle: s.header.cycle,
            iteration: s.iteration,
            agent: s.agent,
            published_ns: s.header.mono_ns,
            compute_us: s.compute_us,
        }
    }
}

/// A recorded `plan` of a cycle (not the final `finished` one), as the figures need it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlanStamp {
    /// Cycle.
    pub cycle: u64,
    /// Publication stamp (`header.mono_ns`), `CLOCK_MONOTONIC` ns.
    pub published_ns: u64,
    /// IBR iterations played (one cut short by the budget counts).
    pub iterations: u32,
    /// Rounds the coordinator published in the cycle.
    pub rounds: u32,
    /// Why IBR stopped (`None`: a stop reason this build does not know).
    pub stop: Option<StopReason>,
    /// Rounds missed, summed over agents (`late_rounds`).
    pub late_rounds: u32,
}

impl From<&Plan> for PlanStamp {
    fn from(p: &Plan) -> Self {
        Self {
            cycle: p.header.cycle,
            published_ns: p.header.mono_ns,
            iterations: p.iterations,
            rounds: p.rounds,
            stop: p.stop_reason().ok(),
            late_rounds: p.late_rounds[..p.agent_count()].iter().sum(),
        }
    }
}

/// One stack cycle's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StackCycle {
    /// Cycle.
    pub cycle: u64,
    /// Plan stamp − first round stamp, ns.
    pub ibr_ns: u64,
    /// `plan.iterations`.
    pub iterations: u32,
    /// Accepted replies ÷ agents asked in the cycle: the IBR iterations the replies
    /// carried (= `iterations` in a clean cycle).
    pub equivalent_iterations: f64,
    /// Stopped by convergence or the iteration limit, and no round late.
    pub clean: bool,
    /// `ibr/round` messages recorded for the cycle (≠ `rounds_published`: the recording
    /// lost some).
    pub rounds_recorded: usize,
    /// `plan.rounds`.
    pub rounds_published: u32,
}

/// The stack figures of a run ([`stack_timings`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StackTimings {
    /// Every cycle with a plan and at least one recorded round, in cycle order.
    pub cycles: Vec<StackCycle>,
    /// Exchange latency of every reply matched to its round, µs.
    pub exchange_us: Vec<f64>,
    /// `compute_us` of the same replies, µs.
    pub compute_us: Vec<f64>,
    /// Coordinator overhead of every pair of consecutive rounds (previous one answered on
    /// time by every agent asked), µs.
    pub overhead_us: Vec<f64>,
}

/// The stack figures from a run's rounds, replies and cycle plans (any order; the
/// module doc defines them).
pub fn stack_timings(rounds: &[RoundStamp], replies: &[ReplyStamp], plans: &[PlanStamp]) -> StackTimings {
    let mut by_cycle: BTreeMap<u64, Vec<RoundStamp>> = BTreeMap::new();
    for r in rounds {
        by_cycle.entry(r.cycle).or_default().push(*r);
    }
    // (cycle, iteration, agent) → the replies, in stamp order
    let mut answers: BTreeMap<(u64, u32, u32), Vec<ReplyStamp>> = BTreeMap::new();
    for s in replies {
        answers.entry((s.cycle, s.iteration, s.agent)).or_default().push(*s);
    }
    for v in answers.values_mut() {
        v.sort_by_key(|s| s.published_ns);
    }
    let mut plans: Vec<PlanStamp> = plans.to_vec();
    plans.sort_by_key(|p| p.cycle);
    plans.dedup_by_key(|p| p.cycle);

    let mut out = StackTimings::default();
    for plan in &plans {
        let Some(cycle_rounds) = by_cycle.get_mut(&plan.cycle) else { continue };
        cycle_rounds.sort_by_key(|r| r.published_ns);
        let first = cycle_rounds[0].published_ns;
        let mut accepted = 0usize;
        let mut asked = 0u32;
        // last accepted reply stamp of the previous round, if every agent it asked was on time
        let mut previous_complete: Option<u64> = None;
        for r in cycle_rounds.iter() {
            if let Some(last) = previous_complete {
                out.overhead_us.push(ns_diff_us(r.published_ns, last));
            }
            asked |= r.respond_mask;
            let mut last_on_time = None;
            let mut on_time = 0u32;
            for agent in (0..32).filter(|a| r.respond_mask & (1 << a) != 0) {
                let Some(reply) = answers
                    .get(&(r.cycle, r.iteration, agent))
                    .and_then(|v| v.iter().find(|s| s.published_ns >= r.published_ns))
                else {
                    continue;
                };
                out.exchange_us.push(ns_diff_us(reply.published_ns, r.published_ns) - f64::from(reply.compute_us));
                out.compute_us.push(f64::from(reply.compute_us));
                if reply.published_ns <= r.deadline_ns {
                    accepted += 1;
                    on_time += 1;
                    last_on_time = last_on_time.max(Some(reply.published_ns));
                }
            }
            previous_complete = if on_time == r.respond_mask.count_ones() { last_on_time } else { None };
        }
        let clean =
            matches!(plan.stop, Some(StopReason::Converged | StopReason::IterationLimit)) && plan.late_rounds == 0;
        out.cycles.push(StackCycle {
            cycle: plan.cycle,
            ibr_ns: plan.published_ns.saturating_sub(first),
            iterations: plan.iterations,
            equivalent_iterations: if asked == 0 { 0.0 } else { accepted as f64 / f64::from(asked.count_ones()) },
            clean,
            rounds_recorded: cycle_rounds.len(),
            rounds_published: plan.rounds,
        });
    }
    out
}

/// `a − b` in µs (negative when `b` is later).
fn ns_diff_us(a: u64, b: u64) -> f64 {
    (i128::from(a) - i128::from(b)) as f64 / 1e3
}

/// The nearest-rank `q`-quantile (`q` in [0, 1]) of `values`, `None` when empty: the
/// smallest value with at least ⌈q·n⌉ values ≤ it.
pub fn percentile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = (q.clamp(0.0, 1.0) * v.len() as f64).ceil() as usize;
    Some(v[rank.clamp(1, v.len()) - 1])
}

/// One cycle replayed in one process.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InProcessCycle {
    /// Cycle.
    pub cycle: u64,
    /// Wall time of `Game::ibr`, ns.
    pub ns: u64,
    /// Its iterations.
    pub iterations: usize,
    /// The plan's committed profile is bit-identical to the outcome's, and the plan's
    /// iterations equal its.
    pub identical: bool,
}

/// The stack against the in-process replay ([`compare`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Comparison {
    /// Clean cycles replayed (the ratio's cycles).
    pub cycles_compared: usize,
    /// Every cycle replayed.
    pub cycles_all: usize,
    /// Clean cycles: Σ in-process time / Σ in-process iterations, ms.
    pub in_process_ms_per_iteration: Option<f64>,
    /// Clean cycles: Σ stack IBR time / Σ `plan.iterations`, ms.
    pub stack_ms_per_iteration: Option<f64>,
    /// Clean cycles: stack / in-process ms per iteration.
    pub ratio: Option<f64>,
    /// Every cycle: in-process ms per iteration.
    pub in_process_ms_per_iteration_all: Option<f64>,
    /// Every cycle: Σ stack IBR time / Σ equivalent iterations, ms.
    pub stack_ms_per_iteration_all: Option<f64>,
    /// Every cycle: stack / in-process ms per iteration.
    pub ratio_all: Option<f64>,
    /// Cycles whose plan equals the in-process outcome (profile bits and iterations).
    pub identical_cycles: usize,
    /// Clean cycles among them.
    pub identical_clean_cycles: usize,
}

/// Σ ns / Σ iterations in ms, `None` without iterations.
fn ms_per_iteration(items: impl Iterator<Item = (u64, f64)>) -> Option<f64> {
    let (ns, it) = items.fold((0u128, 0.0), |(ns, it), (n, i)| (ns + u128::from(n), it + i));
    (it > 0.0).then(|| ns as f64 / 1e6 / it)
}

fn ratio(stack: Option<f64>, in_process: Option<f64>) -> Option<f64> {
    match (stack, in_process) {
        (Some(s), Some(p)) if p > 0.0 => Some(s / p),
        _ => None,
    }
}

/// Compares the stack cycles with their in-process replays (matched by cycle; cycles
/// without a replay are left out).
pub fn compare(stack: &[StackCycle], in_process: &[InProcessCycle]) -> Comparison {
    let replays: BTreeMap<u64, &InProcessCycle> = in_process.iter().map(|c| (c.cycle, c)).collect();
    let pairs: Vec<(&StackCycle, &InProcessCycle)> =
        stack.iter().filter_map(|s| replays.get(&s.cycle).map(|p| (s, *p))).collect();
    let clean = || pairs.iter().filter(|(s, _)| s.clean);
    let stack_clean = ms_per_iteration(clean().map(|(s, _)| (s.ibr_ns, f64::from(s.iterations))));
    let process_clean = ms_per_iteration(clean().map(|(_, p)| (p.ns, p.iterations as f64)));
    let stack_all = ms_per_iteration(pairs.iter().map(|(s, _)| (s.ibr_ns, s.equivalent_iterations)));
    let process_all = ms_per_iteration(pairs.iter().map(|(_, p)| (p.ns, p.iterations as f64)));
    Comparison {
        cycles_compared: clean().count(),
        cycles_all: pairs.len(),
        in_process_ms_per_iteration: process_clean,
        stack_ms_per_iteration: stack_clean,
        ratio: ratio(stack_clean, process_clean),
        in_process_ms_per_iteration_all: process_all,
        stack_ms_per_iteration_all: stack_all,
        ratio_all: ratio(stack_all, process_all),
        identical_cycles: pairs.iter().filter(|(_, p)| p.identical).count(),
        identical_clean_cycles: clean().filter(|(_, p)| p.identical).count(),
    }
}

/// True when `plan`'s committed trajectories and actions (its `n_agents` × `horizon`) are
/// bit-identical to `profile`.
pub fn same_profile_bits(plan: &Plan, profile: &Profile) -> bool {
    let committed =
        profile_wire::profile_from(&plan.trajectories, &plan.actions, plan.agent_count(), plan.horizon_steps());
    let bits = |a: &[Vec<Vector3<f64>>], b: &[Vec<Vector3<f64>>]| {
        a.len() == b.len()
            && a.iter().zip(b).all(|(x, y)| {
                x.len() == y.len()
                    && x.iter().zip(y).all(|(p, q)| p.iter().zip(q.iter()).all(|(u, v)| u.to_bits() == v.to_bits()))
            })
    };
    bits(&committed.actions, &profile.actions) && bits(&committed.trajectories, &profile.trajectories)
}

/// Mean, p50 and p99 of a set of values (µs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Percentiles {
    /// Values.
    pub count: usize,
    /// Mean, µs.
    pub mean_us: Option<f64>,
    /// Median (nearest rank), µs.
    pub p50_us: Option<f64>,
    /// 99th percentile (nearest rank), µs.
    pub p99_us: Option<f64>,
}

impl Percentiles {
    /// The mean, p50 and p99 of `values` (µs).
    pub fn of(values: &[f64]) -> Self {
        let mean_us = (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64);
        Self { count: values.len(), mean_us, p50_us: percentile(values, 0.5), p99_us: percentile(values, 0.99) }
    }
}

/// The figures of one sample count.
#[derive(Debug, Clone, Serialize)]
pub struct StackFigure {
    /// Agents.
    pub agents: usize,
    /// Samples per best response (`game.samples`).
    pub samples: usize,
    /// The stack run's folder (`runs/<run-id>`).
    pub run_dir: PathBuf,
    /// 1-minute load average before the stack run.
    pub load_average_before_stack: Option<f64>,
    /// 1-minute load average before the in-process run.
    pub load_average_before_in_process: Option<f64>,
    /// Cycles planned by the stack (plans with at least one recorded round).
    pub cycles: usize,
    /// Cycles per stop reason.
    pub stops: BTreeMap<String, usize>,
    /// Cycles with a round late.
    pub cycles_with_late_rounds: usize,
    /// Cycles whose recorded rounds differ from `plan.rounds` (the recording lost some).
    pub cycles_with_missing_rounds: usize,
    /// The comparison.
    pub comparison: Comparison,
    /// Exchange latency per reply (µs).
    pub exchange_latency: Percentiles,
    /// Coordinator overhead per round (µs).
    pub coordinator_overhead: Percentiles,
    /// Best-response compute time per reply (`compute_us` of the replies of the
    /// exchange latency, µs): with it and the two above, where a stack round's time goes.
    pub compute: Percentiles,
    /// What went wrong in the stack run (the launcher's failures); empty for a clean run.
    pub failures: Vec<String>,
}

/// Everything `brswarm bench --stack` measured.
#[derive(Debug, Clone, Serialize)]
pub struct StackBenchReport {
    /// The config.
    pub config: PathBuf,
    /// The `--set` overrides (besides `game.samples`).
    pub sets: Vec<String>,
    /// CPU model.
    pub cpu: String,
    /// Cores of the planners and of the in-process pool (one pinned thread each).
    pub cores: Vec<usize>,
    /// The target ratio (≤).
    pub target_ratio: f64,
    /// One figure per sample count.
    pub figures: Vec<StackFigure>,
}

/// Parses `--stack-samples` values: a positive integer, also as `2e4`.
pub fn parse_samples(s: &str) -> Result<usize, String> {
    let s = s.trim();
    if let Ok(n) = s.replace('_', "").parse::<usize>() {
        return if n == 0 { Err("samples must be at least 1".into()) } else { Ok(n) };
    }
    match s.parse::<f64>() {
        Ok(x) if x >= 1.0 && x.fract() == 0.0 && x <= u32::MAX as f64 => Ok(x as usize),
        _ => Err(format!("{s:?} is not a positive whole number of samples (e.g. 20000 or 2e4)")),
    }
}

/// The cores the planners of `config` run on (`launch.cores`, or every online core).
fn cores_of(config: &RunConfig) -> Vec<usize> {
    launch::placement::launch_cores(config)
}

/// A rayon pool with one thread per core of `cores`, each pinned to its core.
fn pinned_pool(cores: &[usize]) -> anyhow::Result<rayon::ThreadPool> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cores.len().max(1))
        .thread_name(|i| format!("bench-ibr-{i}"))
        .build()
        .context("building the in-process rayon pool")?;
    for r in pool.broadcast(|ctx| affinity::pin_current_thread(cores[ctx.index()])) {
        r.with_context(|| format!("pinning the in-process pool to cores {cores:?} (launch.cores)"))?;
    }
    Ok(pool)
}

/// What the replay needs of a run: the stamps and each cycle's first round and plan.
struct Recorded {
    rounds: Vec<RoundStamp>,
    replies: Vec<ReplyStamp>,
    plans: Vec<PlanStamp>,
    /// Per cycle: the first round's positions (m) and profile, and the plan.
    inputs: BTreeMap<u64, (u64, Vec<Vector3<f64>>, Profile)>,
    plan_msgs: BTreeMap<u64, Plan>,
}

fn read_run(run: &RunFile) -> anyhow::Result<Recorded> {
    let mut rounds = Vec::new();
    let mut inputs: BTreeMap<u64, (u64, Vec<Vector3<f64>>, Profile)> = BTreeMap::new();
    run.rounds(|t| {
        let r = &t.value;
        rounds.push(RoundStamp::from(r));
        let earlier = inputs.get(&r.header.cycle).is_none_or(|(ns, _, _)| r.header.mono_ns < *ns);
        if earlier {
            let (positions, profile) = profile_wire::round_profile(r);
            inputs.insert(r.header.cycle, (r.header.mono_ns, positions, profile));
        }
        Ok(true)
    })?;
    let mut replies = Vec::new();
    run.strategies(|t| {
        replies.push(ReplyStamp::from(&t.value));
        Ok(true)
    })?;
    let cycle_plans: Vec<&Plan> = run.cycle_plans().into_iter().map(|p| &p.value).filter(|p| !p.finished).collect();
    let plans = cycle_plans.iter().map(|p| PlanStamp::from(*p)).collect();
    let plan_msgs = cycle_plans.iter().map(|p| (p.header.cycle, **p)).collect();
    Ok(Recorded { rounds, replies, plans, inputs, plan_msgs })
}

/// The stack run of `samples`, then the figures.
fn measure(
    args: &BenchArgs,
    config_path: &Path,
    samples: usize,
    shutdown: &Shutdown,
) -> anyhow::Result<(StackFigure, Vec<usize>)> {
    let mut sets = args.set.clone();
    sets.push(format!("game.samples={samples}"));
    // the config errors before anything starts
    let config = RunConfig::load(config_path, &sets)?;
    let cores = cores_of(&config);
    let stem = config_path.file_stem().map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
    let launch_args = LaunchArgs {
        config: config_path.to_path_buf(),
        set: sets,
        json: None,
        run_id: Some(launch::new_run_id(&format!("bench-{stem}-{samples}"))),
        bin_dir: None,
        dry_run: false,
        live: None,
        planner_args: Vec::new(),
        monitor: false,
    };
    let load_average_before_stack = clock::load_average();
    println!("stack bench: {samples} samples: launching {} ...", config_path.display());
    let outcome = launch::launch(&launch_args)?;
    if outcome.interrupted || shutdown.is_requested() {
        bail!("interrupted (ctrl-c) during the stack run {}", outcome.run_dir.display());
    }
    for f in &outcome.failures {
        eprintln!("warning: stack run {}: {f}", outcome.run_id);
    }
    let run = RunFile::open(&outcome.mcap)?;
    let rec = read_run(&run)?;
    let timings = stack_timings(&rec.rounds, &rec.replies, &rec.plans);
    if timings.cycles.is_empty() {
        bail!(
            "stack run {}: no planned cycle recorded (failures: {})",
            outcome.run_dir.display(),
            if outcome.failures.is_empty() { "none".to_string() } else { outcome.failures.join("; ") }
        );
    }

    let game: Game = run.config.game()?;
    let seed = run.config.seed();
    let pool = pinned_pool(&cores)?;
    let load_average_before_in_process = clock::load_average();
    println!("stack bench: {samples} samples: replaying {} cycles in one process ...", timings.cycles.len());
    let mut replays = Vec::with_capacity(timings.cycles.len());
    for c in &timings.cycles {
        if shutdown.is_requested() {
            bail!("interrupted (ctrl-c) during the in-process run");
        }
        let (Some((_, positions, initial)), Some(plan)) = (rec.inputs.get(&c.cycle), rec.plan_msgs.get(&c.cycle))
        else {
            continue;
        };
        if positions.len() != game.scenario.len() {
            bail!(
                "{}: cycle {} has {} agents, the recorded config {}",
                outcome.mcap.display(),
                c.cycle,
                positions.len(),
                game.scenario.len()
            );
        }
        let initial = initial.clone();
        let started = Instant::now();
        let out: IbrOutcome = pool.install(|| game.ibr(positions, initial, c.cycle, seed));
        let ns = u64::try_from(started.elapsed().as_nanos()).unwrap_or(u64::MAX);
        let identical = out.iterations == plan.iterations as usize && same_profile_bits(plan, &out.profile);
        replays.push(InProcessCycle { cycle: c.cycle, ns, iterations: out.iterations, identical });
    }
    let mut stops: BTreeMap<String, usize> = BTreeMap::new();
    for p in &rec.plans {
        if timings.cycles.iter().any(|c| c.cycle == p.cycle) {
            let name = p.stop.map_or("unknown", |s| s.as_str());
            *stops.entry(name.to_string()).or_default() += 1;
        }
    }
    let figure = StackFigure {
        agents: game.scenario.len(),
        samples,
        run_dir: outcome.run_dir.clone(),
        load_average_before_stack,
        load_average_before_in_process,
        cycles: timings.cycles.len(),
        stops,
        cycles_with_late_rounds: rec
            .plans
            .iter()
            .filter(|p| p.late_rounds > 0 && timings.cycles.iter().any(|c| c.cycle == p.cycle))
            .count(),
        cycles_with_missing_rounds: timings
            .cycles
            .iter()
            .filter(|c| c.rounds_recorded != c.rounds_published as usize)
            .count(),
        comparison: compare(&timings.cycles, &replays),
        exchange_latency: Percentiles::of(&timings.exchange_us),
        coordinator_overhead: Percentiles::of(&timings.overhead_us),
        compute: Percentiles::of(&timings.compute_us),
        failures: outcome.failures.clone(),
    };
    Ok((figure, cores))
}

/// `brswarm bench --stack CONFIG`: measures, prints the table, writes `--json`.
pub fn run(args: &BenchArgs) -> anyhow::Result<StackBenchReport> {
    let Some(config_path) = &args.stack else { bail!("--stack CONFIG is required for the stack benchmark") };
    if args.stack_samples.is_empty() {
        bail!("--stack-samples: give at least one sample count, e.g. 20000,100000");
    }
    if !config_path.is_file() {
        bail!("--stack {}: no such config file", config_path.display());
    }
    let shutdown = Shutdown::install()?;
    let mut figures = Vec::new();
    let mut cores = Vec::new();
    for &samples in &args.stack_samples {
        let (figure, c) = measure(args, config_path, samples, &shutdown)?;
        cores = c;
        figures.push(figure);
    }
    let report = StackBenchReport {
        config: config_path.clone(),
        sets: args.set.clone(),
        cpu: clock::cpu_model().unwrap_or_else(|| "unknown".into()),
        cores,
        target_ratio: TARGET_RATIO,
        figures,
    };
    print!("{}", report.table());
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(report)
}

fn opt(x: Option<f64>, decimals: usize) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.decimals$}"))
}

impl StackBenchReport {
    /// The figures as a text table.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "\nstack benchmark: {}{} | cpu: {} | cores: {:?} (planners as brswarm launch pins them; in process: {} pinned rayon threads)",
            self.config.display(),
            if self.sets.is_empty() { String::new() } else { format!(" --set {}", self.sets.join(" --set ")) },
            self.cpu,
            self.cores,
            self.cores.len()
        );
        let _ = writeln!(
            s,
            "{:>6} {:>8} {:>9} {:>13} {:>11} {:>15} {:>8} {:>17} {:>15} {:>9} {:>11}",
            "agents",
            "samples",
            "compared",
            "in-proc ms/it",
            "stack ms/it",
            "ratio (<= 1.25)",
            "all-cyc",
            "exchange p50/p99",
            "coord p50/p99",
            "identical",
            "load st/ip"
        );
        for f in &self.figures {
            let c = &f.comparison;
            let met = c.ratio.map_or("", |r| if r <= self.target_ratio { " ok" } else { " NO" });
            let pair = |p: &Percentiles| format!("{}/{} us", opt(p.p50_us, 0), opt(p.p99_us, 0));
            let _ = writeln!(
                s,
                "{:>6} {:>8} {:>9} {:>13} {:>11} {:>15} {:>8} {:>17} {:>15} {:>9} {:>11}",
                f.agents,
                f.samples,
                format!("{}/{}", c.cycles_compared, c.cycles_all),
                opt(c.in_process_ms_per_iteration, 2),
                opt(c.stack_ms_per_iteration, 2),
                format!("{}{met}", opt(c.ratio, 2)),
                opt(c.ratio_all, 2),
                pair(&f.exchange_latency),
                pair(&f.coordinator_overhead),
                format!("{}/{}", c.identical_cycles, c.cycles_all),
                format!("{}/{}", opt(f.load_average_before_stack, 2), opt(f.load_average_before_in_process, 2)),
            );
        }
        let _ = writeln!(
            s,
            "compared = clean cycles (converged or iteration limit, no round late) / replayed cycles; ratio = stack / in-process ms per IBR iteration over the clean cycles, all-cyc over every cycle"
        );
        let _ = writeln!(
            s,
            "exchange = reply stamp - round stamp - compute_us per reply; coord = next round stamp - last on-time reply of the previous round; identical = plan bit-identical to the in-process IBR (all / replayed); load = 1-min load average before the stack / in-process run"
        );
        for f in &self.figures {
            let stops: Vec<String> = f.stops.iter().map(|(k, v)| format!("{k} {v}")).collect();
            let _ = writeln!(
                s,
                "  {} samples: run {}; stops: {}; cycles with late rounds: {}; identical clean cycles: {}/{}{}",
                f.samples,
                f.run_dir.display(),
                stops.join(", "),
                f.cycles_with_late_rounds,
                f.comparison.identical_clean_cycles,
                f.comparison.cycles_compared,
                if f.cycles_with_missing_rounds > 0 {
                    format!("; {} cycles lost rounds in the recording", f.cycles_with_missing_rounds)
                } else {
                    String::new()
                }
            );
            let _ = writeln!(
                s,
                "    means per reply / round: compute {} us, exchange {} us, coordinator {} us",
                opt(f.compute.mean_us, 0),
                opt(f.exchange_latency.mean_us, 0),
                opt(f.coordinator_overhead.mean_us, 0)
            );
            for failure in &f.failures {
                let _ = writeln!(s, "    stack run failure: {failure}");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn round(cycle: u64, iteration: u32, mask: u32, at: u64, deadline: u64) -> RoundStamp {
        RoundStamp { cycle, iteration, respond_mask: mask, published_ns: at, deadline_ns: deadline }
    }

    fn reply(cycle: u64, iteration: u32, agent: u32, at: u64, compute_us: u32) -> ReplyStamp {
        ReplyStamp { cycle, iteration, agent, published_ns: at, compute_us }
    }

    fn plan(cycle: u64, at: u64, iterations: u32, rounds: u32, stop: StopReason, late: u32) -> PlanStamp {
        PlanStamp { cycle, published_ns: at, iterations, rounds, stop: Some(stop), late_rounds: late }
    }

    /// Two agents, Gauss-Seidel: one round per agent and iteration.
    fn gauss_seidel_cycle() -> (Vec<RoundStamp>, Vec<ReplyStamp>, Vec<PlanStamp>) {
        let t0 = 100 * MS;
        let rounds = vec![
            round(3, 0, 0b01, t0, t0 + 30 * MS),
            round(3, 0, 0b10, t0 + 5 * MS, t0 + 35 * MS),
            round(3, 1, 0b10, t0 + 10 * MS, t0 + 40 * MS),
            round(3, 1, 0b01, t0 + 15 * MS, t0 + 45 * MS),
        ];
        let replies = vec![
            // agent 0 computes 4000 µs, published 4.5 ms after the round: 500 µs exchange
            reply(3, 0, 0, t0 + 4_500_000, 4000),
            reply(3, 0, 1, t0 + 9_200_000, 4000),
            reply(3, 1, 1, t0 + 14_100_000, 3900),
            reply(3, 1, 0, t0 + 19_300_000, 4000),
        ];
        let plans = vec![plan(3, t0 + 20 * MS, 2, 4, StopReason::Converged, 0)];
        (rounds, replies, plans)
    }

    #[test]
    fn cycle_time_latencies_and_overheads_from_the_stamps() {
        let (rounds, replies, plans) = gauss_seidel_cycle();
        let t = stack_timings(&rounds, &replies, &plans);
        assert_eq!(t.cycles.len(), 1);
        let c = t.cycles[0];
        assert_eq!((c.cycle, c.ibr_ns, c.iterations, c.clean), (3, 20 * MS, 2, true));
        assert_eq!(c.equivalent_iterations, 2.0);
        assert_eq!((c.rounds_recorded, c.rounds_published), (4, 4));
        // 4.5 ms − 4.0; 4.2 − 4.0; 4.1 − 3.9; 4.3 − 4.0 (µs)
        let expected = [500.0, 200.0, 200.0, 300.0];
        assert_eq!(t.compute_us, vec![4000.0, 4000.0, 3900.0, 4000.0]);
        assert_eq!(t.exchange_us.len(), 4);
        for (got, want) in t.exchange_us.iter().zip(expected) {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
        // next round − last reply of the previous one: 5 − 4.5, 10 − 9.2, 15 − 14.1 ms
        let expected = [500.0, 800.0, 900.0];
        assert_eq!(t.overhead_us.len(), 3);
        for (got, want) in t.overhead_us.iter().zip(expected) {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
    }

    #[test]
    fn input_order_does_not_matter() {
        let (mut rounds, mut replies, plans) = gauss_seidel_cycle();
        let sorted = stack_timings(&rounds, &replies, &plans);
        rounds.reverse();
        replies.reverse();
        let shuffled = stack_timings(&rounds, &replies, &plans);
        assert_eq!(sorted.cycles, shuffled.cycles);
        assert_eq!(sorted.overhead_us, shuffled.overhead_us);
        let (mut a, mut b) = (sorted.exchange_us, shuffled.exchange_us);
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        assert_eq!(a, b);
    }

    #[test]
    fn jacobi_round_overhead_counts_from_the_last_reply() {
        let t0 = 7 * MS;
        let rounds = vec![round(0, 0, 0b111, t0, t0 + 30 * MS), round(0, 1, 0b111, t0 + 10 * MS, t0 + 40 * MS)];
        let replies = vec![
            reply(0, 0, 0, t0 + 6 * MS, 5000),
            reply(0, 0, 1, t0 + 9 * MS, 5000),
            reply(0, 0, 2, t0 + 8 * MS, 5000),
            reply(0, 1, 0, t0 + 16 * MS, 5000),
            reply(0, 1, 1, t0 + 17 * MS, 5000),
            reply(0, 1, 2, t0 + 18 * MS, 5000),
        ];
        let plans = vec![plan(0, t0 + 19 * MS, 2, 2, StopReason::IterationLimit, 0)];
        let t = stack_timings(&rounds, &replies, &plans);
        assert_eq!(t.overhead_us, vec![1000.0]); // 10 ms − 9 ms
        assert_eq!(t.exchange_us, vec![1000.0, 4000.0, 3000.0, 1000.0, 2000.0, 3000.0]);
        assert_eq!((t.cycles[0].ibr_ns, t.cycles[0].equivalent_iterations), (19 * MS, 2.0));
    }

    #[test]
    fn a_late_reply_counts_in_latency_but_breaks_the_overhead_and_the_clean_flag() {
        let t0 = 0;
        let rounds = vec![
            round(1, 0, 0b01, t0, t0 + 10 * MS),
            round(1, 0, 0b10, t0 + 10 * MS + 200_000, t0 + 20 * MS),
            round(1, 1, 0b01, t0 + 14 * MS, t0 + 24 * MS),
        ];
        let replies = vec![
            reply(1, 0, 0, t0 + 12 * MS, 11_000), // late: after the 10 ms deadline
            reply(1, 0, 1, t0 + 13 * MS, 2_000),
            // a reply to a round of another cycle with the same iteration is not matched
            reply(2, 0, 1, t0 + 13 * MS, 2_000),
        ];
        let plans = vec![plan(1, t0 + 15 * MS, 2, 3, StopReason::BudgetExhausted, 1)];
        let t = stack_timings(&rounds, &replies, &plans);
        // 12 − 11 ms; 13 − 10.2 − 2 ms
        assert_eq!(t.exchange_us.len(), 2);
        assert_eq!(t.compute_us, vec![11_000.0, 2_000.0]);
        assert!((t.exchange_us[0] - 1000.0).abs() < 1e-9 && (t.exchange_us[1] - 800.0).abs() < 1e-9);
        // only round 1 → round 2 (round 0's agent was late): 14 − 13 ms
        assert_eq!(t.overhead_us, vec![1000.0]);
        let c = t.cycles[0];
        assert!(!c.clean);
        // one accepted reply of two agents asked
        assert_eq!(c.equivalent_iterations, 0.5);
    }

    #[test]
    fn cycles_without_rounds_and_duplicate_plans_are_skipped() {
        let (rounds, replies, mut plans) = gauss_seidel_cycle();
        plans.push(plans[0]);
        plans.push(plan(9, 500 * MS, 0, 0, StopReason::Aborted, 0));
        let t = stack_timings(&rounds, &replies, &plans);
        assert_eq!(t.cycles.len(), 1);
        assert_eq!(t.cycles[0].cycle, 3);
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), Some(50.0));
        assert_eq!(percentile(&v, 0.99), Some(99.0));
        assert_eq!(percentile(&v, 1.0), Some(100.0));
        assert_eq!(percentile(&v, 0.0), Some(1.0));
        assert_eq!(percentile(&[7.0], 0.99), Some(7.0));
        assert_eq!(percentile(&[3.0, 1.0, 2.0], 0.5), Some(2.0));
        assert_eq!(percentile(&[], 0.5), None);
        let p = Percentiles::of(&[10.0, 20.0]);
        assert_eq!((p.count, p.mean_us, p.p50_us, p.p99_us), (2, Some(15.0), Some(10.0), Some(20.0)));
        assert_eq!(Percentiles::of(&[]).mean_us, None);
    }

    fn stack_cycle(cycle: u64, ibr_ms: u64, iterations: u32, equivalent: f64, clean: bool) -> StackCycle {
        StackCycle {
            cycle,
            ibr_ns: ibr_ms * MS,
            iterations,
            equivalent_iterations: equivalent,
            clean,
            rounds_recorded: 1,
            rounds_published: 1,
        }
    }

    fn replay(cycle: u64, ms: u64, iterations: usize, identical: bool) -> InProcessCycle {
        InProcessCycle { cycle, ns: ms * MS, iterations, identical }
    }

    #[test]
    fn ratio_over_clean_cycles_and_over_all() {
        let stack = [
            stack_cycle(0, 30, 3, 3.0, true),
            stack_cycle(1, 20, 2, 2.0, true),
            // cut by the budget: 90 ms for 2.5 iterations' worth of replies
            stack_cycle(2, 90, 3, 2.5, false),
            // no replay: left out
            stack_cycle(3, 50, 5, 5.0, true),
        ];
        let process = [replay(0, 12, 3, true), replay(1, 8, 2, true), replay(2, 40, 10, false)];
        let c = compare(&stack, &process);
        assert_eq!((c.cycles_compared, c.cycles_all), (2, 3));
        // stack 50 ms / 5 it = 10; in process 20 ms / 5 it = 4
        assert_eq!(c.stack_ms_per_iteration, Some(10.0));
        assert_eq!(c.in_process_ms_per_iteration, Some(4.0));
        assert_eq!(c.ratio, Some(2.5));
        // stack 140 ms / 7.5 it; in process 60 ms / 15 it = 4
        let stack_all = 140.0 / 7.5;
        assert!((c.stack_ms_per_iteration_all.unwrap() - stack_all).abs() < 1e-12);
        assert_eq!(c.in_process_ms_per_iteration_all, Some(4.0));
        assert!((c.ratio_all.unwrap() - stack_all / 4.0).abs() < 1e-12);
        assert_eq!((c.identical_cycles, c.identical_clean_cycles), (2, 2));
    }

    #[test]
    fn no_clean_cycle_gives_no_ratio() {
        let c = compare(&[stack_cycle(0, 90, 2, 1.5, false)], &[replay(0, 30, 4, false)]);
        assert_eq!((c.cycles_compared, c.ratio, c.stack_ms_per_iteration), (0, None, None));
        assert_eq!(c.ratio_all, Some((90.0 / 1.5) / (30.0 / 4.0)));
        assert_eq!(compare(&[], &[]).ratio_all, None);
    }

    #[test]
    fn profile_bits_are_compared_exactly() {
        let starts = [Vector3::new(0.0, 0.0, 0.3), Vector3::new(1.0, 0.0, 0.3)];
        let goals = [starts[1], starts[0]];
        let profile = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
        let mut plan = Plan { n_agents: 2, horizon: 10, ..Plan::ZERO };
        profile_wire::write_profile(&profile, &mut plan.trajectories, &mut plan.actions);
        assert!(same_profile_bits(&plan, &profile));
        let mut other = profile.clone();
        other.actions[1][9].x = f64::from_bits(other.actions[1][9].x.to_bits() ^ 1);
        assert!(!same_profile_bits(&plan, &other));
        let mut zero = profile.clone();
        zero.trajectories[0][0].y = -0.0; // == 0.0, but not the same bits
        assert!(!same_profile_bits(&plan, &zero));
        let shorter = Plan { n_agents: 1, ..plan };
        assert!(!same_profile_bits(&shorter, &profile));
    }

    #[test]
    fn sample_counts_parse_as_integers_or_exponents() {
        assert_eq!(parse_samples("20000"), Ok(20_000));
        assert_eq!(parse_samples("1e5"), Ok(100_000));
        assert_eq!(parse_samples("20_000"), Ok(20_000));
        assert!(parse_samples("0").is_err());
        assert!(parse_samples("2.5").is_err());
        assert!(parse_samples("many").is_err());
    }
}
