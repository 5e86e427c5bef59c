//! One body's track: alpha-beta filter, outlier rejection, stale detection.

use brswarm_config::{MocapConfig, MocapSource, RunConfig};
use brswarm_game::dynamics::reach_m;
use nalgebra::Vector3;

/// Position gain α of the alpha-beta filter (per frame).
pub const ALPHA: f64 = 0.5;
/// A measurement implying a speed above this, relative to the prediction, is an
/// outlier, m/s.
pub const OUTLIER_SPEED_MPS: f64 = 5.0;
/// Slack added to the outlier gate for noise, m.
pub const OUTLIER_SLACK_M: f64 = 0.01;
/// Slack added to the re-acquisition gate (the braking reach), m (0.1 m: a drone lags
/// its setpoints by a few cm, more while catching up after a hold, and the last accepted
/// pose carries the noise).
pub const REACQUIRE_SLACK_M: f64 = 0.1;

/// The velocity gain β that goes with α for a constant-velocity target (the
/// steady-state Kalman filter's relation, Kalata 1984): β = 2(2 − α) − 4√(1 − α).
///
/// ```
/// let beta = brswarm_mocap::beta_for_alpha(0.5);
/// assert!((beta - 0.1716).abs() < 1e-4);
/// ```
pub fn beta_for_alpha(alpha: f64) -> f64 {
    let a = alpha.clamp(0.0, 1.0);
    2.0 * (2.0 - a) - 4.0 * (1.0 - a).sqrt()
}

/// Parameters of a [`BodyFilter`].
///
/// # Example
/// ```
/// use brswarm_mocap::FilterParams;
/// let p = FilterParams::from_config(&brswarm_config::MocapConfig::default());
/// assert_eq!(p.alpha, 0.5);
/// assert!((p.beta - 0.1716).abs() < 1e-4);
/// assert_eq!((p.outlier_speed_mps, p.outlier_slack_m), (5.0, 0.01));
/// assert_eq!(p.stale_after_ns, 100_000_000);
/// assert_eq!(p.frozen_frames, 0); // the sim source: no frozen detection
/// assert_eq!(p.reacquire_max_speed_mps, f64::INFINITY); // no re-acquisition gate
///
/// // the agents of a NatNet run: frozen after 30 identical frames, re-acquired within
/// // the braking reach of bridge.max_speed_mps = 1.5 m/s, bridge.max_accel_mps2 = 3 m/s²
/// let mut config = brswarm_config::RunConfig::default();
/// config.mocap.source = brswarm_config::MocapSource::Natnet;
/// let p = FilterParams::for_agents(&config);
/// assert_eq!(p.frozen_frames, 30);
/// assert_eq!((p.reacquire_max_speed_mps, p.reacquire_max_accel_mps2), (1.5, 3.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterParams {
    /// Position gain α, in (0, 1] (default [`ALPHA`] = 0.5).
    pub alpha: f64,
    /// Velocity gain β (default [`beta_for_alpha`]`(α)` ≈ 0.172).
    pub beta: f64,
    /// Outlier gate speed, m/s (default [`OUTLIER_SPEED_MPS`] = 5).
    pub outlier_speed_mps: f64,
    /// Outlier gate slack, m (default [`OUTLIER_SLACK_M`] = 0.01).
    pub outlier_slack_m: f64,
    /// No accepted measurement for longer than this: stale, ns (`mocap.stale_after_ms`,
    /// default 100 ms).
    pub stale_after_ns: u64,
    /// A track whose raw pose was bit-identical in this many consecutive frames is
    /// frozen ([`Update::Frozen`]): published stale until the pose changes (frames; 0: no
    /// detection). `mocap.frozen_frames` (default 30) for the real sources (`natnet`,
    /// `poses`), 0 for `sim` and `replay`.
    pub frozen_frames: u32,
    /// Speed bound of the re-acquisition gate, m/s: a stale track restarts only at a
    /// pose within [`reach_m`] (this speed, [`FilterParams::reacquire_max_accel_mps2`],
    /// the time since its last accepted pose) + [`FilterParams::reacquire_slack_m`] of its
    /// last accepted pose, else [`Update::Jump`]. ∞: no gate (the default; uncontrolled
    /// bodies). For agents `bridge.max_speed_mps` (default 1.5).
    pub reacquire_max_speed_mps: f64,
    /// Acceleration bound of the re-acquisition gate, m/s² (agents:
    /// `bridge.max_accel_mps2`, default 3.0).
    pub reacquire_max_accel_mps2: f64,
    /// Slack of the re-acquisition gate, m (default [`REACQUIRE_SLACK_M`] = 0.1).
    pub reacquire_slack_m: f64,
}

impl FilterParams {
    /// The default gains with a stale time of `stale_after_ms` (ms).
    pub fn new(stale_after_ms: f64) -> Self {
        let stale = if stale_after_ms.is_finite() { (stale_after_ms.max(0.0) * 1e6).round() as u64 } else { u64::MAX };
        Self {
            alpha: ALPHA,
            beta: beta_for_alpha(ALPHA),
            outlier_speed_mps: OUTLIER_SPEED_MPS,
            outlier_slack_m: OUTLIER_SLACK_M,
            stale_after_ns: stale,
            frozen_frames: 0,
            reacquire_max_speed_mps: f64::INFINITY,
            reacquire_max_accel_mps2: f64::INFINITY,
            reacquire_slack_m: REACQUIRE_SLACK_M,
        }
    }

    /// The parameters of `[mocap]` for any body: its stale time, and frozen detection
    /// (`mocap.frozen_frames`) when the source is a real one (`natnet`, `poses`); no
    /// re-acquisition gate (the uncontrolled bodies' parameters).
    pub fn from_config(mocap: &MocapConfig) -> Self {
        let real = matches!(mocap.source, MocapSource::Natnet | MocapSource::Poses);
        Self { frozen_frames: if real { mocap.frozen_frames } else { 0 }, ..Self::new(mocap.stale_after_ms) }
    }

    /// The agents' parameters: [`FilterParams::from_config`] with the re-acquisition gate
    /// of the drones' limits (`bridge.max_speed_mps`, `bridge.max_accel_mps2`: the bridge
    /// never streams faster).
    pub fn for_agents(config: &RunConfig) -> Self {
        Self {
            reacquire_max_speed_mps: config.bridge.max_speed_mps,
            reacquire_max_accel_mps2: config.bridge.max_accel_mps2,
            ..Self::from_config(&config.mocap)
        }
    }
}

/// What one measurement did to a track.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Update {
    /// The track (re)started at the measurement: the first one, or the first after the
    /// track went stale.
    Initialised,
    /// The measurement updated the track.
    Accepted,
    /// Rejected: farther from the prediction than `outlier_speed_mps`·Δt + slack.
    Outlier,
    /// No (finite) measurement this frame.
    Untracked,
    /// Captured no later than the last accepted one: ignored.
    OutOfOrder,
    /// The raw pose was bit-identical in [`FilterParams::frozen_frames`] consecutive
    /// frames: the stream is frozen, the track stale until the pose changes.
    Frozen,
    /// A stale track's pose farther from its last accepted pose than the braking reach
    /// allows (a swap of two bodies, a ghost): rejected, the track stays stale.
    Jump,
}

impl Update {
    /// True when the measurement was used (`Initialised` or `Accepted`).
    pub fn is_valid(self) -> bool {
        matches!(self, Self::Initialised | Self::Accepted)
    }
}

/// The published state of one track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackState {
    /// Filtered position, m (the last estimate when not updated; zero before the first).
    pub position_m: Vector3<f64>,
    /// Velocity estimate, m/s (zero while stale).
    pub velocity_m_s: Vector3<f64>,
    /// Capture time of the last accepted measurement, `CLOCK_MONOTONIC` ns (0: never).
    pub stamp_mono_ns: u64,
    /// The last update used a measurement.
    pub valid: bool,
    /// No accepted measurement for longer than `stale_after_ns` (or never), or frozen.
    pub stale: bool,
    /// The stream of this body is frozen ([`Update::Frozen`]) until its pose changes.
    pub frozen: bool,
    /// The last pose offered to the stale track was out of its braking reach
    /// ([`Update::Jump`]); cleared when a pose is accepted.
    pub jumped: bool,
}

/// One body's track: an alpha-beta filter on position and velocity.
///
/// Per measurement z captured Δt after the last accepted one:
/// - prediction x̂ = x + v·Δt; if |z − x̂| > `outlier_speed_mps`·Δt + `outlier_slack_m`
///   the measurement is an [`Update::Outlier`] and ignored;
/// - the second measurement of a track sets v = (z − x)/Δt (finite difference), x = z;
/// - afterwards r = z − x̂, x = x̂ + α·r, v = v + (β/Δt)·r.
///
/// A track without an accepted measurement for `stale_after_ns` is stale; the next
/// measurement restarts it without the outlier gate, but within the **re-acquisition
/// gate**: at most [`reach_m`]`(|v|, reacquire_max_speed_mps, reacquire_max_accel_mps2,
/// Δt)` + `reacquire_slack_m` from the last accepted pose, Δt since it (else
/// [`Update::Jump`], still stale). The reach grows with Δt, so a body that really moved
/// far is recovered once it could have got there; a swapped body (a ghost) is not while
/// its drone could not have (`docs/safety.md`, "Mocap integrity"). A first measurement
/// ever is not gated.
///
/// **Frozen**: a finite raw pose bit-identical to the previous one in `frozen_frames`
/// consecutive frames (misses in between do not break the run) is [`Update::Frozen`]:
/// not used, and the track is stale until a different pose arrives, which is then
/// re-acquired through the gate above.
///
/// # Example
/// ```
/// use brswarm_mocap::{BodyFilter, FilterParams, Update};
/// use nalgebra::Vector3;
/// let mut f = BodyFilter::new(FilterParams::new(100.0));
/// for k in 0..100u64 {
///     let z = Vector3::new(0.01 * k as f64, 0.0, 0.3); // 1 m/s at 100 Hz
///     f.update(k * 10_000_000, Some(z));
/// }
/// let s = f.state(990_000_000);
/// assert!((s.velocity_m_s.x - 1.0).abs() < 1e-6);
/// assert!(s.valid && !s.stale);
/// // a 0.5 m jump in 10 ms is an outlier
/// assert_eq!(f.update(1_000_000_000, Some(Vector3::new(1.5, 0.0, 0.3))), Update::Outlier);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BodyFilter {
    params: FilterParams,
    position_m: Vector3<f64>,
    velocity_m_s: Vector3<f64>,
    /// Capture time of the last accepted measurement.
    last_ns: Option<u64>,
    /// Accepted measurements since the track (re)started (saturating).
    samples: u32,
    last_update: Update,
    /// The last finite raw pose, and in how many consecutive frames it came (saturating).
    last_raw: Option<[u64; 3]>,
    repeats: u32,
    /// The raw pose repeated `frozen_frames` times: stale until it changes.
    frozen: bool,
    /// The last pose offered to the stale track was out of reach.
    jumped: bool,
}

impl BodyFilter {
    /// An empty track.
    pub fn new(params: FilterParams) -> Self {
        Self {
            params,
            position_m: Vector3::zeros(),
            velocity_m_s: Vector3::zeros(),
            last_ns: None,
            samples: 0,
            last_update: Update::Untracked,
            last_raw: None,
            repeats: 0,
            frozen: false,
            jumped: false,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &FilterParams {
        &self.params
    }

    /// What the last update did.
    pub fn last_update(&self) -> Update {
        self.last_update
    }

    /// Feeds the measurement of a frame captured at `capture_ns` (`None`: not seen).
    pub fn update(&mut self, capture_ns: u64, measurement: Option<Vector3<f64>>) -> Update {
        let outcome = self.apply(capture_ns, measurement);
        self.last_update = outcome;
        outcome
    }

    fn apply(&mut self, capture_ns: u64, measurement: Option<Vector3<f64>>) -> Update {
        let Some(z) = measurement.filter(|z| z.iter().all(|x| x.is_finite())) else {
            return Update::Untracked;
        };
        if self.note_raw(&z) {
            return Update::Frozen;
        }
        let Some(last) = self.last_ns else {
            return self.restart(capture_ns, z);
        };
        if capture_ns <= last {
            return Update::OutOfOrder;
        }
        if capture_ns - last > self.params.stale_after_ns {
            return self.reacquire(capture_ns, last, z);
        }
        let dt = (capture_ns - last) as f64 * 1e-9;
        let predicted = self.position_m + self.velocity_m_s * dt;
        let residual = z - predicted;
        let gate = self.params.outlier_speed_mps * dt + self.params.outlier_slack_m;
        let distance = residual.norm();
        if distance.is_nan() || distance > gate {
            return Update::Outlier;
        }
        let (position, velocity) = if self.samples <= 1 {
            (z, (z - self.position_m) / dt)
        } else {
            (predicted + residual * self.params.alpha, self.velocity_m_s + residual * (self.params.beta / dt))
        };
        if !(position.iter().chain(velocity.iter()).all(|x| x.is_finite())) {
            return self.restart(capture_ns, z);
        }
        self.position_m = position;
        self.velocity_m_s = velocity;
        self.last_ns = Some(capture_ns);
        self.samples = self.samples.saturating_add(1);
        Update::Accepted
    }

    /// Counts the raw pose `z` into the current run of bit-identical poses; true when the
    /// stream is frozen (the run reached `frozen_frames`). A different pose ends the run
    /// (and a freeze).
    fn note_raw(&mut self, z: &Vector3<f64>) -> bool {
        let bits = [z.x.to_bits(), z.y.to_bits(), z.z.to_bits()];
        if self.last_raw == Some(bits) {
            self.repeats = self.repeats.saturating_add(1);
        } else {
            self.last_raw = Some(bits);
            self.repeats = 1;
            self.frozen = false;
        }
        let n = self.params.frozen_frames;
        if n >= 2 && self.repeats >= n {
            self.frozen = true;
        }
        self.frozen
    }

    /// A stale track's measurement `z` at `capture_ns`, its last accepted one at `last_ns`:
    /// restarted within the braking reach, else [`Update::Jump`].
    fn reacquire(&mut self, capture_ns: u64, last_ns: u64, z: Vector3<f64>) -> Update {
        let p = &self.params;
        let dt = (capture_ns - last_ns) as f64 * 1e-9;
        let reach = reach_m(self.velocity_m_s.norm(), p.reacquire_max_speed_mps, p.reacquire_max_accel_mps2, dt)
            + p.reacquire_slack_m;
        let distance = (z - self.position_m).norm();
        if distance.is_nan() || distance > reach {
            self.jumped = true;
            return Update::Jump;
        }
        self.restart(capture_ns, z)
    }

    fn restart(&mut self, capture_ns: u64, z: Vector3<f64>) -> Update {
        self.position_m = z;
        self.velocity_m_s = Vector3::zeros();
        self.last_ns = Some(capture_ns);
        self.samples = 1;
        self.jumped = false;
        Update::Initialised
    }

    /// True when no measurement was accepted for longer than the stale time before
    /// `now_ns` (or none ever), or the stream is frozen.
    pub fn is_stale(&self, now_ns: u64) -> bool {
        self.frozen || self.last_ns.is_none_or(|t| now_ns.saturating_sub(t) > self.params.stale_after_ns)
    }

    /// The track as published at `now_ns` (`CLOCK_MONOTONIC` ns; the frame's capture time).
    pub fn state(&self, now_ns: u64) -> TrackState {
        let stale = self.is_stale(now_ns);
        TrackState {
            position_m: self.position_m,
            velocity_m_s: if stale { Vector3::zeros() } else { self.velocity_m_s },
            stamp_mono_ns: self.last_ns.unwrap_or(0),
            valid: self.last_update.is_valid() && !stale,
            stale,
            frozen: self.frozen,
            jumped: self.jumped,
        }
    }
}

#[cfg(test)]
mod tests;
