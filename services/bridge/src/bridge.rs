//! The bridge core: plans in, setpoints and high-level commands out. No IPC.

use brswarm_msgs::{AgentStatus, BridgeSetpoints, Command, Control, MAX_AGENTS, Plan};
use nalgebra::Vector3;

use crate::{
    AgentMode, Backend, BridgeError, BridgeParams, BridgeState, DronePhase, Envelope, HoldReason, PlanError, PlanTrack,
    Reference, Setpoint,
};

/// One agent's bookkeeping.
#[derive(Debug, Clone)]
struct AgentSlot {
    mode: AgentMode,
    reference: Reference,
    /// When the last usable plan for the agent arrived, s.
    last_plan_s: Option<f64>,
    /// Where the drone holds (valid in `Holding`), m.
    hold_m: Vector3<f64>,
    /// Setpoints with any clamp applied.
    clamps: u64,
    /// What was streamed last (seeded when tracking starts, reset on hold and land).
    envelope: Envelope,
}

/// The Crazyswarm bridge without the bus: turns each agent's plans into a smooth
/// reference ([`Reference`]), streams clamped setpoints to a [`Backend`], and decides
/// when drones hold and land.
///
/// Rules (DESIGN §3):
/// - a plan (newer than the last one by its snapshot time) replans every agent whose
///   status is `Ok` or `Late`, whose drone is flying, and who is waiting, tracking, or
///   holding on a stale plan; its points are clamped into the geofence first (the
///   reference stops at the fence instead of running into it), and the join into it
///   respects `bridge.max_accel_mps2` where the plan allows;
/// - an agent without a plan for [`BridgeParams::stale_after_s`] holds where its
///   reference is ([`Backend::hold`]); a later plan resumes it;
/// - an agent whose status is `Failed` holds for [`BridgeParams::failed_hold_s`], then lands;
/// - `Land` lands the addressed agents, `Stop` lands all (and the service exits once
///   they are down); a landed agent stays down. `Start` takes off drones that are on
///   the floor without having been told to land (the sim's drones start in the air).
///
/// Times are `CLOCK_MONOTONIC` ns (as in the messages), measured on a bridge clock
/// whose zero is `epoch_ns`.
///
/// # Example
/// ```
/// use brswarm_bridge::{AgentMode, Backend, Bridge, BridgeParams, SimBackend};
/// use brswarm_msgs::{BridgeSetpoints, Plan};
/// let mut config = brswarm_config::RunConfig::default();
/// config.scenario.agents = 2;
/// config.bridge.sim_noise_m = 0.0;
/// let backend = SimBackend::from_config(&config).unwrap();
/// let mut bridge = Bridge::new(backend, BridgeParams::from_config(&config), 0).unwrap();
///
/// // A plan: agent 0 flies +y at 0.5 m/s from its start, agent 1 stays.
/// let mut plan = Plan { n_agents: 2, horizon: 10, snapshot_mono_ns: 1, ..Plan::ZERO };
/// for (i, start) in bridge.params().starts.clone().iter().enumerate() {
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
/// ```
#[derive(Debug)]
pub struct Bridge<B: Backend> {
    backend: B,
    params: BridgeParams,
    epoch_ns: u64,
    agents: Vec<AgentSlot>,
    last_plan_ns: Option<u64>,
    cycle: u64,
    seq: u64,
    errors: u64,
    last_error: Option<String>,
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
                hold_m: *s,
                clamps: 0,
                envelope: Envelope::default(),
            })
            .collect();
        Ok(Self {
            backend,
            params,
            epoch_ns,
            agents,
            last_plan_ns: None,
            cycle: 0,
            seq: 0,
            errors: 0,
            last_error: None,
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

    /// Bad inputs so far (unusable plan parts, unknown commands, agent-count mismatches).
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

    /// Bridge-clock seconds of a `CLOCK_MONOTONIC` time.
    pub fn time_s(&self, mono_ns: u64) -> f64 {
        (i128::from(mono_ns) - i128::from(self.epoch_ns)) as f64 * 1e-9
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
            let mode = self.agents[agent].mode;
            // A drone still on the floor (or taking off) waits for its take-off first.
            let replannable = matches!(
                mode,
                AgentMode::Waiting | AgentMode::Tracking | AgentMode::Holding { reason: HoldReason::StalePlan, .. }
            ) && self.backend.phase(agent) == DronePhase::Flying;
            if !replannable {
                continue;
            }
            match status {
                AgentStatus::Failed => self.hold(agent, now_s, HoldReason::Failed),
                AgentStatus::Ok | AgentStatus::Late => {
                    match PlanTrack::from_plan(plan, agent, self.params.dt_s, t0_s) {
                        Ok(mut track) => {
                            let limits = self.params.limits;
                            // Plan points outside the fence are moved onto it, so the
                            // reference itself slows down and stops at the fence.
                            track.points.iter_mut().for_each(|p| *p = limits.geofence.clamp(p));
                            let slot = &mut self.agents[agent];
                            let tracking = slot.mode == AgentMode::Tracking;
                            let start =
                                slot.envelope.replan_start(&limits, tracking, &slot.reference.sample(now_s), now_s);
                            slot.reference.replan_from(now_s, start, &track, self.params.blend_s);
                            slot.last_plan_s = Some(now_s);
                            slot.mode = AgentMode::Tracking;
                            updated += 1;
                        }
                        Err(e) => self.note_error(e.to_string()),
                    }
                }
            }
        }
        updated
    }

    /// Takes a `control` command: `Land` lands the addressed agents, `Stop`
    /// lands every agent, `Start` takes off drones on the floor that were not told to land.
    pub fn on_control(&mut self, control: &Control) -> Result<(), BridgeError> {
        match control.command() {
            Ok(Command::Land) => {
                for agent in 0..self.agents.len() {
                    if control.addresses(agent) {
                        self.land(agent)?;
                    }
                }
            }
            Ok(Command::Stop) => self.land_all()?,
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

    /// Lands `agent` (no effect when it is landing or landed, or unknown).
    pub fn land(&mut self, agent: usize) -> Result<(), BridgeError> {
        let Some(slot) = self.agents.get_mut(agent) else { return Ok(()) };
        if slot.mode.is_down_or_going_down() {
            return Ok(());
        }
        slot.mode = AgentMode::Landing;
        slot.envelope.reset();
        self.backend.land(agent)?;
        Ok(())
    }

    /// Lands every agent.
    pub fn land_all(&mut self) -> Result<(), BridgeError> {
        for agent in 0..self.agents.len() {
            self.land(agent)?;
        }
        Ok(())
    }

    /// Advances the backend to `now_ns` and applies time-driven transitions (stale plans,
    /// failed holds ending in a landing, landings completed).
    pub fn poll(&mut self, now_ns: u64) -> Result<(), BridgeError> {
        let now_s = self.time_s(now_ns);
        self.backend.poll(now_s)?;
        self.update_modes(now_s)
    }

    /// One setpoint period at `now_ns`: applies transitions, samples every tracking
    /// agent's reference, clamps it, streams it, and writes what was sent into `out`
    /// (everything but `header`; `seq` counts ticks). Holding agents report their hold
    /// point with `sent = false`.
    pub fn tick(&mut self, now_ns: u64, out: &mut BridgeSetpoints) -> Result<(), BridgeError> {
        let now_s = self.time_s(now_ns);
        self.update_modes(now_s)?;
        let header = out.header;
        *out = BridgeSetpoints { header, seq: self.seq, n_agents: self.agents.len() as u32, ..BridgeSetpoints::ZERO };
        self.seq += 1;
        let mut setpoints = [None; MAX_AGENTS];
        for (i, slot) in self.agents.iter_mut().enumerate() {
            let shown = match slot.mode {
                AgentMode::Tracking if self.backend.phase(i) == DronePhase::Flying => {
                    let p = &self.params;
                    let (sent, flags) =
                        slot.envelope.step(&p.limits, &p.obstacles, &slot.reference.sample(now_s), now_s);
                    setpoints[i] = Some(sent);
                    out.sent[i] = true;
                    out.clamps[i] = flags;
                    if flags != 0 {
                        slot.clamps += 1;
                    }
                    sent
                }
                AgentMode::Holding { .. } => Setpoint::hover(slot.hold_m),
                AgentMode::Waiting | AgentMode::Tracking => Setpoint::hover(slot.reference.end_m()),
                AgentMode::Landing | AgentMode::Landed => continue,
            };
            out.position_m[i] = shown.position_m.into();
            out.velocity_m_s[i] = shown.velocity_m_s.into();
            out.acceleration_m_s2[i] = shown.acceleration_m_s2.into();
        }
        self.backend.send_setpoints(&setpoints[..self.agents.len()])?;
        Ok(())
    }

    /// The bridge's overall state from the drones' phases.
    pub fn state(&self) -> BridgeState {
        let phases = (0..self.agents.len()).map(|i| self.backend.phase(i));
        let airborne: Vec<DronePhase> = phases.filter(|p| p.is_airborne()).collect();
        if airborne.is_empty() {
            BridgeState::Landed
        } else if airborne.iter().all(|p| *p == DronePhase::Landing) {
            BridgeState::Landing
        } else {
            BridgeState::Flying
        }
    }

    /// Drones not on the floor.
    pub fn airborne_count(&self) -> usize {
        (0..self.agents.len()).filter(|i| self.backend.phase(*i).is_airborne()).count()
    }

    /// A short status for the `health` message, e.g. `"flying: tracking 5, holding 1"`.
    pub fn status_message(&self) -> String {
        let mut counts = [0usize; 5];
        for slot in &self.agents {
            let k = match slot.mode {
                AgentMode::Waiting => 0,
                AgentMode::Tracking => 1,
                AgentMode::Holding { .. } => 2,
                AgentMode::Landing => 3,
                AgentMode::Landed => 4,
            };
            counts[k] += 1;
        }
        let names = ["waiting", "tracking", "holding", "landing", "landed"];
        let parts: Vec<String> =
            names.iter().zip(counts).filter(|(_, n)| *n > 0).map(|(name, n)| format!("{name} {n}")).collect();
        let clamps: u64 = self.agents.iter().map(|a| a.clamps).sum();
        let mut text = format!("{}: {}", self.state().as_str(), parts.join(", "));
        if clamps > 0 {
            text.push_str(&format!(", clamps {clamps}"));
        }
        text
    }

    fn hold(&mut self, agent: usize, now_s: f64, reason: HoldReason) {
        let limits = self.params.limits;
        let slot = &mut self.agents[agent];
        let here = slot.envelope.hold_point(&limits, &slot.reference.sample(now_s));
        slot.hold_m = here.position_m;
        slot.reference.hover_at(here.position_m);
        slot.mode = AgentMode::Holding { since_s: now_s, reason };
        if let Err(e) = self.backend.hold(agent, here.position_m) {
            self.note_error(e.to_string());
        }
    }

    fn update_modes(&mut self, now_s: f64) -> Result<(), BridgeError> {
        for agent in 0..self.agents.len() {
            let phase = self.backend.phase(agent);
            let slot = &self.agents[agent];
            match slot.mode {
                AgentMode::Tracking if slot.last_plan_s.is_none_or(|t| now_s - t > self.params.stale_after_s) => {
                    self.hold(agent, now_s, HoldReason::StalePlan);
                }
                AgentMode::Holding { since_s, reason: HoldReason::Failed }
                    if now_s - since_s >= self.params.failed_hold_s =>
                {
                    self.land(agent)?;
                }
                AgentMode::Landing if phase == DronePhase::Landed => self.agents[agent].mode = AgentMode::Landed,
                AgentMode::Tracking | AgentMode::Holding { .. } if phase == DronePhase::Landed => {
                    self.agents[agent].mode = AgentMode::Landed;
                    self.note_error(format!("drone {agent} landed without being told to"));
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn note_error(&mut self, text: String) {
        self.errors += 1;
        self.last_error = Some(text);
    }
}

#[cfg(test)]
mod tests;
