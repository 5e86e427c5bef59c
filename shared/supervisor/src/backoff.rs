//! The planners' restart back-off.

/// Doublings of the back-off at most (2¹⁰ × the base: 512 s at the default 0.5 s).
pub const MAX_DOUBLINGS: u32 = 10;

/// The wait before restarting a planner (s): `base_s` (`launch.restart_backoff_s`,
/// default 0.5 s) doubled per earlier restart of this same planner (`restarts`), unless
/// its last incarnation ran longer than `reset_s` (default 30 s; then `base_s` again).
/// At most [`MAX_DOUBLINGS`] doublings.
///
/// # Example
/// ```
/// use brswarm_supervisor::restart_backoff_s;
/// assert_eq!(restart_backoff_s(0.5, 0, 1.0, 30.0), 0.5);
/// assert_eq!(restart_backoff_s(0.5, 1, 1.0, 30.0), 1.0); // a quick second failure: doubled
/// assert_eq!(restart_backoff_s(0.5, 2, 1.0, 30.0), 2.0);
/// assert_eq!(restart_backoff_s(0.5, 2, 31.0, 30.0), 0.5); // it ran 31 s: reset
/// ```
pub fn restart_backoff_s(base_s: f64, restarts: u32, ran_s: f64, reset_s: f64) -> f64 {
    let k = if ran_s > reset_s { 0 } else { restarts.min(MAX_DOUBLINGS) };
    base_s * f64::from(1u32 << k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_backoff_doubles_per_quick_restart_of_the_same_planner() {
        let waits: Vec<f64> = (0..5).map(|k| restart_backoff_s(0.5, k, 1.0, 30.0)).collect();
        assert_eq!(waits, [0.5, 1.0, 2.0, 4.0, 8.0]);
        assert_eq!(restart_backoff_s(0.25, 3, 29.9, 30.0), 2.0);
    }

    #[test]
    fn a_planner_that_ran_longer_than_the_reset_starts_again_from_the_base() {
        assert_eq!(restart_backoff_s(0.5, 4, 30.1, 30.0), 0.5);
        assert_eq!(restart_backoff_s(0.5, 4, 600.0, 30.0), 0.5);
        // 30 s exactly is still a quick restart
        assert_eq!(restart_backoff_s(0.5, 4, 30.0, 30.0), 8.0);
    }

    #[test]
    fn the_doubling_stops_at_ten() {
        assert_eq!(restart_backoff_s(0.5, MAX_DOUBLINGS, 0.0, 30.0), 512.0);
        assert_eq!(restart_backoff_s(0.5, u32::MAX, 0.0, 30.0), 512.0);
    }
}
