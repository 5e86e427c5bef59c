//! The `sim` source: the bridge's `sim/truth`, sampled like a mocap system would.

use std::collections::VecDeque;

use brswarm_config::RunConfig;
use brswarm_game::ScriptedPath;
use brswarm_msgs::{Plan, SimTruth};
use nalgebra::Vector3;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt as _, SeedableRng};
use rand_distr::{Distribution, Normal};

use crate::{BodySample, Frame, Source, SourceError};

/// ChaCha stream of the mocap simulation (noise and dropouts; the run seed picks the key).
pub const SIM_MOCAP_STREAM: u64 = 0x0C4A_0001;
/// Longest time a pose is extrapolated past the newest `sim/truth` sample, ns (25 ms):
/// past it the bodies count as not seen (the bridge stopped publishing).
pub const MAX_EXTRAPOLATE_NS: u64 = 25_000_000;
/// Most `sim/truth` samples kept (≈ 2 s at 125 Hz; more than any latency needs).
pub const TRUTH_QUEUE_LEN: usize = 256;

const NAME: &str = "sim";

/// Imperfections of the simulated mocap (`[mocap]`).
///
/// # Example
/// ```
/// use brswarm_mocap::SimSourceParams;
/// let p = SimSourceParams::from_config(&brswarm_config::RunConfig::default());
/// assert_eq!((p.noise_m, p.latency_ms, p.dropout, p.rate_hz, p.seed), (0.001, 5.0, 0.0, 100.0, 1));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSourceParams {
    /// Standard deviation of the position noise per axis, m (`mocap.noise_m`, default 0.001).
    pub noise_m: f64,
    /// Capture-to-delivery latency, ms (`mocap.latency_ms`, default 5).
    pub latency_ms: f64,
    /// Probability that a body is missing from a frame, in [0, 1) (`mocap.dropout`,
    /// default 0).
    pub dropout: f64,
    /// Frames per second, Hz (`mocap.rate_hz`, default 100).
    pub rate_hz: f64,
    /// Seed of the noise and dropouts (`game.seed`, default 1; stream [`SIM_MOCAP_STREAM`]).
    pub seed: u64,
}

impl SimSourceParams {
    /// The parameters of a run config.
    pub fn from_config(config: &RunConfig) -> Self {
        let m = &config.mocap;
        Self {
            noise_m: m.noise_m,
            latency_ms: m.latency_ms,
            dropout: m.dropout,
            rate_hz: m.rate_hz,
            seed: config.seed(),
        }
    }
}

/// Simulated motion capture of the bridge's simulated drones.
///
/// Every 1/`rate_hz` s it delivers a frame captured `latency_ms` earlier: each body's
/// true position at the capture time (interpolated between the two `sim/truth` samples
/// around it, or extrapolated with the true velocity for at most
/// [`MAX_EXTRAPOLATE_NS`]), plus Gaussian noise N(0, `noise_m`²) per axis; with
/// probability `dropout` (per body and frame, seeded) the body is missing. Body *i* is
/// truth slot *i*, named after scenario agent *i* (`cf1`, ...). A poll that comes more
/// than a period late delivers one frame, not a burst.
///
/// # Example
/// ```
/// use brswarm_mocap::{Frame, SimSource, SimSourceParams, Source};
/// use brswarm_msgs::SimTruth;
/// let params = SimSourceParams { noise_m: 0.0, latency_ms: 5.0, dropout: 0.0, rate_hz: 100.0, seed: 1 };
/// let mut source = SimSource::new(params, vec!["cf1".into()]).unwrap();
/// for k in 0..3u64 {
///     let mut t = SimTruth { n_agents: 1, ..SimTruth::ZERO };
///     t.header.mono_ns = k * 8_000_000; // 125 Hz
///     t.position_m[0] = [k as f64 * 0.008, 0.0, 0.3]; // 1 m/s along x
///     t.velocity_m_s[0] = [1.0, 0.0, 0.0];
///     t.valid[0] = true;
///     source.on_sim_truth(&t);
/// }
/// let mut frame = Frame::default();
/// assert!(source.poll_frame(15_000_000, &mut frame).unwrap());
/// assert_eq!(frame.capture_mono_ns, 10_000_000);
/// assert!(frame.bodies[0].tracked);
/// assert!((frame.bodies[0].position_m.x - 0.010).abs() < 1e-12); // interpolated
/// assert_eq!(source.next_frame_due_ns(), Some(25_000_000));
/// ```
#[derive(Debug)]
pub struct SimSource {
    params: SimSourceParams,
    names: Vec<String>,
    truths: VecDeque<SimTruth>,
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    latency_ns: u64,
    period_ns: u64,
    next_due_ns: Option<u64>,
    frame_number: u64,
    /// The uncontrolled bodies' scripts; their bodies follow the agents' in `names`.
    scripts: Vec<ScriptedPath>,
    /// The first cycle's start (`CLOCK_MONOTONIC` ns), from the first `plan`: time 0 of
    /// the scripts. Before it the bodies wait at their first waypoints.
    t0_ns: Option<u64>,
}

impl SimSource {
    /// A source with `params` whose bodies are named `body_names` (truth slot order).
    pub fn new(params: SimSourceParams, body_names: Vec<String>) -> Result<Self, SourceError> {
        let bad =
            |key, value: f64, why| SourceError::BadParameter { source_name: NAME, key, value: value.to_string(), why };
        if !(params.rate_hz.is_finite() && params.rate_hz > 0.0) {
            return Err(bad("mocap.rate_hz", params.rate_hz, "must be finite and > 0"));
        }
        if !(params.latency_ms.is_finite() && params.latency_ms >= 0.0) {
            return Err(bad("mocap.latency_ms", params.latency_ms, "must be finite and >= 0"));
        }
        if !(0.0..1.0).contains(&params.dropout) {
            return Err(bad("mocap.dropout", params.dropout, "is a probability: must be in [0, 1)"));
        }
        let s = params.noise_m;
        let noise = if s == 0.0 {
            None
        } else if s.is_finite() && s > 0.0 {
            Some(Normal::new(0.0, s).map_err(|_| bad("mocap.noise_m", s, "must be finite and >= 0"))?)
        } else {
            return Err(bad("mocap.noise_m", s, "must be finite and >= 0"));
        };
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        rng.set_stream(SIM_MOCAP_STREAM);
        Ok(Self {
            params,
            names: body_names,
            truths: VecDeque::with_capacity(TRUTH_QUEUE_LEN),
            rng,
            noise,
            latency_ns: (params.latency_ms * 1e6).round() as u64,
            period_ns: ((1e9 / params.rate_hz).round() as u64).max(1),
            next_due_ns: None,
            frame_number: 0,
            scripts: Vec::new(),
            t0_ns: None,
        })
    }

    /// The same source also showing the uncontrolled bodies `bodies` (name, script; config
    /// order), driven on their scripts from the first cycle's start, with the same noise
    /// and dropouts as the drones.
    pub fn with_scripted(mut self, bodies: Vec<(String, ScriptedPath)>) -> Self {
        for (name, script) in bodies {
            self.names.push(name);
            self.scripts.push(script);
        }
        self
    }

    /// Where scripted body `b` is at capture time `t_ns` (m).
    pub fn scripted_at(&self, b: usize, t_ns: u64) -> Option<Vector3<f64>> {
        let t_s = self.t0_ns.map_or(0.0, |t0| t_ns.saturating_sub(t0) as f64 * 1e-9);
        self.scripts.get(b).map(|s| s.position_at(t_s))
    }

    /// The source of a run config: bodies named after the scenario's agents.
    pub fn from_config(config: &RunConfig) -> Result<Self, SourceError> {
        let scenario = config.scenario();
        let names = scenario.agents.into_iter().map(|a| a.name).collect();
        let scripted = scenario
            .uncontrolled
            .into_iter()
            .filter_map(|b| Some((b.name, b.path?)))
            .take(brswarm_msgs::MAX_UNCONTROLLED);
        Ok(Self::new(SimSourceParams::from_config(config), names)?.with_scripted(scripted.collect()))
    }

    /// The parameters.
    pub fn params(&self) -> &SimSourceParams {
        &self.params
    }

    /// Where body `body` truly was at `t_ns` (ns), if the truth covers it.
    pub fn truth_at(&self, body: usize, t_ns: u64) -> Option<Vector3<f64>> {
        let after = self.truths.partition_point(|s| s.header.mono_ns <= t_ns);
        let a = self.truths.get(after.checked_sub(1)?)?;
        let pa = state_of(a, body)?;
        match self.truths.get(after).and_then(|b| Some((b.header.mono_ns, state_of(b, body)?))) {
            Some((tb, pb)) => {
                let span = (tb - a.header.mono_ns) as f64;
                let w = if span > 0.0 { (t_ns - a.header.mono_ns) as f64 / span } else { 0.0 };
                Some(pa.0 + (pb.0 - pa.0) * w)
            }
            None => {
                let dt = t_ns - a.header.mono_ns;
                (dt <= MAX_EXTRAPOLATE_NS).then(|| pa.0 + pa.1 * (dt as f64 * 1e-9))
            }
        }
    }
}

/// Position and velocity of `body` in `truth`, if valid and finite.
fn state_of(truth: &SimTruth, body: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
    if body >= truth.agent_count() || !truth.valid[body] {
        return None;
    }
    let p = Vector3::from(truth.position_m[body]);
    let v = Vector3::from(truth.velocity_m_s[body]);
    (p.iter().chain(v.iter()).all(|x| x.is_finite())).then_some((p, v))
}

impl Source for SimSource {
    fn name(&self) -> &'static str {
        NAME
    }

    fn body_names(&self) -> &[String] {
        &self.names
    }

    fn next_frame_due_ns(&self) -> Option<u64> {
        self.next_due_ns
    }

    fn poll_frame(&mut self, now_ns: u64, frame: &mut Frame) -> Result<bool, SourceError> {
        let due = *self.next_due_ns.get_or_insert(now_ns);
        if now_ns < due {
            return Ok(false);
        }
        let next = due.saturating_add(self.period_ns);
        self.next_due_ns = Some(if next <= now_ns { now_ns.saturating_add(self.period_ns) } else { next });

        let capture = now_ns.saturating_sub(self.latency_ns);
        frame.number = self.frame_number;
        self.frame_number += 1;
        frame.capture_mono_ns = capture;
        frame.bodies.clear();
        for body in 0..self.names.len() {
            let seen = self.params.dropout <= 0.0 || self.rng.random::<f64>() >= self.params.dropout;
            let agents = self.names.len() - self.scripts.len();
            let truth = match (seen, body.checked_sub(agents)) {
                (false, _) => None,
                (true, Some(b)) => self.scripted_at(b, capture),
                (true, None) => self.truth_at(body, capture),
            };
            let position_m = match (truth, &self.noise) {
                (Some(p), Some(n)) => {
                    p + Vector3::new(n.sample(&mut self.rng), n.sample(&mut self.rng), n.sample(&mut self.rng))
                }
                (Some(p), None) => p,
                (None, _) => Vector3::zeros(),
            };
            frame.bodies.push(BodySample { body, position_m, tracked: truth.is_some() });
        }
        Ok(true)
    }

    fn wants_sim_truth(&self) -> bool {
        true
    }

    /// Queues a truth sample (stamped by its `header.mono_ns`); older-than-newest samples
    /// are dropped, and so is history no frame can need any more.
    fn on_plan(&mut self, plan: &Plan) {
        if self.t0_ns.is_none() && plan.cycle_start_mono_ns > 0 {
            self.t0_ns = Some(plan.cycle_start_mono_ns);
        }
    }

    fn on_sim_truth(&mut self, truth: &SimTruth) {
        if self.truths.back().is_some_and(|last| truth.header.mono_ns <= last.header.mono_ns) {
            return;
        }
        self.truths.push_back(*truth);
        // Keep the newest sample at or before the oldest capture time still to come.
        let horizon = truth.header.mono_ns.saturating_sub(self.latency_ns + 2 * self.period_ns);
        while self.truths.len() > TRUTH_QUEUE_LEN || self.truths.get(1).is_some_and(|s| s.header.mono_ns <= horizon) {
            self.truths.pop_front();
        }
    }
}

#[cfg(test)]
mod tests;
