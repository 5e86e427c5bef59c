//! The planners' restart back-off.

/// The wait before restarting a planner (s): `base_s` doubled per earlier restart of this
/// same planner (`restarts`), unless its last incarnation ran at least `reset_s` (then
/// `base_s` again). The exponent stops at 10.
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
    let k = if ran_s >= reset_s { 0 } else { restarts.min(10) };
    base_s * f64::from(1u32 << k)
}
