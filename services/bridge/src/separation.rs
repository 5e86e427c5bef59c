//! The separation filter: the bridge's last line between two drones, after the envelope
//! and independent of the planners (`docs/safety.md`, "The separation filter").
//!
//! Every setpoint period each drone is given an [`Occupancy`]: the segment from its
//! setpoint to where it would come to rest braking at `bridge.max_accel_mps2` from the
//! setpoint's velocity after [`RESPONSE_LAG_S`], and the same from its measured pose and
//! velocity (a drone that is not streamed: from where it is to where the backend takes
//! it: its hold point, the floor below it). A
//! streamed drone whose next setpoint would bring its occupancy closer than
//! `game.safety_distance_m` + [`SEPARATION_MARGIN_M`] to another's, and closer than it
//! was, **brakes** instead: its envelope steps towards its own stopping point
//! ([`crate::Envelope::brake`]).
//!
//! Why this keeps them apart: a braking step's setpoint-to-stop segment lies inside the
//! previous one (it moves along it towards the same braking point, which it keeps, and
//! its slower speed shortens the lag's part), so
//! two drones that brake can only get *further* apart by their commanded parts, and the
//! filter brakes every streamed drone of a pair that would close in below the distance.
//! By induction the commanded parts of two streamed drones never get closer than the
//! distance once they were farther. Motion that does not close a pair in (sideways,
//! apart) is never braked, so the planners can still lead everyone past each other.

use brswarm_msgs::MAX_AGENTS;
use nalgebra::Vector3;

use crate::Setpoint;

/// Added to `game.safety_distance_m`, m: the filter keeps occupancies this much farther
/// apart than the safety distance, for what the measured pose cannot show (mocap latency
/// and noise, the drone's motion between two poses, its overshoot while braking).
pub const SEPARATION_MARGIN_M: f64 = 0.05;

/// How long a drone takes to follow a change of its setpoint, s: every occupancy's
/// stopping point lies this much of its speed further (a Crazyflie's position loop, and
/// the simulated drones' (`bridge.sim_lag_s` = 0.1 s and a 5 rad/s loop), trail a braking
/// setpoint by about that; measured in the bridge's separation tests).
pub const RESPONSE_LAG_S: f64 = 0.2;

/// A drone braked again within this long of its last braking period is still in the
/// same braking episode ([`SeparationFilter::interventions`]), s.
pub const EPISODE_GAP_S: f64 = 1.0;

/// Decrease of the whole occupancies' distance (measured poses included) below which the
/// filter does not call a pair closing in, m: mocap noise (the commanded parts have no
/// such tolerance).
pub const POSE_NOISE_M: f64 = 0.002;

/// Where one drone may be until it stops, m (world frame): the segment from its setpoint
/// to where it comes to rest (the commanded part), and the segment from its measured
/// pose to where it would rest from its measured velocity (when mocap has a fresh pose).
///
/// # Example
/// ```
/// use brswarm_bridge::{Occupancy, RESPONSE_LAG_S, Setpoint};
/// use nalgebra::Vector3;
/// // 1 m/s along x braking at 2 m/s²: at rest 0.25 m further, plus the response lag.
/// let s = Setpoint { velocity_m_s: Vector3::new(1.0, 0.0, 0.0), ..Setpoint::hover(Vector3::zeros()) };
/// let a = Occupancy::braking(&s, 2.0, None);
/// assert!((a.stop_m.x - (0.25 + RESPONSE_LAG_S)).abs() < 1e-12);
/// let b = Occupancy::still(Vector3::new(0.3, 0.3, 0.0));
/// assert!((a.distance(&b) - 0.3).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Occupancy {
    /// From the measured pose to where the drone rests at its measured velocity, m.
    pub measured_m: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Its setpoint now (a drone not streamed: where it is, or was last seen), m.
    pub setpoint_m: Vector3<f64>,
    /// Where it comes to rest, m.
    pub stop_m: Vector3<f64>,
}

/// Where a body at `p` (m) moving at `v` (m/s) rests braking at `a` (m/s²) after
/// [`RESPONSE_LAG_S`], m.
fn rest(p: Vector3<f64>, v: Vector3<f64>, a: f64) -> Vector3<f64> {
    p + v * (v.norm() / (2.0 * a.max(1e-3)) + RESPONSE_LAG_S)
}

impl Occupancy {
    /// A drone at rest at `p` (m).
    pub fn still(p: Vector3<f64>) -> Self {
        Self { measured_m: None, setpoint_m: p, stop_m: p }
    }

    /// A drone not streamed, moving from `from` to rest at `to` (m) (the backend takes it
    /// there: a hold point, the floor).
    pub fn towards(from: Vector3<f64>, to: Vector3<f64>) -> Self {
        Self { measured_m: None, setpoint_m: from, stop_m: to }
    }

    /// A streamed drone at `setpoint` braking at `max_accel_mps2` (m/s², > 0) from its
    /// velocity: it rests |v|²/(2a) + |v|·[`RESPONSE_LAG_S`] further along v; `measured`
    /// its fresh mocap pose and velocity (m, m/s), braking alike.
    pub fn braking(setpoint: &Setpoint, max_accel_mps2: f64, measured: Option<(Vector3<f64>, Vector3<f64>)>) -> Self {
        Self {
            measured_m: measured.map(|(p, v)| (p, rest(p, v, max_accel_mps2))),
            setpoint_m: setpoint.position_m,
            stop_m: rest(setpoint.position_m, setpoint.velocity_m_s, max_accel_mps2),
        }
    }

    /// Distance between the commanded parts (setpoint → stop) of two drones, m.
    pub fn commanded_distance(&self, other: &Self) -> f64 {
        segment_distance(self.setpoint_m, self.stop_m, other.setpoint_m, other.stop_m)
    }

    /// Distance between the whole occupancies (measured parts included), m.
    pub fn distance(&self, other: &Self) -> f64 {
        let mine = [Some((self.setpoint_m, self.stop_m)), self.measured_m];
        let theirs = [Some((other.setpoint_m, other.stop_m)), other.measured_m];
        let mut d = f64::INFINITY;
        for (p0, p1) in mine.into_iter().flatten() {
            for (q0, q1) in theirs.into_iter().flatten() {
                d = d.min(segment_distance(p0, p1, q0, q1));
            }
        }
        d
    }
}

/// The smallest distance between segments `p0–p1` and `q0–q1`, m (either may be a point).
/// The closest-points method of Ericson, *Real-Time Collision Detection* (2005), §5.1.9.
///
/// # Example
/// ```
/// use brswarm_bridge::segment_distance;
/// use nalgebra::Vector3;
/// let x = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
/// // two crossing segments, 1 m apart in z
/// assert!((segment_distance(x(-1.0, 0.0, 0.0), x(1.0, 0.0, 0.0), x(0.0, -1.0, 1.0), x(0.0, 1.0, 1.0)) - 1.0).abs() < 1e-12);
/// // a point and a segment
/// assert!((segment_distance(x(0.0, 2.0, 0.0), x(0.0, 2.0, 0.0), x(-1.0, 0.0, 0.0), x(1.0, 0.0, 0.0)) - 2.0).abs() < 1e-12);
/// ```
pub fn segment_distance(p0: Vector3<f64>, p1: Vector3<f64>, q0: Vector3<f64>, q1: Vector3<f64>) -> f64 {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    const EPS: f64 = 1e-18;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS * a * e { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

/// The filter's memory: last period's occupancies, which drones were braking, and how
/// often each was made to brake.
///
/// # Example
/// ```
/// use brswarm_bridge::{Occupancy, SeparationFilter};
/// use nalgebra::Vector3;
/// let mut f = SeparationFilter::new(2, 0.3);
/// let at = |x: f64| Occupancy::still(Vector3::new(x, 0.0, 0.5));
/// // 1 m apart: nothing to do
/// assert_eq!(f.resolve(&[at(0.0), at(1.0)], &[Some(at(0.0)), None], 0.0)[..2], [false, false]);
/// // drone 0 would step to 0.25 m from drone 1: it brakes (drone 1 is not streamed)
/// assert_eq!(f.resolve(&[at(0.75), at(1.0)], &[Some(at(0.0)), None], 0.02)[..2], [true, false]);
/// // moving away is never braked
/// assert_eq!(f.resolve(&[at(-0.1), at(1.0)], &[Some(at(0.0)), None], 0.04)[..2], [false, false]);
/// assert_eq!(f.interventions(0), 1);
/// ```
#[derive(Debug, Clone)]
pub struct SeparationFilter {
    n: usize,
    distance_m: f64,
    last: [Option<Occupancy>; MAX_AGENTS],
    last_braked_s: [Option<f64>; MAX_AGENTS],
    interventions: [u32; MAX_AGENTS],
    braked_periods: [u64; MAX_AGENTS],
}

impl SeparationFilter {
    /// A filter for `n` drones (at most `MAX_AGENTS`) keeping occupancies `distance_m`
    /// (m) apart: `game.safety_distance_m` + [`SEPARATION_MARGIN_M`] in the bridge.
    pub fn new(n: usize, distance_m: f64) -> Self {
        Self {
            n: n.min(MAX_AGENTS),
            distance_m,
            last: [None; MAX_AGENTS],
            last_braked_s: [None; MAX_AGENTS],
            interventions: [0; MAX_AGENTS],
            braked_periods: [0; MAX_AGENTS],
        }
    }

    /// The distance the filter keeps, m.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// One setpoint period: `candidate[i]` is drone i's occupancy if it goes on as the
    /// envelope wants (a drone not streamed: where it is and goes), `braked[i]` its
    /// occupancy if it brakes instead (`None`: not streamed, it cannot be braked here).
    /// Returns which drones must brake, and remembers the chosen occupancies for the
    /// next period; `now_s` (s) dates the braking episodes.
    ///
    /// A pair is closing in when its distance falls below [`Self::distance_m`] and below
    /// last period's: by the commanded parts at all, by the whole occupancies by more than
    /// [`POSE_NOISE_M`]. Every streamed drone of a closing pair brakes, until no pair with
    /// a drone still free to brake is closing in.
    pub fn resolve(&mut self, candidate: &[Occupancy], braked: &[Option<Occupancy>], now_s: f64) -> [bool; MAX_AGENTS] {
        let n = self.n.min(candidate.len()).min(braked.len());
        let mut chosen = [None; MAX_AGENTS];
        chosen[..n].iter_mut().zip(candidate).for_each(|(c, o)| *c = Some(*o));
        let mut brake = [false; MAX_AGENTS];
        loop {
            let mut changed = false;
            for i in 0..n {
                for j in i + 1..n {
                    let (Some(a), Some(b)) = (chosen[i], chosen[j]) else { continue };
                    if !self.closing(i, j, &a, &b) {
                        continue;
                    }
                    for k in [i, j] {
                        if let (false, Some(o)) = (brake[k], braked[k]) {
                            brake[k] = true;
                            chosen[k] = Some(o);
                            changed = true;
                        }
                    }
                }
            }
            if !changed {
                break;
            }
        }
        for i in 0..n {
            if brake[i] {
                self.braked_periods[i] += 1;
                if self.last_braked_s[i].is_none_or(|t| now_s - t > EPISODE_GAP_S) {
                    self.interventions[i] = self.interventions[i].saturating_add(1);
                }
                self.last_braked_s[i] = Some(now_s);
            }
            self.last[i] = chosen[i];
        }
        brake
    }

    fn closing(&self, i: usize, j: usize, a: &Occupancy, b: &Occupancy) -> bool {
        let d = self.distance_m;
        let before = self.last[i].zip(self.last[j]);
        let commanded = a.commanded_distance(b);
        if commanded < d && before.is_none_or(|(x, y)| commanded < x.commanded_distance(&y)) {
            return true;
        }
        let whole = a.distance(b);
        whole < d && before.is_none_or(|(x, y)| whole < x.distance(&y) - POSE_NOISE_M)
    }

    /// How many times drone `agent` was made to brake: braking episodes, a brake within
    /// [`EPISODE_GAP_S`] of the last one continuing it (0 for an unknown agent).
    pub fn interventions(&self, agent: usize) -> u32 {
        self.interventions.get(agent).copied().unwrap_or(0)
    }

    /// Setpoint periods drone `agent` spent braking (0 for an unknown agent).
    pub fn braked_periods(&self, agent: usize) -> u64 {
        self.braked_periods.get(agent).copied().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests;
