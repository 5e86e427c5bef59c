//! What the recorder knows about each payload: its loss counter and whether it stops the run.

use brswarm_msgs::{
    BridgeSetpoints, Command, Control, Health, IbrRound, IbrStrategy, MocapState, Payload, Plan, SafetyReport, SimTruth,
};

use crate::Probe;

/// A payload the recorder records, with the per-type knowledge it needs.
pub trait Recorded: Payload {
    /// The sample's place in its publisher's stream, for [`LossTracker`](crate::LossTracker).
    fn probe(&self) -> Probe {
        Probe::None
    }

    /// Whether the sample ends the run (a `control` stop command).
    fn requests_stop(&self) -> bool {
        false
    }
}

impl Recorded for SimTruth {
    /// `step`: the bridge publishes every simulation step.
    fn probe(&self) -> Probe {
        Probe::Counter { source: 0, value: self.step }
    }
}

/// `frame` follows the mocap source and may skip (dropouts, NatNet frames): no probe.
impl Recorded for MocapState {}

impl Recorded for IbrRound {
    /// `iteration` counts the rounds of `header.cycle` from 0.
    fn probe(&self) -> Probe {
        Probe::Round { cycle: self.header.cycle, iteration: u64::from(self.iteration) }
    }
}

/// A planner answers only the rounds that ask it to: no probe.
impl Recorded for IbrStrategy {}

/// The coordinator may skip cycles when it overruns: no probe.
impl Recorded for Plan {}

impl Recorded for BridgeSetpoints {
    /// `seq`: one per setpoint period.
    fn probe(&self) -> Probe {
        Probe::Counter { source: 0, value: self.seq }
    }
}

impl Recorded for SafetyReport {
    /// `seq`: one per report (every transition and a 5 Hz heartbeat).
    fn probe(&self) -> Probe {
        Probe::Counter { source: 0, value: self.seq }
    }
}

impl Recorded for Health {
    /// `heartbeat` counts each process's beats (keyed by pid).
    fn probe(&self) -> Probe {
        Probe::Counter { source: u64::from(self.pid), value: self.heartbeat }
    }
}

impl Recorded for Control {
    /// `seq`: +1 per command of one publisher, named by the header's cycle (0: the
    /// launcher; `brswarm emergency`: its pid), so a tool's command is no gap in the
    /// launcher's.
    fn probe(&self) -> Probe {
        Probe::Counter { source: self.header.cycle, value: self.seq }
    }

    fn requests_stop(&self) -> bool {
        matches!(self.command(), Ok(Command::Stop))
    }
}
