//! The launcher's own emergency line: a Crazyswarm2 `/all/emergency` client of its own,
//! apart from the bridge's, so an emergency stop gets through when the bridge is dead,
//! hung or the cause (`docs/safety.md`, "Emergency").
//!
//! The client lives on a thread of its own (the ROS 2 node is made and used there), joins
//! the graph when the run starts — discovered before take-off — and answers each
//! [`EmergencyLine::fire`] with the call's outcome: retried until answered within
//! [`EMERGENCY_LIMIT_S`], or failed.

use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

use brswarm_bridge::{Crazyswarm2Params, SERVER_UP_SERVICE};
use brswarm_config::RunConfig;
use brswarm_ros2::{CallPolicy, CallStatus, EmptyRequest, EmptyResponse, Ros2Node, ServiceCaller, type_names};

/// How long an emergency stop is retried before it is reported failed, s: 2 s, every
/// attempt waiting 0.2 s for its answer (10 attempts).
pub const EMERGENCY_LIMIT_S: f64 = 2.0;

/// Each attempt's wait for the answer, s.
const ATTEMPT_S: f64 = 0.2;

/// A `/all/emergency` client on a ROS 2 node of its own.
pub struct EmergencyClient {
    node: Ros2Node,
    caller: ServiceCaller<EmptyRequest, EmptyResponse>,
}

impl EmergencyClient {
    /// Joins the ROS 2 graph of `config` (its domain and interface, as the bridge does) as
    /// node `/brswarm/<name>` with a client of `/all/emergency`, and waits up to `wait` for
    /// the server to offer it.
    pub fn connect(config: &RunConfig, name: &str, wait: Duration) -> Result<Self, String> {
        let dds = Crazyswarm2Params::dds_from_config(config).map_err(|e| e.to_string())?;
        let mut node = Ros2Node::open("/brswarm", name, &dds).map_err(|e| format!("joining ROS 2: {e}"))?;
        let caller = node
            .client(SERVER_UP_SERVICE, &type_names::empty())
            .map_err(|e| format!("a client of {SERVER_UP_SERVICE}: {e}"))?;
        let me = Self { node, caller };
        me.caller.wait_for_service(&me.node, wait).map_err(|e| e.to_string())?;
        Ok(me)
    }

    /// Calls `/all/emergency`, retried until answered within `limit`: `Ok(attempts)`, or
    /// why it failed.
    pub fn call(&self, limit: Duration) -> Result<u32, String> {
        let attempts = ((limit.as_secs_f64() / ATTEMPT_S).ceil() as u32).max(1);
        let policy = CallPolicy { attempts, attempt_timeout: Duration::from_secs_f64(ATTEMPT_S) };
        let mut call = self.caller.start_call(EmptyRequest::default(), policy).map_err(|e| e.to_string())?;
        let until = Instant::now() + limit + Duration::from_millis(100);
        loop {
            match self.caller.poll_call(&mut call) {
                CallStatus::Answered(_) => return Ok(call.attempts_sent()),
                CallStatus::Failed(e) => return Err(format!("{SERVER_UP_SERVICE}: {e}")),
                CallStatus::Pending if Instant::now() > until => {
                    return Err(format!(
                        "{SERVER_UP_SERVICE}: no answer within {:.1} s ({} attempts)",
                        limit.as_secs_f64(),
                        call.attempts_sent()
                    ));
                }
                CallStatus::Pending => std::thread::sleep(Duration::from_millis(1)),
            }
        }
    }
}

/// What the emergency line's thread tells the launcher.
#[derive(Debug, Clone, PartialEq)]
pub enum LineReport {
    /// Connected and the server's `/all/emergency` discovered.
    Ready,
    /// Could not connect or discover (the line still tries when fired).
    NotReady(String),
    /// An emergency stop's outcome: attempts when answered, or why it failed.
    Fired(Result<u32, String>),
}

/// The emergency client on its thread.
pub struct EmergencyLine {
    fire: Sender<()>,
    reports: Receiver<LineReport>,
}

impl EmergencyLine {
    /// Starts the thread: it connects (waiting up to `bridge.server_timeout_s` for the
    /// server), reports [`LineReport::Ready`] or [`LineReport::NotReady`], then calls the
    /// emergency each time it is fired.
    pub fn start(config: &RunConfig) -> Self {
        let (fire, fired) = channel::<()>();
        let (report, reports) = channel();
        let config = config.clone();
        let wait = Duration::from_secs_f64(config.bridge.server_timeout_s);
        let spawned = std::thread::Builder::new().name("emergency-line".into()).spawn(move || {
            let limit = Duration::from_secs_f64(EMERGENCY_LIMIT_S);
            let mut client = match EmergencyClient::connect(&config, "launcher_emergency", wait) {
                Ok(c) => {
                    let _ = report.send(LineReport::Ready);
                    Some(c)
                }
                Err(e) => {
                    let _ = report.send(LineReport::NotReady(e));
                    None
                }
            };
            while fired.recv().is_ok() {
                if client.is_none() {
                    client = EmergencyClient::connect(&config, "launcher_emergency", Duration::from_millis(200))
                        .map_err(|e| {
                            let _ = report.send(LineReport::Fired(Err(format!("not connected: {e}"))));
                        })
                        .ok();
                }
                if let Some(c) = &client {
                    let _ = report.send(LineReport::Fired(c.call(limit)));
                }
            }
        });
        if let Err(e) = spawned {
            let (_, none) = channel();
            let (dead, _) = channel();
            let line = Self { fire: dead, reports: none };
            crate::launch::output::err_line(&format!("emergency line: could not start its thread: {e}"));
            return line;
        }
        Self { fire, reports }
    }

    /// Sends the emergency stop (its outcome comes as [`LineReport::Fired`]).
    pub fn fire(&self) {
        let _ = self.fire.send(());
    }

    /// The next report, if any.
    pub fn try_report(&self) -> Option<LineReport> {
        self.reports.try_recv().ok()
    }
}
