//! `brswarm-bridge --run-id ID --config FILE [--set KEY=VALUE]... [--standby | --land-from POSITIONS]`:
//! the Crazyswarm bridge; with `--standby` the standby lander started with the run beside
//! it; with `--land-from` the lander the launcher starts when the bridge (and the
//! standby lander) died.

use anyhow::Context as _;
use brswarm_service::ServiceCli;
use nalgebra::Vector3;

/// The bridge's own arguments.
#[derive(Debug, Clone, clap::Args)]
struct BridgeCli {
    /// Land every drone now from these positions (m), `x,y,z;x,y,z;...` one per agent:
    /// the lander the launcher starts after the bridge died or hung.
    #[arg(long, value_name = "POSITIONS", value_parser = parse_positions, conflicts_with = "standby")]
    land_from: Option<Positions>,
    /// Stand by beside the bridge (node `bridge-lander`): connect the backend now, watch
    /// the bridge's setpoints, and take its landing over when they stop for 0.15 s.
    #[arg(long)]
    standby: bool,
}

#[derive(Debug, Clone)]
struct Positions(Vec<Vector3<f64>>);

fn parse_positions(text: &str) -> Result<Positions, String> {
    let mut out = Vec::new();
    for (i, part) in text.split(';').enumerate() {
        let xyz: Vec<f64> = part
            .split(',')
            .map(|v| v.trim().parse::<f64>().map_err(|e| format!("position {i} ({part:?}): {e}")))
            .collect::<Result<_, _>>()?;
        match xyz[..] {
            [x, y, z] if xyz.iter().all(|v| v.is_finite()) => out.push(Vector3::new(x, y, z)),
            _ => return Err(format!("position {i} ({part:?}): expected three finite numbers x,y,z (m)")),
        }
    }
    Ok(Positions(out))
}

fn main() -> anyhow::Result<()> {
    let about = "Streams the committed plans to the drones (bridge.backend: sim | crazyswarm2)";
    let cli = ServiceCli::<BridgeCli>::parse_as("brswarm-bridge", about);
    let run = &cli.service.run_id;
    match &cli.extra.land_from {
        Some(p) => {
            brswarm_bridge::run_lander(&cli.service, &p.0).with_context(|| format!("brswarm-bridge lander (run {run})"))
        }
        None if cli.extra.standby => brswarm_bridge::run_standby(&cli.service)
            .with_context(|| format!("brswarm-bridge standby lander (run {run})")),
        None => brswarm_bridge::run(&cli.service).with_context(|| format!("brswarm-bridge (run {run})")),
    }
}
