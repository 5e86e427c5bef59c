//! `brswarm-mocap --run-id ID --config FILE [--set KEY=VALUE]...`: poses to `mocap/state`.

use anyhow::Context as _;
use brswarm_service::{NoArgs, ServiceCli};

fn main() -> anyhow::Result<()> {
    let about = "Publishes the agents' tracked poses (mocap.source: sim | natnet | poses | replay)";
    let cli = ServiceCli::<NoArgs>::parse_as("brswarm-mocap", about);
    brswarm_mocap::run(&cli.service).with_context(|| format!("brswarm-mocap (run {})", cli.service.run_id))
}
