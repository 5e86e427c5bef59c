//! `brswarm-planner --run-id ID --config FILE [--set K=V]... --agent I [--core C] [--threads N] [--inject-delay-ms MS]`
use anyhow::Context as _;
use clap::Parser as _;

fn main() -> anyhow::Result<()> {
    let args = brswarm_planner::PlannerArgs::parse();
    brswarm_planner::run(&args).with_context(|| format!("planner of agent {}", args.agent))?;
    Ok(())
}
