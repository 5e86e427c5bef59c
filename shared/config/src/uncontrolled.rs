//! `[[uncontrolled]]`: bodies the mocap tracks that nobody plans for (a person, a
//! hand-flown drone) but every planner predicts and keeps clear of.

use brswarm_game::{ScriptedPath, UncontrolledModel, UncontrolledSpec};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::check::{finite3, non_negative, positive};

/// Most uncontrolled bodies a run may have (the stack's fixed message capacity).
pub const MAX_UNCONTROLLED: usize = brswarm_game::MAX_UNCONTROLLED;

fn default_speed() -> f64 {
    0.5
}

/// One `[[uncontrolled]]` entry. In keys it is `uncontrolled.<n>`, n from 0 in file order.
///
/// # Example
/// ```
/// let u: brswarm_config::UncontrolledConfig =
///     toml::from_str("name = \"person\"\npath_m = [[-2, -2, 0.3], [2, 2, 0.3]]").unwrap();
/// assert_eq!(u.model, brswarm_game::UncontrolledModel::ConstantVelocity);
/// assert_eq!((u.speed_mps, u.start_s), (0.5, 0.0));
/// assert!(u.candidate_goals_m.is_empty());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncontrolledConfig {
    /// `uncontrolled.<n>.name`: the body's mocap rigid-body name (NatNet, `/poses`), not
    /// an agent's and not another body's. Required.
    pub name: String,
    /// `uncontrolled.<n>.model`: how the planners predict it: `"constant-velocity"` (its
    /// current velocity held over the horizon), `"bounded-rational"` (a best response
    /// toward the most probable of `candidate_goals_m` at an estimated β, inferred from
    /// its motion) or `"ignored"` (not predicted: for comparisons). Default
    /// `"constant-velocity"`.
    #[serde(default)]
    pub model: UncontrolledModel,
    /// `uncontrolled.<n>.candidate_goals_m`: the goals `[x, y, z]` (m) a bounded-rational
    /// body may be heading for; at least one for that model. Default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub candidate_goals_m: Vec<[f64; 3]>,
    /// `uncontrolled.<n>.path_m`: the simulation's script, waypoints `[x, y, z]` (m)
    /// flown in order (one waypoint: the body stands there). `brswarm sim` and the sim
    /// mocap source drive the body on it; natnet, `/poses` and replay read the real
    /// body instead. Required (at least one waypoint).
    pub path_m: Vec<[f64; 3]>,
    /// `uncontrolled.<n>.speed_mps`: the speed along `path_m` (m/s), > 0. Default 0.5.
    #[serde(default = "default_speed")]
    pub speed_mps: f64,
    /// `uncontrolled.<n>.start_s`: when the body leaves its first waypoint (s from the
    /// run's start, the first cycle), ≥ 0. Default 0.
    #[serde(default)]
    pub start_s: f64,
}

impl UncontrolledConfig {
    /// Checks the entry as `uncontrolled.<n>`, naming the key, its value and why.
    pub fn validate(&self, n: usize) -> Result<(), ConfigError> {
        let key = |field: &str| format!("uncontrolled.{n}.{field}");
        if self.name.trim().is_empty() {
            return Err(ConfigError::invalid(key("name"), format!("{:?}", self.name), "must not be empty"));
        }
        if self.path_m.is_empty() {
            return Err(ConfigError::invalid(key("path_m"), "[]", "must give at least one waypoint [x, y, z]"));
        }
        for (k, p) in self.path_m.iter().enumerate() {
            finite3(&format!("{}.{k}", key("path_m")), p)?;
        }
        for (k, g) in self.candidate_goals_m.iter().enumerate() {
            finite3(&format!("{}.{k}", key("candidate_goals_m")), g)?;
        }
        if self.model == UncontrolledModel::BoundedRational && self.candidate_goals_m.is_empty() {
            return Err(ConfigError::invalid(
                key("candidate_goals_m"),
                "[]",
                "a \"bounded-rational\" body needs at least one candidate goal [x, y, z]",
            ));
        }
        positive(&key("speed_mps"), self.speed_mps)?;
        non_negative(&key("start_s"), self.start_s)
    }

    /// The body as the game takes it.
    pub fn spec(&self) -> UncontrolledSpec {
        UncontrolledSpec {
            name: self.name.clone(),
            model: self.model,
            candidate_goals_m: self.candidate_goals_m.iter().map(|g| Vector3::from(*g)).collect(),
            path: Some(ScriptedPath {
                waypoints_m: self.path_m.iter().map(|p| Vector3::from(*p)).collect(),
                speed_mps: self.speed_mps,
                start_s: self.start_s,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::{err, names, rejects_in};

    const ONE: &str = "[[uncontrolled]]\nname = \"person\"\npath_m = [[-2, -2, 0.3], [2, 2, 0.3]]\n";

    #[test]
    fn a_body_reaches_the_scenario() {
        let c = RunConfig::from_toml_str(
            &format!("{ONE}model = \"bounded-rational\"\ncandidate_goals_m = [[2, 2, 0.3]]\nspeed_mps = 0.8\n"),
            "ok",
        )
        .unwrap();
        let s = c.scenario();
        assert_eq!(s.uncontrolled.len(), 1);
        let b = &s.uncontrolled[0];
        assert_eq!(b.name, "person");
        assert_eq!(b.model, brswarm_game::UncontrolledModel::BoundedRational);
        assert_eq!(b.path.as_ref().unwrap().speed_mps, 0.8);
        // the effective config round-trips
        let text = c.to_toml_string().unwrap();
        assert_eq!(RunConfig::from_toml_str(&text, "again").unwrap(), c);
        // --set reaches a body's keys
        let c = RunConfig::from_toml_str_with_sets(ONE, "ok", &["uncontrolled.0.start_s=1.5".into()]).unwrap();
        assert_eq!(c.uncontrolled[0].start_s, 1.5);
    }

    #[test]
    fn bad_bodies_are_rejected_naming_the_key() {
        rejects_in("[[uncontrolled]]\npath_m = [[0, 0, 0]]\n", &[], "uncontrolled.0.name");
        rejects_in("[[uncontrolled]]\nname = \"p\"\n", &[], "uncontrolled.0.path_m");
        rejects_in("[[uncontrolled]]\nname = \"p\"\npath_m = []\n", &[], "uncontrolled.0.path_m");
        rejects_in("[[uncontrolled]]\nname = \"p\"\npath_m = [[0, 0]]\n", &[], "uncontrolled.0.path_m");
        rejects_in(ONE, &["uncontrolled.0.speed_mps=0"], "uncontrolled.0.speed_mps");
        rejects_in(ONE, &["uncontrolled.0.start_s=-1"], "uncontrolled.0.start_s");
        rejects_in(ONE, &["uncontrolled.0.model=\"bounded-rational\""], "uncontrolled.0.candidate_goals_m");
        rejects_in(ONE, &["uncontrolled.0.model=\"ballistic\""], "uncontrolled.0.model");
        rejects_in(ONE, &["uncontrolled.0.height=2"], "uncontrolled.0.height");
        rejects_in(
            &format!("{ONE}path_m = [[0, 0, inf]]\n").replace("path_m = [[-2, -2, 0.3], [2, 2, 0.3]]\n", ""),
            &[],
            "uncontrolled.0.path_m.0",
        );
        // names: not an agent's, not another body's
        let e = err(&ONE.replace("person", "cf2"), &[]);
        names(&e, "uncontrolled.0.name");
        assert!(e.to_string().contains("agent 1"), "{e}");
        let e = err(&format!("{ONE}{ONE}"), &[]);
        names(&e, "uncontrolled.1.name");
        let many = ONE.repeat(super::MAX_UNCONTROLLED + 1);
        names(&err(&many, &[]), "uncontrolled");
    }
}
