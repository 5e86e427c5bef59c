//! Why a planner could not start, could not run, or could not answer a round.

/// Why the planner process failed.
#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    /// The shared service scaffolding (signal handler, config, bus, heartbeat) failed.
    #[error(transparent)]
    Service(#[from] brswarm_service::ServiceError),
    /// The bus failed.
    #[error("bus: {0}")]
    Bus(#[from] brswarm_msgs::BusError),
    /// The run config does not describe a valid game.
    #[error("config: {0}")]
    Config(#[from] brswarm_config::ConfigError),
    /// `--agent` names no agent of the run.
    #[error("--agent {agent} is out of range: the run has {agents} agents (0..{agents})")]
    AgentOutOfRange {
        /// The agent asked for.
        agent: usize,
        /// Agents in the run.
        agents: usize,
    },
    /// `--threads 0`.
    #[error("--threads must be at least 1")]
    NoThreads,
    /// `--core` names a core this process may not run on, or pinning failed.
    #[error(transparent)]
    Affinity(#[from] brswarm_service::affinity::AffinityError),
    /// The rayon pool of best-response threads could not be built.
    #[error("cannot build the best-response thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// Sleeping in the WaitSet failed.
    #[error("waiting for ibr/round in the WaitSet failed: {0}")]
    Wait(iceoryx2::waitset::WaitSetRunError),
}

/// Why a round cannot be answered (the planner counts it as an error and goes on).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoundError {
    /// The round does not ask this agent.
    #[error("round (cycle {cycle}, iteration {iteration}) does not ask agent {agent} (respond_mask {mask:#x})")]
    NotAsked {
        /// Cycle of the round.
        cycle: u64,
        /// Iteration of the round.
        iteration: u32,
        /// This planner's agent.
        agent: usize,
        /// The round's `respond_mask`.
        mask: u32,
    },
    /// The round has another number of agents than the run config.
    #[error("round (cycle {cycle}, iteration {iteration}) has n_agents = {got}, the config has {expected}")]
    AgentCount {
        /// Cycle of the round.
        cycle: u64,
        /// Iteration of the round.
        iteration: u32,
        /// `n_agents` of the round.
        got: u32,
        /// Agents in the config.
        expected: usize,
    },
    /// The round has another horizon than the run config.
    #[error("round (cycle {cycle}, iteration {iteration}) has horizon = {got} steps, the config has {expected}")]
    Horizon {
        /// Cycle of the round.
        cycle: u64,
        /// Iteration of the round.
        iteration: u32,
        /// `horizon` of the round.
        got: u32,
        /// `game.horizon`.
        expected: usize,
    },
    /// A position or trajectory point the best response uses is NaN or infinite.
    #[error("round (cycle {cycle}, iteration {iteration}): agent {of}'s {what} is not finite")]
    NotFinite {
        /// Cycle of the round.
        cycle: u64,
        /// Iteration of the round.
        iteration: u32,
        /// The agent whose value is bad.
        of: usize,
        /// `"position"` or `"trajectory"`.
        what: &'static str,
    },
}
