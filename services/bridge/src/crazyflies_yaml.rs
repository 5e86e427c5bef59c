//! Crazyswarm2's `crazyflies.yaml`: which robots exist, where they sit.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;

use crate::BackendError;

/// One robot of `crazyflies.yaml` (`robots.<name>`); other keys (`uri`, `type`, …) are
/// Crazyswarm2's business and ignored.
#[derive(Debug, Clone, PartialEq, Deserialize)]
struct RobotEntry {
    /// Crazyswarm2 reads `enabled` for every robot; a missing key counts as disabled.
    #[serde(default)]
    enabled: bool,
    #[serde(default)]
    initial_position: Option<Vec<f64>>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
struct File {
    #[serde(default)]
    robots: BTreeMap<String, Option<RobotEntry>>,
}

/// The enabled robots of a `crazyflies.yaml`: name → initial position (m, world frame;
/// where the drone sits before take-off).
///
/// # Example
/// ```
/// use brswarm_bridge::CrazyfliesYaml;
/// let yaml = "robots:\n  cf1:\n    enabled: true\n    uri: radio://0/80/2M/E7E7E7E701\n    initial_position: [-1.0, -1.5, 0.0]\n    type: cf21\n  cf9:\n    enabled: false\n    initial_position: [0, 0, 0]\n";
/// let robots = CrazyfliesYaml::parse(yaml, "crazyflies.yaml").unwrap();
/// assert_eq!(robots.names(), vec!["cf1"]);
/// assert_eq!(robots.initial_position("cf1").unwrap().x, -1.0);
/// assert!(robots.initial_position("cf9").is_none()); // disabled
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CrazyfliesYaml {
    enabled: BTreeMap<String, Vector3<f64>>,
}

fn bad(path: &str, why: String) -> BackendError {
    BackendError::CrazyfliesYaml { path: path.to_owned(), why }
}

impl CrazyfliesYaml {
    /// Reads and parses the file at `path`.
    pub fn load(path: &Path) -> Result<Self, BackendError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| bad(&shown, format!("cannot read it: {e}")))?;
        Self::parse(&text, &shown)
    }

    /// Parses `text` (`path` names it in errors).
    pub fn parse(text: &str, path: &str) -> Result<Self, BackendError> {
        let file: File = serde_yaml_ng::from_str(text).map_err(|e| {
            let at = e.location().map(|l| format!(" at line {}, column {}", l.line(), l.column())).unwrap_or_default();
            bad(path, format!("not a crazyflies.yaml{at}: {e}"))
        })?;
        let mut enabled = BTreeMap::new();
        for (name, entry) in file.robots {
            let Some(entry) = entry.filter(|e| e.enabled) else { continue };
            let p = entry
                .initial_position
                .ok_or_else(|| bad(path, format!("robots.{name}: enabled but has no initial_position")))?;
            if p.len() != 3 || !p.iter().all(|x| x.is_finite()) {
                return Err(bad(path, format!("robots.{name}.initial_position = {p:?}: expected [x, y, z] in metres")));
            }
            enabled.insert(name, Vector3::new(p[0], p[1], p[2]));
        }
        if enabled.is_empty() {
            return Err(bad(path, "no enabled robot under robots:".into()));
        }
        Ok(Self { enabled })
    }

    /// The enabled robots' names, sorted.
    pub fn names(&self) -> Vec<&str> {
        self.enabled.keys().map(String::as_str).collect()
    }

    /// The initial position of enabled robot `name`, m.
    pub fn initial_position(&self, name: &str) -> Option<Vector3<f64>> {
        self.enabled.get(name).copied()
    }

    /// The initial positions of `agents` (names, in agent order); errors naming the first
    /// agent that is not an enabled robot.
    pub fn for_agents(&self, agents: &[String], path: &str) -> Result<Vec<Vector3<f64>>, BackendError> {
        agents
            .iter()
            .enumerate()
            .map(|(i, name)| {
                self.initial_position(name).ok_or_else(|| {
                    bad(
                        path,
                        format!(
                            "agent {i} is named {name:?} but no enabled robot has that name (enabled: {}); \
                             agent names (agent.<i>.name) must be the robots' names",
                            self.names().join(", ")
                        ),
                    )
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_problem() {
        let e = CrazyfliesYaml::parse("robots: [1, 2", "x.yaml").unwrap_err().to_string();
        assert!(e.contains("x.yaml") && e.contains("line"), "{e}");
        let e = CrazyfliesYaml::parse("robots:\n  cf1:\n    enabled: true\n", "x.yaml").unwrap_err().to_string();
        assert!(e.contains("robots.cf1") && e.contains("initial_position"), "{e}");
        let e = CrazyfliesYaml::parse("robots:\n  cf1:\n    enabled: true\n    initial_position: [1, 2]\n", "x.yaml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("[x, y, z]"), "{e}");
        let e = CrazyfliesYaml::parse("robots:\n  cf1:\n    enabled: false\n", "x.yaml").unwrap_err().to_string();
        assert!(e.contains("no enabled robot"), "{e}");
        let y =
            CrazyfliesYaml::parse("robots:\n  cf1:\n    enabled: true\n    initial_position: [1, 2, 0]\n", "x.yaml")
                .unwrap();
        let e = y.for_agents(&["cf1".into(), "cf7".into()], "x.yaml").unwrap_err().to_string();
        assert!(e.contains("agent 1") && e.contains("\"cf7\"") && e.contains("enabled: cf1"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn never_panics_on_garbage(text in "\\PC{0,200}") {
            let _ = CrazyfliesYaml::parse(&text, "fuzz.yaml");
        }
    }
}
