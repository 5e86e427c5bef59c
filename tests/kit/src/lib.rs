//! # brswarm-test-kit
//!
//! The helpers every test of the workspace shares, so that each exists once:
//!
//! - a unique run of a test ([`TestRun`]: run id, scratch folder, config file, service
//!   arguments, iceoryx2 leftovers removed on drop) and a scratch folder for `brswarm`
//!   runs ([`Scratch`]);
//! - child processes ([`KillOnDrop`], [`wait_output`], [`service_command`]) found in the
//!   target folder ([`bin_dir`]) and the live processes of a run ([`run_processes`]);
//! - the python peers under `tests/peers/` ([`peer_python`], [`peer_script`],
//!   [`Crazyswarm2Peer`]) and their JSON-lines logs ([`log_lines`], [`wait_line`]);
//! - terminal programs under tmux ([`Tmux`]: windows, keys, screens);
//! - waiting ([`poll_until`], [`wait_for`], [`collect_until_done`]) and the process's
//!   signal handler ([`install_signal_handler`]).
//!
//! A dev-dependency only. It depends on shared crates and no service crate, so that
//! every service crate may use it without importing another service.

#![warn(missing_docs)]

mod bus_wait;
mod crazyswarm2_peer;
mod json_log;
mod paths;
mod poll;
mod process;
mod procfs;
mod python;
mod scratch;
mod signals;
mod test_run;
mod tmux;

pub use bus_wait::{collect_until_done, wait_for};
pub use crazyswarm2_peer::Crazyswarm2Peer;
pub use json_log::{log_lines, wait_line};
pub use paths::{bin_dir, peer_script, workspace};
pub use poll::poll_until;
pub use process::{KillOnDrop, service_command, wait_output};
pub use procfs::{RunProcess, run_processes};
pub use python::peer_python;
pub use scratch::Scratch;
pub use signals::install_signal_handler;
pub use test_run::TestRun;
pub use tmux::Tmux;
