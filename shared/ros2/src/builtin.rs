//! `builtin_interfaces/Time` and `builtin_interfaces/Duration`.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/Time`: `int32 sec`, `uint32 nanosec` (since the Unix epoch, or
/// since whatever clock the publisher uses).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds, s.
    pub sec: i32,
    /// Nanoseconds within the second, `0..1e9`.
    pub nanosec: u32,
}

/// `builtin_interfaces/Duration`: `int32 sec`, `uint32 nanosec`.
///
/// # Example
/// ```
/// use brswarm_ros2::Duration;
/// let d = Duration::from_secs_f64(2.25);
/// assert_eq!((d.sec, d.nanosec), (2, 250_000_000));
/// assert_eq!(d.as_secs_f64(), 2.25);
/// assert_eq!(Duration::from_secs_f64(-1.0), Duration::default()); // clamped at 0
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds, s.
    pub sec: i32,
    /// Nanoseconds within the second, `0..1e9`.
    pub nanosec: u32,
}

impl Time {
    /// A time of `ns` nanoseconds since the clock's zero (saturating at `i32::MAX` s).
    pub fn from_nanos(ns: u64) -> Self {
        let sec = (ns / 1_000_000_000).min(i32::MAX as u64) as i32;
        Self { sec, nanosec: (ns % 1_000_000_000) as u32 }
    }

    /// The current wall-clock time (Unix epoch), as ROS 2 stamps headers.
    pub fn now() -> Self {
        let ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        Self::from_nanos(ns)
    }

    /// Seconds since the clock's zero.
    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

impl Duration {
    /// A duration of `s` seconds; negative or NaN durations become 0, huge ones
    /// saturate at `i32::MAX` s.
    pub fn from_secs_f64(s: f64) -> Self {
        if s.is_nan() || s <= 0.0 {
            return Self::default();
        }
        let ns = (s * 1e9).round().min(i32::MAX as f64 * 1e9) as u64;
        Self { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
    }

    /// The duration in seconds.
    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

impl ros2_client::Message for Time {}
impl ros2_client::Message for Duration {}
