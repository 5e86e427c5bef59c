//! `[mocap]`: where the poses come from.

use serde::{Deserialize, Serialize};

/// The pose source (`mocap.source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MocapSource {
    /// Poses of the simulated drones (`sim/truth`) with noise, latency and dropouts.
    /// The default.
    #[default]
    Sim,
    /// A NatNet (OptiTrack Motive) stream.
    Natnet,
    /// The ROS 2 `/poses` topic (e.g. from Crazyswarm2's motion-capture node).
    Poses,
    /// Poses replayed from a recorded run.
    Replay,
}

impl MocapSource {
    /// Every source, in the order the docs list them.
    pub const ALL: [Self; 4] = [Self::Sim, Self::Natnet, Self::Poses, Self::Replay];

    /// The config spelling: `sim`, `natnet`, `poses` or `replay`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Sim => "sim",
            Self::Natnet => "natnet",
            Self::Poses => "poses",
            Self::Replay => "replay",
        }
    }
}

/// `[mocap]`: the pose source and, for `sim`, its imperfections.
///
/// # Example
/// ```
/// use brswarm_config::{MocapConfig, MocapSource};
/// let m = MocapConfig::default();
/// assert_eq!(m.source, MocapSource::Sim);
/// assert_eq!(m.noise_m, 0.001);
/// assert_eq!(m.latency_ms, 5.0);
/// assert_eq!(m.dropout, 0.0);
/// assert_eq!(m.rate_hz, 100.0);
/// assert_eq!(m.stale_after_ms, 100.0);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MocapConfig {
    /// `mocap.source`: `"sim"`, `"natnet"`, `"poses"` or `"replay"`. Default `"sim"`.
    pub source: MocapSource,
    /// `mocap.noise_m`: standard deviation of the simulated position noise (m), ≥ 0.
    /// Default 0.001.
    pub noise_m: f64,
    /// `mocap.latency_ms`: simulated measurement latency (ms), ≥ 0. Default 5.0.
    pub latency_ms: f64,
    /// `mocap.dropout`: probability that a simulated body is missing from a frame, in
    /// [0, 1). Default 0.0.
    pub dropout: f64,
    /// `mocap.rate_hz`: frames per second (Hz), > 0. Default 100.0.
    pub rate_hz: f64,
    /// `mocap.stale_after_ms`: a pose older than this counts as lost (ms), at least one
    /// frame period 1000 / `rate_hz`. Default 100.0.
    pub stale_after_ms: f64,
}

impl Default for MocapConfig {
    fn default() -> Self {
        Self {
            source: MocapSource::Sim,
            noise_m: 0.001,
            latency_ms: 5.0,
            dropout: 0.0,
            rate_hz: 100.0,
            stale_after_ms: 100.0,
        }
    }
}
