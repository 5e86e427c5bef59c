//! The bridge core: plans, mocap and commands in; setpoints, high-level commands and
//! safety transitions out. No IPC.

use brswarm_msgs::{
    AgentStatus, BridgeSetpoints, Command, Control, MAX_AGENTS, MocapState, Plan, SafetyReason, SafetyReport,
    SafetyState,
};
use nalgebra::Vector3;

use crate::{
    AgentMode, Backend, BridgeError, BridgeParams, BridgeState, DronePhase, Envelope, FAULT_LAND_S, HoldReason,
    LAND_RETRY_S, MAX_RELANDS, Occupancy, PlanError, PlanTrack, Reference, SEPARATION_MARGIN_M, SeparationFilter,
    Setpoint, TOUCHDOWN_CONFIRM_S, TOUCHDOWN_LIMIT_S, Touchdown,
};
use brswarm_game::dynamics::reach_m;

/// One agent's bookkeeping.
#[derive(Debug, Clone)]
struct AgentSlot {
    mode: AgentMode,
    reference: Reference,
    /// When the last usable plan for the agent arrived, s.
    last_plan_s: Option<f64>,
    /// The last plan(s) since `last_plan_s` had this agent's state invalid.
    plan_state_invalid: bool,
    /// When this drone's pose was last fresh (tracked, not stale) in `mocap/state`, s.
    last_fresh_pose_s: Option<f64>,
    /// Since when its planner has been failed, s (`None`: not failed).
    failed_since_s: Option<f64>,
    /// Where the drone holds (valid in `Holding`), m.
    hold_m: Vector3<f64>,
    /// Setpoints with any clamp applied.
    clamps: u64,
    /// A `land` that failed is tried again at this time, s.
    land_retry_s: Option<f64>,
    /// What was streamed last (seeded when tracking starts, reset on hold and land).
    envelope: Envelope,
    /// Touch-down confirmation from this drone's mocap poses (restarted by each landing).
    touchdown: Touchdown,
    /// When the current landing began, s, and why.
    landing_since_s: Option<f64>,
    land_reason: SafetyReason,
    /// Lands sent again because mocap did not confirm the touch-down.
    relands: u32,
    /// Since when the backend has called the landing done without mocap confirming it, s.
    unconfirmed_since_s: Option<f64>,
    /// The failure of this drone's own emergency stop was reported.
    emergency_failure_seen: bool,
    /// Where the drone was last known to be without a fresh pose, m: its last streamed
    /// setpoint, hold point or hover point (the separation filter's fallback).
    known_m: Vector3<f64>,
    /// The velocity of its last fresh mocap pose, m/s.
    pose_velocity_m_s: Vector3<f64>,
    /// Mocap integrity (`docs/safety.md`, "Mocap integrity"), all set by `on_mocap`.
    integrity: PoseIntegrity,
}

/// One drone's mocap integrity: why its pose is not fresh, the re-acquisition gate, the
/// tracking-error run and a latched pose fault.
#[derive(Debug, Clone)]
struct PoseIntegrity {
    /// Why the pose is not fresh when it is not: `mocap-stale`, `mocap-frozen`, `pose-jump`.
    lost: SafetyReason,
    /// The last `mocap/state` had this drone stale (or none had it yet).
    was_stale: bool,
    /// Its poses are rejected until one agrees with its reference within the reach.
    gated: bool,
    /// Since when its fresh poses have been off its reference, s.
    off_since_s: Option<f64>,
    /// A pose fault (`pose-outside-fence`, `tracking-error`) and when: it holds, then lands.
    fault: Option<(SafetyReason, f64)>,
    /// The last plan(s) since `last_plan_s` started too far from its reference.
    plan_far: bool,
}

impl Default for PoseIntegrity {
    fn default() -> Self {
        Self {
            lost: SafetyReason::MocapStale,
            was_stale: true,
            gated: false,
            off_since_s: None,
            fault: None,
            plan_far: false,
        }
    }
}

/// The Crazyswarm bridge without the bus: turns each agent's plans into a smooth
/// reference ([`Reference`]), streams clamped setpoints to a [`Backend`], and runs every
/// drone's **safety state machine** (`docs/safety.md`): Flying → Hold → Landing → Landed,
/// and Emergency from anywhere. Every transition is recorded with its reason in the
/// [`SafetyReport`] ([`Bridge::safety`], published on `bridge/safety`).
///
/// Rules (`docs/architecture.md`, "The safety chain"):
/// - a plan (newer than the last one by its snapshot time) replans every agent whose
///   status is `Ok` or `Late`, whose state in the plan's snapshot is valid, whose drone is
///   flying with a fresh pose, and who is waiting, tracking, or holding for a cause that
///   has cleared; its points are clamped into the geofence first, and the join into it
///   respects `bridge.max_accel_mps2` where the plan allows;
/// - **plan lost**: an agent without a usable plan for [`BridgeParams::stale_after_s`]
///   holds where its reference is ([`Backend::hold`]; reason `plan-stale`, or
///   `state-invalid` when plans came but planned from an invalid state), and lands
///   [`BridgeParams::plan_land_s`] after its last usable plan;
/// - **mocap lost** (armed by the first `mocap/state`): a drone whose pose has not been
///   fresh for [`BridgeParams::mocap_hold_s`] holds (`mocap-stale`; `mocap-silent` when no
///   `mocap/state` came at all), and lands [`BridgeParams::mocap_land_s`] after its last
///   fresh pose;
/// - **mocap integrity** (`docs/safety.md`, "Mocap integrity"; [`Bridge::on_mocap`]): a
///   pose lost because the mocap service found its stream frozen or its re-acquisition
///   out of reach follows the mocap rule as `mocap-frozen` or `pose-jump`; so does a
///   re-acquired pose out of reach of the drone's reference (`pose-jump`); a pose
///   outside the fence (`pose-outside-fence`) or off the reference for
///   [`BridgeParams::tracking_error_s`] (`tracking-error`) holds the drone and lands it
///   [`FAULT_LAND_S`] later; a plan starting farther than [`BridgeParams::plan_start_m`]
///   from the drone's reference is refused for it (counted in [`Bridge::errors`]), and
///   plans refused so count as none for the plan rule (`plan-far`);
/// - **planner lost**: an agent whose status is `Failed` holds, and lands
///   [`BridgeParams::planner_land_s`] after the failure unless its planner is back;
/// - `Land` lands the addressed agents, `Stop` lands all, `Emergency` cuts every motor;
///   a landed (or cut) agent stays down. `Start` takes off drones that are on the floor
///   without having been told to land (the sim's drones start in the air). A `land` the
///   backend refuses, or that stays unanswered after the backend's attempts
///   ([`Backend::land_failed`]; reason `land-unanswered`), is sent again every
///   [`LAND_RETRY_S`];
/// - **landed means on the ground**: a landing drone is `Landed` once mocap confirms its
///   touch-down ([`Touchdown`]: on the floor and still), at the confirmation's time (the
///   report's touch-down time); a drone without a fresh pose (no mocap in the run, or its
///   pose lost) is `Landed` on the backend's word. A landing the backend calls done that
///   mocap does not confirm within [`TOUCHDOWN_CONFIRM_S`] is sent again
///   (`touchdown-unconfirmed`, at most [`MAX_RELANDS`] times); then, or when the drone is
///   not down [`TOUCHDOWN_LIMIT_S`] after its landing began, the drone gets its own
///   emergency stop ([`Backend::emergency_one`]; state `emergency`, reason
///   `touchdown-unconfirmed`), and a failed stop is reported ([`Bridge::take_events`],
///   [`Bridge::status_message`]).
///
/// Times are `CLOCK_MONOTONIC` ns (as in the messages), measured on a bridge clock
/// whose zero is `epoch_ns`.
///
/// # Example
/// ```
/// use brswarm_bridge::{AgentMode, Backend, Bridge, BridgeParams, SimBackend};
/// use brswarm_msgs::{BridgeSetpoints, Plan, SafetyReason, SafetyState};
/// let mut config = brswarm_config::RunConfig::default();
/// config.scenario.agents = 2;
/// config.bridge.sim_noise_m = 0.0;
/// let backend = SimBackend::from_config(&config).unwrap();
/// let mut bridge = Bridge::new(backend, BridgeParams::from_config(&config), 0).unwrap();
///
/// // A plan: agent 0 flies +y at 0.5 m/s from its start, agent 1 stays.
/// let mut plan = Plan { n_agents: 2, horizon: 10, snapshot_mono_ns: 1, ..Plan::ZERO };
/// for (i, start) in bridge.params().starts.clone().iter().enumerate() {
///     plan.state_valid[i] = true; // planned from a tracked pose
///     let v = if i == 0 { [0.0, 0.5, 0.0] } else { [0.0; 3] };
///     for k in 0..10 {
///         plan.actions[i].actions[k] = v;
///         let t = 0.2 * (k + 1) as f64;
///         plan.trajectories[i].points[k] = [start.x + v[0] * t, start.y + v[1] * t, start.z];
///     }
/// }
/// assert_eq!(bridge.on_plan(&plan, 1), 2);
/// assert_eq!(bridge.mode(0), Some(AgentMode::Tracking));
/// let mut out = BridgeSetpoints::ZERO;
/// for k in 1..=10 {
///     bridge.tick(k * 20_000_000, &mut out).unwrap(); // 0.2 s of 50 Hz setpoints
/// }
/// assert!(out.sent[0] && out.sent[1]);
/// assert!(out.velocity_m_s[0][1] > 0.1); // speeding up into the plan
/// for k in 11..=25 {
///     bridge.tick(k * 20_000_000, &mut out).unwrap(); // no new plan for 0.5 s
/// }
/// assert_eq!(bridge.mode(0).map(|m| m.as_str()), Some("holding"));
/// assert!(!out.sent[0]);
/// let report = bridge.safety();
/// assert_eq!(report.state(0), Ok(SafetyState::Hold));
/// assert_eq!(report.reason(0), Ok(SafetyReason::PlanStale));
/// for k in 26..=100 {
///     bridge.tick(k * 20_000_000, &mut out).unwrap(); // still nothing: 2 s in all
/// }
/// assert_eq!(bridge.safety().state(0), Ok(SafetyState::Landing));
/// ```
#[derive(Debug)]
pub struct Bridge<B: Backend> {
    backend: B,
    params: BridgeParams,
    epoch_ns: u64,
    agents: Vec<AgentSlot>,
    last_plan_ns: Option<u64>,
    /// When the last `mocap/state` arrived, s (`None`: mocap supervision not armed yet).
    last_mocap_s: Option<f64>,
    /// When the first `mocap/state` arrived, s (a drone never seen counts from then).
    mocap_armed_s: Option<f64>,
    safety: SafetyReport,
    cycle: u64,
    seq: u64,
    errors: u64,
    last_error: Option<String>,
    /// Escalation steps not yet handed out ([`Bridge::take_events`]).
    events: Vec<String>,
    /// Drones given their own emergency stop, and how many of those stops failed.
    escalated: usize,
    emergency_failures: usize,
    /// Why the backend's link was lost, once it was ([`Bridge::watch_link`]).
    link_lost: Option<String>,
    /// The separation filter over every drone's setpoints ([`SeparationFilter`]).
    separation: SeparationFilter,
}

impl<B: Backend> Bridge<B> {
    /// A bridge over `backend` whose clock starts at `epoch_ns` (`CLOCK_MONOTONIC`).
    /// Every agent waits at its start position.
    ///
    /// Errors when the backend's drones do not match `params.starts`.
    pub fn new(backend: B, params: BridgeParams, epoch_ns: u64) -> Result<Self, BridgeError> {
        if backend.agent_count() != params.starts.len() || params.starts.len() > MAX_AGENTS {
            return Err(BridgeError::AgentCount {
                backend: backend.name(),
                config: params.starts.len(),
                backend_agents: backend.agent_count(),
            });
        }
        let agents = params
            .starts
            .iter()
            .map(|s| AgentSlot {
                mode: AgentMode::Waiting,
                reference: Reference::hover(*s).with_join_accel_limit(params.limits.max_accel_mps2),
                last_plan_s: None,
                plan_state_invalid: false,
                last_fresh_pose_s: None,
                failed_since_s: None,
                hold_m: *s,
                clamps: 0,
                land_retry_s: None,
                envelope: Envelope::default(),
                touchdown: Touchdown::default(),
                landing_since_s: None,
                land_reason: SafetyReason::None,
                relands: 0,
                unconfirmed_since_s: None,
                emergency_failure_seen: false,
                known_m: *s,
                pose_velocity_m_s: Vector3::zeros(),
                integrity: PoseIntegrity::default(),
            })
            .collect();
        let separation = SeparationFilter::new(params.starts.len(), params.separation_m + SEPARATION_MARGIN_M);
        let safety = SafetyReport { n_agents: params.starts.len() as u32, ..SafetyReport::ZERO };
        Ok(Self {
            backend,
            params,
            epoch_ns,
            agents,
            last_plan_ns: None,
            last_mocap_s: None,
            mocap_armed_s: None,
            safety,
            cycle: 0,
            seq: 0,
            errors: 0,
            last_error: None,
            events: Vec::new(),
            escalated: 0,
            emergency_failures: 0,
            link_lost: None,
            separation,
        })
    }

    /// The backend.
    pub fn backend(&self) -> &B {
        &self.backend
    }

    /// The backend, mutably (tests, tools).
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }

    /// The parameters.
    pub fn params(&self) -> &BridgeParams {
        &self.params
    }

    /// Number of agents.
    pub fn agent_count(&self) -> usize {
        self.agents.len()
    }

    /// The cycle of the last accepted plan (0 before the first).
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// Bad inputs so far (unusable plan parts, unknown commands, agent-count mismatches,
    /// refused backend commands).
    pub fn errors(&self) -> u64 {
        self.errors
    }

    /// The last bad input, as text.
    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    /// The mode of `agent`.
    pub fn mode(&self, agent: usize) -> Option<AgentMode> {
        self.agents.get(agent).map(|a| a.mode)
    }

    /// The reference of `agent`.
    pub fn reference(&self, agent: usize) -> Option<&Reference> {
        self.agents.get(agent).map(|a| &a.reference)
    }

    /// Setpoints of `agent` that needed any clamp so far (0 for an unknown agent).
    pub fn clamp_count(&self, agent: usize) -> u64 {
        self.agents.get(agent).map_or(0, |a| a.clamps)
    }

    /// Every drone's safety state, the reason of its last transition, and since when
    /// (`header` unset). `changed` has the bits of the drones that moved since the last
    /// [`Bridge::take_safety`].
    pub fn safety(&self) -> &SafetyReport {
        &self.safety
    }

    /// The safety report, clearing its `changed` bits and counting it in `seq` (the
    /// service publishes it).
    pub fn take_safety(&mut self) -> SafetyReport {
        let out = self.safety;
        self.safety.changed = 0;
        self.safety.seq += 1;
        out
    }

    /// Bridge-clock seconds of a `CLOCK_MONOTONIC` time.
    pub fn time_s(&self, mono_ns: u64) -> f64 {
        (i128::from(mono_ns) - i128::from(self.epoch_ns)) as f64 * 1e-9
    }

    fn mono_ns(&self, time_s: f64) -> u64 {
        (self.epoch_ns as f64 + time_s * 1e9).max(0.0) as u64
    }

    /// Takes a `mocap/state` that arrived at `now_ns`: arms mocap supervision, notes
    /// which drones' poses are fresh (valid and not stale, and not rejected by the gate
    /// below), feeds those poses to the touch-down confirmation ([`Touchdown`]) and hands
    /// them, only them, to the backend for the drones' own estimators
    /// ([`Backend::mocap_poses`]: Crazyswarm2's `/poses` when the bridge reads NatNet
    /// itself).
    ///
    /// Mocap integrity (`docs/safety.md`, "Mocap integrity"), for a drone the bridge
    /// commands (tracking or holding, airborne):
    /// - a pose **re-acquired** (stale before) is accepted only within
    ///   [`BridgeParams::tracking_error_m`] + the braking reach ([`reach_m`] from rest at
    ///   `bridge.max_speed_mps`, `bridge.max_accel_mps2` over the time since its last
    ///   accepted pose) of its reference; until one is, its poses are not fresh
    ///   (`pose-jump`), and a landing drone's never are again (it lands on the backend's
    ///   word);
    /// - a fresh pose outside the geofence by more than [`BridgeParams::fence_margin_m`]
    ///   is a fault (`pose-outside-fence`), and so are fresh poses off the reference by
    ///   more than [`BridgeParams::tracking_error_m`] for
    ///   [`BridgeParams::tracking_error_s`] (`tracking-error`): held, landed
    ///   [`FAULT_LAND_S`] later;
    /// - a pose not fresh is lost for the mocap service's reason: `mocap-frozen` or
    ///   `pose-jump` by its [`MocapState::integrity`] bits, else `mocap-stale`.
    pub fn on_mocap(&mut self, state: &MocapState, now_ns: u64) {
        let now_s = self.time_s(now_ns);
        self.last_mocap_s = Some(now_s);
        self.mocap_armed_s.get_or_insert(now_s);
        let floor = self.params.floor_z_m;
        // the frame with only the poses this bridge accepts as fresh, for the drones' own
        // estimators: a pose the gate below rejects (a swap, a ghost) never reaches one
        let mut fresh = MocapState { valid: [false; MAX_AGENTS], ..*state };
        for agent in 0..state.agent_count().min(self.agents.len()) {
            let commanded = self.commanded_m(agent, now_s);
            let p = &self.params;
            let since = self.agents[agent].last_fresh_pose_s.or(self.mocap_armed_s).unwrap_or(now_s);
            let reach =
                p.tracking_error_m + reach_m(0.0, p.limits.max_speed_mps, p.limits.max_accel_mps2, now_s - since);
            let (fence, margin) = (p.limits.geofence, p.fence_margin_m);
            let (track_m, track_s) = (p.tracking_error_m, p.tracking_error_s);
            let landing = self.agents[agent].mode == AgentMode::Landing;
            let slot = &mut self.agents[agent];
            let it = &mut slot.integrity;
            if !state.valid[agent] || state.stale[agent] {
                let bits = state.integrity[agent];
                it.lost = if bits & MocapState::INTEGRITY_FROZEN != 0 {
                    SafetyReason::MocapFrozen
                } else if bits & MocapState::INTEGRITY_JUMP != 0 {
                    SafetyReason::PoseJump
                } else if it.gated {
                    it.lost // still rejected by the bridge's gate
                } else {
                    SafetyReason::MocapStale
                };
                it.was_stale |= state.stale[agent];
                continue;
            }
            let pose = Vector3::from(state.position_m[agent]);
            if std::mem::take(&mut it.was_stale) && commanded.is_some() {
                it.gated = true;
            }
            if it.gated {
                match commanded {
                    Some(c) if (pose - c).norm() <= reach => it.gated = false,
                    Some(_) => {
                        it.lost = SafetyReason::PoseJump;
                        continue;
                    }
                    None if landing => continue,
                    None => it.gated = false,
                }
            }
            it.lost = SafetyReason::MocapStale;
            fresh.valid[agent] = true;
            slot.last_fresh_pose_s = Some(now_s);
            slot.pose_velocity_m_s = Vector3::from(state.velocity_m_s[agent]);
            slot.touchdown.on_pose(pose, floor, now_s);
            let Some(c) = commanded else {
                it.off_since_s = None;
                continue;
            };
            if it.fault.is_some() {
                continue;
            }
            if (pose - fence.clamp(&pose)).norm() > margin {
                it.fault = Some((SafetyReason::PoseOutsideFence, now_s));
            } else if (pose - c).norm() > track_m {
                let off = *it.off_since_s.get_or_insert(now_s);
                if now_s - off >= track_s {
                    it.fault = Some((SafetyReason::TrackingError, now_s));
                }
            } else {
                it.off_since_s = None;
            }
        }
        if let Err(e) = self.backend.mocap_poses(&fresh) {
            self.note_error(e.to_string());
        }
    }

    /// Where the bridge has `agent` now, m, when it commands it (tracking: the last
    /// streamed setpoint, else its reference; holding: its hold point), airborne; `None`
    /// otherwise (waiting for its first plan, taking off, landing, down).
    fn commanded_m(&self, agent: usize, now_s: f64) -> Option<Vector3<f64>> {
        let slot = &self.agents[agent];
        if self.backend.phase(agent) != DronePhase::Flying {
            return None;
        }
        match slot.mode {
            AgentMode::Tracking => {
                Some(slot.envelope.last().map_or_else(|| slot.reference.sample(now_s).position_m, |s| s.position_m))
            }
            AgentMode::Holding { .. } => Some(slot.hold_m),
            _ => None,
        }
    }

    /// True when `agent`'s mocap pose was fresh within `safety.mocap_hold_s` of `now_s`.
    fn pose_fresh(&self, agent: usize, now_s: f64) -> bool {
        self.agents[agent].last_fresh_pose_s.is_some_and(|t| now_s - t <= self.params.mocap_hold_s)
    }

    /// Takes over the states a previous bridge reported (the standby lander): every
    /// drone `report` has down (`landed`, `emergency`) is down here too, with its
    /// reason, since and touch-down time, and is never commanded. Returns those agents.
    pub fn adopt_down(&mut self, report: &SafetyReport) -> Vec<usize> {
        let mut down = Vec::new();
        for agent in 0..self.agents.len().min(report.agent_count()) {
            let mode = match report.state(agent) {
                Ok(SafetyState::Landed) => AgentMode::Landed,
                Ok(SafetyState::Emergency) => AgentMode::Emergency,
                _ => continue,
            };
            self.agents[agent].mode = mode;
            let reason = report.reason(agent).unwrap_or(SafetyReason::None);
            self.safety.set(agent, mode.safety_state(), reason, report.since_mono_ns[agent]);
            self.safety.landed_mono_ns[agent] = report.landed_mono_ns[agent];
            down.push(agent);
        }
        down
    }

    /// Moves the escalation steps since the last call (a `land` unanswered and sent
    /// again, a touch-down not confirmed, a drone's own emergency stop and its failure)
    /// into `out`, one line each, oldest first.
    pub fn take_events(&mut self, out: &mut Vec<String>) {
        out.append(&mut self.events);
    }

    /// Why `agent` cannot be flown on a plan now, if it cannot (mocap or planner lost).
    /// A pose fault (outside the fence, off its reference) blocks for good: the drone
    /// lands [`FAULT_LAND_S`] after it.
    fn blocking_cause(&self, agent: usize, now_s: f64) -> Option<HoldReason> {
        let slot = &self.agents[agent];
        if let Some((reason, _)) = slot.integrity.fault {
            return HoldReason::of_pose(reason);
        }
        if let Some(armed) = self.last_mocap_s {
            if now_s - armed > self.params.mocap_hold_s {
                return Some(HoldReason::MocapSilent);
            }
            let fresh = slot.last_fresh_pose_s.unwrap_or(f64::NEG_INFINITY);
            if now_s - fresh > self.params.mocap_hold_s {
                return Some(HoldReason::of_pose(slot.integrity.lost).unwrap_or(HoldReason::MocapStale));
            }
        }
        slot.failed_since_s.map(|_| HoldReason::Failed)
    }

    /// Takes a plan that arrived at `now_ns`. Returns how many agents' references it
    /// updated. Unusable parts are counted in [`Bridge::errors`], never fatal.
    pub fn on_plan(&mut self, plan: &Plan, now_ns: u64) -> usize {
        let plan_ns = [plan.snapshot_mono_ns, plan.header.mono_ns].into_iter().find(|t| *t != 0).unwrap_or(now_ns);
        if self.last_plan_ns.is_some_and(|last| plan_ns <= last) {
            return 0; // a duplicate or an older plan
        }
        self.last_plan_ns = Some(plan_ns);
        self.cycle = plan.header.cycle;
        let now_s = self.time_s(now_ns);
        let t0_s = self.time_s(plan_ns);
        if plan.agent_count() != self.agents.len() {
            self.note_error(format!("plan has {} agents, the bridge {}", plan.n_agents, self.agents.len()));
        }
        let mut updated = 0;
        for agent in 0..plan.agent_count().min(self.agents.len()) {
            let status = match plan.status(agent) {
                Ok(s) => s,
                Err(e) => {
                    self.note_error(PlanError::UnknownStatus { agent, value: e.value }.to_string());
                    continue;
                }
            };
            if self.agents[agent].mode.is_down_or_going_down() {
                continue;
            }
            match status {
                AgentStatus::Failed => {
                    let slot = &mut self.agents[agent];
                    slot.failed_since_s.get_or_insert(now_s);
                    continue;
                }
                AgentStatus::Ok | AgentStatus::Late => self.agents[agent].failed_since_s = None,
            }
            if !plan.state_valid[agent] {
                self.agents[agent].plan_state_invalid = true;
                continue;
            }
            // A drone still on the floor (or taking off) waits for its take-off first.
            if self.backend.phase(agent) != DronePhase::Flying || self.blocking_cause(agent, now_s).is_some() {
                continue;
            }
            if plan.horizon_steps() > 0
                && let Some(far_m) = self.plan_start_off_m(plan, agent, t0_s)
                && far_m > self.params.plan_start_m
            {
                self.agents[agent].integrity.plan_far = true;
                let bound = self.params.plan_start_m;
                self.note_error(format!(
                    "plan of cycle {} refused for drone {agent}: it starts {far_m:.2} m from the drone's reference \
                     (safety.plan_start_m = {bound} m)",
                    plan.header.cycle
                ));
                continue;
            }
            match PlanTrack::from_plan(plan, agent, self.params.dt_s, t0_s) {
                Ok(mut track) => {
                    let limits = self.params.limits;
                    // Plan points outside the fence are moved onto it, so the
                    // reference itself slows down and stops at the fence.
                    track.points.iter_mut().for_each(|p| *p = limits.geofence.clamp(p));
                    let slot = &mut self.agents[agent];
                    let tracking = slot.mode == AgentMode::Tracking;
                    let start = slot.envelope.replan_start(&limits, tracking, &slot.reference.sample(now_s), now_s);
                    slot.reference.replan_from(now_s, start, &track, self.params.blend_s);
                    slot.last_plan_s = Some(now_s);
                    slot.plan_state_invalid = false;
                    slot.integrity.plan_far = false;
                    let resumed = matches!(slot.mode, AgentMode::Holding { .. });
                    slot.mode = AgentMode::Tracking;
                    if resumed {
                        self.record(agent, SafetyReason::None, now_s);
                    }
                    updated += 1;
                }
                Err(e) => self.note_error(e.to_string()),
            }
        }
        updated
    }

    /// How far `agent`'s part of `plan` starts from the drone's reference, m: where the
    /// cycle planned from (the first point less the first action's step, `game.dt_s`)
    /// against where the bridge had the drone at the plan's time `t0_s` (its last
    /// streamed setpoint, hold point, or reference). `None` when the plan's numbers are
    /// not finite (the plan's own check refuses those).
    fn plan_start_off_m(&self, plan: &Plan, agent: usize, t0_s: f64) -> Option<f64> {
        let first = Vector3::from(*plan.trajectories[agent].points.first()?);
        let action = Vector3::from(*plan.actions[agent].actions.first()?);
        let start = first - action * self.params.dt_s;
        let here =
            self.commanded_m(agent, t0_s).unwrap_or_else(|| self.agents[agent].reference.sample(t0_s).position_m);
        let off = (start - here).norm();
        off.is_finite().then_some(off)
    }

    /// Takes a `control` command at `now_ns`: `Land` lands the addressed agents, `Stop`
    /// lands every agent, `Emergency` cuts every motor, `Start` takes off drones on the
    /// floor that were not told to land. The command's reason (default `operator` for
    /// `Land`, `run-end` for `Stop`) is recorded with each transition.
    pub fn on_control(&mut self, control: &Control, now_ns: u64) -> Result<(), BridgeError> {
        let reason = control.reason().unwrap_or(SafetyReason::None);
        let or = |default| if reason == SafetyReason::None { default } else { reason };
        let now_s = self.time_s(now_ns);
        match control.command() {
            Ok(Command::Land) => {
                for agent in 0..self.agents.len() {
                    if control.addresses(agent) {
                        self.land(agent, or(SafetyReason::Operator), now_s);
                    }
                }
            }
            Ok(Command::Stop) => self.land_all(or(SafetyReason::RunEnd), now_s),
            Ok(Command::Emergency) => self.emergency(now_s)?,
            Ok(Command::Start) => self.take_off_waiting()?,
            Err(e) => self.note_error(e.to_string()),
        }
        Ok(())
    }

    /// Takes off every drone that is on the floor without having been told to land
    /// (waiting agents), to `bridge.takeoff_height_m`.
    pub fn take_off_waiting(&mut self) -> Result<(), BridgeError> {
        for agent in 0..self.agents.len() {
            if self.agents[agent].mode == AgentMode::Waiting && self.backend.phase(agent) == DronePhase::Landed {
                self.backend.takeoff(agent, self.params.takeoff_height_m)?;
            }
        }
        Ok(())
    }

    /// Lands `agent` for `reason` at `now_s` (bridge clock; no effect when it is landing,
    /// landed or cut, or unknown). A backend that refuses the landing is counted in
    /// [`Bridge::errors`] and asked again every [`LAND_RETRY_S`].
    pub fn land(&mut self, agent: usize, reason: SafetyReason, now_s: f64) {
        let Some(slot) = self.agents.get_mut(agent) else { return };
        if slot.mode.is_down_or_going_down() {
            return;
        }
        slot.mode = AgentMode::Landing;
        slot.envelope.reset();
        slot.touchdown.restart();
        slot.landing_since_s = Some(now_s);
        slot.land_reason = reason;
        slot.relands = 0;
        slot.unconfirmed_since_s = None;
        self.record(agent, reason, now_s);
        self.try_land(agent, now_s);
    }

    fn try_land(&mut self, agent: usize, now_s: f64) {
        match self.backend.land(agent) {
            Ok(()) => self.agents[agent].land_retry_s = None,
            Err(e) => {
                self.agents[agent].land_retry_s = Some(now_s + LAND_RETRY_S);
                self.note_error(format!("landing drone {agent}: {e}"));
            }
        }
    }

    /// Lands every agent for `reason` at `now_s` (bridge clock).
    pub fn land_all(&mut self, reason: SafetyReason, now_s: f64) {
        for agent in 0..self.agents.len() {
            self.land(agent, reason, now_s);
        }
    }

    /// Emergency stop at `now_s`: the backend cuts every motor (they fall); every agent
    /// is `Emergency` and stays down. The backend's error is returned (after the modes
    /// changed: nothing is flown any more either way).
    pub fn emergency(&mut self, now_s: f64) -> Result<(), BridgeError> {
        for agent in 0..self.agents.len() {
            if !matches!(self.agents[agent].mode, AgentMode::Landed | AgentMode::Emergency) {
                self.agents[agent].mode = AgentMode::Emergency;
                self.record(agent, SafetyReason::Emergency, now_s);
            }
        }
        self.backend.emergency()?;
        Ok(())
    }

    /// The `link-lost` rule (docs/safety.md): the first time the backend says its link to
    /// the drones is lost ([`crate::BackendLink::lost`]), every drone lands at once (reason
    /// `link-lost`); returns why, that once, for the caller to report. `None` after.
    pub fn watch_link(&mut self, now_ns: u64) -> Option<String> {
        if self.link_lost.is_some() {
            return None;
        }
        let why = self.backend.link().lost?;
        self.land_all(SafetyReason::LinkLost, self.time_s(now_ns));
        self.link_lost = Some(why.clone());
        Some(why)
    }

    /// Why the link was lost, if it was.
    pub fn link_lost(&self) -> Option<&str> {
        self.link_lost.as_deref()
    }

    /// Advances the backend to `now_ns` and applies time-driven transitions (stale plans,
    /// lost mocap, failed planners, landings completed).
    pub fn poll(&mut self, now_ns: u64) -> Result<(), BridgeError> {
        let now_s = self.time_s(now_ns);
        self.backend.poll(now_s)?;
        self.update_modes(now_s);
        Ok(())
    }

    /// One setpoint period at `now_ns`: applies transitions, samples every tracking
    /// agent's reference, clamps it ([`Envelope`](crate::Envelope)), passes every drone's
    /// step through the [separation filter](SeparationFilter) (a drone that would close in
    /// on another below `game.safety_distance_m` + [`SEPARATION_MARGIN_M`] brakes instead:
    /// `CLAMP_SEPARATION`), streams it, and writes what was sent into `out` (everything but
    /// `header`; `seq` counts ticks). Holding agents report their hold point with
    /// `sent = false`.
    pub fn tick(&mut self, now_ns: u64, out: &mut BridgeSetpoints) -> Result<(), BridgeError> {
        let now_s = self.time_s(now_ns);
        self.update_modes(now_s);
        let header = out.header;
        *out = BridgeSetpoints { header, seq: self.seq, n_agents: self.agents.len() as u32, ..BridgeSetpoints::ZERO };
        self.seq += 1;
        let n = self.agents.len();
        let accel = self.params.limits.max_accel_mps2;
        let floor = self.params.floor_z_m;
        // Each drone's step as the envelope wants it, and its braking step instead.
        let mut steps: [Option<(Setpoint, u8)>; MAX_AGENTS] = [None; MAX_AGENTS];
        let mut brakes: [Option<(crate::Envelope, Setpoint, u8)>; MAX_AGENTS] = [None; MAX_AGENTS];
        let mut candidate = [Occupancy::still(Vector3::zeros()); MAX_AGENTS];
        let mut braked = [None; MAX_AGENTS];
        for i in 0..n {
            let measured = self.fresh_pose(i, now_s);
            let streamed = self.agents[i].mode == AgentMode::Tracking && self.backend.phase(i) == DronePhase::Flying;
            let p = &self.params;
            let slot = &mut self.agents[i];
            let here = measured.map_or(slot.known_m, |(p, _)| p);
            candidate[i] = match slot.mode {
                _ if streamed => {
                    let mut stopping = slot.envelope;
                    let sent = slot.envelope.step(&p.limits, &p.obstacles, &slot.reference.sample(now_s), now_s);
                    steps[i] = Some(sent);
                    if let Some((b, flags)) = stopping.brake(&p.limits, &p.obstacles, now_s) {
                        braked[i] = Some(Occupancy::braking(&b, accel, measured));
                        brakes[i] = Some((stopping, b, flags | BridgeSetpoints::CLAMP_SEPARATION));
                    }
                    Occupancy::braking(&sent.0, accel, measured)
                }
                AgentMode::Holding { .. } => Occupancy::towards(here, slot.hold_m),
                AgentMode::Waiting | AgentMode::Tracking => Occupancy::towards(here, slot.reference.end_m()),
                AgentMode::Landing | AgentMode::Emergency => {
                    Occupancy::towards(here, Vector3::new(here.x, here.y, floor.min(here.z)))
                }
                AgentMode::Landed => Occupancy::still(here),
            };
        }
        let brake = if self.params.separation_filter {
            self.separation.resolve(&candidate[..n], &braked[..n], now_s)
        } else {
            [false; MAX_AGENTS]
        };
        let mut setpoints = [None; MAX_AGENTS];
        for (i, slot) in self.agents.iter_mut().enumerate() {
            let shown = if let Some(step) = steps[i] {
                let (sent, flags) = match brakes[i] {
                    Some((envelope, b, flags)) if brake[i] => {
                        slot.envelope = envelope;
                        (b, flags)
                    }
                    _ => step,
                };
                setpoints[i] = Some(sent);
                out.sent[i] = true;
                out.clamps[i] = flags;
                if flags != 0 {
                    slot.clamps += 1;
                }
                sent
            } else {
                match slot.mode {
                    AgentMode::Holding { .. } => Setpoint::hover(slot.hold_m),
                    AgentMode::Waiting | AgentMode::Tracking => Setpoint::hover(slot.reference.end_m()),
                    AgentMode::Landing | AgentMode::Landed | AgentMode::Emergency => continue,
                }
            };
            slot.known_m = shown.position_m;
            out.position_m[i] = shown.position_m.into();
            out.velocity_m_s[i] = shown.velocity_m_s.into();
            out.acceleration_m_s2[i] = shown.acceleration_m_s2.into();
        }
        for i in 0..n {
            self.safety.separation_brakes[i] = self.separation.interventions(i);
            let status = self.backend.robot_status(i);
            self.safety.battery_v[i] = status.map_or(0.0, |s| s.battery_v as f32);
            self.safety.rssi[i] = status.map_or(0, |s| s.rssi);
            self.safety.status_age_ms[i] =
                status.map_or(0, |s| ((now_s - s.received_s).max(0.0) * 1e3).min(f64::from(u32::MAX)) as u32);
        }
        self.backend.send_setpoints(&setpoints[..n])?;
        Ok(())
    }

    /// `agent`'s mocap pose (m) and velocity (m/s) when fresh at `now_s` (within
    /// `safety.mocap_hold_s`).
    fn fresh_pose(&self, agent: usize, now_s: f64) -> Option<(Vector3<f64>, Vector3<f64>)> {
        if !self.pose_fresh(agent, now_s) {
            return None;
        }
        let slot = &self.agents[agent];
        slot.touchdown.last_pose().map(|(_, p)| (p, slot.pose_velocity_m_s))
    }

    /// How many times the separation filter made `agent` brake (0 for an unknown agent).
    pub fn separation_brakes(&self, agent: usize) -> u32 {
        self.separation.interventions(agent)
    }

    /// True when `agent` is down: `Landed` (touch-down confirmed by mocap where it has
    /// poses) or `Emergency`, or waiting on the floor (never taken off).
    fn is_down(&self, agent: usize) -> bool {
        match self.agents[agent].mode {
            AgentMode::Landed | AgentMode::Emergency => true,
            AgentMode::Waiting => self.backend.phase(agent) == DronePhase::Landed,
            _ => false,
        }
    }

    /// The bridge's overall state from the drones' modes: `Landed` when every drone is
    /// down ([`Bridge::airborne_count`] = 0), `Landing` when every other one is landing.
    pub fn state(&self) -> BridgeState {
        let up: Vec<AgentMode> =
            (0..self.agents.len()).filter(|i| !self.is_down(*i)).map(|i| self.agents[i].mode).collect();
        if up.is_empty() {
            BridgeState::Landed
        } else if up.iter().all(|m| *m == AgentMode::Landing) {
            BridgeState::Landing
        } else {
            BridgeState::Flying
        }
    }

    /// Drones not down (a landing drone counts until its touch-down is confirmed).
    pub fn airborne_count(&self) -> usize {
        (0..self.agents.len()).filter(|i| !self.is_down(*i)).count()
    }

    /// A short status for the `health` message, e.g. `"flying: tracking 5, holding 1"`.
    pub fn status_message(&self) -> String {
        let names = ["waiting", "tracking", "holding", "landing", "landed", "emergency"];
        let mut counts = [0usize; 6];
        for slot in &self.agents {
            let k = names.iter().position(|n| *n == slot.mode.as_str()).unwrap_or(0);
            counts[k] += 1;
        }
        let parts: Vec<String> =
            names.iter().zip(counts).filter(|(_, n)| *n > 0).map(|(name, n)| format!("{name} {n}")).collect();
        let clamps: u64 = self.agents.iter().map(|a| a.clamps).sum();
        let mut text = format!("{}: {}", self.state().as_str(), parts.join(", "));
        if self.escalated > 0 {
            text.push_str(&format!(", escalated {}", self.escalated));
        }
        if self.emergency_failures > 0 {
            text.push_str(&format!(", emergency FAILED {}", self.emergency_failures));
        }
        if clamps > 0 {
            text.push_str(&format!(", clamps {clamps}"));
        }
        text
    }

    fn hold(&mut self, agent: usize, now_s: f64, reason: HoldReason) {
        let limits = self.params.limits;
        let slot = &mut self.agents[agent];
        if let AgentMode::Holding { reason: held, .. } = slot.mode {
            if held != reason {
                slot.mode = AgentMode::Holding { since_s: now_s, reason };
                self.record(agent, reason.safety_reason(), now_s);
            }
            return; // already hovering at its hold point
        }
        // Where the drone comes to rest braking at bridge.max_accel_mps2 from its last
        // streamed velocity (not where it is: it would overshoot that), kept in the fence.
        let v = slot.envelope.last().map_or_else(Vector3::zeros, |s| s.velocity_m_s);
        let mut here = slot.envelope.hold_point(&limits, &slot.reference.sample(now_s));
        let a = limits.max_accel_mps2.max(1e-3);
        let stop = limits.geofence.clamp(&crate::envelope::braking_rest(here.position_m, v, a));
        if !self.params.obstacles.iter().any(|b| b.contains_strictly(&stop)) {
            here.position_m = stop;
        }
        let here = self.separated(agent, here.position_m);
        let slot = &mut self.agents[agent];
        let here = Setpoint::hover(here);
        slot.hold_m = here.position_m;
        slot.reference.hover_at(here.position_m);
        slot.mode = AgentMode::Holding { since_s: now_s, reason };
        self.record(agent, reason.safety_reason(), now_s);
        if let Err(e) = self.backend.hold(agent, here.position_m) {
            self.note_error(e.to_string());
        }
    }

    /// `point` (m) moved, if it must, to at least the safety distance (+5 cm) from every
    /// other drone **horizontally**: from every holding drone's hold point, every other
    /// drone's last streamed position, and where landed, landing or cut drones are (their
    /// last pose). Holds freeze the drones where their plans took them, which kept them
    /// apart by moving on, and a hold ends in a vertical landing: a hold point above or
    /// below another drone would end with one landing onto the other (docs/safety.md).
    /// The point keeps its height, stays in the fence and out of the inflated obstacles (a
    /// push that would leave them is not made).
    fn separated(&self, agent: usize, point: Vector3<f64>) -> Vector3<f64> {
        let d = self.params.separation_m + 0.05;
        let mut p = point;
        for _ in 0..4 {
            let mut moved = false;
            for (j, other) in self.agents.iter().enumerate() {
                if j == agent {
                    continue;
                }
                let q = match other.mode {
                    AgentMode::Holding { .. } => other.hold_m,
                    AgentMode::Landing | AgentMode::Landed | AgentMode::Emergency => {
                        other.touchdown.last_pose().map_or(other.known_m, |(_, p)| p)
                    }
                    // where it is now: its last streamed position (a waiting drone: its start)
                    _ => other.envelope.last().map_or(other.hold_m, |s| s.position_m),
                };
                let gap = Vector3::new(p.x - q.x, p.y - q.y, 0.0);
                let dist = gap.norm();
                if dist >= d {
                    continue;
                }
                let dir = if dist > 1e-6 { gap / dist } else { Vector3::x() };
                let candidate = self.params.limits.geofence.clamp(&Vector3::new(q.x + dir.x * d, q.y + dir.y * d, p.z));
                if !self.params.obstacles.iter().any(|b| b.contains_strictly(&candidate)) {
                    p = candidate;
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
        p
    }

    /// The drone's own status lands it now (`docs/safety.md`): its battery read below
    /// `safety.battery_land_v` (`battery-low`), or its status, seen before, silent for
    /// more than `safety.link_lost_s` (`status-lost`). `None` without a status (the sim).
    fn status_cause(&self, agent: usize, now_s: f64) -> Option<SafetyReason> {
        let status = self.backend.robot_status(agent)?;
        if now_s - status.received_s > self.params.link_lost_s {
            return Some(SafetyReason::StatusLost);
        }
        (status.battery_v < self.params.battery_land_v).then_some(SafetyReason::BatteryLow)
    }

    /// The cause that lands `agent` now, if its hold has lasted too long or its status
    /// says so.
    fn landing_cause(&self, agent: usize, now_s: f64) -> Option<SafetyReason> {
        if let Some(reason) = self.status_cause(agent, now_s) {
            return Some(reason);
        }
        let slot = &self.agents[agent];
        let p = &self.params;
        if let Some((reason, at)) = slot.integrity.fault
            && now_s - at >= FAULT_LAND_S
        {
            return Some(reason);
        }
        if let Some(armed) = self.last_mocap_s {
            if now_s - armed > p.mocap_land_s {
                return Some(SafetyReason::MocapSilent);
            }
            // a drone never seen since the mocap started counts from then
            let since = slot.last_fresh_pose_s.or(self.mocap_armed_s).unwrap_or(armed);
            if now_s - since > p.mocap_land_s {
                return Some(slot.integrity.lost);
            }
        }
        if slot.failed_since_s.is_some_and(|t| now_s - t >= p.planner_land_s) {
            return Some(SafetyReason::PlannerFailed);
        }
        // (a failed planner's drone follows the planner rule above: plans still come; a
        // drone that never had a plan waits for the coordinator's start-up)
        let plan_lost = slot.failed_since_s.is_none() && slot.last_plan_s.is_some_and(|t| now_s - t > p.plan_land_s);
        if plan_lost {
            // plans planned from a lost pose are the mocap's fault, not the coordinator's
            return Some(match self.blocking_cause(agent, now_s) {
                Some(
                    r @ (HoldReason::MocapSilent
                    | HoldReason::MocapStale
                    | HoldReason::MocapFrozen
                    | HoldReason::PoseJump
                    | HoldReason::OutsideFence
                    | HoldReason::TrackingError),
                ) => r.safety_reason(),
                _ if slot.plan_state_invalid => SafetyReason::StateInvalid,
                _ if slot.integrity.plan_far => SafetyReason::PlanFar,
                _ => SafetyReason::PlanStale,
            });
        }
        None
    }

    fn update_modes(&mut self, now_s: f64) {
        for agent in 0..self.agents.len() {
            let phase = self.backend.phase(agent);
            let mode = self.agents[agent].mode;
            match mode {
                AgentMode::Landing => self.update_landing(agent, phase, now_s),
                AgentMode::Emergency => {
                    let slot = &self.agents[agent];
                    if !slot.emergency_failure_seen
                        && let Some(why) = self.backend.emergency_failed(agent)
                    {
                        self.agents[agent].emergency_failure_seen = true;
                        self.emergency_failures += 1;
                        self.event(format!("drone {agent}: its emergency stop FAILED: {why}"));
                        self.note_error(format!("emergency of drone {agent} failed: {why}"));
                    }
                }
                AgentMode::Landed => {}
                AgentMode::Waiting | AgentMode::Tracking | AgentMode::Holding { .. } if phase == DronePhase::Landed => {
                    if mode == AgentMode::Waiting {
                        // on the floor with a low battery or a lost status: it stays there
                        if let Some(reason) = self.status_cause(agent, now_s) {
                            self.agents[agent].mode = AgentMode::Landed;
                            self.record(agent, reason, now_s);
                            self.event(format!("drone {agent}: {reason} on the floor: it does not take off"));
                        }
                    } else {
                        self.agents[agent].mode = AgentMode::Landed;
                        self.record(agent, SafetyReason::Unexpected, now_s);
                        self.note_error(format!("drone {agent} landed without being told to"));
                    }
                }
                AgentMode::Waiting | AgentMode::Tracking | AgentMode::Holding { .. } => {
                    if let Some(reason) = self.landing_cause(agent, now_s) {
                        self.land(agent, reason, now_s);
                        continue;
                    }
                    let slot = &self.agents[agent];
                    let plan_stale = mode == AgentMode::Tracking
                        && slot.last_plan_s.is_none_or(|t| now_s - t > self.params.stale_after_s);
                    let cause =
                        self.blocking_cause(agent, now_s).or(plan_stale.then_some(if slot.plan_state_invalid {
                            HoldReason::StateInvalid
                        } else if slot.integrity.plan_far {
                            HoldReason::PlanFar
                        } else {
                            HoldReason::StalePlan
                        }));
                    if let Some(reason) = cause
                        && (mode != AgentMode::Waiting || phase == DronePhase::Flying)
                    {
                        self.hold(agent, now_s, reason);
                    }
                }
            }
        }
    }

    /// One landing drone at `now_s` (`docs/safety.md`, "Landed means on the ground"):
    /// `Landed` once mocap confirms the touch-down (at the confirmation's time), or on
    /// the backend's word when the drone has no fresh pose; a touch-down the backend
    /// calls done that mocap does not confirm within [`TOUCHDOWN_CONFIRM_S`] is landed
    /// again ([`MAX_RELANDS`] times, reason `touchdown-unconfirmed`); a `land` unanswered
    /// after the backend's attempts is sent again every [`LAND_RETRY_S`]
    /// (`land-unanswered`); a drone not down [`TOUCHDOWN_LIMIT_S`] after its landing
    /// began, or after its re-lands, gets its own emergency stop.
    fn update_landing(&mut self, agent: usize, phase: DronePhase, now_s: f64) {
        let fresh = self.pose_fresh(agent, now_s);
        let slot = &mut self.agents[agent];
        if let Some(t) = slot.touchdown.confirmed_s() {
            slot.mode = AgentMode::Landed;
            let reason = slot.land_reason;
            let z = slot.touchdown.last_pose().map_or(f64::NAN, |(_, p)| p.z);
            self.record(agent, reason, t.min(now_s));
            self.event(format!("drone {agent}: touch-down confirmed by mocap at {t:.3} s (z = {z:.3} m, still)"));
            return;
        }
        if phase == DronePhase::Landed {
            if !fresh {
                // no pose to confirm with (no mocap, or this drone's lost): the backend's word
                slot.mode = AgentMode::Landed;
                let reason = slot.land_reason;
                self.record(agent, reason, now_s);
                self.event(format!(
                    "drone {agent}: landed on the backend's word at {now_s:.3} s (no fresh mocap pose)"
                ));
                return;
            }
            let since = *slot.unconfirmed_since_s.get_or_insert(now_s);
            if now_s - since >= TOUCHDOWN_CONFIRM_S {
                if slot.relands >= MAX_RELANDS {
                    let why = format!("touch-down not confirmed by mocap after {} landings", slot.relands + 1);
                    self.escalate(agent, now_s, why);
                    return;
                }
                slot.relands += 1;
                slot.unconfirmed_since_s = None;
                slot.touchdown.restart();
                let at = slot.touchdown.last_pose().map(|(_, p)| p);
                let n = slot.relands;
                self.record(agent, SafetyReason::TouchdownUnconfirmed, now_s);
                let z = at.map_or(f64::NAN, |p| p.z);
                self.event(format!(
                    "drone {agent}: landed by the backend, mocap has it at z = {z:.2} m: land again ({n})"
                ));
                if let Some(p) = at
                    && let Err(e) = self.backend.assume_airborne(agent, p)
                {
                    self.note_error(e.to_string());
                }
                self.try_land(agent, now_s);
                return;
            }
        } else {
            slot.unconfirmed_since_s = None;
            if slot.land_retry_s.is_none() && self.backend.land_failed(agent) {
                self.agents[agent].land_retry_s = Some(now_s + LAND_RETRY_S);
                self.record(agent, SafetyReason::LandUnanswered, now_s);
                self.event(format!("drone {agent}: land unanswered: sending it again in {LAND_RETRY_S} s"));
            }
            if self.agents[agent].land_retry_s.is_some_and(|t| now_s >= t) {
                self.try_land(agent, now_s);
            }
        }
        if self.agents[agent].landing_since_s.is_some_and(|t| now_s - t > TOUCHDOWN_LIMIT_S) {
            let why = format!("not down {TOUCHDOWN_LIMIT_S} s after its landing began");
            self.escalate(agent, now_s, why);
        }
    }

    /// The drone's own emergency stop at `now_s` for `why`: state `emergency`, reason
    /// `touchdown-unconfirmed`; a refused stop is counted and reported.
    fn escalate(&mut self, agent: usize, now_s: f64, why: String) {
        self.agents[agent].mode = AgentMode::Emergency;
        self.record(agent, SafetyReason::TouchdownUnconfirmed, now_s);
        self.escalated += 1;
        match self.backend.emergency_one(agent) {
            Ok(()) => self.event(format!("drone {agent}: {why}: its emergency stop")),
            Err(e) => {
                self.agents[agent].emergency_failure_seen = true;
                self.emergency_failures += 1;
                self.event(format!("drone {agent}: {why}: its emergency stop FAILED: {e}"));
                self.note_error(format!("emergency of drone {agent} failed: {e}"));
            }
        }
    }

    fn event(&mut self, text: String) {
        self.events.push(text);
    }

    /// Records `agent`'s current mode as a safety transition for `reason` at `now_s`.
    fn record(&mut self, agent: usize, reason: SafetyReason, now_s: f64) {
        let state = self.agents[agent].mode.safety_state();
        let at = self.mono_ns(now_s);
        self.safety.set(agent, state, reason, at);
    }

    fn note_error(&mut self, text: String) {
        self.errors += 1;
        self.last_error = Some(text);
    }
}

#[cfg(test)]
mod rule_tests;
#[cfg(test)]
mod tests;

#[cfg(test)]
mod landing_tests;

#[cfg(test)]
mod separation_tests;

#[cfg(test)]
mod integrity_tests;

#[cfg(test)]
mod status_tests;
