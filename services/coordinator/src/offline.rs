//! The coordinator's cycle logic on a simulated clock: the stack's IBR under its real-time
//! budget, without processes.
//!
//! [`simulate`] plays a whole run the way the stack does — cycles of `1 / cycle_hz`, each
//! an [`IbrCycle`] with the configured budget and deadlines, the previous plan advanced
//! as the next start, and the first action of each committed plan executed for one cycle
//! by a perfect single integrator — but every best response is computed in this process
//! and its *reply time* comes from a [`CostModel`] of the planners sharing the cores. So
//! one can measure how many IBR iterations fit in a cycle and what each IBR order does to
//! safety at the stack's rate, on any machine, deterministically.
//!
//! # Example
//! ```
//! use brswarm_config::RunConfig;
//! use brswarm_coordinator::offline::{CostModel, simulate};
//! let sets = ["scenario.agents=2", "scenario.diameter_m=2", "game.samples=500", "game.steps=10"];
//! let config = RunConfig::from_toml_str_with_sets("", "inline", &sets.map(String::from)).unwrap();
//! let run = simulate(&config, &CostModel::default()).unwrap();
//! assert_eq!(run.iterations.len(), 20); // 10 steps × 0.2 s at 10 Hz
//! assert!(run.metrics.min_separation_m > 0.25);
//! ```

use brswarm_config::{ConfigError, RunConfig};
use brswarm_game::{EpisodeMetrics, dynamics};
use brswarm_msgs::StopReason;
use nalgebra::Vector3;
use rayon::prelude::*;

use crate::cycle_budget::ms_to_ns;
use crate::initial_profile::initial_profile;
use crate::round_schedule::mask_agents;
use crate::{CycleBudget, IbrCycle, RoundTiming};

/// How long planners take to answer a round: best responses share `cores` cores, each
/// planner using at most `planner_threads` of them, plus a fixed round overhead.
///
/// # Example
/// ```
/// use brswarm_coordinator::offline::CostModel;
/// let c = CostModel { round_overhead_s: 0.0, ..CostModel::default() };
/// // 2e4 samples × 10 steps at 4e7 sample-steps/s/core: 5 ms on one core.
/// let one = c.reply_times_s(&[20_000], 10);
/// assert!((one[0] - 0.005).abs() < 1e-12);
/// // three such planners on two cores (fair sharing): all done after 7.5 ms
/// let three = c.reply_times_s(&[20_000; 3], 10);
/// assert!(three.iter().all(|t| (t - 0.0075).abs() < 1e-12));
/// // one planner with two threads alone uses both cores: 2.5 ms
/// let fast = CostModel { planner_threads: 2, ..c };
/// assert!((fast.reply_times_s(&[20_000], 10)[0] - 0.0025).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostModel {
    /// Best-response throughput of one core (sample-steps per second). Default 4e7
    /// (measured on the lab's 2-core machines, H = 10, hold = H).
    pub sample_steps_per_s: f64,
    /// Cores the planners share. Default 2.
    pub cores: usize,
    /// Threads of each planner (`--threads`). Default 1.
    pub planner_threads: usize,
    /// Fixed cost of a round: publish, wake-ups, copies, coordinator bookkeeping (s).
    /// Default 0.0003.
    pub round_overhead_s: f64,
}

impl Default for CostModel {
    fn default() -> Self {
        Self { sample_steps_per_s: 4e7, cores: 2, planner_threads: 1, round_overhead_s: 0.0003 }
    }
}

impl CostModel {
    /// When each of a round's planners (with `samples[j]` samples, horizon `horizon`)
    /// answers, seconds after the round's publication: processor sharing of the cores,
    /// each planner capped at its threads, freed capacity shared among the rest.
    pub fn reply_times_s(&self, samples: &[usize], horizon: usize) -> Vec<f64> {
        let cores = self.cores.max(1) as f64;
        let cap = self.planner_threads.clamp(1, self.cores.max(1)) as f64;
        let rate = self.sample_steps_per_s.max(1.0);
        let mut left: Vec<f64> = samples.iter().map(|&s| (s * horizon) as f64 / rate).collect();
        let mut done = vec![f64::NAN; samples.len()];
        let mut t = 0.0;
        loop {
            let running: Vec<usize> = (0..left.len()).filter(|&j| done[j].is_nan()).collect();
            if running.is_empty() {
                break;
            }
            let share = (cores / running.len() as f64).min(cap);
            let next = running.iter().map(|&j| left[j] / share).fold(f64::INFINITY, f64::min);
            t += next;
            for &j in &running {
                left[j] -= next * share;
                if left[j] <= 1e-15 {
                    done[j] = t;
                }
            }
        }
        done.into_iter().map(|d| d + self.round_overhead_s).collect()
    }
}

/// A run simulated by [`simulate`].
#[derive(Debug, Clone, PartialEq)]
pub struct OfflineRun {
    /// Metrics of the executed states, sampled every cycle (DESIGN §7.1).
    pub metrics: EpisodeMetrics,
    /// IBR iterations per cycle.
    pub iterations: Vec<u32>,
    /// Why IBR stopped, per cycle.
    pub stops: Vec<StopReason>,
    /// Simulated IBR time per cycle (s): publication of the first round to the end.
    pub ibr_time_s: Vec<f64>,
    /// Rounds missed over the run (all agents).
    pub late_rounds: u64,
}

impl OfflineRun {
    /// Mean IBR iterations per cycle.
    pub fn iterations_mean(&self) -> f64 {
        self.iterations.iter().map(|&i| f64::from(i)).sum::<f64>() / self.iterations.len().max(1) as f64
    }

    /// Fraction of cycles whose IBR converged.
    pub fn converged_fraction(&self) -> f64 {
        let c = self.stops.iter().filter(|s| **s == StopReason::Converged).count();
        c as f64 / self.stops.len().max(1) as f64
    }
}

/// Plays the run of `config` as the stack would, with reply times from `cost`: cycles
/// of `1 / coordinator.cycle_hz` for `game.steps × game.dt_s` seconds (or until every
/// agent is within `game.goal_tolerance_m` of its goal), each cycle's IBR limited by
/// `coordinator.cycle_budget_ms` and `coordinator.iteration_deadline_ms`.
///
/// Best responses are computed here (in parallel with rayon) with the planners' stream
/// keys, so the strategies equal what the stack's planners would send. The committed
/// plan's first action is executed for one cycle (speed limits, floor).
pub fn simulate(config: &RunConfig, cost: &CostModel) -> Result<OfflineRun, ConfigError> {
    let game = config.game()?;
    let p = &game.params;
    let n = game.scenario.len();
    let period_s = 1.0 / config.coordinator.cycle_hz;
    let cycles = (p.steps as f64 * p.dt_s / period_s - 1e-9).ceil().max(1.0) as u64;
    let goals: Vec<Vector3<f64>> = game.scenario.agents.iter().map(|a| a.goal).collect();
    let samples: Vec<usize> = game.scenario.agents.iter().map(|a| a.samples).collect();
    let budget_ns = ms_to_ns(config.coordinator.budget_ms());
    let deadline_ns = ms_to_ns(config.coordinator.deadline_ms());
    let mut positions: Vec<Vector3<f64>> = game.scenario.agents.iter().map(|a| a.start).collect();
    let mut states = vec![positions.clone()];
    let mut previous = None;
    let mut timing = RoundTiming::default();
    let mut run = OfflineRun {
        metrics: EpisodeMetrics::compute(&game.scenario, &states, period_s, 1.0, 1.0),
        iterations: Vec::new(),
        stops: Vec::new(),
        ibr_time_s: Vec::new(),
        late_rounds: 0,
    };
    let active = vec![true; n];
    for k in 0..cycles {
        if positions.iter().zip(&goals).all(|(x, g)| (x - g).norm() <= p.goal_tolerance_m) {
            break;
        }
        let prev = previous.as_ref().map(|plan| (plan, period_s));
        let initial = initial_profile(prev, &positions, &goals, &active, p.horizon, p.dt_s, p.speed_max_mps);
        let budget = CycleBudget::new(0, budget_ns, deadline_ns);
        let mut cycle = IbrCycle::new(&game, k, config.seed(), budget, positions.clone(), initial, active.clone());
        let mut now = 0u64;
        while let Some(round) = cycle.next_round(now, |mask| timing.predict_ns(mask)) {
            let agents = mask_agents(round.mask);
            let profile = cycle.profile().clone();
            let strategies: Vec<_> = agents
                .par_iter()
                .map(|&i| game.best_response(i, positions[i], &profile, cycle.stream_key(i, round.iteration)))
                .collect();
            let work: Vec<usize> = agents.iter().map(|&i| samples[i]).collect();
            let times = cost.reply_times_s(&work, p.horizon);
            let mut last = now;
            for ((&i, s), t) in agents.iter().zip(&strategies).zip(&times) {
                let stamp = now + ms_to_ns(t * 1e3);
                last = last.max(stamp);
                let us = u32::try_from(ms_to_ns(t * 1e3) / 1000).unwrap_or(u32::MAX);
                cycle.on_reply(i, k, round.iteration, &s.actions, us, stamp);
            }
            now = last.min(round.deadline_ns);
            cycle.expire(now);
        }
        let outcome = cycle.finish(now);
        for &(mask, ns) in &outcome.round_durations {
            timing.record(mask, ns);
        }
        positions = positions
            .iter()
            .zip(&outcome.profile.actions)
            .map(|(x, a)| {
                let a0 = a.first().copied().unwrap_or_else(Vector3::zeros);
                dynamics::step(*x, a0, period_s, p.speed_min_mps, p.speed_max_mps, game.scenario.floor_z_m)
            })
            .collect();
        states.push(positions.clone());
        run.iterations.push(outcome.iterations);
        run.stops.push(outcome.stop);
        run.ibr_time_s.push(now as f64 * 1e-9);
        run.late_rounds += outcome.late_rounds.iter().map(|&l| u64::from(l)).sum::<u64>();
        previous = Some(outcome.profile);
    }
    run.metrics = EpisodeMetrics::compute(&game.scenario, &states, period_s, p.safety_distance_m, p.goal_tolerance_m);
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn processor_sharing_frees_cores_for_the_slow() {
        let c = CostModel { round_overhead_s: 0.0, ..CostModel::default() };
        // 1e4 and 3e4 samples on 2 cores, one thread each: both run at 1 core; the small
        // one ends at 2.5 ms, the big one at 7.5 ms.
        let t = c.reply_times_s(&[10_000, 30_000], 10);
        assert!((t[0] - 0.0025).abs() < 1e-12 && (t[1] - 0.0075).abs() < 1e-12, "{t:?}");
        // with 2 threads, the big one takes both cores once the small one is done
        let c2 = CostModel { planner_threads: 2, ..c };
        let t = c2.reply_times_s(&[10_000, 30_000], 10);
        assert!((t[0] - 0.0025).abs() < 1e-12 && (t[1] - 0.005).abs() < 1e-12, "{t:?}");
    }

    #[test]
    fn a_tight_budget_plays_fewer_iterations() {
        let sets = |budget: &str| {
            ["scenario.agents=3", "game.samples=2000", "game.steps=3", "coordinator.iteration_deadline_ms=8"]
                .map(String::from)
                .into_iter()
                .chain([format!("coordinator.cycle_budget_ms={budget}")])
                .collect::<Vec<_>>()
        };
        let slow = CostModel { sample_steps_per_s: 4e6, ..CostModel::default() }; // 5 ms per best response
        let loose =
            simulate(&RunConfig::from_toml_str_with_sets("", "t", &sets("90")).expect("valid"), &slow).expect("runs");
        let tight =
            simulate(&RunConfig::from_toml_str_with_sets("", "t", &sets("12")).expect("valid"), &slow).expect("runs");
        assert!(tight.iterations_mean() < loose.iterations_mean(), "{tight:?} vs {loose:?}");
        assert!(tight.stops.iter().all(|s| *s == StopReason::BudgetExhausted || *s == StopReason::Converged));
        assert!(tight.ibr_time_s.iter().all(|t| *t <= 0.012 + 1e-9));
    }
}
