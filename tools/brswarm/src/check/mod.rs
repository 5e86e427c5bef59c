//! `brswarm check CONFIG [--set KEY=VALUE]...`: the pre-flight, before a dry run or a
//! flight (README, "Flying real Crazyflies").
//!
//! Prints a ✔/✘ checklist and exits non-zero on any ✘:
//!
//! - **config**: loads and validates the config with its `--set`s (every key's range
//!   and the rules between keys, as `launch` does);
//! - **ROS 2 domain**: the one in force (`ros2.domain_id`, else `ROS_DOMAIN_ID`, else
//!   0) and where it came from; skipped (but shown) when nothing joins ROS 2;
//! - **crazyflies.yaml** (`bridge.backend = "crazyswarm2"`): the bridge's reading of
//!   `bridge.crazyflies_yaml`: every agent is an enabled robot of that name;
//! - **mocap** (`natnet`, `poses`, `replay`; not `sim`): the mocap service's own source
//!   and tracker run for `--wait` seconds: frames arrive (their rate), and every agent's
//!   **body** is known by name and tracked in the last frame;
//! - **take-off points**: where the drones sit — as mocap sees them, and as
//!   `crazyflies.yaml` says — at `bridge.takeoff_height_m`, checked like a flight's own
//!   points (the bridge's `PlanCheck`): inside the geofence, out of the inflated
//!   obstacles, at least `game.safety_distance_m` apart;
//! - **Crazyswarm2 server** and every **robot** (`crazyswarm2`): what the bridge's
//!   connect waits for — `/all/emergency`, each robot's `takeoff`, `land`,
//!   `notify_setpoints_stop` and `go_to` services and a `cmd_full_state` subscriber —
//!   looked for on the ROS 2 graph (that domain, `bridge.dds_interface`,
//!   `bridge.service_mapping`): the server for up to `bridge.server_timeout_s` (as the
//!   bridge waits), the robots for `--wait` seconds more. Nothing is called or sent;
//! - **radio** of every robot (`crazyswarm2`), the rehearsal of the radio path with the
//!   drones powered on the floor: its `/<name>/status` heard within `--wait` seconds more
//!   (the server has it from the Crazyflie over the Crazyradio), the battery at least
//!   `safety.battery_start_v`, on battery power (not charging, not low), the supervisor
//!   able to fly, not tumbled, not locked ([`radio`]).
//!
//! Checks that do not apply to the config are shown as skipped (–).

mod checklist;
mod preflight;
mod radio;

pub use checklist::{Checklist, Item, Mark};
pub use preflight::preflight;
pub use radio::radio;

use std::path::PathBuf;
use std::time::Duration;

use anyhow::bail;

/// Options of `brswarm check`.
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// The run config (TOML), e.g. `configs/lab-6cf-swap.toml`.
    pub config: PathBuf,
    /// Override a config key by its dotted path (repeatable), as for `launch`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// How long to listen to the mocap source, and to look for the robots once the
    /// Crazyswarm2 server is found (the server itself: up to `bridge.server_timeout_s`), s.
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    pub wait: f64,
}

/// `brswarm check`: prints the checklist; an error naming every failed check.
pub fn run(args: &CheckArgs) -> anyhow::Result<()> {
    if !(args.wait.is_finite() && args.wait > 0.0 && args.wait <= 600.0) {
        bail!("--wait {}: must be a number of seconds in (0, 600]", args.wait);
    }
    brswarm_msgs::init_iceoryx_log_level();
    println!("pre-flight of {}", args.config.display());
    let list = preflight(&args.config, &args.set, Duration::from_secs_f64(args.wait));
    print!("{list}");
    let failed = list.failed();
    if !failed.is_empty() {
        bail!("pre-flight failed: {}", failed.join(", "));
    }
    Ok(())
}
