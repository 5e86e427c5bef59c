//! The envelope: one agent's streamed *motion* kept safe, not just its fields.
//!
//! [`SetpointLimits::clamp`](crate::SetpointLimits::clamp) clamps one setpoint; it
//! cannot stop the *position reference* from jumping or moving faster than the speed
//! limit. The envelope remembers what it streamed last and moves the position towards
//! the reference by at most `max_speed_mps × dt`, changing the implied velocity by at
//! most `max_accel_mps2 × dt`, braking ahead of geofence faces and obstacles (inflated
//! by half the agent size) so that it can stop, and, as a last resort, clamping into
//! the fence and cutting steps at obstacle faces (the [shield](brswarm_game::shield),
//! keeping the motion along the face). The velocity and acceleration it sends are those
//! of the limited motion.

use brswarm_game::Aabb;
use brswarm_game::shield::shield;
use brswarm_msgs::BridgeSetpoints;
use nalgebra::Vector3;

use crate::{Setpoint, SetpointLimits};

/// Longest time step the envelope integrates over at once, s: after a longer gap
/// between two setpoints (a paused bridge) it moves as if only this much had passed.
pub const MAX_ENVELOPE_DT_S: f64 = 0.1;

/// Distance before an (inflated) obstacle face at which the envelope brakes to a stop,
/// m: room for the drone's tracking overshoot. Only a reference that keeps pushing
/// reaches the face itself (the hard limit).
pub const OBSTACLE_STANDOFF_M: f64 = 0.02;

/// Tolerance of the envelope's bounds, m (rounding).
pub const ENVELOPE_EPS_M: f64 = 1e-9;

/// The last streamed state: position (m), implied velocity (m/s), time (s).
#[derive(Debug, Clone, Copy, PartialEq)]
struct State {
    p: Vector3<f64>,
    v: Vector3<f64>,
    /// The acceleration sent, m/s².
    a: Vector3<f64>,
    t_s: f64,
    /// The `CLAMP_*` bits of the last step.
    flags: u8,
}

/// One agent's envelope: the state of what was last streamed to its drone.
///
/// Unseeded (after [`Envelope::reset`]) it starts from the first setpoint it is given,
/// clamped into the fence, at rest.
///
/// # Example
/// ```
/// use brswarm_bridge::{Envelope, Geofence, Setpoint, SetpointLimits};
/// use nalgebra::Vector3;
/// let limits = SetpointLimits { geofence: Geofence::new(None, Some(0.0), 0.1), max_speed_mps: 1.0, max_accel_mps2: 2.0 };
/// let mut env = Envelope::default();
/// env.seed(&limits, &Setpoint::hover(Vector3::new(0.0, 0.0, 0.5)), 0.0);
/// // The reference teleports 3 m away: the setpoint accelerates towards it at 2 m/s².
/// let (s, flags) = env.step(&limits, &[], &Setpoint::hover(Vector3::new(3.0, 0.0, 0.5)), 0.02);
/// assert!((s.position_m.x - 0.0008).abs() < 1e-9 && flags != 0);
/// assert!((s.velocity_m_s.x - 0.04).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Envelope {
    state: Option<State>,
}

/// The speed from which a body `d` m before a wall can still stop at it with
/// deceleration `a` (m/s²) when it first moves one step of `dt` s at that speed:
/// the largest `v` with `v·dt + v²/(2a) ≤ d`.
fn brake_speed(d: f64, a: f64, dt: f64) -> f64 {
    if !(d > 0.0 && a > 0.0) {
        return 0.0;
    }
    if d.is_infinite() {
        return f64::INFINITY;
    }
    a * ((dt * dt + 2.0 * d / a).sqrt() - dt)
}

/// Where a body at `p` (m) moving at `v` (m/s) comes to rest braking at `a` (m/s², > 0)
/// straight along its velocity, m: |v|²/(2a) ahead of it.
pub(crate) fn braking_rest(p: Vector3<f64>, v: Vector3<f64>, a: f64) -> Vector3<f64> {
    p + v * (v.norm() / (2.0 * a))
}

/// A finite, non-negative limit (anything else counts as 0).
fn limit(x: f64) -> f64 {
    if x.is_finite() { x.max(0.0) } else { 0.0 }
}

fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `v` scaled down to norm at most `max`; whether it changed. A norm above `max` by
/// rounding only (relative 1e-9) is left alone.
fn cap_norm(v: Vector3<f64>, max: f64) -> (Vector3<f64>, bool) {
    let n = v.norm();
    if n <= max * (1.0 + 1e-9) {
        return (v, false);
    }
    let mut out = v * (max / n);
    if out.norm() > max {
        out *= 1.0 - 4.0 * f64::EPSILON;
    }
    (out, true)
}

impl Envelope {
    /// True once seeded (streaming).
    pub fn is_seeded(&self) -> bool {
        self.state.is_some()
    }

    /// Forgets the state (the agent stops streaming: holds or lands).
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// The last streamed setpoint, if seeded (position m, velocity m/s, acceleration m/s²).
    pub fn last(&self) -> Option<Setpoint> {
        self.state.map(|s| Setpoint { position_m: s.p, velocity_m_s: s.v, acceleration_m_s2: s.a })
    }

    /// Starts streaming at `now_s` (s) from `setpoint`: its position clamped into the
    /// fence (a non-finite one: the fence's point nearest the origin) and its velocity
    /// capped to `max_speed_mps` (non-finite: zero). Returns the seeded setpoint.
    pub fn seed(&mut self, limits: &SetpointLimits, setpoint: &Setpoint, now_s: f64) -> Setpoint {
        let p = limits.geofence.clamp(&setpoint.position_m);
        let v = if finite(&setpoint.velocity_m_s) {
            cap_norm(setpoint.velocity_m_s, limit(limits.max_speed_mps)).0
        } else {
            Vector3::zeros()
        };
        let t_s = if now_s.is_finite() { now_s } else { 0.0 };
        self.state = Some(State { p, v, a: Vector3::zeros(), t_s, flags: 0 });
        Setpoint { position_m: p, velocity_m_s: v, acceleration_m_s2: Vector3::zeros() }
    }

    /// Where a replan at `now_s` (s) should start from. Not streaming yet (not
    /// `tracking`, or unseeded): the envelope is seeded from `sample` (the reference
    /// now) and that is returned, clamped. Streaming and the last step followed the
    /// reference unlimited: `sample` clamped into the fence (the reference goes on
    /// smoothly). Streaming but limited: the last streamed state extrapolated to
    /// `now_s`, so the new reference joins what the drone was actually told.
    pub fn replan_start(&mut self, limits: &SetpointLimits, tracking: bool, sample: &Setpoint, now_s: f64) -> Setpoint {
        match self.state {
            Some(s) if tracking && s.flags != 0 => {
                let tau = (now_s - s.t_s).clamp(0.0, MAX_ENVELOPE_DT_S);
                Setpoint {
                    position_m: limits.geofence.clamp(&(s.p + s.v * tau + s.a * (0.5 * tau * tau))),
                    velocity_m_s: s.v + s.a * tau,
                    acceleration_m_s2: s.a,
                }
            }
            Some(_) if tracking => limits.clamp(sample).0,
            _ => self.seed(limits, sample, now_s),
        }
    }

    /// Where the drone holds when streaming stops: the last streamed position when
    /// seeded (inside the fence and outside every obstacle), else `sample`'s clamped
    /// into the fence. Resets the envelope.
    pub fn hold_point(&mut self, limits: &SetpointLimits, sample: &Setpoint) -> Setpoint {
        let p = self.state.map_or_else(|| limits.geofence.clamp(&sample.position_m), |s| s.p);
        self.reset();
        Setpoint::hover(p)
    }

    /// Where the last streamed setpoint comes to rest braking at `max_accel_mps2` (m/s²)
    /// straight along its velocity, m: |v|²/(2a) ahead of it. `None` when unseeded.
    pub fn stop_point(&self, max_accel_mps2: f64) -> Option<Vector3<f64>> {
        let a = limit(max_accel_mps2).max(1e-3);
        self.state.map(|s| braking_rest(s.p, s.v, a))
    }

    /// One braking step at `now_s` (s) (the [separation filter](crate::SeparationFilter)):
    /// the last setpoint decelerated at `max_accel_mps2` straight along its velocity, so
    /// the step ends on the segment from the last setpoint to its
    /// [`Envelope::stop_point`] and keeps that stopping point (exactly: constant
    /// deceleration), at rest once the speed is below `max_accel_mps2 × dt`. A step that
    /// would leave the fence or enter an obstacle is [`Envelope::step`] towards the
    /// stopping point instead (the fence and obstacle limits come first). The state
    /// counts as limited (`CLAMP_SEPARATION`: a replan joins it). Unseeded: `None`,
    /// nothing changes.
    pub fn brake(&mut self, limits: &SetpointLimits, obstacles: &[Aabb], now_s: f64) -> Option<(Setpoint, u8)> {
        let prev = self.state?;
        let dt = now_s - prev.t_s;
        if dt.is_nan() || dt <= 0.0 {
            return Some((
                Setpoint { position_m: prev.p, velocity_m_s: prev.v, acceleration_m_s2: Vector3::zeros() },
                0,
            ));
        }
        let dt = dt.min(MAX_ENVELOPE_DT_S);
        let a = limit(limits.max_accel_mps2).max(1e-3);
        let speed = prev.v.norm();
        let (q, v) = if speed <= a * dt {
            (braking_rest(prev.p, prev.v, a), Vector3::zeros())
        } else {
            let v = prev.v * ((speed - a * dt) / speed);
            (prev.p + (prev.v + v) * (dt / 2.0), v)
        };
        let blocked = !finite(&q)
            || limits.geofence.clamp(&q) != q
            || shield(
                prev.p,
                q,
                &obstacles.iter().filter(|b| !b.contains_strictly(&prev.p)).copied().collect::<Vec<_>>(),
            )
            .is_some();
        if blocked {
            let stop = limits.geofence.clamp(&braking_rest(prev.p, prev.v, a));
            let (s, flags) = self.step(limits, obstacles, &Setpoint::hover(stop), now_s);
            if let Some(st) = self.state.as_mut() {
                st.flags |= BridgeSetpoints::CLAMP_SEPARATION;
            }
            return Some((s, flags));
        }
        let acc = cap_norm((v - prev.v) / dt, a).0;
        self.state = Some(State { p: q, v, a: acc, t_s: now_s, flags: BridgeSetpoints::CLAMP_SEPARATION });
        Some((Setpoint { position_m: q, velocity_m_s: v, acceleration_m_s2: acc }, 0))
    }

    /// The setpoint to stream at `now_s` (s) for the reference sample `reference`, and
    /// which `BridgeSetpoints::CLAMP_*` bits the envelope applied. `obstacles` are the
    /// boxes (m) the drone's centre must stay out of (already inflated by half the
    /// agent size). Unseeded, the envelope is seeded from `reference` first.
    ///
    /// Guarantees (given a seeded position inside the fence and outside the obstacles):
    /// the position stays inside the fence and outside every obstacle, and moves at most
    /// `max_speed_mps × dt` (dt = time since the last step, at most
    /// [`MAX_ENVELOPE_DT_S`]); the implied velocity changes by at most
    /// `max_accel_mps2 × dt` unless a fence or obstacle face had to stop it
    /// (`CLAMP_POSITION` / `CLAMP_OBSTACLE` set then; the velocity through that face is
    /// then zeroed rather than implied). Braking ahead of a fence face
    /// sets `CLAMP_VELOCITY`, ahead of an obstacle `CLAMP_OBSTACLE`. The velocity sent is the implied
    /// one (position change / dt), the acceleration its change / dt; both finite and
    /// within the limits. A non-finite reference position holds the last position
    /// (`CLAMP_POSITION`); `now_s` not after the last step repeats the last setpoint.
    pub fn step(
        &mut self,
        limits: &SetpointLimits,
        obstacles: &[Aabb],
        reference: &Setpoint,
        now_s: f64,
    ) -> (Setpoint, u8) {
        let Some(prev) = self.state else {
            let s = self.seed(limits, reference, now_s);
            let flags = if s.position_m == reference.position_m { 0 } else { BridgeSetpoints::CLAMP_POSITION };
            return (s, flags);
        };
        let dt = now_s - prev.t_s;
        if dt.is_nan() || dt <= 0.0 {
            // Same instant (or a clock going back, or NaN): nothing moves.
            let same = Setpoint { position_m: prev.p, velocity_m_s: prev.v, acceleration_m_s2: Vector3::zeros() };
            return (same, 0);
        }
        let dt = dt.min(MAX_ENVELOPE_DT_S);
        let (vmax, amax) = (limit(limits.max_speed_mps), limit(limits.max_accel_mps2));
        let fence = &limits.geofence;
        let mut flags = 0u8;

        // 1. Where the reference wants the drone: inside the fence.
        let target = if finite(&reference.position_m) {
            let t = fence.clamp(&reference.position_m);
            if t != reference.position_m {
                flags |= BridgeSetpoints::CLAMP_POSITION;
            }
            t
        } else {
            flags |= BridgeSetpoints::CLAMP_POSITION;
            prev.p
        };
        let v_ff =
            if finite(&reference.velocity_m_s) { cap_norm(reference.velocity_m_s, vmax).0 } else { Vector3::zeros() };

        // 2. The velocity that follows the reference's motion and closes the remaining
        //    gap: at once when it is what the reference's own acceleration explains
        //    (exact tracking), else no faster than it can stop at the target.
        let r = target - (prev.p + v_ff * dt);
        let rn = r.norm();
        let mut v = v_ff;
        if rn > 0.0 {
            let closing = if rn <= amax * dt * dt { rn / dt } else { brake_speed(rn, amax, dt).min(rn / dt) };
            v += r * (closing / rn);
        }

        // 3. Brake ahead of fence faces and obstacles (per axis, so several axes may
        //    brake at once within amax), keeping the motion along them.
        let a_axis = amax / 3f64.sqrt();
        for a in 0..3 {
            let toward_low = v[a] < 0.0;
            let d = if toward_low { prev.p[a] - fence.min_m[a] } else { fence.max_m[a] - prev.p[a] };
            let cap = brake_speed(d.max(0.0), a_axis, dt);
            if v[a].abs() > cap {
                v[a] = cap.copysign(v[a]);
                flags |= BridgeSetpoints::CLAMP_VELOCITY;
            }
        }
        for b in obstacles {
            if let Some((a, gap, side)) = separating_axis(&prev.p, b) {
                // `side` > 0: the box lies towards +a.
                if v[a] * side > 0.0 {
                    let cap = brake_speed(gap - OBSTACLE_STANDOFF_M, a_axis, dt);
                    if v[a].abs() > cap {
                        v[a] = cap.copysign(v[a]);
                        flags |= BridgeSetpoints::CLAMP_OBSTACLE;
                    }
                }
            }
        }

        // 4. Speed, then the change of velocity.
        let (capped, c) = cap_norm(v, vmax);
        v = capped;
        if c {
            flags |= BridgeSetpoints::CLAMP_VELOCITY;
        }
        let (dv, c) = cap_norm(v - prev.v, amax * dt);
        if c {
            v = prev.v + dv;
            flags |= BridgeSetpoints::CLAMP_ACCELERATION;
            // prev.v may exceed the speed limit only through rounding.
            v = cap_norm(v, vmax).0;
        }

        // 5. Hard limits: the fence, then the obstacles (cut at the face, sliding along it).
        let wanted = prev.p + v * dt;
        let mut q = fence.clamp(&wanted);
        if q != wanted {
            flags |= BridgeSetpoints::CLAMP_POSITION;
        }
        // A box the previous position is inside (a seed inside an obstacle) only keeps
        // the drone from going deeper; the step may leave it.
        let outside: Vec<Aabb> = obstacles.iter().filter(|b| !b.contains_strictly(&prev.p)).copied().collect();
        if let Some(cut) = shield(prev.p, q, &outside) {
            flags |= BridgeSetpoints::CLAMP_OBSTACLE;
            // The shield leaves a small gap before the face; from a position closer than
            // that it would step back: stay on that axis instead.
            let wanted = q;
            q = cut;
            for a in 0..3 {
                let (want, got) = (wanted[a] - prev.p[a], q[a] - prev.p[a]);
                if got * want < 0.0 || got.abs() > want.abs() {
                    q[a] = prev.p[a];
                }
            }
            if inside_any(&q, &outside) {
                q = prev.p;
            }
        }
        for b in obstacles.iter().filter(|b| b.contains_strictly(&prev.p)) {
            if b.contains_strictly(&q) && depth(&q, b) > depth(&prev.p, b) {
                q = prev.p;
                flags |= BridgeSetpoints::CLAMP_OBSTACLE;
            }
        }
        if !finite(&q) || (q - prev.p).norm() > vmax * dt + ENVELOPE_EPS_M {
            q = prev.p;
        }

        // Where a fence face or an obstacle cut the step, the drone stops on that axis:
        // no velocity through the face.
        let mut v_new = cap_norm((q - prev.p) / dt, vmax).0;
        for a in 0..3 {
            if (q[a] - wanted[a]).abs() > ENVELOPE_EPS_M && v_new[a] * (wanted[a] - q[a]) > 0.0 {
                v_new[a] = 0.0;
            }
        }
        let a_new = cap_norm((v_new - prev.v) / dt, amax).0;
        self.state = Some(State { p: q, v: v_new, a: a_new, t_s: now_s, flags });
        (Setpoint { position_m: q, velocity_m_s: v_new, acceleration_m_s2: a_new }, flags)
    }
}

/// For a point outside box `b`: the axis along which it is farthest outside, that gap
/// (m) and on which side the box lies (+1: towards +axis). `None` when it is inside or
/// on the boundary.
fn separating_axis(p: &Vector3<f64>, b: &Aabb) -> Option<(usize, f64, f64)> {
    let mut best: Option<(usize, f64, f64)> = None;
    for a in 0..3 {
        let (gap, side) = if p[a] < b.min[a] {
            (b.min[a] - p[a], 1.0)
        } else if p[a] > b.max[a] {
            (p[a] - b.max[a], -1.0)
        } else {
            continue;
        };
        if best.is_none_or(|(_, g, _)| gap > g) {
            best = Some((a, gap, side));
        }
    }
    best
}

fn inside_any(p: &Vector3<f64>, boxes: &[Aabb]) -> bool {
    boxes.iter().any(|b| b.contains_strictly(p))
}

/// How deep `p` is inside `b` (distance to its nearest face, m).
fn depth(p: &Vector3<f64>, b: &Aabb) -> f64 {
    (0..3).map(|a| (p[a] - b.min[a]).min(b.max[a] - p[a])).fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests;
