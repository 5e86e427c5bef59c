//! # brswarm
//!
//! The `brswarm` command line as a library: `sim` (the game in one process),
//! `launch` (the multi-process stack), `analyze` (post-mortem of a recording), `fly` (plan-then-fly through Crazyswarm2), `experiment` (the paper's experiments),
//! `bench` (throughput figures), `replay` (a recording's Foxglove view, served live), `top`
//! (a terminal view of a running stack), `check` (the pre-flight).
//! The binary in `main.rs` only parses arguments and calls these.

pub mod analyze;
pub mod bench;
pub mod chaos;
pub mod chaos_real;
pub mod check;
pub mod emergency_cmd;
pub mod experiment;
pub mod experiment_cli;
pub mod fly;
pub mod format;
pub mod launch;
pub mod plot;
pub mod replay;
pub mod sim;
pub mod sim_recording;
pub mod soak;
pub mod summary;
pub mod top;
