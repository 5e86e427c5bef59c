//! Uncontrolled bodies: a person or a hand-flown drone the mocap tracks, that nobody plans
//! for but every planner predicts and keeps clear of (`[[uncontrolled]]`).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::ScriptedPath;

/// How the planners predict an uncontrolled body over their horizon. Config
/// `uncontrolled.<n>.model`. Default [`UncontrolledModel::ConstantVelocity`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UncontrolledModel {
    /// Not predicted: the planners do not know it is there (for comparisons only; it is
    /// still tracked, recorded and measured).
    Ignored,
    /// It keeps its current velocity: position + v·dt·(k + 1) after step k. The default.
    #[default]
    ConstantVelocity,
    /// A bounded-rational agent of unknown goal and β: its goal among
    /// `candidate_goals_m` and its β on [`crate::beta_estimate::BetaGrid`] are inferred
    /// from its motion, and it is predicted as its best response to the agents' plans
    /// ([`crate::BodyPredictor`]).
    BoundedRational,
}

impl UncontrolledModel {
    /// The config spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Ignored => "ignored",
            Self::ConstantVelocity => "constant-velocity",
            Self::BoundedRational => "bounded-rational",
        }
    }

    /// Every model, in config order.
    pub const ALL: [UncontrolledModel; 3] = [Self::Ignored, Self::ConstantVelocity, Self::BoundedRational];
}

/// One uncontrolled body of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UncontrolledSpec {
    /// Its mocap rigid-body name (distinct from every agent's).
    pub name: String,
    /// How the planners predict it.
    pub model: UncontrolledModel,
    /// The goals it may be heading for (m), for [`UncontrolledModel::BoundedRational`];
    /// may be empty for the other models.
    pub candidate_goals_m: Vec<Vector3<f64>>,
    /// Where the simulation drives it (the sim mocap source and `brswarm sim`); `None`
    /// for a body only a real mocap system sees (it then stands at the origin offline).
    pub path: Option<ScriptedPath>,
}

impl UncontrolledSpec {
    /// Where the simulation has it at time `t_s` (s from the run's start; m).
    pub fn position_at(&self, t_s: f64) -> Vector3<f64> {
        self.path.as_ref().map_or_else(Vector3::zeros, |p| p.position_at(t_s))
    }
}
