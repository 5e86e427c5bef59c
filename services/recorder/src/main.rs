//! `brswarm-recorder`: records every service of a run into one MCAP file.

use anyhow::Context as _;
use clap::Parser as _;

fn main() -> anyhow::Result<()> {
    let args = brswarm_recorder::RecorderArgs::parse();
    let outcome = brswarm_recorder::run(&args)
        .with_context(|| format!("recording run {} into {}", args.service.run_id, args.output.display()))?;
    eprintln!(
        "brswarm-recorder: {} ({}): {} messages, {} known lost, stopped by {}",
        outcome.output.display(),
        args.compression.codec().map_or("uncompressed", |_| "compressed"),
        outcome.stats.messages_total(),
        outcome.stats.dropped_total(),
        outcome.stop.as_str(),
    );
    Ok(())
}
