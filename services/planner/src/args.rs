//! The planner's command line.

use std::time::Duration;

use brswarm_service::ServiceArgs;

use crate::PlannerOptions;

/// `brswarm-planner --run-id ID --config FILE [--set K=V]... --agent I [--core C]
/// [--threads N] [--inject-delay-ms MS]`.
///
/// # Example
/// ```
/// use clap::Parser;
/// let a = brswarm_planner::PlannerArgs::try_parse_from([
///     "brswarm-planner", "--run-id", "r1", "--config", "run.toml", "--agent", "3", "--core", "1",
/// ]).unwrap();
/// assert_eq!((a.agent, a.core, a.threads, a.inject_delay_ms), (3, Some(1), 1, 0));
/// assert_eq!(a.options().threads, 1);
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
    /// Pin the planner to this CPU core (further threads to the next cores). Default: no pinning.
    #[arg(long)]
    pub core: Option<usize>,
    /// Best-response threads. With Gauss-Seidel IBR only one planner computes at a time,
    /// so give it every core (e.g. 2 on a 2-core machine).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// TEST HOOK, not for flights: sleep MS milliseconds after computing each best
    /// response, before publishing it (makes the planner miss its deadlines on purpose).
    #[arg(long, default_value_t = 0, value_name = "MS")]
    pub inject_delay_ms: u64,
}

impl PlannerArgs {
    /// The planner options these arguments ask for.
    pub fn options(&self) -> PlannerOptions {
        PlannerOptions {
            threads: self.threads,
            core: self.core,
            inject_delay: Duration::from_millis(self.inject_delay_ms),
        }
    }
}
