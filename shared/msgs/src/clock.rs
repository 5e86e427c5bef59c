//! Clocks shared by every process on the machine.
//!
//! `CLOCK_MONOTONIC` is system-wide on Linux, so a monotonic stamp taken in one process can be
//! compared with one taken in another (latency, deadlines). Wall time is only for humans and
//! for joining a recording with the outside world.

use std::time::{SystemTime, UNIX_EPOCH};

/// Nanoseconds of `CLOCK_MONOTONIC` (ns since an arbitrary boot-time origin, never jumps).
///
/// Comparable across processes on the same machine; use it for deadlines and latencies.
///
/// ```
/// let a = brswarm_msgs::monotonic_ns();
/// let b = brswarm_msgs::monotonic_ns();
/// assert!(b >= a);
/// ```
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec and CLOCK_MONOTONIC is always supported on
    // Linux, so clock_gettime only writes into `ts`.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    assert_eq!(rc, 0, "CLOCK_MONOTONIC is always available on Linux");
    // tv_sec and tv_nsec are non-negative for CLOCK_MONOTONIC.
    (ts.tv_sec as u64) * 1_000_000_000 + ts.tv_nsec as u64
}

/// Nanoseconds since the Unix epoch (wall clock, may jump when the clock is adjusted).
///
/// Returns 0 if the system clock is set before 1970.
pub fn wall_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}
