//! The pre-flight's checks, each done by the code the flight itself runs: the config's
//! validation (`brswarm-config`), the bridge's `crazyflies.yaml` reading, take-off
//! point checks (`PlanCheck`) and Crazyswarm2 endpoint waits, the mocap service's
//! source and tracker.

use std::path::Path;
use std::time::Duration;

use brswarm_bridge::{CrazyfliesYaml, Crazyswarm2Params, PlanCheck, SERVER_UP_SERVICE, probe_crazyswarm2};
use brswarm_config::{BridgeBackend, MocapSource, RunConfig};
use nalgebra::Vector3;

use super::Checklist;
use super::radio::radio;

/// Runs every check of `config_path` with `sets`, listening to the mocap source and the
/// Crazyswarm2 graph for up to `wait` (both at once).
pub fn preflight(config_path: &Path, sets: &[String], wait: Duration) -> Checklist {
    let mut list = Checklist::default();
    // the config as `launch` takes it: valid, and real drones on real mocap
    let config = match RunConfig::load(config_path, sets).and_then(|c| c.check_stack_mocap().map(|()| c)) {
        Ok(c) => c,
        Err(e) => {
            list.fail("config", e.to_string());
            list.skip("the rest", "needs a valid config");
            return list;
        }
    };
    let names: Vec<String> = config.scenario().agents.iter().map(|a| a.name.clone()).collect();
    list.pass(
        "config",
        format!(
            "{}: valid (every key; starts and goals inside the workspace, out of the obstacles, \
             >= game.safety_distance_m apart); {} agents ({}), bridge.backend = {}, mocap.source = {}",
            config_path.display(),
            names.len(),
            names.join(", "),
            config.bridge.backend.as_str(),
            config.mocap.source.as_str()
        ),
    );
    let crazyswarm2 = config.bridge.backend == BridgeBackend::Crazyswarm2;
    let domain = config.ros_domain();
    if crazyswarm2 || config.mocap.source == MocapSource::Poses {
        list.pass("ROS 2 domain", format!("{domain}: the bridge, the poses source and brswarm emergency join it"));
    } else {
        list.skip("ROS 2 domain", format!("{domain}; unused: bridge.backend = sim and mocap.source is not poses"));
    }
    let yaml_points = crazyflies_yaml(&mut list, &config, &names, crazyswarm2);
    let (mocap, server) = std::thread::scope(|s| {
        let mocap = s.spawn(|| probe_mocap(&config, wait));
        let server = s.spawn(|| crazyswarm2.then(|| probe_server(&config, &names, wait)));
        (mocap.join(), server.join())
    });
    let mocap_points = match mocap {
        Ok(m) => report_mocap(&mut list, &config, m),
        Err(_) => {
            list.fail("mocap", "the mocap probe panicked");
            None
        }
    };
    let check = PlanCheck::from_config(&config);
    let height = config.bridge.takeoff_height_m;
    for (label, points) in
        [("take-off points (mocap)", mocap_points), ("take-off points (crazyflies.yaml)", yaml_points)]
    {
        let Some(points) = points else {
            // shown skipped, not dropped: the pre-flight lists every check it knows
            let why = if label.ends_with("(mocap)") {
                "needs every body tracked by a real mocap source (natnet, poses, replay)"
            } else {
                "needs bridge.crazyflies_yaml read (bridge.backend = crazyswarm2)"
            };
            list.skip(label, why);
            continue;
        };
        let lifted: Vec<Vector3<f64>> = points.iter().map(|p| Vector3::new(p.x, p.y, height)).collect();
        list.result(
            label,
            check.check_points(&names, &lifted).map(|()| {
                format!(
                    "at bridge.takeoff_height_m = {height} m: inside the geofence, out of the obstacles, \
                     >= game.safety_distance_m = {} m apart{}",
                    check.safety_distance_m,
                    closest(&names, &lifted)
                )
            }),
        );
    }
    match server {
        Ok(Some(lines)) => list.items.extend(lines.items),
        Ok(None) => list.skip("Crazyswarm2", "bridge.backend = sim: no server, robots or radios to reach"),
        Err(_) => list.fail("Crazyswarm2 server", "the Crazyswarm2 probe panicked"),
    }
    list
}

/// `", closest: cf1–cf2 1.000 m"` (empty for one agent).
fn closest(names: &[String], p: &[Vector3<f64>]) -> String {
    let mut best: Option<(usize, usize, f64)> = None;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = (p[i] - p[j]).norm();
            if best.is_none_or(|b| d < b.2) {
                best = Some((i, j, d));
            }
        }
    }
    best.map_or_else(String::new, |(i, j, d)| format!(" (closest: {}–{} {d:.3} m)", names[i], names[j]))
}

/// `crazyflies.yaml` against the agents (the bridge's own reading); the robots'
/// initial positions when it passed.
fn crazyflies_yaml(
    list: &mut Checklist,
    config: &RunConfig,
    names: &[String],
    crazyswarm2: bool,
) -> Option<Vec<Vector3<f64>>> {
    let path = &config.bridge.crazyflies_yaml;
    if !crazyswarm2 {
        list.skip("crazyflies.yaml", "bridge.backend = sim: no robots");
        return None;
    }
    if path.is_empty() {
        list.skip(
            "crazyflies.yaml",
            "bridge.crazyflies_yaml is not set: the drones are taken to sit under their starts",
        );
        return None;
    }
    let yaml = match CrazyfliesYaml::load(Path::new(path)) {
        Ok(y) => y,
        Err(e) => {
            list.fail("crazyflies.yaml", e.to_string());
            return None;
        }
    };
    match yaml.for_agents(names, path) {
        Ok(points) => {
            let idle: Vec<&str> = yaml.names().into_iter().filter(|r| !names.iter().any(|n| n == r)).collect();
            let mut detail = format!("{path}: every agent is an enabled robot ({})", names.join(", "));
            if !idle.is_empty() {
                detail += &format!(
                    "; enabled but no agent's: {} (the server connects it, nothing flies it)",
                    idle.join(", ")
                );
            }
            list.pass("crazyflies.yaml", detail);
            Some(points)
        }
        Err(e) => {
            list.fail("crazyflies.yaml", e.to_string());
            None
        }
    }
}

/// What probing the mocap source gave: `None` for the simulated source (nothing to
/// reach).
type MocapOutcome = Option<Result<brswarm_mocap::MocapProbe, brswarm_mocap::SourceError>>;

fn probe_mocap(config: &RunConfig, wait: Duration) -> MocapOutcome {
    (config.mocap.source != MocapSource::Sim).then(|| brswarm_mocap::probe(config, wait))
}

/// Where the mocap source is, for the messages.
fn mocap_where(config: &RunConfig) -> String {
    match config.mocap.source {
        MocapSource::Natnet => format!(" from {}", config.mocap.natnet_server),
        MocapSource::Poses => {
            format!(" on {} in ROS 2 domain {}", config.mocap.poses_topic, config.mocap.ros_domain_id)
        }
        MocapSource::Replay => format!(" from {}", config.mocap.replay_file),
        MocapSource::Sim => String::new(),
    }
}

/// The mocap items; every agent's tracked position when all are tracked.
fn report_mocap(list: &mut Checklist, config: &RunConfig, outcome: MocapOutcome) -> Option<Vec<Vector3<f64>>> {
    let probe = match outcome {
        None => {
            list.skip("mocap", "mocap.source = sim: simulated, nothing to reach");
            return None;
        }
        Some(Err(e)) => {
            list.fail("mocap", format!("{}{}: {e}", config.mocap.source.as_str(), mocap_where(config)));
            return None;
        }
        Some(Ok(p)) => p,
    };
    let source = format!("{}{}", probe.source, mocap_where(config));
    if probe.frames == 0 {
        let note = if probe.note.is_empty() { String::new() } else { format!(" ({})", probe.note) };
        list.fail(
            "mocap",
            format!("{source}: no frame in {:.1} s: is the mocap system streaming?{note}", probe.waited_s),
        );
        return None;
    }
    let bad = if probe.bad_inputs > 0 { format!(", {} malformed", probe.bad_inputs) } else { String::new() };
    list.pass(
        "mocap",
        format!(
            "{source}: {} frames in {:.1} s ({:.0} Hz{bad}), bodies: {}",
            probe.frames,
            probe.waited_s,
            probe.rate_hz,
            probe.bodies.join(", ")
        ),
    );
    let mut all = true;
    for a in &probe.agents {
        let what = format!("body {}", a.name);
        match a.position_m {
            _ if !probe.bodies.contains(&a.name) => {
                all = false;
                list.fail(
                    &what,
                    format!(
                        "no rigid body named {} (bodies: {}): name it as the agent (agent.<i>.name)",
                        a.name,
                        probe.bodies.join(", ")
                    ),
                );
            }
            Some(p) if a.tracked_now => list.pass(
                &what,
                format!(
                    "tracked in {} of {} frames, at ({:.2}, {:.2}, {:.2}) m",
                    a.tracked_frames, probe.frames, p[0], p[1], p[2]
                ),
            ),
            _ => {
                all = false;
                list.fail(
                    &what,
                    format!(
                        "known to {} but not tracked (tracked in {} of {} frames, not in the last): markers hidden?",
                        probe.source, a.tracked_frames, probe.frames
                    ),
                );
            }
        }
    }
    all.then(|| probe.agents.iter().filter_map(|a| a.position_m.map(Vector3::from)).collect())
}

/// The Crazyswarm2 items: the server and every robot's endpoints (the backend's waits).
fn probe_server(config: &RunConfig, names: &[String], wait: Duration) -> Checklist {
    let mut list = Checklist::default();
    let dds = match Crazyswarm2Params::dds_from_config(config) {
        Ok(d) => d,
        Err(e) => {
            list.fail("Crazyswarm2 server", e.to_string());
            return list;
        }
    };
    let domain = config.ros_domain();
    let server_timeout = Duration::from_secs_f64(config.bridge.server_timeout_s);
    let probe = match probe_crazyswarm2(names, &dds, server_timeout, wait) {
        Ok(p) => p,
        Err(e) => {
            list.fail("Crazyswarm2 server", e.to_string());
            return list;
        }
    };
    if !probe.server_up {
        list.fail(
            "Crazyswarm2 server",
            format!(
                "no {SERVER_UP_SERVICE} within bridge.server_timeout_s = {:.1} s in {domain}: is \
                 crazyflie_server running on that domain (and bridge.dds_interface, bridge.service_mapping = {} \
                 right)?",
                probe.server_timeout_s,
                config.bridge.service_mapping.as_str()
            ),
        );
        list.skip("robots", "need the server");
        return list;
    }
    list.pass("Crazyswarm2 server", format!("{SERVER_UP_SERVICE} found in {domain}"));
    for r in &probe.robots {
        let what = format!("robot {}", r.name);
        if r.missing.is_empty() {
            list.pass(&what, "takeoff, land, notify_setpoints_stop, go_to served; cmd_full_state subscribed");
        } else {
            // all five endpoints gone: the server does not know the robot at all
            let hint = if r.missing.len() >= 5 {
                "is it enabled in the server's crazyflies.yaml?"
            } else {
                "the server offers this robot only in part"
            };
            list.fail(&what, format!("missing: {} ({hint})", r.missing.join(", ")));
        }
    }
    for r in &probe.robots {
        list.result(&format!("radio {}", r.name), radio(r, probe.status_wait_s, config.safety.battery_start_v));
    }
    list
}
