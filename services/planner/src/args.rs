//! The planner's command line.

use std::time::Duration;

use brswarm_service::ServiceArgs;

use crate::PlannerOptions;

/// `brswarm-planner --run-id ID --config FILE [--set K=V]... --agent I
/// [--cores C,C,... | --core C] [--threads N] [--inject-delay-ms MS]`.
///
/// # Example
/// ```
/// use clap::Parser;
/// let a = brswarm_planner::PlannerArgs::try_parse_from([
///     "brswarm-planner", "--run-id", "r1", "--config", "run.toml", "--agent", "3", "--core", "1",
/// ]).unwrap();
/// assert_eq!((a.agent, a.core, a.inject_delay_ms), (3, Some(1), 0));
/// assert_eq!((a.options().threads, a.options().cores), (1, vec![1]));
/// // a Gauss-Seidel planner on both cores of a 2-core machine: two threads
/// let b = brswarm_planner::PlannerArgs::try_parse_from([
///     "brswarm-planner", "--run-id", "r1", "--config", "run.toml", "--agent", "0", "--cores", "1,0",
/// ]).unwrap();
/// assert_eq!((b.options().threads, b.options().cores), (2, vec![1, 0]));
/// assert!(b.options().join_pool);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, clap::Parser)]
#[command(name = "brswarm-planner", version, about = "One agent's best-response planner of the brswarm stack")]
pub struct PlannerArgs {
    /// Run id, config and overrides.
    #[command(flatten)]
    pub service: ServiceArgs,
    /// The agent this planner serves, from 0.
    #[arg(long)]
    pub agent: usize,
    /// Pin the planner to this CPU core alone. Default: no pinning.
    #[arg(long, conflicts_with = "cores")]
    pub core: Option<usize>,
    /// Pin the planner's main thread to the first of these cores and its best-response
    /// threads round robin to all of them (comma separated). With Gauss-Seidel IBR only
    /// one planner computes at a time, so `brswarm launch` gives each planner every core
    /// of `launch.cores`. Default: no pinning.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub cores: Vec<usize>,
    /// Best-response threads. Default: one per core of `--cores`, else 1.
    #[arg(long)]
    pub threads: Option<usize>,
    /// TEST HOOK, not for flights: sleep MS milliseconds after computing each best
    /// response, before publishing it (makes the planner miss its deadlines on purpose).
    #[arg(long, default_value_t = 0, value_name = "MS")]
    pub inject_delay_ms: u64,
}

impl PlannerArgs {
    /// The planner options these arguments ask for (the calling thread joins the pool:
    /// call it for the process's main thread).
    pub fn options(&self) -> PlannerOptions {
        let cores = if self.cores.is_empty() { self.core.into_iter().collect() } else { self.cores.clone() };
        PlannerOptions {
            threads: self.threads.unwrap_or(cores.len().max(1)),
            cores,
            join_pool: true,
            inject_delay: Duration::from_millis(self.inject_delay_ms),
        }
    }
}
