//! `brswarm fly CONFIG --trajectories DIR`: plan-then-fly (the paper's physical
//! experiment). Uploads each agent's minimum-snap trajectory (`brswarm sim
//! --trajectory-csv DIR`) to its Crazyflie through Crazyswarm2 and flies them all at once.
//!
//! Before anything is sent the plan is checked as it will be flown (the same checks as
//! `brswarm sim --trajectory-csv`): the trajectories against each other
//! (`game.safety_distance_m`), the geofence and the obstacles, and the straight `go_to`
//! moves from the take-off points to the trajectories' first points — sequenced in
//! groups when they would conflict at once. An unsafe plan is refused naming the pair,
//! the time and the distance.
//!
//! Sequence: wait for the server (`/all/emergency`), per robot `takeoff` to
//! `bridge.takeoff_height_m`, `go_to` the trajectory's first point (group by group),
//! `upload_trajectory` (id 1, all pieces), `start_trajectory` (absolute, `--timescale`),
//! wait for the longest trajectory, `land`. ctrl-c lands at once (no further command of
//! the flight is sent); a second ctrl-c, whenever it comes, calls `/all/emergency`.
//! `--dry-run` addresses every command to the unused group 8 (README, "Dry run").

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_bridge::{
    CrazyfliesYaml, Crazyswarm2Params, DRY_RUN_GROUP_MASK, GO_TO_SPEED_MPS, GoToPlan, LAND_HEIGHT_M, MAX_PIECES,
    PiecewisePoly, PlanCheck, TAKEOFF_SPEED_MPS, read_trajectory_csv,
};
use brswarm_config::RunConfig;
use brswarm_ros2::{
    CallPolicy, EmptyRequest, EmptyResponse, GoToRequest, LandRequest, Point, Ros2Node, ServiceCaller,
    StartTrajectoryRequest, TakeoffRequest, TrajectoryPolynomialPiece, UploadTrajectoryRequest, type_names,
};
use brswarm_service::Shutdown;

use crate::launch::output::out_line;

/// Options of `brswarm fly`.
#[derive(Debug, Clone, clap::Args)]
pub struct FlyArgs {
    /// The run config (TOML): agent names, `[bridge]` Crazyswarm2 settings and limits.
    pub config: PathBuf,
    /// Folder of `<agent name>.csv` trajectories (`brswarm sim --trajectory-csv DIR`).
    #[arg(long, value_name = "DIR")]
    pub trajectories: PathBuf,
    /// Override a config key by its dotted path (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Time scale of `start_trajectory` (> 0; 2 = twice as slow). Default 1.
    #[arg(long, default_value_t = 1.0)]
    pub timescale: f64,
    /// Address every command to the unused group 8 (no drone executes them); point it at
    /// Crazyswarm2's `backend:=sim` or the test peer.
    #[arg(long)]
    pub dry_run: bool,
}

/// Trajectory slot used on every drone.
const TRAJECTORY_ID: u8 = 1;

/// How long after the landing command a second ctrl-c still sends `/all/emergency`
/// beyond the landing's own duration, s.
const EMERGENCY_WINDOW_S: f64 = 2.0;

/// Duration of the final landing, s.
const LAND_S: f64 = 3.0;

/// Where each agent is after its take-off, m: its `crazyflies.yaml` `initial_position`
/// (`bridge.crazyflies_yaml`; without one, under its start on the floor) at
/// `bridge.takeoff_height_m`.
pub fn takeoff_points(config: &RunConfig, names: &[String]) -> anyhow::Result<Vec<nalgebra::Vector3<f64>>> {
    let b = &config.bridge;
    let initial = if b.crazyflies_yaml.is_empty() {
        config.scenario().agents.iter().map(|a| a.start).collect()
    } else {
        CrazyfliesYaml::load(std::path::Path::new(&b.crazyflies_yaml))?.for_agents(names, &b.crazyflies_yaml)?
    };
    Ok(initial
        .into_iter()
        .map(|p: nalgebra::Vector3<f64>| nalgebra::Vector3::new(p.x, p.y, b.takeoff_height_m))
        .collect())
}

struct Robot {
    name: String,
    traj: PiecewisePoly,
    takeoff: ServiceCaller<TakeoffRequest, EmptyResponse>,
    go_to: ServiceCaller<GoToRequest, EmptyResponse>,
    land: ServiceCaller<LandRequest, EmptyResponse>,
    upload: ServiceCaller<UploadTrajectoryRequest, EmptyResponse>,
    start: ServiceCaller<StartTrajectoryRequest, EmptyResponse>,
}

fn pieces(traj: &PiecewisePoly) -> Vec<TrajectoryPolynomialPiece> {
    let f = |c: &[f64; 8]| c.iter().map(|v| *v as f32).collect::<Vec<f32>>();
    traj.pieces
        .iter()
        .map(|p| TrajectoryPolynomialPiece {
            poly_x: f(&p.coeffs[0]),
            poly_y: f(&p.coeffs[1]),
            poly_z: f(&p.coeffs[2]),
            poly_yaw: f(&p.coeffs[3]),
            duration: brswarm_ros2::Duration::from_secs_f64(p.duration_s),
        })
        .collect()
}

/// Sleeps `s` seconds unless ctrl-c comes first; true when it did.
fn sleep_or_interrupt(shutdown: &Shutdown, s: f64) -> bool {
    let until = Instant::now() + Duration::from_secs_f64(s.max(0.0));
    while Instant::now() < until {
        if shutdown.is_requested() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    shutdown.is_requested()
}

/// Runs `brswarm fly`.
pub fn run(args: &FlyArgs) -> anyhow::Result<()> {
    let shutdown = Shutdown::install()?;
    if !(args.timescale.is_finite() && args.timescale > 0.0) {
        bail!("--timescale {}: must be a number > 0", args.timescale);
    }
    let mut sets = args.set.clone();
    sets.push("bridge.backend=\"crazyswarm2\"".into());
    if args.dry_run {
        sets.push("bridge.dry_run=true".into());
    }
    let config = RunConfig::load(&args.config, &sets)?;
    let params = Crazyswarm2Params::from_config(&config)?;
    let group_mask = if args.dry_run { DRY_RUN_GROUP_MASK } else { 0 };
    let (vmax, amax) = (config.bridge.max_speed_mps, config.bridge.max_accel_mps2);

    // Read and check everything before joining ROS 2: nothing is sent for an unsafe plan.
    let mut trajectories = Vec::new();
    for name in &params.names {
        let path = args.trajectories.join(format!("{name}.csv"));
        let traj = read_trajectory_csv(&path)?;
        if traj.pieces.len() > MAX_PIECES {
            bail!("{}: {} pieces exceed the Crazyflie's {MAX_PIECES}", path.display(), traj.pieces.len());
        }
        // Time stretched by the timescale: speeds / s, accelerations / s².
        let s = args.timescale;
        let peaks = traj.peaks(100);
        if peaks.speed_mps.0 / s > vmax || peaks.accel_mps2.0 / (s * s) > amax {
            bail!(
                "{}: at timescale {s} it peaks at {:.2} m/s and {:.2} m/s², above bridge.max_speed_mps = {vmax} / bridge.max_accel_mps2 = {amax}",
                path.display(),
                peaks.speed_mps.0 / s,
                peaks.accel_mps2.0 / (s * s)
            );
        }
        trajectories.push(traj);
    }
    let check = PlanCheck::from_config(&config);
    check
        .check_trajectories(&params.names, &trajectories)
        .with_context(|| format!("{}: refusing to fly, nothing sent", args.trajectories.display()))?;
    let takeoff = takeoff_points(&config, &params.names)?;
    let firsts: Vec<nalgebra::Vector3<f64>> = trajectories.iter().map(|t| t.position(0.0)).collect();
    let go_to = check
        .plan_go_to(&params.names, &takeoff, &firsts, GO_TO_SPEED_MPS)
        .context("the go_to from the take-off points to the trajectories' starts: refusing to fly, nothing sent")?;
    if go_to.groups.len() > 1 {
        out_line(&format!("fly: go_to to the starts in {} groups, one after the other", go_to.groups.len()));
    }

    let mut node = Ros2Node::open("/brswarm", "fly", &params.dds).context("joining ROS 2")?;
    let emergency: ServiceCaller<EmptyRequest, EmptyResponse> = node.client("/all/emergency", &type_names::empty())?;
    let mut robots = Vec::new();
    for (name, traj) in params.names.iter().zip(trajectories) {
        let srv = |s: &str| format!("/{name}/{s}");
        robots.push(Robot {
            name: name.clone(),
            traj,
            takeoff: node.client(&srv("takeoff"), &type_names::takeoff())?,
            go_to: node.client(&srv("go_to"), &type_names::go_to())?,
            land: node.client(&srv("land"), &type_names::land())?,
            upload: node.client(&srv("upload_trajectory"), &type_names::upload_trajectory())?,
            start: node.client(&srv("start_trajectory"), &type_names::start_trajectory())?,
        });
    }
    emergency.wait_for_service(&node, params.server_timeout).context("waiting for the Crazyswarm2 server")?;
    for r in &robots {
        r.takeoff.wait_for_service(&node, params.server_timeout)?;
        r.go_to.wait_for_service(&node, params.server_timeout)?;
        r.upload.wait_for_service(&node, params.server_timeout)?;
        r.start.wait_for_service(&node, params.server_timeout)?;
        r.land.wait_for_service(&node, params.server_timeout)?;
    }
    let policy: CallPolicy = params.policy;
    out_line(&format!("fly: {} drones, trajectories from {}", robots.len(), args.trajectories.display()));

    let result = fly(&robots, &params, group_mask, args.timescale, policy, &config, &go_to, &shutdown);
    // Every exit path lands (a second ctrl-c: emergency).
    let land_result = land_all(&robots, &params, group_mask, policy, &shutdown, &emergency);
    result.and(land_result)
}

#[allow(clippy::too_many_arguments)]
fn fly(
    robots: &[Robot],
    params: &Crazyswarm2Params,
    group_mask: u8,
    timescale: f64,
    policy: CallPolicy,
    config: &RunConfig,
    go_to: &GoToPlan,
    shutdown: &Shutdown,
) -> anyhow::Result<()> {
    let height = config.bridge.takeoff_height_m;
    let mut wait_s: f64 = 1.0;
    for (r, initial) in robots.iter().zip(&params.initial_m) {
        if shutdown.is_requested() {
            return Ok(());
        }
        let d = ((height - initial.z).max(0.0) / TAKEOFF_SPEED_MPS).max(1.0);
        let req =
            TakeoffRequest { group_mask, height: height as f32, duration: brswarm_ros2::Duration::from_secs_f64(d) };
        r.takeoff.call(&req, policy).with_context(|| format!("takeoff of {}", r.name))?;
        wait_s = wait_s.max(d);
    }
    if sleep_or_interrupt(shutdown, wait_s + 0.2) {
        return Ok(());
    }
    // The go_to to the starts, group by group (checked: no conflict within a group, the
    // others hover at their take-off points or starts).
    for (g, group) in go_to.groups.iter().enumerate() {
        for m in group {
            if shutdown.is_requested() {
                return Ok(());
            }
            let r = &robots[m.agent];
            let req = GoToRequest {
                group_mask,
                relative: false,
                goal: Point { x: m.to_m.x, y: m.to_m.y, z: m.to_m.z },
                yaw: 0.0,
                duration: brswarm_ros2::Duration::from_secs_f64(m.duration_s),
            };
            r.go_to.call(&req, policy).with_context(|| format!("go_to of {}", r.name))?;
        }
        if sleep_or_interrupt(shutdown, go_to.group_duration_s(g) + 0.2) {
            return Ok(());
        }
    }
    for r in robots {
        if shutdown.is_requested() {
            return Ok(());
        }
        let req = UploadTrajectoryRequest { trajectory_id: TRAJECTORY_ID, piece_offset: 0, pieces: pieces(&r.traj) };
        r.upload.call(&req, policy).with_context(|| format!("upload_trajectory of {}", r.name))?;
    }
    let req = StartTrajectoryRequest {
        group_mask,
        trajectory_id: TRAJECTORY_ID,
        timescale: timescale as f32,
        reversed: false,
        relative: false,
    };
    for r in robots {
        if shutdown.is_requested() {
            return Ok(());
        }
        r.start.call(&req, policy).with_context(|| format!("start_trajectory of {}", r.name))?;
    }
    let longest = robots.iter().map(|r| r.traj.duration_s()).fold(0.0, f64::max) * timescale;
    out_line(&format!("fly: trajectories started ({longest:.1} s)"));
    sleep_or_interrupt(shutdown, longest + 0.5);
    Ok(())
}

/// Lands every drone; a second ctrl-c — before, during or up to
/// [`EMERGENCY_WINDOW_S`] after the landing — calls `/all/emergency` at once.
fn land_all(
    robots: &[Robot],
    params: &Crazyswarm2Params,
    group_mask: u8,
    policy: CallPolicy,
    shutdown: &Shutdown,
    emergency: &ServiceCaller<EmptyRequest, EmptyResponse>,
) -> anyhow::Result<()> {
    let emergency_stop = || -> anyhow::Result<()> {
        out_line("fly: interrupted twice: /all/emergency");
        emergency.call(&EmptyRequest::default(), policy).context("/all/emergency")?;
        bail!("interrupted twice: emergency stop sent");
    };
    let height = params.floor_z_m + LAND_HEIGHT_M;
    let req =
        LandRequest { group_mask, height: height as f32, duration: brswarm_ros2::Duration::from_secs_f64(LAND_S) };
    let mut failed = Vec::new();
    for r in robots {
        if shutdown.emergency_requested() {
            return emergency_stop();
        }
        if let Err(e) = r.land.call(&req, policy) {
            failed.push(format!("land of {}: {e}", r.name));
        }
    }
    out_line("fly: landing");
    let until = Instant::now() + Duration::from_secs_f64(LAND_S + EMERGENCY_WINDOW_S);
    while Instant::now() < until {
        if shutdown.emergency_requested() {
            return emergency_stop();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    if !failed.is_empty() {
        bail!("{}", failed.join("; "));
    }
    Ok(())
}
