//! What a process is to the supervisor.

/// A process's part in the run, from its name (`planner-2`, `coordinator`, `mocap`,
/// `bridge`, `bridge-lander`, `recorder`).
///
/// # Example
/// ```
/// use brswarm_supervisor::Role;
/// assert_eq!(Role::of("planner-3"), Role::Planner(3));
/// assert_eq!(Role::of("bridge-lander"), Role::Lander);
/// assert!(Role::of("mocap").is_vital() && !Role::of("planner-0").is_vital());
/// assert!(Role::Bridge.flies() && Role::Lander.flies() && !Role::Recorder.flies());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The planner of one agent: restarted under `launch.restart = "planners"`, else its
    /// drone holds, then lands; the others fly on.
    Planner(usize),
    /// The coordinator: its clean exit ends the scenario; any other end is a fault.
    Coordinator,
    /// The mocap service.
    Mocap,
    /// The bridge: the one process that streams to the drones.
    Bridge,
    /// The standby lander (`brswarm-bridge --standby`), or a lander started after the
    /// bridge was lost.
    Lander,
    /// The recorder.
    Recorder,
    /// Anything else (a tool's helper): watched, never vital.
    Other,
}

impl Role {
    /// The role of the process called `name`.
    pub fn of(name: &str) -> Self {
        match name {
            "coordinator" => Self::Coordinator,
            "mocap" => Self::Mocap,
            "bridge" => Self::Bridge,
            "bridge-lander" => Self::Lander,
            "recorder" => Self::Recorder,
            _ => match name.strip_prefix("planner-").and_then(|i| i.parse().ok()) {
                Some(i) => Self::Planner(i),
                None => Self::Other,
            },
        }
    }

    /// True for the processes whose loss ends the flight (coordinator, mocap, bridge,
    /// lander, recorder): every drone lands.
    pub const fn is_vital(self) -> bool {
        matches!(self, Self::Coordinator | Self::Mocap | Self::Bridge | Self::Lander | Self::Recorder)
    }

    /// True for the processes that command drones (bridge, lander): never killed while a
    /// drone may be in the air.
    pub const fn flies(self) -> bool {
        matches!(self, Self::Bridge | Self::Lander)
    }
}
