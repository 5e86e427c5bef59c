//! The planners' restart back-off (`docs/safety.md`, "The launcher"): how long a crashed
//! or hung planner waits before it is started again, and whether it still may be.

/// A planner that ran this long before it failed starts again from the base back-off, s.
pub const RESTART_RESET_S: f64 = 30.0;

/// Doublings of the back-off at most (2¹⁰ × the base: 512 s at the default 0.5 s).
pub const MAX_DOUBLINGS: u32 = 10;

/// The wait before restarting a planner that failed after running `ran_s` (s), with
/// `restarts` restarts of the same planner before this one: `base_s`
/// (`launch.restart_backoff_s`, default 0.5 s) doubled per quick restart
/// (`base_s × 2^restarts`, at most [`MAX_DOUBLINGS`] doublings), back to `base_s` when it
/// ran longer than [`RESTART_RESET_S`] (30 s). s.
///
/// # Example
/// ```
/// use brswarm::launch::backoff::restart_backoff_s;
/// assert_eq!(restart_backoff_s(0.5, 0, 2.0), 0.5); // the first restart
/// assert_eq!(restart_backoff_s(0.5, 2, 2.0), 2.0); // the third quick one
/// assert_eq!(restart_backoff_s(0.5, 2, 31.0), 0.5); // it ran 31 s: reset
/// ```
pub fn restart_backoff_s(base_s: f64, restarts: u32, ran_s: f64) -> f64 {
    let doublings = if ran_s > RESTART_RESET_S { 0 } else { restarts.min(MAX_DOUBLINGS) };
    base_s * f64::from(1u32 << doublings)
}

/// Whether one more planner restart is allowed after `restarts_in_run` restarts of any
/// planner in this run, with `limit` (`launch.restart_limit`, default 3) restarts per run
/// at most.
///
/// # Example
/// ```
/// use brswarm::launch::backoff::restart_allowed;
/// assert!(restart_allowed(2, 3));
/// assert!(!restart_allowed(3, 3));
/// ```
pub fn restart_allowed(restarts_in_run: usize, limit: usize) -> bool {
    restarts_in_run < limit
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_backoff_doubles_per_quick_restart_of_the_same_planner() {
        let waits: Vec<f64> = (0..5).map(|k| restart_backoff_s(0.5, k, 1.0)).collect();
        assert_eq!(waits, [0.5, 1.0, 2.0, 4.0, 8.0]);
        assert_eq!(restart_backoff_s(0.25, 3, 29.9), 2.0);
    }

    #[test]
    fn a_planner_that_ran_longer_than_30_s_starts_again_from_the_base() {
        assert_eq!(restart_backoff_s(0.5, 4, RESTART_RESET_S + 0.1), 0.5);
        assert_eq!(restart_backoff_s(0.5, 4, 600.0), 0.5);
        // 30 s exactly is still a quick restart
        assert_eq!(restart_backoff_s(0.5, 4, RESTART_RESET_S), 8.0);
    }

    #[test]
    fn the_doubling_stops_at_ten() {
        assert_eq!(restart_backoff_s(0.5, MAX_DOUBLINGS, 0.0), 512.0);
        assert_eq!(restart_backoff_s(0.5, 11, 0.0), 512.0);
        assert_eq!(restart_backoff_s(0.5, u32::MAX, 0.0), 512.0);
    }

    #[test]
    fn restarts_stop_at_the_limit_per_run() {
        let allowed: Vec<bool> = (0..5).map(|k| restart_allowed(k, 3)).collect();
        assert_eq!(allowed, [true, true, true, false, false]);
        assert!(!restart_allowed(0, 0), "launch.restart_limit = 0: never");
    }
}
