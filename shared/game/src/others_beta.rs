//! How an agent models the other agents' rationality (`agent.<i>.others_beta`).
//!
//! The paper's IBR hands every agent the others' plans as they announce them
//! ([`OthersBeta::Announced`], the default). An agent may instead predict each other agent
//! itself, as that agent's best response to the current profile drawn from samples of
//! its own ([`Game::predict_others`]), at the other's true β ([`OthersBeta::Known`]) or at
//! the β it estimates online from the plans it sees ([`OthersBeta::Estimated`],
//! [`crate::beta_estimate`]). Known and estimated differ only in the β, so comparing them
//! isolates what not knowing β costs.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{BestResponseInput, Game, Profile, StreamKey};

/// Where an agent's picture of the other agents comes from. Config `agent.<i>.others_beta`
/// (`"announced"`, `"known"` or `"estimated"`). Default [`OthersBeta::Announced`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OthersBeta {
    /// The others' plans as they announce them (the paper's IBR). The default.
    #[default]
    Announced,
    /// Each other predicted by this agent as a best response at its true β (or its
    /// information budget).
    Known,
    /// Each other predicted by this agent as a best response at the β it estimates online.
    Estimated,
}

impl OthersBeta {
    /// The config spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Announced => "announced",
            Self::Known => "known",
            Self::Estimated => "estimated",
        }
    }

    /// Every mode, in config order.
    pub const ALL: [OthersBeta; 3] = [Self::Announced, Self::Known, Self::Estimated];
}

/// The rationality at which an agent predicts another.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Assumed {
    /// A rationality level β ≥ 0 (1/utility units).
    Beta(f64),
    /// An information budget K ≥ 0 (bits).
    Bits(f64),
}

/// What an agent predicting the others needs: where they are and how rational it takes
/// them to be, per agent id (its own entry is not used).
#[derive(Debug, Clone, Copy)]
pub struct OthersPrediction<'a> {
    /// Every agent's position at the cycle's start (m).
    pub positions: &'a [Vector3<f64>],
    /// Every agent's assumed rationality.
    pub assumed: &'a [Assumed],
}

/// Mixed into the run seed of a prediction's stream, so an agent's samples of another's
/// problem never repeat that agent's own.
pub const PREDICTION_SALT: u64 = 0x0DD5_BE7A_5EED_0001;

/// The stream agent `observer` draws its samples of agent `other`'s problem from, for the
/// best response keyed `key`.
pub fn prediction_key(key: StreamKey, observer: usize, other: usize) -> StreamKey {
    StreamKey {
        seed: key.seed ^ PREDICTION_SALT.wrapping_mul(observer as u64 + 1),
        agent: other as u32,
        cycle: key.cycle,
        iteration: key.iteration,
    }
}

impl Game {
    /// The profile as agent `observer` predicts it: every other agent's plan replaced by
    /// that agent's best response to `profile` at `prediction.assumed[j]`, from samples of
    /// the observer's own ([`prediction_key`], `params.others.samples` of them).
    pub fn predict_others(
        &self,
        observer: usize,
        profile: &Profile,
        key: StreamKey,
        prediction: &OthersPrediction<'_>,
    ) -> Profile {
        let n = profile.len();
        let samples = self.params.others.samples.max(1);
        let predicted: Vec<Option<Vec<Vector3<f64>>>> = (0..n)
            .into_par_iter()
            .map(|j| {
                let (Some(agent), Some(start), Some(assumed)) =
                    (self.scenario.agents.get(j), prediction.positions.get(j), prediction.assumed.get(j))
                else {
                    return None;
                };
                if j == observer {
                    return None;
                }
                let others = profile.others(j);
                let (beta, kl_bits) = match *assumed {
                    Assumed::Beta(b) => (b, None),
                    Assumed::Bits(k) => (0.0, Some(k)),
                };
                let s = self.sampler().best_response(&BestResponseInput {
                    start: *start,
                    goal: agent.goal,
                    beta,
                    kl_bits,
                    samples,
                    others: &others,
                    key: prediction_key(key, observer, j),
                    previous: &profile.actions[j],
                });
                Some(s.actions)
            })
            .collect();
        let mut out = profile.clone();
        for (j, actions) in predicted.into_iter().enumerate() {
            if let Some(a) = actions {
                out.set(j, prediction.positions[j], a, self.params.dt_s);
            }
        }
        out
    }
}
