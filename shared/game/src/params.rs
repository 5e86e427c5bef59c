//! Game parameters with the defaults of `docs/architecture.md`, "Defaults".

use serde::{Deserialize, Serialize};

use crate::beta_estimate::EstimateParams;
use crate::{IbrParams, Kernel, PriorParams, ProposalParams, RewardParams, Sampling};

/// Largest number of agents a game may have (the stack's fixed message capacity).
pub const MAX_AGENTS: usize = 16;
/// Largest planning horizon in steps (the stack's fixed message capacity).
pub const MAX_HORIZON: usize = 64;
/// Largest number of uncontrolled bodies of a game (the stack's fixed message capacity).
pub const MAX_UNCONTROLLED: usize = 4;

/// All numeric parameters of a game. Every field has the default of `docs/architecture.md`, "Defaults".
///
/// # Example
/// ```
/// let p = brswarm_game::GameParams::default();
/// assert_eq!(p.dt_s, 0.2);
/// assert_eq!(p.horizon, 10);
/// assert_eq!(p.steps, 80);
/// assert_eq!(p.speed_max_mps, 1.0);
/// assert_eq!(p.safety_distance_m, 0.25);
/// assert_eq!(p.goal_tolerance_m, 0.1);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GameParams {
    /// Time step of dynamics and plans (s). Default 0.2.
    pub dt_s: f64,
    /// Planning horizon H (steps). Default 10 (2 s).
    pub horizon: usize,
    /// Executed steps T of an episode. Default 80 (16 s).
    pub steps: usize,
    /// Minimum speed a_min (m/s), also the prior's lower speed. Default 0.
    pub speed_min_mps: f64,
    /// Maximum speed a_max (m/s), also the prior's upper speed. Default 1.
    pub speed_max_mps: f64,
    /// Centre distance below which two agents count as colliding (m). Default 0.25.
    pub safety_distance_m: f64,
    /// Distance to the goal within which an agent counts as arrived (m). Default 0.1.
    pub goal_tolerance_m: f64,
    /// The one-step reward.
    pub reward: RewardParams,
    /// The default policy q.
    pub prior: PriorParams,
    /// Iterated best response.
    pub ibr: IbrParams,
    /// How best-response samples are drawn from the prior. Default [`Sampling::Iid`].
    pub sampling: Sampling,
    /// The proposal the samples come from. Default the prior ([`ProposalParams::default`]).
    #[serde(default)]
    pub proposal: ProposalParams,
    /// The kernel path forced on every best response (`game.kernel`), or `None` for the
    /// widest this CPU runs ([`Kernel::detect`]). Default `None`.
    #[serde(default)]
    pub kernel: Option<Kernel>,
    /// How agents that predict the others themselves draw and estimate them
    /// (`[game.others]`, [`crate::beta_estimate`]). Default [`EstimateParams::default`].
    #[serde(default)]
    pub others: EstimateParams,
}

impl Default for GameParams {
    fn default() -> Self {
        Self {
            dt_s: 0.2,
            horizon: 10,
            steps: 80,
            speed_min_mps: 0.0,
            speed_max_mps: 1.0,
            safety_distance_m: 0.25,
            goal_tolerance_m: 0.1,
            reward: RewardParams::default(),
            prior: PriorParams::default(),
            ibr: IbrParams::default(),
            sampling: Sampling::Iid,
            proposal: ProposalParams::default(),
            kernel: None,
            others: EstimateParams::default(),
        }
    }
}
