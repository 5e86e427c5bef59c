//! `brswarm-coordinator --run-id ID --config FILE [--set K=V]...`
use anyhow::Context as _;
use clap::Parser as _;

fn main() -> anyhow::Result<()> {
    let args = brswarm_coordinator::CoordinatorArgs::parse();
    let report = brswarm_coordinator::run(&args).context("coordinator")?;
    eprintln!("coordinator: {} after {} cycles", report.end, report.cycles.len());
    Ok(())
}
