//! Why the bridge moved a drone to its current safety state.

use crate::u8_enum::u8_enum;

u8_enum! {
    /// The cause of a safety transition ([`SafetyReport::reason`](crate::SafetyReport::reason),
    /// [`Control::reason`](crate::Control::reason)).
    pub enum SafetyReason {
        /// No cause: the initial state, or flying normally.
        None = 0 => "none",
        /// The scenario ended (the coordinator's `finished` plan, the launcher's `stop`).
        RunEnd = 1 => "run-end",
        /// The operator asked (ctrl-c, a `land` command).
        Operator = 2 => "operator",
        /// This drone's mocap pose is stale (`safety.mocap_hold_s`, `safety.mocap_land_s`).
        MocapStale = 3 => "mocap-stale",
        /// The whole mocap source is silent: no `mocap/state` at all.
        MocapSilent = 4 => "mocap-silent",
        /// No fresh plan: the coordinator is silent, hung or dead (`safety.plan_land_s`).
        PlanStale = 5 => "plan-stale",
        /// The coordinator planned from an invalid state of this drone (`state_valid = false`).
        StateInvalid = 6 => "state-invalid",
        /// This drone's planner failed (crashed, hung, or silent for `dead_after` cycles).
        PlannerFailed = 7 => "planner-failed",
        /// A process of the stack died or hung (the launcher's watchdog).
        ProcessFault = 8 => "process-fault",
        /// The drones' link failed (Crazyswarm2 server lost, a backend error).
        LinkLost = 9 => "link-lost",
        /// An emergency stop (second ctrl-c, `emergency` command).
        Emergency = 10 => "emergency",
        /// The drone came down without being told to.
        Unexpected = 11 => "unexpected",
        /// The bridge stopped streaming (died or hung) with drones not down: the standby
        /// lander (`brswarm-bridge --standby`) fenced it and took over their landing.
        BridgeLost = 12 => "bridge-lost",
        /// A `land` stayed unanswered after all the backend's attempts: sent again every
        /// `LAND_RETRY_S` (0.5 s) while the drone is not confirmed down.
        LandUnanswered = 13 => "land-unanswered",
        /// The landing's touch-down was not confirmed by mocap (on the floor and still):
        /// `land` sent again (state `landing`), or, past the bridge's limit, the drone's own
        /// emergency stop (state `emergency`).
        TouchdownUnconfirmed = 14 => "touchdown-unconfirmed",
        /// This drone's mocap pose stopped changing: bit-identical in `mocap.frozen_frames`
        /// consecutive frames of a real source (NatNet, `/poses`), so the mocap service
        /// published it stale (`safety.mocap_hold_s`, `safety.mocap_land_s`).
        MocapFrozen = 15 => "mocap-frozen",
        /// This drone's pose came back (re-acquired) farther from where it can be than its
        /// braking reach allows (a swap of two bodies, a ghost): rejected by the mocap
        /// service's gate or by the bridge's against the drone's own reference, so it is
        /// not fresh (`safety.mocap_hold_s`, `safety.mocap_land_s`).
        PoseJump = 16 => "pose-jump",
        /// This drone's pose is outside the geofence by more than `safety.fence_margin_m`:
        /// held at once, landed `FAULT_LAND_S` (1.0 s) later.
        PoseOutsideFence = 17 => "pose-outside-fence",
        /// This drone's pose stayed farther than `safety.tracking_error_m` from its
        /// reference for `safety.tracking_error_s`: held, landed `FAULT_LAND_S` (1.0 s) later.
        TrackingError = 18 => "tracking-error",
        /// Its plans started farther than `safety.plan_start_m` from the drone's reference:
        /// refused (the drone keeps its reference), so it holds, then lands, by the plan rule
        /// (`safety.plan_land_s`).
        PlanFar = 19 => "plan-far",
        /// The drone's battery (Crazyswarm2's `/<name>/status`) read below
        /// `safety.battery_land_v`: it lands at once.
        BatteryLow = 20 => "battery-low",
        /// The drone's status (`/<name>/status`), seen before, stopped for
        /// `safety.link_lost_s`: its radio link is gone or its Crazyflie is off; it lands.
        StatusLost = 21 => "status-lost",
    }
}
