//! The run summary JSON (`docs/architecture.md`, "Summary JSON", a contract), written by `sim`, `launch` and `analyze`.

use std::path::Path;

use anyhow::Context;
use brswarm_game::{EpisodeMetrics, Game};
use serde::{Deserialize, Serialize};

/// One agent's line of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentSummary {
    /// Agent id from 0.
    pub id: usize,
    /// Agent name (e.g. `cf1`).
    pub name: String,
    /// Rationality level β of the config (not played when `kl_bits_target` is given).
    pub beta: f64,
    /// The information budget K (bits) the agent played instead of a β, if any
    /// (`agent.<i>.kl_bits`, `game.kl_bits`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kl_bits_target: Option<f64>,
    /// Mean over the cycles of the β the agent's committed strategy played: its own, or
    /// the one its budget implied; `null` without a cycle.
    #[serde(default)]
    pub beta_played: Option<f64>,
    /// Mean over the cycles of KL(π̂ ‖ q) its committed strategy reached (bits); `null`
    /// without a cycle.
    #[serde(default)]
    pub kl_bits: Option<f64>,
    /// Samples per best response.
    pub samples: usize,
    /// Path length (m).
    pub travelled_m: f64,
    /// Arrived within the goal tolerance and stayed.
    pub reached_goal: bool,
    /// Time from which it stayed at the goal (s), `null` if it never did.
    pub time_to_goal_s: Option<f64>,
    /// Distance to the goal at the end (m).
    pub final_goal_error_m: f64,
    /// Smallest distance to any other agent (m).
    pub min_separation_m: f64,
    /// Smallest distance to any uncontrolled body (m); absent without `[[uncontrolled]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_separation_uncontrolled_m: Option<f64>,
    /// `launch` only: the coordinator's last status of the agent's planner (`ok`, `late`, `failed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<String>,
    /// `launch` only, for failed agents: what the drone did at the end, from mocap:
    /// `landed` (on the floor), `holding` (moved < 5 cm over the last second) or `moving`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_state: Option<String>,
    /// `launch` only: the drone's last state in the bridge's safety state machine
    /// (`flying`, `hold`, `landing`, `landed`, `emergency`; `docs/safety.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety_state: Option<String>,
    /// `launch` only: when the drone touched down (or its motors were cut), s from the
    /// start of the first cycle; `null` while it was not down.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landed_at_s: Option<f64>,
    /// `launch` only: why it got to that state (`run-end`, `operator`, `mocap-stale`,
    /// `mocap-silent`, `plan-stale`, `state-invalid`, `planner-failed`, `process-fault`,
    /// `link-lost`, `emergency`, `unexpected`, `mocap-frozen`, `pose-jump`,
    /// `pose-outside-fence`, `tracking-error`, `plan-far`, ...: every
    /// `brswarm_msgs::SafetyReason`; `none` while flying normally).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// `launch` only: how many times the bridge's separation filter made the drone brake
    /// (braking episodes; `docs/safety.md`, "The separation filter").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub separation_brakes: Option<u32>,
}

/// IBR statistics over the cycles of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IbrSummary {
    /// Mean IBR iterations per cycle.
    pub iterations_mean: f64,
    /// Fraction of cycles whose IBR stopped by convergence.
    pub converged_fraction: f64,
    /// Fraction of cycles whose IBR the cycle budget cut short (stop reason
    /// `budget-exhausted`: neither converged nor at `game.ibr_iterations`); 0 for `sim`.
    #[serde(default)]
    pub cut_by_budget_fraction: f64,
}

impl IbrSummary {
    /// The fraction of `stops` that are `budget-exhausted` (0 without cycles).
    ///
    /// # Example
    /// ```
    /// use brswarm::summary::IbrSummary;
    /// use brswarm_msgs::StopReason::{BudgetExhausted, Converged};
    /// assert_eq!(IbrSummary::cut_fraction(&[Some(Converged), Some(BudgetExhausted), None, Some(Converged)]), 0.25);
    /// assert_eq!(IbrSummary::cut_fraction(&[]), 0.0);
    /// ```
    pub fn cut_fraction(stops: &[Option<brswarm_msgs::StopReason>]) -> f64 {
        let cut = stops.iter().filter(|s| **s == Some(brswarm_msgs::StopReason::BudgetExhausted)).count();
        cut as f64 / stops.len().max(1) as f64
    }
}

/// Cycle timing of a live run (`null` for `sim`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingSummary {
    /// Median cycle wall time (ms).
    pub cycle_ms_p50: f64,
    /// 99th percentile cycle wall time (ms).
    pub cycle_ms_p99: f64,
    /// Planner replies that missed their iteration deadline, over the run.
    pub deadline_misses: u64,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

/// The summary of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// False when the run never started (no cycle was planned): then `agents` is empty and
    /// no metric was computed. Written only when false.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub started: bool,
    /// The config file the run was made from.
    pub config: String,
    /// Run seed.
    pub seed: u64,
    /// Executed steps.
    pub steps: usize,
    /// Step length (s).
    pub dt_s: f64,
    /// Per agent, in id order.
    pub agents: Vec<AgentSummary>,
    /// Smallest distance between any two agents (m).
    pub min_separation_m: f64,
    /// (step, pair) with centre distance below the safety distance.
    pub collisions: usize,
    /// `launch` with simulated drones: the smallest true centre distance of two drones
    /// in any `sim/truth` of the run (m; `min_separation_m` is the planners' view, at the
    /// cycles' snapshots).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_true_separation_m: Option<f64>,
    /// Smallest distance between any agent and any uncontrolled body at any step (m;
    /// `launch`: at the cycles' snapshots); absent without `[[uncontrolled]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_separation_uncontrolled_m: Option<f64>,
    /// (step, agent, body) with centre distance below the safety distance; absent without
    /// `[[uncontrolled]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncontrolled_violations: Option<usize>,
    /// (step, agent) with the agent's box inside an obstacle.
    pub obstacle_penetrations: usize,
    /// (step, agent) with the agent's box outside the workspace.
    pub bounds_violations: usize,
    /// Executed steps the obstacle shield cut short (`sim`; see `brswarm_game::shield`).
    #[serde(default)]
    pub shield_interventions: usize,
    /// IBR statistics.
    pub ibr: IbrSummary,
    /// Cycle timing, `null` for `sim`.
    pub timing: Option<TimingSummary>,
}

impl Summary {
    /// The summary of an episode of `game` given its metrics and per-cycle IBR statistics.
    pub fn new(
        config: &str,
        seed: u64,
        game: &Game,
        metrics: &EpisodeMetrics,
        ibr_iterations: &[usize],
        ibr_converged: &[bool],
        timing: Option<TimingSummary>,
    ) -> Self {
        let agents = game
            .scenario
            .agents
            .iter()
            .zip(&metrics.agents)
            .enumerate()
            .map(|(id, (a, m))| AgentSummary {
                id,
                name: a.name.clone(),
                beta: a.beta,
                kl_bits_target: a.kl_bits,
                beta_played: None,
                kl_bits: None,
                samples: a.samples,
                travelled_m: m.travelled_m,
                reached_goal: m.reached_goal,
                time_to_goal_s: m.time_to_goal_s,
                final_goal_error_m: m.final_goal_error_m,
                min_separation_m: m.min_separation_m,
                min_separation_uncontrolled_m: m.min_separation_uncontrolled_m,
                status: None,
                final_state: None,
                safety_state: None,
                landed_at_s: None,
                reason: None,
                separation_brakes: None,
            })
            .collect();
        let cycles = ibr_iterations.len().max(1) as f64;
        Self {
            started: true,
            config: config.to_string(),
            seed,
            steps: ibr_iterations.len(),
            dt_s: game.params.dt_s,
            agents,
            min_separation_m: metrics.min_separation_m,
            collisions: metrics.collisions,
            min_true_separation_m: None,
            min_separation_uncontrolled_m: metrics.min_separation_uncontrolled_m,
            uncontrolled_violations: metrics.min_separation_uncontrolled_m.map(|_| metrics.uncontrolled_violations),
            obstacle_penetrations: metrics.obstacle_penetrations,
            bounds_violations: metrics.bounds_violations,
            shield_interventions: 0,
            ibr: IbrSummary {
                iterations_mean: ibr_iterations.iter().sum::<usize>() as f64 / cycles,
                converged_fraction: ibr_converged.iter().filter(|c| **c).count() as f64 / cycles,
                cut_by_budget_fraction: 0.0,
            },
            timing,
        }
    }

    /// The summary of a run that never planned a cycle: no agents, no metrics.
    pub fn never_started(config: &str, seed: u64, dt_s: f64, timing: Option<TimingSummary>) -> Self {
        Self {
            started: false,
            config: config.to_string(),
            seed,
            steps: 0,
            dt_s,
            agents: Vec::new(),
            min_separation_m: 0.0,
            collisions: 0,
            min_true_separation_m: None,
            min_separation_uncontrolled_m: None,
            uncontrolled_violations: None,
            obstacle_penetrations: 0,
            bounds_violations: 0,
            shield_interventions: 0,
            ibr: IbrSummary { iterations_mean: 0.0, converged_fraction: 0.0, cut_by_budget_fraction: 0.0 },
            timing,
        }
    }

    /// Sets each agent's `beta_played` and `kl_bits` to the means over `cycles`, each a row
    /// per agent of the β its committed strategy played and the KL (bits) it reached.
    ///
    /// # Example
    /// ```
    /// # use brswarm::summary::Summary;
    /// # let mut s: Summary = serde_json::from_str(r#"{"config":"c","seed":1,"steps":2,"dt_s":0.2,"agents":[{"id":0,"name":"cf1","beta":0.1,"samples":100,"travelled_m":1.0,"reached_goal":true,"time_to_goal_s":1.0,"final_goal_error_m":0.0,"min_separation_m":1.0}],"min_separation_m":1.0,"collisions":0,"obstacle_penetrations":0,"bounds_violations":0,"ibr":{"iterations_mean":1.0,"converged_fraction":1.0},"timing":null}"#).unwrap();
    /// s.set_rationality(&[vec![[0.05, 3.0]], vec![[0.07, 3.2]]]);
    /// assert!((s.agents[0].beta_played.unwrap() - 0.06).abs() < 1e-12);
    /// assert!((s.agents[0].kl_bits.unwrap() - 3.1).abs() < 1e-12);
    /// ```
    pub fn set_rationality(&mut self, cycles: &[Vec<[f64; 2]>]) {
        for a in &mut self.agents {
            let rows: Vec<[f64; 2]> = cycles.iter().filter_map(|c| c.get(a.id).copied()).collect();
            let mean =
                |k: usize| (!rows.is_empty()).then(|| rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64);
            a.beta_played = mean(0);
            a.kl_bits = mean(1);
        }
    }

    /// True when every agent reached its goal.
    pub fn all_reached(&self) -> bool {
        self.agents.iter().all(|a| a.reached_goal)
    }

    /// Writes the summary as pretty JSON to `path`.
    pub fn write_json(&self, path: &Path) -> anyhow::Result<()> {
        let text = serde_json::to_string_pretty(self).context("encoding the summary")?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing the summary to {}", path.display()))
    }

    /// The per-agent table and the totals, as printed by the CLI.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        if !self.started {
            let _ = writeln!(s, "the run never started: no cycle was planned (nothing to summarise)");
            return s;
        }
        let safety = self.agents.iter().any(|a| a.safety_state.is_some());
        let _ = write!(
            s,
            "{:>3} {:<8} {:>9} {:>8} {:>7} {:>8} {:>10} {:>7} {:>9} {:>10} {:>9}",
            "id",
            "name",
            "beta",
            "beta play",
            "KL bits",
            "samples",
            "travel m",
            "reached",
            "t_goal s",
            "goal err m",
            "min sep m"
        );
        if safety {
            let _ = write!(s, "  {:<9} {:>8} {:>6} reason", "safety", "down at", "brakes");
        }
        s.push('\n');
        for a in &self.agents {
            let t = a.time_to_goal_s.map_or_else(|| "-".to_string(), |t| format!("{t:.1}"));
            // an agent on an information budget shows its K where the others show β
            let rationality = a.kl_bits_target.map_or_else(|| format!("{:.3}", a.beta), |k| format!("K={k}"));
            let played = a.beta_played.map_or_else(|| "-".to_string(), |b| format!("{b:.4}"));
            let kl = a.kl_bits.map_or_else(|| "-".to_string(), |k| format!("{k:.3}"));
            let _ = write!(
                s,
                "{:>3} {:<8} {:>9} {:>8} {:>7} {:>8} {:>10.3} {:>7} {:>9} {:>10.3} {:>9.3}",
                a.id,
                a.name,
                rationality,
                played,
                kl,
                a.samples,
                a.travelled_m,
                a.reached_goal,
                t,
                a.final_goal_error_m,
                a.min_separation_m
            );
            if safety {
                let down = a.landed_at_s.map_or_else(|| "-".to_string(), |t| format!("{t:.1} s"));
                let state = a.safety_state.as_deref().unwrap_or("-");
                let brakes = a.separation_brakes.map_or_else(|| "-".to_string(), |n| n.to_string());
                let _ = write!(s, "  {state:<9} {down:>8} {brakes:>6} {}", a.reason.as_deref().unwrap_or("-"));
            }
            s.push('\n');
        }
        let _ = writeln!(
            s,
            "min separation {:.3} m, collisions {}, obstacle penetrations {}, bounds violations {}, shield interventions {}, IBR iterations {:.2} (converged {:.0} %, cut by the budget {:.0} %)",
            self.min_separation_m,
            self.collisions,
            self.obstacle_penetrations,
            self.bounds_violations,
            self.shield_interventions,
            self.ibr.iterations_mean,
            100.0 * self.ibr.converged_fraction,
            100.0 * self.ibr.cut_by_budget_fraction
        );
        if let Some(d) = self.min_true_separation_m {
            let brakes: u32 = self.agents.iter().filter_map(|a| a.separation_brakes).sum();
            let _ = writeln!(s, "true min separation {d:.3} m (sim truth), separation filter brakes {brakes}");
        }
        if let (Some(d), Some(v)) = (self.min_separation_uncontrolled_m, self.uncontrolled_violations) {
            let _ = writeln!(s, "min distance to uncontrolled bodies {d:.3} m, below the safety distance {v} times");
        }
        if let Some(t) = &self.timing {
            let _ = writeln!(
                s,
                "cycle time p50 {:.1} ms, p99 {:.1} ms, deadline misses {}",
                t.cycle_ms_p50, t.cycle_ms_p99, t.deadline_misses
            );
        }
        s
    }
}
