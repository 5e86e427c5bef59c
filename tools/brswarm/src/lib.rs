//! # brswarm
//!
//! The `brswarm` command line as a library: `sim` (the game in one process),
//! `launch` (the multi-process stack), `fly` (plan-then-fly through Crazyswarm2), `experiment` (the paper's experiments),
//! `bench` (throughput figures).
//! The binary in `main.rs` only parses arguments and calls these.

pub mod bench;
pub mod experiment;
pub mod experiment_cli;
pub mod fly;
pub mod launch;
pub mod plot;
pub mod sim;
pub mod summary;
