//! # brswarm-wire
//!
//! The game's types in their message form and back (docs/architecture.md, "Where each
//! concern lives"): the planner writes its best response with [`strategy_wire`], the
//! coordinator writes the profile of every `ibr/round` and `plan` with [`profile_wire`]
//! and reads the replies back, and the tools use the same functions offline
//! (`brswarm sim --mcap`, `brswarm bench --stack`), so every process agrees on one
//! conversion.
//!
//! Messages hold fixed arrays ([`brswarm_msgs::MAX_AGENTS`] agents,
//! [`brswarm_msgs::MAX_HORIZON`] steps); the game holds `Vec`s. Writing zeroes unused
//! slots; reading clamps a foreign writer's counts to the capacity, never out of bounds.

#![warn(missing_docs)]

pub mod profile_wire;
pub mod strategy_wire;
