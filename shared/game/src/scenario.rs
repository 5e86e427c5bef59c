//! The world the agents play in: agents, obstacles, workspace bounds and floor.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::{Aabb, AgentSpec, UncontrolledSpec};

/// Default altitude of the start circle of a swap (m): `docs/architecture.md`, "Defaults".
pub const DEFAULT_SWAP_ALTITUDE_M: f64 = 0.3;

/// Everything static about one game: the agents, the obstacles and the space.
///
/// # Example
/// ```
/// use brswarm_game::Scenario;
/// let s = Scenario::swap(6, 6.0, 0.3, 0.05, 20_000);
/// assert_eq!(s.agents.len(), 6);
/// // Every agent's goal is diametrically opposite its start: 6 m away.
/// let a = &s.agents[0];
/// assert!(((a.goal - a.start).norm() - 6.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// The agents, in id order.
    pub agents: Vec<AgentSpec>,
    /// Static obstacles (not inflated; the reward inflates them by half the agent size).
    pub obstacles: Vec<Aabb>,
    /// Workspace bounds for agent centres' boxes, if any.
    pub bounds: Option<Aabb>,
    /// Floor height (m); rollouts below it are penalised and executed positions are
    /// clipped to it. `None`: no floor. Default `Some(0.0)`.
    pub floor_z_m: Option<f64>,
    /// Edge length of an agent's cubic collision box (m). Default 0.125 (paper).
    pub agent_size_m: f64,
    /// Bodies nobody plans for but every agent predicts and keeps clear of
    /// ([`crate::uncontrolled`]). Default none.
    #[serde(default)]
    pub uncontrolled: Vec<UncontrolledSpec>,
}

impl Scenario {
    /// The paper's position swap: `n` agents evenly spaced on a horizontal circle of
    /// `diameter_m` at `altitude_m`, each flying to the diametrically opposite point.
    /// Agents are named `cf1..cfN`; all share `beta` and `samples`.
    pub fn swap(n: usize, diameter_m: f64, altitude_m: f64, beta: f64, samples: usize) -> Self {
        let r = diameter_m / 2.0;
        let agents = (0..n)
            .map(|i| {
                let phi = 2.0 * std::f64::consts::PI * i as f64 / n.max(1) as f64;
                let start = Vector3::new(r * phi.cos(), r * phi.sin(), altitude_m);
                let goal = Vector3::new(-start.x, -start.y, altitude_m);
                AgentSpec {
                    name: format!("cf{}", i + 1),
                    start,
                    goal,
                    beta,
                    samples,
                    kl_bits: None,
                    others_beta: Default::default(),
                }
            })
            .collect();
        Self {
            agents,
            obstacles: Vec::new(),
            bounds: None,
            floor_z_m: Some(0.0),
            agent_size_m: 0.125,
            uncontrolled: Vec::new(),
        }
    }

    /// Number of agents.
    pub fn len(&self) -> usize {
        self.agents.len()
    }

    /// True when there are no agents.
    pub fn is_empty(&self) -> bool {
        self.agents.is_empty()
    }

    /// The obstacle `p` penetrates (agent box of `agent_size_m` intersecting it), if any.
    pub fn penetrated_obstacle(&self, p: &Vector3<f64>) -> Option<usize> {
        let half = self.agent_size_m / 2.0;
        self.obstacles.iter().position(|o| o.inflated(half).contains_strictly(p))
    }

    /// The executed step `from → to` passed through the [obstacle shield](crate::shield):
    /// the end position, and whether the shield changed it.
    pub fn shield_step(&self, from: &Vector3<f64>, to: Vector3<f64>) -> (Vector3<f64>, bool) {
        if self.obstacles.is_empty() {
            return (to, false);
        }
        let half = self.agent_size_m / 2.0;
        let inflated: Vec<Aabb> = self.obstacles.iter().map(|o| o.inflated(half)).collect();
        match crate::shield::shield(*from, to, &inflated) {
            Some(q) => (q, true),
            None => (to, false),
        }
    }

    /// True when the agent box at `p` lies inside the workspace bounds (or there are none).
    pub fn inside_bounds(&self, p: &Vector3<f64>) -> bool {
        let half = self.agent_size_m / 2.0;
        self.bounds.is_none_or(|b| b.inflated(-half).contains(p))
    }
}
