//! The smooth reference of one drone: piecewise quintic through its plan, replanned
//! without jumps.

use nalgebra::Vector3;

use crate::{PlanTrack, QuinticSegment, Setpoint};

/// Default time the reference takes to blend from where it is into a new plan, s.
pub const REPLAN_BLEND_S: f64 = 0.3;

/// One drone's position/velocity/acceleration reference over time: a chain of
/// [`QuinticSegment`]s, then a hover at the end.
///
/// [`Reference::replan`] keeps it C² (position, velocity and acceleration continuous): the
/// first new segment starts from the reference's own state at the replan time and joins
/// the plan at its first point at least `blend_s` later; from there the reference passes
/// through every plan point, with velocities and accelerations from the plan's central
/// differences ([`PlanTrack::knot`]). After the plan's last point it hovers there.
///
/// # Example
/// ```
/// use brswarm_bridge::{PlanTrack, Reference};
/// use nalgebra::Vector3;
/// let mut r = Reference::hover(Vector3::new(0.0, 0.0, 0.3));
/// // a plan at 1 m/s along x, snapshot at t = 0, points every 0.2 s
/// let points = (0..=10).map(|k| Vector3::new(0.2 * k as f64, 0.0, 0.3)).collect();
/// let track = PlanTrack { t0_s: 0.0, dt_s: 0.2, points };
/// r.replan(0.1, &track, 0.3);
/// assert_eq!(r.sample(0.1).velocity_m_s, Vector3::zeros()); // starts from the hover
/// assert!((r.sample(0.6).position_m.x - 0.6).abs() < 1e-12); // on the plan from t = 0.4
/// assert!((r.sample(1.0).velocity_m_s.x - 1.0).abs() < 1e-12);
/// assert!((r.sample(5.0).position_m.x - 2.0).abs() < 1e-12); // hovers at the end
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    segments: Vec<QuinticSegment>,
    end_m: Vector3<f64>,
    join_accel_limit_mps2: f64,
}

/// Samples per join segment when checking its acceleration.
const JOIN_CHECK_SAMPLES: usize = 16;
/// Longest stretch of a join into a hover (× `blend_s`) to respect the acceleration limit.
const MAX_JOIN_STRETCH: f64 = 8.0;

impl Reference {
    /// Hovering at `position_m` forever, no acceleration limit on joins.
    pub fn hover(position_m: Vector3<f64>) -> Self {
        Self { segments: Vec::new(), end_m: position_m, join_accel_limit_mps2: f64::INFINITY }
    }

    /// Sets the acceleration a join may need, m/s²: [`Reference::replan_from`] joins a
    /// later plan point (or, into a hover, takes longer) rather than exceed it, when the
    /// plan allows. Default unlimited.
    pub fn with_join_accel_limit(mut self, limit_mps2: f64) -> Self {
        self.join_accel_limit_mps2 = if limit_mps2 > 0.0 { limit_mps2 } else { f64::INFINITY };
        self
    }

    /// Drops the plan and hovers at `position_m` from now on (keeps the join limit).
    pub fn hover_at(&mut self, position_m: Vector3<f64>) {
        self.segments.clear();
        self.end_m = position_m;
    }

    /// The reference at `t_s` (bridge clock, s). Before the first segment it gives that
    /// segment's start; after the last, a hover at the end point.
    pub fn sample(&self, t_s: f64) -> Setpoint {
        match self.segments.iter().position(|s| t_s < s.t1_s) {
            Some(i) => self.segments[i].sample(t_s),
            None => Setpoint::hover(self.end_m),
        }
    }

    /// Where the reference ends (and then hovers), m.
    pub fn end_m(&self) -> Vector3<f64> {
        self.end_m
    }

    /// When the reference reaches its end point, s (`None` for a pure hover).
    pub fn end_time_s(&self) -> Option<f64> {
        self.segments.last().map(|s| s.t1_s)
    }

    /// Follows `track` from `now_s` on, starting from `start` (normally
    /// `self.sample(now_s)`, or what was actually sent after clamping): joins a plan point
    /// at or after `now_s + blend_s` with a quintic — the first one whose join stays within
    /// the join acceleration limit, else the gentlest — then passes through every later
    /// point. When the plan ends before `now_s + blend_s` it blends into a hover at the
    /// plan's last point over at least `blend_s`.
    pub fn replan_from(&mut self, now_s: f64, start: Setpoint, track: &PlanTrack, blend_s: f64) {
        self.segments.clear();
        let Some(last) = track.len().checked_sub(1) else {
            self.end_m = start.position_m;
            return;
        };
        let blend_s = if blend_s.is_finite() { blend_s.max(0.0) } else { REPLAN_BLEND_S };
        let join_at = now_s + blend_s;
        let limit = self.join_accel_limit_mps2;
        // (knot, segment, its peak acceleration)
        let mut best: Option<(Option<usize>, QuinticSegment, f64)> = None;
        for j in (0..=last).filter(|&k| track.knot_time_s(k) >= join_at) {
            let join = QuinticSegment::new(now_s, start, track.knot_time_s(j), track.knot(j));
            let peak = peak_accel(&join);
            if best.as_ref().is_none_or(|b| peak < b.2) {
                best = Some((Some(j), join, peak));
            }
            if peak <= limit {
                break;
            }
        }
        if best.is_none() {
            let hover = Setpoint::hover(track.points[last]);
            let mut duration = blend_s;
            loop {
                let join = QuinticSegment::new(now_s, start, now_s + duration, hover);
                let peak = peak_accel(&join);
                if peak <= limit || duration >= blend_s * MAX_JOIN_STRETCH || duration <= 0.0 {
                    best = Some((None, join, peak));
                    break;
                }
                duration *= 2.0;
            }
        }
        let Some((j, join, _)) = best else { return };
        const MIN_SEGMENT_S: f64 = 1e-6;
        if join.duration_s() > MIN_SEGMENT_S {
            self.segments.push(join);
        }
        if let Some(j) = j {
            for k in j..last {
                let (t0, t1) = (track.knot_time_s(k), track.knot_time_s(k + 1));
                self.segments.push(QuinticSegment::new(t0, track.knot(k), t1, track.knot(k + 1)));
            }
        }
        self.end_m = track.points[last];
    }

    /// [`Reference::replan_from`] starting from the reference's own state at `now_s`.
    pub fn replan(&mut self, now_s: f64, track: &PlanTrack, blend_s: f64) {
        let start = self.sample(now_s);
        self.replan_from(now_s, start, track, blend_s);
    }
}

/// Largest |acceleration| of `segment` over its samples, m/s².
fn peak_accel(segment: &QuinticSegment) -> f64 {
    (0..=JOIN_CHECK_SAMPLES)
        .map(|i| segment.t0_s + segment.duration_s() * i as f64 / JOIN_CHECK_SAMPLES as f64)
        .map(|t| segment.sample(t).acceleration_m_s2.norm())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests;
