//! The coordinator's command line.

use brswarm_service::ServiceArgs;

/// `brswarm-coordinator --run-id ID --config FILE [--set K=V]...`.
///
/// # Example
/// ```
/// use clap::Parser;
/// let a = brswarm_coordinator::CoordinatorArgs::try_parse_from([
///     "brswarm-coordinator", "--run-id", "r1", "--config", "run.toml", "--set", "coordinator.cycle_hz=5",
/// ]).unwrap();
/// assert_eq!(a.service.set, vec!["coordinator.cycle_hz=5".to_string()]);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, clap::Parser)]
#[command(name = "brswarm-coordinator", version, about = "The brswarm coordinator: cycle clock, IBR rounds, plans")]
pub struct CoordinatorArgs {
    /// Run id, config and overrides.
    #[command(flatten)]
    pub service: ServiceArgs,
}
