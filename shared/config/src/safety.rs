//! `[safety]`: when the bridge holds and lands a drone on its own.

use serde::{Deserialize, Serialize};

use crate::ConfigError;

/// `[safety]`: the timeouts of the bridge's per-drone safety state machine
/// (Flying → Hold → Landing → Landed, and Emergency; `docs/safety.md`).
///
/// Hold means: hover where the drone is, on its own estimate (Crazyswarm2: the
/// high-level `go_to` its current position; sim: hover with drift), nothing planned is
/// flown. A hold ends when its cause clears; a landing never does.
///
/// # Example
/// ```
/// let s = brswarm_config::SafetyConfig::default();
/// assert_eq!((s.mocap_hold_s, s.mocap_land_s), (0.3, 1.5));
/// assert_eq!(s.plan_land_s, 1.5);
/// assert_eq!(s.planner_land_s, 3.0);
/// assert!(s.validate().is_ok());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyConfig {
    /// `safety.mocap_hold_s`: a drone whose pose has not been fresh (tracked, not stale)
    /// for this long holds (s), > 0. When no `mocap/state` arrives at all, every drone
    /// holds after it (reason `mocap-silent`). Default 0.3 (3 frames at 10 Hz, 30 at
    /// 100 Hz).
    pub mocap_hold_s: f64,
    /// `safety.mocap_land_s`: ... and lands when it is still not fresh this long after the
    /// last fresh pose (s), > `mocap_hold_s`. Default 1.5.
    pub mocap_land_s: f64,
    /// `safety.plan_land_s`: a drone without a fresh plan (the coordinator silent, hung
    /// or dead; it holds after 3 cycle periods) lands this long after its last plan (s),
    /// greater than 3 / `coordinator.cycle_hz`. A plan whose snapshot has this drone's state invalid
    /// (`state_valid = false`) counts as no plan for it. Default 1.5.
    pub plan_land_s: f64,
    /// `safety.planner_land_s`: a drone whose planner failed (crashed, hung, silent for
    /// `coordinator.dead_after` cycles) holds, and lands this long after the failure
    /// unless the planner is back (s), > 0. Room for `launch.restart = "planners"`.
    /// Default 3.0.
    pub planner_land_s: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self { mocap_hold_s: 0.3, mocap_land_s: 1.5, plan_land_s: 1.5, planner_land_s: 3.0 }
    }
}

impl SafetyConfig {
    /// Checks every key of the section, naming the key, its value and why.
    /// `plan_land_s` against the cycle rate is checked with the whole config.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (key, v) in [
            ("safety.mocap_hold_s", self.mocap_hold_s),
            ("safety.mocap_land_s", self.mocap_land_s),
            ("safety.plan_land_s", self.plan_land_s),
            ("safety.planner_land_s", self.planner_land_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::invalid(key, format!("{v:?}"), "must be finite and > 0 (s)"));
            }
        }
        if self.mocap_land_s <= self.mocap_hold_s {
            return Err(ConfigError::invalid(
                "safety.mocap_land_s",
                format!("{:?}", self.mocap_land_s),
                format!("must be > safety.mocap_hold_s = {:?} (hold first, then land)", self.mocap_hold_s),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_each_bad_key_by_name() {
        for (set, key) in [
            (SafetyConfig { mocap_hold_s: 0.0, ..Default::default() }, "safety.mocap_hold_s"),
            (SafetyConfig { mocap_land_s: f64::NAN, ..Default::default() }, "safety.mocap_land_s"),
            (SafetyConfig { mocap_land_s: 0.2, ..Default::default() }, "safety.mocap_land_s"),
            (SafetyConfig { plan_land_s: -1.0, ..Default::default() }, "safety.plan_land_s"),
            (SafetyConfig { planner_land_s: f64::INFINITY, ..Default::default() }, "safety.planner_land_s"),
        ] {
            let e = set.validate().unwrap_err().to_string();
            assert!(e.starts_with(key), "{e}");
        }
    }
}
