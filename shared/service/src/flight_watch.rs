//! Whether the drones are down, for processes that must outlive the flight.
//!
//! When the launcher dies (SIGKILL, a crash) every child gets SIGTERM (its
//! `PR_SET_PDEATHSIG`); a closed terminal or `kill` gives the same. The bridge then lands
//! every drone; the recorder must go on recording until the landing is in the file, and
//! mocap must go on feeding the bridge (it confirms touch-down by mocap). Such a process
//! calls [`ServiceContext::outlive_flight`](crate::ServiceContext::outlive_flight) and a
//! signal then stops it only once [`flight_down`] says so (`docs/safety.md`, "Signals").

use std::time::{Duration, Instant};

use brswarm_msgs::{Bus, Health, ProcessKind, SafetyReport, Subscriber, topic};

use crate::ServiceError;

/// The longest a process outlives the flight after a signal: the bridge's own landing limit
/// (30 s, `brswarm_bridge::LAND_TIMEOUT_S`) plus 10 s for a lander to take over.
pub const OUTLIVE_LIMIT: Duration = Duration::from_secs(40);

/// How long without a heartbeat of a bridge (or lander) after the signal counts as "no bridge
/// is left to land anything": 3 s (the launcher's watchdog is 2 s; the lander takes over in
/// 0.2 s).
pub const BRIDGE_GONE_AFTER: Duration = Duration::from_secs(3);

/// Why a process that outlives the flight may stop now, or `None` to go on.
///
/// `all_down`: the last `bridge/safety` report says every drone is down (`None`: no report
/// heard). `bridge_silent`: how long since the last heartbeat of a bridge-kind process
/// (bridge or lander), or since the watch began when none was heard. `since_signal`: how long
/// since the signal.
///
/// # Example
/// ```
/// use std::time::Duration;
/// use brswarm_service::flight_down;
/// let s = Duration::from_secs;
/// assert_eq!(flight_down(Some(false), s(0), s(5)), None); // landing: record on
/// assert_eq!(flight_down(Some(true), s(0), s(5)), Some("every drone reported down"));
/// assert!(flight_down(Some(false), s(4), s(5)).is_some()); // no bridge left
/// assert!(flight_down(None, s(0), s(41)).is_some()); // the stated limit
/// ```
pub fn flight_down(all_down: Option<bool>, bridge_silent: Duration, since_signal: Duration) -> Option<&'static str> {
    if all_down == Some(true) {
        Some("every drone reported down")
    } else if bridge_silent >= BRIDGE_GONE_AFTER {
        Some("no bridge or lander heard for 3 s")
    } else if since_signal >= OUTLIVE_LIMIT {
        Some("the 40 s limit after the signal passed")
    } else {
        None
    }
}

/// The bridge's reports and heartbeats, read for [`flight_down`].
pub struct FlightWatch {
    safety: Subscriber<SafetyReport>,
    health: Subscriber<Health>,
    all_down: Option<bool>,
    bridge_beat: Option<Instant>,
    opened: Instant,
}

impl FlightWatch {
    /// Subscribes to `bridge/safety` and `health` on `bus`.
    pub fn open(bus: &Bus) -> Result<Self, ServiceError> {
        Ok(Self {
            safety: bus.subscriber(topic::BRIDGE_SAFETY)?,
            health: bus.subscriber(topic::HEALTH)?,
            all_down: None,
            bridge_beat: None,
            opened: Instant::now(),
        })
    }

    /// Reads what arrived.
    pub fn poll(&mut self) -> Result<(), ServiceError> {
        let all_down = &mut self.all_down;
        self.safety.drain_with(|r: &SafetyReport| *all_down = Some(r.all_down()))?;
        let beat = &mut self.bridge_beat;
        self.health.drain_with(|h: &Health| {
            if h.kind() == Ok(ProcessKind::Bridge) {
                *beat = Some(Instant::now());
            }
        })?;
        Ok(())
    }

    /// [`flight_down`] now, for a signal that came at `signal_at`.
    pub fn down(&self, signal_at: Instant) -> Option<&'static str> {
        let silent = self.bridge_beat.unwrap_or(self.opened.max(signal_at)).elapsed();
        flight_down(self.all_down, silent, signal_at.elapsed())
    }
}
