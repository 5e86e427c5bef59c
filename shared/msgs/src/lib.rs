//! # brswarm-msgs
//!
//! The messages of the brswarm stack and the bus they travel on (`docs/architecture.md`, "Processes and topics"):
//!
//! - **payloads**: `#[repr(C)]`, fixed capacity ([`MAX_AGENTS`], [`MAX_HORIZON`]),
//!   [`ZeroCopySend`](iceoryx2::prelude::ZeroCopySend) for iceoryx2 shared memory, `Copy`, and
//!   serde + [`postcard_schema::Schema`] so the recorder can postcard-encode them with their
//!   schema. Each starts with a [`Header`] (run, cycle, monotonic and wall time).
//!   Enums travel as `u8` with typed accessors.
//! - **service names** ([`services`], the contract) and typed handles ([`topic`]): each
//!   service carries exactly one payload type, checked at compile time.
//! - **the bus**: [`Bus::open`] joins a run (private iceoryx2 prefix per run id, signal
//!   handling disabled); [`Publisher::publish`] = loan + write + send + notify;
//!   [`Subscriber`] sleeps on the paired event service (`wait` or a `WaitSet`), never
//!   busy-polls; [`Bus::cleanup_dead_nodes`] finds crashed processes.
//!
//! This crate knows nothing of MCAP or of the game maths.
//!
//! # Example
//!
//! ```
//! use std::time::Duration;
//! use brswarm_msgs::{topic, Bus, IbrStrategy};
//!
//! # fn main() -> Result<(), brswarm_msgs::BusError> {
//! # let run_id = format!("doc-lib-{}", std::process::id());
//! // Once at start-up: IOX2_LOG_LEVEL or Warn (iceoryx2 does not read it by itself).
//! brswarm_msgs::init_iceoryx_log_level();
//!
//! let planner = Bus::open(&run_id, "planner-0")?;
//! let coordinator = Bus::open(&run_id, "coordinator")?;
//! let strategies = coordinator.subscriber(topic::IBR_STRATEGY)?;
//! let publisher = planner.publisher(topic::IBR_STRATEGY)?;
//!
//! let mut strategy = IbrStrategy { header: planner.header(7), agent: 0, ess: 812.5, ..IbrStrategy::ZERO };
//! strategy.actions.actions[0] = [1.0, 0.0, 0.0]; // m/s
//! publisher.publish(&strategy)?;
//!
//! let received = strategies.wait(Duration::from_secs(1))?;
//! assert_eq!(received.len(), 1);
//! assert_eq!(received[0].header.cycle, 7);
//! assert_eq!(received[0].actions.actions[0], [1.0, 0.0, 0.0]);
//! # drop((strategies, publisher, planner, coordinator));
//! # Bus::remove_run_leftovers(&run_id)?;
//! # Ok(())
//! # }
//! ```

#![warn(missing_docs)]

mod action_sequence;
mod agent_status;
mod bridge_setpoints;
mod bus;
mod bus_error;
mod clock;
mod command;
mod control;
mod header;
mod health;
mod ibr_round;
mod ibr_strategy;
mod log_level;
mod mocap_state;
mod node_info;
mod node_liveness;
mod payload;
mod plan;
mod process_kind;
mod publisher;
mod run_id;
mod safety_reason;
mod safety_report;
mod safety_state;
pub mod services;
mod sim_truth;
mod stop_reason;
mod subscriber;
pub mod topic;
mod topic_id;
mod topic_limits;
mod trajectory;
mod u8_enum;
mod unknown_variant;
mod zero_default;

#[cfg(test)]
mod test_support;

pub use action_sequence::ActionSequence;
pub use agent_status::AgentStatus;
pub use bridge_setpoints::BridgeSetpoints;
pub use bus::{Bus, BusOn, ThreadsafeBus};
pub use bus_error::BusError;
pub use clock::{monotonic_ns, wall_ns};
pub use command::Command;
pub use control::Control;
pub use header::Header;
pub use health::{HEALTH_MESSAGE_LEN, Health};
pub use ibr_round::IbrRound;
pub use ibr_strategy::IbrStrategy;
pub use log_level::init_iceoryx_log_level;
pub use mocap_state::MocapState;
pub use node_info::NodeInfo;
pub use node_liveness::NodeLiveness;
pub use payload::Payload;
pub use plan::Plan;
pub use process_kind::ProcessKind;
pub use publisher::Publisher;
pub use run_id::{iceoryx_prefix, run_id_hash};
pub use safety_reason::SafetyReason;
pub use safety_report::SafetyReport;
pub use safety_state::SafetyState;
pub use sim_truth::SimTruth;
pub use stop_reason::StopReason;
pub use subscriber::Subscriber;
pub use topic::Topic;
pub use topic_id::TopicId;
pub use topic_limits::TopicLimits;
pub use trajectory::Trajectory;
pub use unknown_variant::UnknownVariant;

/// Most agents a run can have: the capacity of every per-agent array.
pub const MAX_AGENTS: usize = 16;

/// Longest planning horizon, steps: the capacity of every trajectory and action sequence.
pub const MAX_HORIZON: usize = 64;

/// Most uncontrolled bodies (`[[uncontrolled]]`) a run can have: the capacity of every
/// per-body array.
pub const MAX_UNCONTROLLED: usize = 4;

// Agent bitmasks (`IbrRound::respond_mask`, `Control::agents_mask`) are u32.
const _: () = assert!(MAX_AGENTS <= 32);
