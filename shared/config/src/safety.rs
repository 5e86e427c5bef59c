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
/// assert_eq!((s.tracking_error_m, s.tracking_error_s), (0.3, 1.0));
/// assert_eq!((s.fence_margin_m, s.plan_start_m), (0.1, 0.5));
/// assert_eq!((s.battery_land_v, s.battery_start_v, s.link_lost_s), (3.2, 3.8, 3.0));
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
    /// `safety.tracking_error_m`: a flying drone's fresh pose farther than this from its
    /// reference (the last streamed setpoint; holding: its hold point), m, > 0, ...
    /// Default 0.3: a simulated drone flown at the bridge's limits (1.5 m/s, 3 m/s², an
    /// about-turn every second) stays within 0.112 m of its streamed setpoints
    /// (`docs/safety.md`, "Mocap integrity"); 0.3 m is also smaller than the lab's 0.5 m
    /// boxes, so a drone that far off is in another's way.
    pub tracking_error_m: f64,
    /// `safety.tracking_error_s`: ... for this long without a pose within it holds, and
    /// lands 1.0 s (`FAULT_LAND_S`) later (reason `tracking-error`), s, > 0. Default 1.0:
    /// the longest a drone legitimately lags, braking from the speed limit onto a hold
    /// point (1.5 m/s at 3 m/s², 0.5 s), with margin.
    pub tracking_error_s: f64,
    /// `safety.fence_margin_m`: a flying drone's fresh pose outside the geofence (the
    /// workspace shrunk by half `scenario.agent_size_m`, which every setpoint is clamped
    /// into) by more than this holds at once and lands 1.0 s later (reason
    /// `pose-outside-fence`), m, ≥ 0. Default 0.1: setpoints never leave the fence, so a
    /// drone tracking them is outside only by its tracking error at a wall (a few cm).
    pub fence_margin_m: f64,
    /// `safety.plan_start_m`: a plan whose start for a drone (its first point less its
    /// first action's step, where the cycle planned from) is farther than this from the
    /// drone's reference at the plan's snapshot time is refused for that drone: counted
    /// as an error, the drone keeps its reference (and holds, then lands, by the plan rule
    /// with reason `plan-far`), m, > 0. Default 0.5: the plan starts at the drone's mocap
    /// pose, which the tracking rule keeps within `tracking_error_m` = 0.3 m of the
    /// reference; 0.2 m more for the pose's latency at the speed limit (a cycle's
    /// snapshot is up to ≈ 0.1 s old: 0.15 m).
    pub plan_start_m: f64,
    /// `safety.battery_land_v`: a drone whose reported battery voltage (Crazyswarm2's
    /// `/<name>/status`, `battery_voltage`, under load while it flies) is below this lands
    /// at once (reason `battery-low`), V, > 0. Default 3.2: the Crazyflie 2.1's 1-cell
    /// LiPo, where the firmware itself reports low power after 5 s below 3.2 V and shuts
    /// down (motors off: it falls) 5 s below 3.0 V (`DEFAULT_BAT_LOW_VOLTAGE`,
    /// `DEFAULT_BAT_CRITICAL_LOW_VOLTAGE`, docs/safety.md "Under the bridge"; nothing in
    /// the firmware lands). Landing at the firmware's own low mark leaves the 0.2 V to
    /// the cut-off for the descent (a landing from 2 m at 0.25 m/s is 8 s).
    pub battery_land_v: f64,
    /// `safety.battery_start_v`: `brswarm check` refuses a run while any robot's status
    /// shows its battery below this, V, > `battery_land_v`. Default 3.8: resting (motors
    /// off) voltage at ≈ 10 % charge on the firmware's `LiPoTypicalChargeCurve` (3.00 V
    /// at 0 %, 3.78 V at 10 %, 4.2 V full; docs/crazyflie-standin.md); below it the
    /// resting curve falls steeply and the ≈ 0.25 V sag under the motors takes a
    /// flight below `battery_land_v` within seconds.
    pub battery_start_v: f64,
    /// `safety.link_lost_s`: a robot whose status (`/<name>/status`) was seen once and
    /// then stops for this long lands (reason `status-lost`), s, > 0. Default 3.0: three
    /// periods of Crazyswarm2's default 1 Hz status, so one or two lost samples (a busy
    /// radio) do not land a drone. Backends without a status (sim) never trigger it.
    pub link_lost_s: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            mocap_hold_s: 0.3,
            mocap_land_s: 1.5,
            plan_land_s: 1.5,
            planner_land_s: 3.0,
            tracking_error_m: 0.3,
            tracking_error_s: 1.0,
            fence_margin_m: 0.1,
            plan_start_m: 0.5,
            battery_land_v: 3.2,
            battery_start_v: 3.8,
            link_lost_s: 3.0,
        }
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
            ("safety.tracking_error_s", self.tracking_error_s),
            ("safety.link_lost_s", self.link_lost_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::invalid(key, format!("{v:?}"), "must be finite and > 0 (s)"));
            }
        }
        for (key, v) in [("safety.tracking_error_m", self.tracking_error_m), ("safety.plan_start_m", self.plan_start_m)]
        {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::invalid(key, format!("{v:?}"), "must be finite and > 0 (m)"));
            }
        }
        if !(self.fence_margin_m.is_finite() && self.fence_margin_m >= 0.0) {
            return Err(ConfigError::invalid(
                "safety.fence_margin_m",
                format!("{:?}", self.fence_margin_m),
                "must be finite and >= 0 (m)",
            ));
        }
        if self.mocap_land_s <= self.mocap_hold_s {
            return Err(ConfigError::invalid(
                "safety.mocap_land_s",
                format!("{:?}", self.mocap_land_s),
                format!("must be > safety.mocap_hold_s = {:?} (hold first, then land)", self.mocap_hold_s),
            ));
        }
        for (key, v) in
            [("safety.battery_land_v", self.battery_land_v), ("safety.battery_start_v", self.battery_start_v)]
        {
            // a 1-cell LiPo: 4.2 V full; above it no reading can ever pass
            if !(v.is_finite() && v > 0.0 && v <= 4.2) {
                return Err(ConfigError::invalid(key, format!("{v:?}"), "must be in (0, 4.2] (V, a 1-cell LiPo)"));
            }
        }
        if self.battery_start_v <= self.battery_land_v {
            return Err(ConfigError::invalid(
                "safety.battery_start_v",
                format!("{:?}", self.battery_start_v),
                format!("must be > safety.battery_land_v = {:?} (a start above the landing mark)", self.battery_land_v),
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
            (SafetyConfig { tracking_error_m: 0.0, ..Default::default() }, "safety.tracking_error_m"),
            (SafetyConfig { tracking_error_s: -1.0, ..Default::default() }, "safety.tracking_error_s"),
            (SafetyConfig { fence_margin_m: -0.01, ..Default::default() }, "safety.fence_margin_m"),
            (SafetyConfig { plan_start_m: f64::NAN, ..Default::default() }, "safety.plan_start_m"),
            (SafetyConfig { link_lost_s: 0.0, ..Default::default() }, "safety.link_lost_s"),
            (SafetyConfig { battery_land_v: f64::NAN, ..Default::default() }, "safety.battery_land_v"),
            (SafetyConfig { battery_start_v: 5.0, ..Default::default() }, "safety.battery_start_v"),
            (SafetyConfig { battery_start_v: 3.1, ..Default::default() }, "safety.battery_start_v"),
        ] {
            let e = set.validate().unwrap_err().to_string();
            assert!(e.starts_with(key), "{e}");
        }
    }
}
