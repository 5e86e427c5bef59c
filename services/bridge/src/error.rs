//! Errors of the bridge: backends, plans and the service.

/// A backend refused a command or failed to talk to its drones.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackendError {
    /// The backend is configured but not implemented yet.
    #[error("bridge.backend = \"{backend}\" is not built yet (only \"sim\" is); use --set bridge.backend=sim")]
    NotBuilt {
        /// The backend's config spelling.
        backend: &'static str,
    },
    /// A command named a drone the backend does not have.
    #[error("{backend} backend: no drone {agent} (it has {agents})")]
    UnknownAgent {
        /// The backend's name.
        backend: &'static str,
        /// The agent index asked for.
        agent: usize,
        /// Number of drones.
        agents: usize,
    },
    /// `send_setpoints` got a slice of the wrong length.
    #[error("{backend} backend: {got} setpoints for {expected} drones")]
    SetpointCount {
        /// The backend's name.
        backend: &'static str,
        /// Setpoints given.
        got: usize,
        /// Drones.
        expected: usize,
    },
    /// A command carried a non-finite number.
    #[error("{backend} backend: drone {agent}: {what} is not finite")]
    NonFinite {
        /// The backend's name.
        backend: &'static str,
        /// The drone.
        agent: usize,
        /// Which value (e.g. "setpoint", "hold position").
        what: &'static str,
    },
    /// More drones than a run can have.
    #[error("{backend} backend: {agents} drones exceed MAX_AGENTS = {max}")]
    TooManyAgents {
        /// The backend's name.
        backend: &'static str,
        /// Drones asked for.
        agents: usize,
        /// The limit.
        max: usize,
    },
    /// `bridge.crazyflies_yaml` is unreadable or does not fit the agents.
    #[error("bridge.crazyflies_yaml {path}: {why}")]
    CrazyfliesYaml {
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// Talking to the Crazyswarm2 server failed (server missing, service call unanswered,
    /// DDS failure).
    #[error("crazyswarm2 backend: {what}: {source}")]
    Ros2 {
        /// What the bridge was doing (e.g. "takeoff of cf3").
        what: String,
        /// The ROS 2 error.
        source: brswarm_ros2::Ros2Error,
    },
    /// Landing on shutdown was not confirmed for some drones: their `land` got no answer
    /// after every attempt, or the wait ran out.
    #[error("{backend} backend: landing not confirmed for {} (last error: {last_error})", drones.join(", "))]
    LandUnconfirmed {
        /// The backend's name.
        backend: &'static str,
        /// The drones whose landing was not answered.
        drones: Vec<String>,
        /// The last failure, or why the wait ended.
        last_error: String,
    },
    /// A parameter is out of range (the config's validation should have caught it).
    #[error("{backend} backend: {key} = {value} is invalid: {why}")]
    BadParameter {
        /// The backend's name.
        backend: &'static str,
        /// The config key the parameter comes from.
        key: &'static str,
        /// The value, as text.
        value: String,
        /// What is wrong.
        why: &'static str,
    },
}

/// Why one agent's part of a plan was not used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The plan has fewer agents.
    #[error("plan has no agent {agent} (n_agents = {n_agents})")]
    MissingAgent {
        /// The agent asked for.
        agent: usize,
        /// The plan's agent count.
        n_agents: usize,
    },
    /// The plan's horizon is 0: no trajectory.
    #[error("plan for agent {agent} has horizon 0")]
    EmptyHorizon {
        /// The agent.
        agent: usize,
    },
    /// A trajectory point or the first action is NaN or infinite.
    #[error("plan for agent {agent}: point {step} is not finite")]
    NonFinite {
        /// The agent.
        agent: usize,
        /// Point index (0 = the recovered snapshot position).
        step: usize,
    },
    /// The plan's step or snapshot time is unusable.
    #[error("plan timing is unusable: dt = {dt_s} s, snapshot at {t0_s} s")]
    BadTiming {
        /// Step, s.
        dt_s: f64,
        /// Snapshot time on the bridge clock, s.
        t0_s: f64,
    },
    /// The agent's status byte is not an `AgentStatus`.
    #[error("plan for agent {agent}: unknown status {value}")]
    UnknownStatus {
        /// The agent.
        agent: usize,
        /// The byte.
        value: u8,
    },
}

/// Why the bridge service stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The service scaffolding failed (config, bus, signal handler).
    #[error(transparent)]
    Service(#[from] brswarm_service::ServiceError),
    /// The bus failed.
    #[error(transparent)]
    Bus(#[from] brswarm_msgs::BusError),
    /// The backend failed.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// Waiting for plans and commands failed.
    #[error("waiting on the WaitSet for plan/control failed")]
    Wait(#[from] iceoryx2::waitset::WaitSetRunError),
    /// The config describes more or fewer drones than the backend has.
    #[error("the config has {config} agents but the {backend} backend has {backend_agents} drones")]
    AgentCount {
        /// The backend's name.
        backend: &'static str,
        /// Agents in the config.
        config: usize,
        /// Drones in the backend.
        backend_agents: usize,
    },
    /// Landing on shutdown did not finish in time.
    #[error("landing did not finish within {timeout_s} s ({still_flying} drones still airborne)")]
    LandTimeout {
        /// The time allowed, s.
        timeout_s: f64,
        /// Drones not landed.
        still_flying: usize,
    },
    /// The standby lander was asked to finish, and the bridge neither landed every drone
    /// and exited nor went silent within the wait.
    #[error("standby lander: the bridge did not land every drone and exit within {waited_s} s of the finish request")]
    StandbyGaveUp {
        /// How long it waited, s.
        waited_s: f64,
    },
    /// A second SIGINT/SIGTERM arrived while landing: the drones got an emergency stop.
    #[error("interrupted again while landing ({still_flying} drones were airborne): emergency stop {}", match emergency { None => "sent".to_string(), Some(e) => format!("failed: {e}") })]
    Interrupted {
        /// Drones not landed.
        still_flying: usize,
        /// Why the emergency stop failed, if it did.
        emergency: Option<BackendError>,
    },
}
