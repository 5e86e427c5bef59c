//! `brswarm emergency [RUN_ID]`: the emergency stop (motors off) from any terminal.
//!
//! Two ways at once, so a dead, hung or unreachable launcher or bridge does not stop it:
//!
//! 1. `emergency` on the run's `control` topic (the newest run under `--runs`, or
//!    `RUN_ID`): the bridge cuts the motors through its backend (simulation: the drones
//!    fall; Crazyswarm2: `/all/emergency`), and the launcher ends the run;
//! 2. with a Crazyswarm2 backend (the run's effective config, or `--config`), a
//!    `/all/emergency` call of its own to the server, retried until answered within
//!    [`EMERGENCY_LIMIT_S`](crate::launch::EMERGENCY_LIMIT_S).
//!
//! It prints what got through and exits non-zero when the direct call failed (or, without
//! Crazyswarm2, when no run's bus could be reached): a failed emergency is reported as
//! failed.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use brswarm_config::{BridgeBackend, RunConfig};
use brswarm_msgs::{Bus, Command, Control, SafetyReason, topic};

use crate::launch::output::{err_line, out_line};
use crate::launch::{EMERGENCY_LIMIT_S, EmergencyClient};
use crate::top::RunTarget;

/// Options of `brswarm emergency`.
#[derive(Debug, Clone, clap::Args)]
pub struct EmergencyArgs {
    /// The run to stop (default: the newest under `--runs`).
    pub run_id: Option<String>,
    /// Where the runs are (`launch.run_dir`).
    #[arg(long, default_value = "runs", value_name = "DIR")]
    pub runs: PathBuf,
    /// The config whose Crazyswarm2 server to call, when no run is found (or to call another
    /// server than the run's).
    #[arg(long, value_name = "CONFIG")]
    pub config: Option<PathBuf>,
    /// Override a key of `--config` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Runs `brswarm emergency`.
pub fn run(args: &EmergencyArgs) -> anyhow::Result<()> {
    brswarm_msgs::init_iceoryx_log_level();
    let target = RunTarget::find(&args.runs, args.run_id.as_deref());
    let config = match (&args.config, &target) {
        (Some(path), _) => Some(RunConfig::load(path, &args.set)?),
        (None, Ok(t)) => Some(t.config.clone()),
        (None, Err(_)) => None,
    };
    let mut reached = false;
    match &target {
        Ok(t) => match send_on_bus(&t.run_id) {
            Ok(()) => {
                out_line(&format!("✔ emergency sent on the control topic of run {}", t.run_id));
                reached = true;
            }
            Err(e) => err_line(&format!("✘ the control topic of run {}: {e:#}", t.run_id)),
        },
        Err(e) if args.config.is_none() => bail!("no run to stop and no --config: {e:#}"),
        Err(e) => err_line(&format!("– no run's bus ({e:#}); calling the server of --config only")),
    }
    let Some(config) = config.filter(|c| c.bridge.backend == BridgeBackend::Crazyswarm2) else {
        if reached {
            return Ok(());
        }
        bail!("the emergency reached nothing (no run's bus, and no Crazyswarm2 backend to call)");
    };
    let wait = Duration::from_secs_f64(config.bridge.server_timeout_s);
    let client = EmergencyClient::connect(&config, &format!("emergency_{}", std::process::id()), wait)
        .map_err(|e| anyhow::anyhow!("✘ emergency FAILED: the Crazyswarm2 server was not reached: {e}"))?;
    match client.call(Duration::from_secs_f64(EMERGENCY_LIMIT_S)) {
        Ok(attempts) => {
            out_line(&format!("✔ /all/emergency answered by the Crazyswarm2 server (attempt {attempts}): motors off"));
            Ok(())
        }
        Err(e) => bail!("✘ emergency FAILED: {e}"),
    }
}

/// Publishes `emergency` on run `run_id`'s `control` and stays on the bus long enough for
/// the subscribers to take it.
fn send_on_bus(run_id: &str) -> anyhow::Result<()> {
    let bus = Bus::open(run_id, &format!("emergency-{}", std::process::id()))
        .with_context(|| format!("joining the bus of run {run_id}"))?;
    let control = bus.publisher(topic::CONTROL)?;
    // the header's cycle names this publisher apart from the launcher (cycle 0), so the
    // recorder counts no gap (services/recorder/src/recorded.rs)
    let msg =
        Control::new(bus.header(u64::from(std::process::id())), 1, Command::Emergency).because(SafetyReason::Emergency);
    control.publish(&msg)?;
    std::thread::sleep(brswarm_service::EXIT_LINGER);
    Ok(())
}
