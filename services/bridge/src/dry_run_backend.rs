//! `--dry-run`: simulated drones close the loop, the Crazyswarm2 wire gets the flight.

use nalgebra::Vector3;

use crate::{
    Backend, BackendError, BackendLink, Crazyswarm2Backend, DronePhase, RobotStatus, Setpoint, SimBackend, TrueState,
};

/// The dry-run backend: every command goes to local [`SimBackend`] drones *and* to a
/// [`Crazyswarm2Backend`] whose high-level commands carry
/// [`DRY_RUN_GROUP_MASK`](crate::DRY_RUN_GROUP_MASK).
///
/// The simulated drones drive the closed loop (they publish `sim/truth`, the mocap
/// service reads them: the launcher forces `mocap.source = "sim"`), so planners and
/// coordinator never depend on a real drone. The wire sees the whole flight sequence:
/// wait for the server, take-off (sent at construction), go_to the start, the streamed
/// `cmd_full_state` of the simulated flight, `notify_setpoints_stop`, land, and
/// `/all/emergency` on a second ctrl-c. Wire failures (unanswered calls, a lost
/// server) are reported through [`Backend::link`] and [`Backend::take_reports`], which
/// forward the wire's (a dry run is there to find them). Phases are the simulation's,
/// except that a drone counts as taking off until its wire take-off (and go_to its
/// start) finished, so the bridge starts tracking only then, as with real drones, and
/// as airborne until its wire landing finished too.
pub struct DryRunBackend {
    sim: SimBackend,
    wire: Crazyswarm2Backend,
}

impl std::fmt::Debug for DryRunBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DryRunBackend").field("wire", &self.wire).finish_non_exhaustive()
    }
}

impl DryRunBackend {
    /// Pairs the simulation with the wire and takes the wire's drones off to
    /// `takeoff_height_m` (m).
    pub fn new(sim: SimBackend, mut wire: Crazyswarm2Backend, takeoff_height_m: f64) -> Result<Self, BackendError> {
        if sim.agent_count() != wire.agent_count() {
            return Err(BackendError::SetpointCount {
                backend: "crazyswarm2 (dry run)",
                got: wire.agent_count(),
                expected: sim.agent_count(),
            });
        }
        for agent in 0..wire.agent_count() {
            wire.takeoff(agent, takeoff_height_m)?;
        }
        Ok(Self { sim, wire })
    }

    /// Pairs the simulation with the wire as they are, sending nothing (the standby
    /// lander's take-over: the drones are in the air already, no take-off).
    pub fn adopting(sim: SimBackend, wire: Crazyswarm2Backend) -> Result<Self, BackendError> {
        if sim.agent_count() != wire.agent_count() {
            return Err(BackendError::SetpointCount {
                backend: "crazyswarm2 (dry run)",
                got: wire.agent_count(),
                expected: sim.agent_count(),
            });
        }
        Ok(Self { sim, wire })
    }

    /// The simulation side, mutably.
    pub fn sim_mut(&mut self) -> &mut SimBackend {
        &mut self.sim
    }

    /// The wire side.
    pub fn wire(&self) -> &Crazyswarm2Backend {
        &self.wire
    }

    /// The wire side, mutably (e.g. for [`Crazyswarm2Backend::shutdown`]).
    pub fn wire_mut(&mut self) -> &mut Crazyswarm2Backend {
        &mut self.wire
    }
}

impl Backend for DryRunBackend {
    fn name(&self) -> &'static str {
        "crazyswarm2"
    }
    fn agent_count(&self) -> usize {
        self.sim.agent_count()
    }
    fn poll(&mut self, now_s: f64) -> Result<(), BackendError> {
        self.sim.poll(now_s)?;
        self.wire.poll(now_s)
    }
    fn send_setpoints(&mut self, setpoints: &[Option<Setpoint>]) -> Result<(), BackendError> {
        self.sim.send_setpoints(setpoints)?;
        self.wire.send_setpoints(setpoints)
    }
    fn hold(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        self.sim.hold(agent, position_m)?;
        self.wire.hold(agent, position_m)
    }
    fn land(&mut self, agent: usize) -> Result<(), BackendError> {
        self.sim.land(agent)?;
        self.wire.land(agent)
    }
    fn takeoff(&mut self, agent: usize, height_m: f64) -> Result<(), BackendError> {
        self.sim.takeoff(agent, height_m)?;
        self.wire.takeoff(agent, height_m)
    }
    fn emergency(&mut self) -> Result<(), BackendError> {
        self.sim.emergency()?;
        self.wire.emergency()
    }
    fn emergency_one(&mut self, agent: usize) -> Result<(), BackendError> {
        self.sim.emergency_one(agent)?;
        self.wire.emergency_one(agent)
    }
    fn emergency_failed(&self, agent: usize) -> Option<String> {
        self.wire.emergency_failed(agent)
    }
    fn land_failed(&self, agent: usize) -> bool {
        self.wire.land_failed(agent)
    }
    fn phase(&self, agent: usize) -> DronePhase {
        if self.wire.link().lost.is_some() {
            // the wire cannot tell any more: the simulated drones are the truth
            return self.sim.phase(agent);
        }
        match (self.sim.phase(agent), self.wire.phase(agent)) {
            (DronePhase::Landed, w) => w,
            // The loop waits for the wire's take-off, as it would for real drones.
            (_, DronePhase::TakingOff) => DronePhase::TakingOff,
            (s, _) => s,
        }
    }
    fn true_state(&self, agent: usize) -> Option<TrueState> {
        self.sim.true_state(agent)
    }
    fn sim_step(&self) -> Option<u64> {
        self.sim.sim_step()
    }
    /// The wire's link: a dry run is there to find its faults.
    fn link(&self) -> BackendLink {
        self.wire.link()
    }
    /// The wire's: the powered drones of a dry run report their battery and link too.
    fn robot_status(&self, agent: usize) -> Option<RobotStatus> {
        self.wire.robot_status(agent)
    }
    fn take_reports(&mut self, out: &mut Vec<String>) {
        self.wire.take_reports(out)
    }
    fn assume_airborne(&mut self, agent: usize, position_m: Vector3<f64>) -> Result<(), BackendError> {
        self.sim.assume_airborne(agent, position_m)?;
        self.wire.assume_airborne(agent, position_m)
    }
}
