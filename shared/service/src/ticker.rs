//! A period timer for status work that is due now and then (heartbeats, safety reports).

use std::time::{Duration, Instant};

/// Due at once, then every `period` after the last time it fired.
///
/// # Example
/// ```
/// use std::time::Duration;
/// let mut t = brswarm_service::Ticker::new(Duration::from_secs(3600));
/// assert!(t.due()); // the first look is due
/// assert!(!t.due()); // then not before the period
/// assert!(t.due_or(true)); // fired by an event
/// t.reset();
/// assert!(t.due());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ticker {
    period: Duration,
    last: Option<Instant>,
}

impl Ticker {
    /// A ticker of `period` that is due at once.
    pub fn new(period: Duration) -> Self {
        Self { period, last: None }
    }

    /// The heartbeat ticker ([`HEARTBEAT_PERIOD`](crate::HEARTBEAT_PERIOD), 200 ms).
    pub fn heartbeat() -> Self {
        Self::new(crate::HEARTBEAT_PERIOD)
    }

    /// True (and restarted) when the period has passed since it last fired, or it never has.
    pub fn due(&mut self) -> bool {
        let now = Instant::now();
        if self.last.is_some_and(|t| now.duration_since(t) < self.period) {
            return false;
        }
        self.last = Some(now);
        true
    }

    /// Fires now when `now` is true (and restarts the period), else as [`due`](Self::due).
    pub fn due_or(&mut self, now: bool) -> bool {
        if now {
            self.last = Some(Instant::now());
            return true;
        }
        self.due()
    }

    /// Due again at the next look.
    pub fn reset(&mut self) {
        self.last = None;
    }
}
