//! `brswarm-bridge --run-id ID --config FILE [--set KEY=VALUE]...`: the Crazyswarm bridge.

use anyhow::Context as _;
use clap::Parser;

/// Streams the committed plans to the drones (bridge.backend: sim | crazyswarm2).
#[derive(Debug, Parser)]
#[command(name = "brswarm-bridge", version, about)]
struct Cli {
    #[command(flatten)]
    service: brswarm_service::ServiceArgs,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    brswarm_bridge::run(&cli.service).with_context(|| format!("brswarm-bridge (run {})", cli.service.run_id))
}
