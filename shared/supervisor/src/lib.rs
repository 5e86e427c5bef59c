//! # brswarm-supervisor
//!
//! The launcher's supervision as a decision core with no process in it: [`Event`]s in
//! (heartbeats, child exits, signals, the bridge's safety reports, the emergency's answer,
//! time), [`Action`]s out (kill a hung process, restart a planner, start a lander, land,
//! emergency, stop, SIGTERM, SIGKILL, finish). `brswarm launch` reads the bus and its
//! children into events and carries the actions out (`docs/architecture.md`, "The
//! launcher"); every rule is a unit test on a clock of the test's own (`docs/safety.md`,
//! "The launcher").
//!
//! # Example
//! ```
//! use brswarm_msgs::SafetyReason;
//! use brswarm_supervisor::{Action, Event, Signal, Supervisor, SupervisorParams};
//! let mut s = Supervisor::new(SupervisorParams::from_launch(&Default::default()));
//! let out = s.handle(Event::Signal { signal: Signal::Hangup, at_s: 1.0 });
//! assert!(out.contains(&Action::Land(SafetyReason::Operator))); // a closed terminal lands
//! let out = s.handle(Event::Signal { signal: Signal::Hangup, at_s: 1.1 });
//! assert!(!out.contains(&Action::Emergency)); // however many arrive
//! ```

mod action;
mod backoff;
mod event;
mod params;
mod role;
mod supervisor;
#[cfg(test)]
mod tests;

pub use action::Action;
pub use backoff::{MAX_DOUBLINGS, restart_backoff_s};
pub use event::{Event, Exit, Signal};
pub use params::SupervisorParams;
pub use role::Role;
pub use supervisor::{EmergencyState, FlightEnd, Phase, Supervisor};
