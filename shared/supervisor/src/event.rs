//! What the supervisor is told.

use brswarm_msgs::SafetyReport;

/// How a process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// It exited with this code.
    Code(i32),
    /// A signal ended it.
    Signal(i32),
}

impl Exit {
    /// True for exit code 0.
    pub const fn success(self) -> bool {
        matches!(self, Self::Code(0))
    }

    /// `exit code N` or `killed by signal N`, as the launcher's messages say it.
    pub fn describe(self) -> String {
        match self {
            Self::Code(c) => format!("exit code {c}"),
            Self::Signal(s) => format!("killed by signal {s}"),
        }
    }
}

/// A signal to the launcher.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// SIGINT (ctrl-c): land; the second one: emergency stop.
    Interrupt,
    /// SIGTERM: land and finish, however many.
    Terminate,
    /// SIGHUP (the terminal closed, an SSH drop): land and finish, however many.
    Hangup,
}

impl Signal {
    /// `SIGINT`, `SIGTERM` or `SIGHUP`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Interrupt => "SIGINT",
            Self::Terminate => "SIGTERM",
            Self::Hangup => "SIGHUP",
        }
    }
}

/// What the supervisor reads. Every event carries the launcher's monotonic time `at_s`
/// (s since the supervisor was made), so a test drives it on a clock of its own.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A process was started (or restarted) with process id `pid`.
    Started {
        /// Its name (`planner-2`, `bridge`, ...).
        name: String,
        /// Its process id.
        pid: u32,
        /// When, s.
        at_s: f64,
    },
    /// A heartbeat (`health`) of process id `pid`.
    Heartbeat {
        /// The process id in the heartbeat.
        pid: u32,
        /// When it was received, s.
        at_s: f64,
    },
    /// A process ended.
    Exited {
        /// Its name.
        name: String,
        /// How.
        exit: Exit,
        /// When it was seen, s.
        at_s: f64,
    },
    /// A signal arrived.
    Signal {
        /// Which.
        signal: Signal,
        /// When, s.
        at_s: f64,
    },
    /// The drones' safety states (`bridge/safety`, from the bridge or a lander).
    Safety {
        /// The report.
        report: Box<SafetyReport>,
        /// True once the run planned its first cycle (a drone that never had a plan never
        /// flew the scenario: its "down" is not a landing on its own).
        started: bool,
        /// When it was received, s.
        at_s: f64,
    },
    /// The answer to an emergency stop sent directly to the drones (the launcher's own
    /// Crazyswarm2 emergency client).
    EmergencyResult {
        /// `Ok(attempts)` when answered, `Err(why)` when it failed within its limit.
        result: Result<u32, String>,
        /// When, s.
        at_s: f64,
    },
    /// The launcher itself failed (an error or a panic in its own code): the drones land
    /// first, then the run stops.
    LauncherError {
        /// What failed.
        what: String,
        /// When, s.
        at_s: f64,
    },
    /// Time passed (timeouts: the watchdog, restarts, the landing wait, the stop).
    Tick {
        /// Now, s.
        at_s: f64,
    },
}

impl Event {
    /// The event's time, s.
    pub fn at_s(&self) -> f64 {
        match self {
            Self::Started { at_s, .. }
            | Self::Heartbeat { at_s, .. }
            | Self::Exited { at_s, .. }
            | Self::Signal { at_s, .. }
            | Self::Safety { at_s, .. }
            | Self::EmergencyResult { at_s, .. }
            | Self::LauncherError { at_s, .. }
            | Self::Tick { at_s } => *at_s,
        }
    }
}
