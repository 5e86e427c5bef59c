//! Arguments every service takes.

use std::path::PathBuf;

/// `--run-id ID --config FILE [--set KEY=VALUE]...`, shared by every service binary.
#[derive(Debug, Clone, PartialEq, Eq, clap::Args)]
pub struct ServiceArgs {
    /// The run id: isolates this run's shared memory from every other run's.
    #[arg(long)]
    pub run_id: String,
    /// The run config (TOML); the launcher passes the effective `runs/<id>/config.toml`.
    #[arg(long)]
    pub config: PathBuf,
    /// Config overrides by dotted key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}
