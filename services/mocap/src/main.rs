//! `brswarm-mocap --run-id ID --config FILE [--set KEY=VALUE]...`: poses to `mocap/state`.

use anyhow::Context as _;
use clap::Parser;

/// Publishes the agents' tracked poses (mocap.source: sim | natnet | poses | replay).
#[derive(Debug, Parser)]
#[command(name = "brswarm-mocap", version, about)]
struct Cli {
    #[command(flatten)]
    service: brswarm_service::ServiceArgs,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    brswarm_mocap::run(&cli.service).with_context(|| format!("brswarm-mocap (run {})", cli.service.run_id))
}
