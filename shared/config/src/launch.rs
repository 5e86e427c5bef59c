//! `[launch]`: how `brswarm launch` places processes and where it writes.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// `[launch]`: planner core pinning and the run directory.
///
/// # Example
/// ```
/// let l = brswarm_config::LaunchConfig::default();
/// assert!(l.cores.is_empty()); // empty: all online cores
/// assert_eq!(l.run_dir, std::path::PathBuf::from("runs"));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LaunchConfig {
    /// `launch.cores`: CPU core ids the planners are pinned to (round robin), without
    /// duplicates. Default `[]` = all online cores.
    pub cores: Vec<usize>,
    /// `launch.run_dir`: directory that receives `<run-id>/run.mcap`, not empty.
    /// Default `"runs"`.
    pub run_dir: PathBuf,
}

impl Default for LaunchConfig {
    fn default() -> Self {
        Self { cores: Vec::new(), run_dir: PathBuf::from("runs") }
    }
}
