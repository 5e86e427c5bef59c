//! Episode metrics: travelled distance, arrival, separation, collisions, penetrations.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::Scenario;

/// Per-agent outcome of an episode (the fields of the summary JSON, `docs/architecture.md`, "Summary JSON").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentMetrics {
    /// Path length of the executed trajectory (m).
    pub travelled_m: f64,
    /// True when the agent arrived within the goal tolerance and stayed there.
    pub reached_goal: bool,
    /// Time from which the agent stayed within the goal tolerance (s).
    pub time_to_goal_s: Option<f64>,
    /// Distance to the goal at the end (m).
    pub final_goal_error_m: f64,
    /// Smallest centre distance to any other agent over the episode (m).
    pub min_separation_m: f64,
    /// Smallest centre distance to any uncontrolled body over the episode (m); `None`
    /// without bodies ([`EpisodeMetrics::with_uncontrolled`]).
    #[serde(default)]
    pub min_separation_uncontrolled_m: Option<f64>,
}

/// Outcome of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// Per agent, in id order.
    pub agents: Vec<AgentMetrics>,
    /// Smallest centre distance between any two agents at any step (m).
    pub min_separation_m: f64,
    /// Number of (step, pair) with centre distance below the safety distance.
    pub collisions: usize,
    /// Number of (step, agent) where the agent's box intersects an obstacle.
    pub obstacle_penetrations: usize,
    /// Number of (step, agent) where the agent's box leaves the workspace bounds.
    pub bounds_violations: usize,
    /// `min_distance_per_step[t][i]`: agent i's distance to its nearest other at step t (m).
    pub min_distance_per_step: Vec<Vec<f64>>,
    /// Smallest centre distance between any agent and any uncontrolled body at any step
    /// (m); `None` without bodies.
    #[serde(default)]
    pub min_separation_uncontrolled_m: Option<f64>,
    /// Number of (step, agent, body) with centre distance below the safety distance.
    #[serde(default)]
    pub uncontrolled_violations: usize,
}

impl EpisodeMetrics {
    /// Metrics of the executed states `states[t][i]` (t = 0 is the start), sampled every `dt_s`.
    pub fn compute(
        scenario: &Scenario,
        states: &[Vec<Vector3<f64>>],
        dt_s: f64,
        safety_distance_m: f64,
        goal_tolerance_m: f64,
    ) -> Self {
        let n = scenario.len();
        let mut collisions = 0;
        let mut obstacle_penetrations = 0;
        let mut bounds_violations = 0;
        let mut min_distance_per_step = Vec::with_capacity(states.len());
        for s in states {
            let mut row = vec![f64::INFINITY; n];
            for i in 0..n {
                for j in i + 1..n {
                    let d = (s[i] - s[j]).norm();
                    row[i] = row[i].min(d);
                    row[j] = row[j].min(d);
                    if d < safety_distance_m {
                        collisions += 1;
                    }
                }
                if scenario.penetrated_obstacle(&s[i]).is_some() {
                    obstacle_penetrations += 1;
                }
                if !scenario.inside_bounds(&s[i]) {
                    bounds_violations += 1;
                }
            }
            min_distance_per_step.push(row);
        }
        let agents: Vec<AgentMetrics> = (0..n)
            .map(|i| {
                let goal = scenario.agents[i].goal;
                let travelled_m = states.windows(2).map(|w| (w[1][i] - w[0][i]).norm()).sum();
                let within: Vec<bool> = states.iter().map(|s| (s[i] - goal).norm() <= goal_tolerance_m).collect();
                let arrive = within.iter().rposition(|w| !w).map_or(0, |last_out| last_out + 1);
                let reached_goal = arrive < states.len();
                let final_goal_error_m = states.last().map_or(f64::NAN, |s| (s[i] - goal).norm());
                let min_separation_m = min_distance_per_step.iter().map(|r| r[i]).fold(f64::INFINITY, f64::min);
                AgentMetrics {
                    travelled_m,
                    reached_goal,
                    time_to_goal_s: reached_goal.then_some(arrive as f64 * dt_s),
                    final_goal_error_m,
                    min_separation_m,
                    min_separation_uncontrolled_m: None,
                }
            })
            .collect();
        let min_separation_m = agents.iter().map(|a| a.min_separation_m).fold(f64::INFINITY, f64::min);
        Self {
            agents,
            min_separation_m,
            collisions,
            obstacle_penetrations,
            bounds_violations,
            min_distance_per_step,
            min_separation_uncontrolled_m: None,
            uncontrolled_violations: 0,
        }
    }

    /// These metrics with the agents' distances to uncontrolled bodies: `states[t][i]` the
    /// agents' and `bodies[t][b]` the bodies' positions at the same times (m; the shorter
    /// of the two counts). Without bodies (every row empty) the figures stay `None` / 0.
    ///
    /// # Example
    /// ```
    /// use brswarm_game::{EpisodeMetrics, Scenario};
    /// use nalgebra::Vector3;
    /// let s = Scenario::swap(1, 2.0, 0.3, 0.1, 10);
    /// let states = vec![vec![Vector3::new(0.0, 0.0, 0.3)]; 2];
    /// let bodies = vec![vec![Vector3::new(1.0, 0.0, 0.3)], vec![Vector3::new(0.2, 0.0, 0.3)]];
    /// let m = EpisodeMetrics::compute(&s, &states, 0.2, 0.25, 0.1).with_uncontrolled(&states, &bodies, 0.25);
    /// assert!((m.min_separation_uncontrolled_m.unwrap() - 0.2).abs() < 1e-12);
    /// assert_eq!(m.uncontrolled_violations, 1);
    /// ```
    pub fn with_uncontrolled(
        mut self,
        states: &[Vec<Vector3<f64>>],
        bodies: &[Vec<Vector3<f64>>],
        safety_distance_m: f64,
    ) -> Self {
        if bodies.iter().all(Vec::is_empty) {
            return self;
        }
        let mut per_agent = vec![f64::INFINITY; self.agents.len()];
        for (s, b) in states.iter().zip(bodies) {
            for (i, p) in s.iter().enumerate().take(per_agent.len()) {
                for q in b {
                    let d = (p - q).norm();
                    per_agent[i] = per_agent[i].min(d);
                    self.uncontrolled_violations += usize::from(d < safety_distance_m);
                }
            }
        }
        for (a, d) in self.agents.iter_mut().zip(&per_agent) {
            a.min_separation_uncontrolled_m = Some(*d);
        }
        self.min_separation_uncontrolled_m = Some(per_agent.iter().copied().fold(f64::INFINITY, f64::min));
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn straight_flight_metrics() {
        let mut s = Scenario::swap(2, 2.0, 0.3, 0.1, 10);
        s.agents[1].goal = s.agents[1].start; // agent 1 stays put at its start
        let a0 = s.agents[0].start;
        let g0 = s.agents[0].goal;
        let states: Vec<Vec<Vector3<f64>>> = (0..=10)
            .map(|t| {
                let f = (t as f64 / 5.0).min(1.0);
                vec![a0 + (g0 - a0) * f, s.agents[1].start]
            })
            .collect();
        let m = EpisodeMetrics::compute(&s, &states, 0.2, 0.25, 0.1);
        assert!((m.agents[0].travelled_m - 2.0).abs() < 1e-9);
        assert!(m.agents[0].reached_goal);
        assert_eq!(m.agents[0].time_to_goal_s, Some(1.0));
        assert!(m.agents[1].reached_goal);
        assert_eq!(m.agents[1].time_to_goal_s, Some(0.0));
        // agent 0 ends on agent 1's start: collision at steps 5..=10
        assert_eq!(m.collisions, 6);
        assert!(m.min_separation_m < 1e-9);
    }
}
