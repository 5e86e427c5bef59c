//! The pre-flight look at a Crazyswarm2 server (`brswarm check`): from the ROS 2 graph,
//! the endpoints [`Crazyswarm2Backend::connect`](crate::Crazyswarm2Backend::connect)
//! waits for, found the same way, without calling a service or sending a setpoint; then
//! every robot's own `/<name>/status` (battery, link, supervisor), which reaches the
//! server over the radio: the rehearsal of the radio path with the drones powered on
//! the floor, before any command.

use std::time::{Duration, Instant};

use brswarm_ros2::{DdsOptions, Ros2Node};
use nalgebra::Vector3;

use crate::crazyswarm2_backend::{Robot, emergency_client};
use crate::{BackendError, RobotStatus};

/// What a Crazyswarm2 server offers for a flight of some robots.
#[derive(Debug, Clone, PartialEq)]
pub struct Crazyswarm2Probe {
    /// The server answered the graph: its `/all/emergency` service (announced last) is
    /// there.
    pub server_up: bool,
    /// How long the probe waited for the server at most, s.
    pub server_timeout_s: f64,
    /// How long it listened to the robots' status at most, s (the `wait` given).
    pub status_wait_s: f64,
    /// Per robot, in the order asked: what is missing (empty: ready).
    pub robots: Vec<RobotProbe>,
}

/// One robot's endpoints, as the probe found them.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotProbe {
    /// The robot's name (= the agent's).
    pub name: String,
    /// Its services that are not offered (`/cf2/go_to`), and `a subscriber of
    /// /cf2/cmd_full_state` when nobody subscribes to its setpoints.
    pub missing: Vec<String>,
    /// Its newest `/<name>/status` heard within the status wait (`None`: none came: the
    /// drone is off, out of radio range, or the server does not publish it), its
    /// `received_s` counted from the start of that wait.
    pub status: Option<RobotStatus>,
}

/// Joins the ROS 2 graph with `dds` and looks for the server (`/all/emergency`, up to
/// `server_timeout`, as the backend's connect waits `bridge.server_timeout_s`), then for
/// every robot of `names` (its `takeoff`, `land`, `notify_setpoints_stop`, `go_to`
/// services and a `cmd_full_state` subscriber, up to `wait` from then on): what the
/// backend's connect waits for; then listens to every robot's `/<name>/status` for up
/// to `wait` more (until each sent two). Publishes and calls nothing; robots are looked
/// at only when the server is up. Errors only when the graph cannot be joined.
pub fn probe_crazyswarm2(
    names: &[String],
    dds: &DdsOptions,
    server_timeout: Duration,
    wait: Duration,
) -> Result<Crazyswarm2Probe, BackendError> {
    let ros = |what: &str| {
        let what = what.to_string();
        move |source| BackendError::Ros2 { what, source }
    };
    let mut node = Ros2Node::open("/brswarm", "check", dds).map_err(ros("joining ROS 2"))?;
    let emergency = emergency_client(&mut node)?;
    let mut robots =
        names.iter().map(|name| Robot::open(&mut node, name, Vector3::zeros())).collect::<Result<Vec<_>, _>>()?;
    let server_up = emergency.wait_for_service(&node, server_timeout).is_ok();
    let deadline = Instant::now() + wait;
    let missing: Vec<Vec<String>> =
        robots.iter().map(|r| if server_up { r.missing_endpoints(&node, deadline) } else { Vec::new() }).collect();
    if server_up {
        listen_status(&mut robots, wait);
    }
    let robots = names
        .iter()
        .zip(missing)
        .zip(&robots)
        .map(|((name, missing), r)| RobotProbe { name: name.clone(), missing, status: r.last_status() })
        .collect();
    Ok(Crazyswarm2Probe {
        server_up,
        server_timeout_s: server_timeout.as_secs_f64(),
        status_wait_s: wait.as_secs_f64(),
        robots,
    })
}

/// Takes every robot's `/<name>/status` for `wait`, or until each has sent two (the
/// second one: the link is live, not one sample left in a queue).
fn listen_status(robots: &mut [Robot], wait: Duration) {
    let began = Instant::now();
    loop {
        let now_s = began.elapsed().as_secs_f64();
        for r in robots.iter_mut() {
            r.take_status(now_s);
        }
        if now_s >= wait.as_secs_f64() || robots.iter().all(|r| r.last_status().is_some_and(|s| s.count >= 2)) {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
