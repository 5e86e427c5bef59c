//! Touch-down confirmed by mocap: a drone is down when its pose is on the floor and still.

use nalgebra::Vector3;

/// A pose this close above the floor (or below it) is on the floor, m (0.05 m above
/// `scenario.floor_z_m`, 0 without a floor; Crazyswarm2's `land` ends 0.04 m above it).
pub const TOUCHDOWN_HEIGHT_M: f64 = 0.05;
/// Below this mean speed the drone is still, m/s (0.05 m/s).
pub const TOUCHDOWN_SPEED_MPS: f64 = 0.05;
/// How long the drone must stay on the floor and still, s (0.3 s).
pub const TOUCHDOWN_STILL_S: f64 = 0.3;
/// Longest gap between two poses within one still run, s (0.1 s; a longer gap starts
/// the run again, so two poses alone never confirm anything).
pub const TOUCHDOWN_MAX_GAP_S: f64 = 0.1;

/// One drone's touch-down confirmation from its mocap poses.
///
/// Rule: every pose of a run lasting [`TOUCHDOWN_STILL_S`] is at most
/// [`TOUCHDOWN_HEIGHT_M`] above the floor and within [`TOUCHDOWN_SPEED_MPS`] ×
/// [`TOUCHDOWN_STILL_S`] (1.5 cm) of the run's first pose (mean speed below
/// [`TOUCHDOWN_SPEED_MPS`]; a per-frame speed would be mocap noise differentiated), with no
/// gap longer than [`TOUCHDOWN_MAX_GAP_S`] between poses. The touch-down is confirmed at the
/// pose that completes such a run; a pose off the floor undoes it.
///
/// # Example
/// ```
/// use brswarm_bridge::Touchdown;
/// use nalgebra::Vector3;
/// let mut td = Touchdown::default();
/// for k in 0..=30 {
///     td.on_pose(Vector3::new(1.0, 2.0, 0.01), 0.0, 10.0 + 0.01 * k as f64);
/// }
/// assert!((td.confirmed_s().unwrap() - 10.3).abs() < 1e-9);
/// td.on_pose(Vector3::new(1.0, 2.0, 0.2), 0.0, 10.31); // lifted again
/// assert_eq!(td.confirmed_s(), None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Touchdown {
    /// The first pose of the current run on the floor: time (s) and position (m).
    anchor: Option<(f64, Vector3<f64>)>,
    /// The last pose: time (s) and position (m).
    last: Option<(f64, Vector3<f64>)>,
    /// When the touch-down was confirmed, s.
    confirmed_s: Option<f64>,
}

impl Touchdown {
    /// Takes the pose `position_m` (m) seen at `t_s` (s) with the floor at `floor_z_m`
    /// (m). Returns the confirmation time once confirmed. A non-finite pose is ignored; a
    /// pose older than the last one is ignored.
    pub fn on_pose(&mut self, position_m: Vector3<f64>, floor_z_m: f64, t_s: f64) -> Option<f64> {
        if !position_m.iter().all(|x| x.is_finite()) || !t_s.is_finite() || !floor_z_m.is_finite() {
            return self.confirmed_s;
        }
        if self.last.is_some_and(|(t, _)| t_s < t) {
            return self.confirmed_s;
        }
        let gap_ok = self.last.is_some_and(|(t, _)| t_s - t <= TOUCHDOWN_MAX_GAP_S);
        self.last = Some((t_s, position_m));
        if position_m.z - floor_z_m > TOUCHDOWN_HEIGHT_M {
            self.anchor = None;
            self.confirmed_s = None;
            return None;
        }
        let still_m = TOUCHDOWN_SPEED_MPS * TOUCHDOWN_STILL_S;
        match self.anchor {
            Some((t0, p0)) if gap_ok && (position_m - p0).norm() <= still_m => {
                if self.confirmed_s.is_none() && t_s - t0 >= TOUCHDOWN_STILL_S - 1e-9 {
                    self.confirmed_s = Some(t_s);
                }
            }
            _ => {
                // moved (or a gap): a new run starts here; a confirmed touch-down that
                // slides stays confirmed only while it stays on the floor
                self.anchor = Some((t_s, position_m));
            }
        }
        self.confirmed_s
    }

    /// When the touch-down was confirmed, s (`None`: not, or no longer).
    pub fn confirmed_s(&self) -> Option<f64> {
        self.confirmed_s
    }

    /// The last pose taken: time (s) and position (m).
    pub fn last_pose(&self) -> Option<(f64, Vector3<f64>)> {
        self.last
    }

    /// Forgets the runs and the confirmation, keeping the last pose (a landing starts:
    /// only poses from now on count).
    pub fn restart(&mut self) {
        self.anchor = None;
        self.confirmed_s = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// On the floor (up to 4.5 cm above it) with mm noise and frames at most 50 ms
        /// apart: confirmed at the first frame 0.3 s after the first, never before.
        #[test]
        fn resting_with_noise_confirms_after_the_window(
            floor in -1.0f64..2.0,
            height in 0.0f64..0.045,
            noise in proptest::collection::vec((-0.004f64..0.004, 0.005f64..0.05), 20..80),
        ) {
            let mut td = Touchdown::default();
            let mut t = 0.0;
            let mut expected = None;
            for (dz, dt) in noise {
                let got = td.on_pose(Vector3::new(dz, -dz, floor + height + dz), floor, t);
                if expected.is_none() && t >= TOUCHDOWN_STILL_S - 1e-9 {
                    expected = Some(t);
                }
                prop_assert_eq!(got, expected);
                t += dt;
            }
        }

        /// Above the threshold, or moving faster than the speed limit, it never confirms.
        #[test]
        fn hovering_or_sliding_never_confirms(
            up in 0.0501f64..1.0,
            speed in 0.06f64..2.0,
            dts in proptest::collection::vec(0.005f64..0.05, 20..80),
        ) {
            let (mut high, mut sliding) = (Touchdown::default(), Touchdown::default());
            let mut t = 0.0;
            for dt in dts {
                prop_assert_eq!(high.on_pose(Vector3::new(0.0, 0.0, up), 0.0, t), None);
                prop_assert_eq!(sliding.on_pose(Vector3::new(speed * t, 0.0, 0.01), 0.0, t), None);
                t += dt;
            }
        }
    }

    fn feed(td: &mut Touchdown, from_s: f64, to_s: f64, dt_s: f64, p: impl Fn(f64) -> Vector3<f64>) -> Option<f64> {
        let mut t = from_s;
        let mut out = None;
        while t <= to_s + 1e-12 {
            out = td.on_pose(p(t), 0.0, t);
            t += dt_s;
        }
        out
    }

    #[test]
    fn still_on_the_floor_for_the_window_confirms_at_its_end() {
        let mut td = Touchdown::default();
        assert_eq!(feed(&mut td, 0.0, 0.29, 0.01, |_| Vector3::new(0.0, 0.0, 0.02)), None);
        let t = feed(&mut td, 0.30, 0.30, 0.01, |_| Vector3::new(0.0, 0.0, 0.02)).expect("confirmed");
        assert!((t - 0.3).abs() < 1e-9);
        // later poses keep the first confirmation time
        assert_eq!(feed(&mut td, 0.31, 1.0, 0.01, |_| Vector3::new(0.0, 0.0, 0.02)), Some(t));
    }

    #[test]
    fn hovering_low_or_sliding_fast_never_confirms() {
        let mut td = Touchdown::default();
        assert_eq!(feed(&mut td, 0.0, 2.0, 0.01, |_| Vector3::new(0.0, 0.0, 0.06)), None, "6 cm up");
        // on the floor but sliding at 0.1 m/s
        let mut td = Touchdown::default();
        assert_eq!(feed(&mut td, 0.0, 2.0, 0.01, |t| Vector3::new(0.1 * t, 0.0, 0.0)), None);
        // sliding at 0.04 m/s is still enough
        let mut td = Touchdown::default();
        assert!(feed(&mut td, 0.0, 2.0, 0.01, |t| Vector3::new(0.04 * t, 0.0, 0.0)).is_some());
    }

    #[test]
    fn the_floor_height_counts_and_mm_noise_does_not_matter() {
        let mut td = Touchdown::default();
        let mut t = 0.0;
        let mut out = None;
        for k in 0..40 {
            let noise = if k % 2 == 0 { 0.002 } else { -0.002 };
            out = td.on_pose(Vector3::new(noise, -noise, 1.0 + 0.04 + noise), 1.0, t);
            t += 0.01;
        }
        assert!(out.is_some(), "on a floor at 1 m, 4 cm up with 2 mm noise");
        let mut td = Touchdown::default();
        let at = feed(&mut td, 0.0, 1.0, 0.01, |_| Vector3::new(0.0, 0.0, 0.0)).expect("confirmed");
        assert!((at - 0.3).abs() < 1e-9, "{at}");
        let mut high = Touchdown::default();
        for k in 0..40 {
            high.on_pose(Vector3::new(0.0, 0.0, 0.0), 1.0, k as f64 * 0.01);
        }
        assert!(high.confirmed_s().is_some(), "below the floor counts as on it");
    }

    #[test]
    fn gaps_and_lifts_restart_the_window_and_bad_poses_are_ignored() {
        let mut td = Touchdown::default();
        // two poses 0.5 s apart are not a still run
        td.on_pose(Vector3::zeros(), 0.0, 0.0);
        assert_eq!(td.on_pose(Vector3::zeros(), 0.0, 0.5), None);
        assert!(feed(&mut td, 0.55, 0.75, 0.05, |_| Vector3::zeros()).is_none());
        assert!(feed(&mut td, 0.80, 0.80, 0.05, |_| Vector3::zeros()).is_some(), "0.5 .. 0.8 s");
        td.on_pose(Vector3::new(0.0, 0.0, 0.3), 0.0, 0.85);
        assert_eq!(td.confirmed_s(), None, "lifted");
        assert_eq!(td.on_pose(Vector3::new(f64::NAN, 0.0, 0.0), 0.0, 0.9), None);
        assert_eq!(td.on_pose(Vector3::zeros(), 0.0, 0.1), None, "older than the last pose");
        assert_eq!(td.last_pose().map(|(t, _)| t), Some(0.85));
        td.restart();
        assert_eq!(td.confirmed_s(), None);
    }
}
