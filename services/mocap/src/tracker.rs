//! Frames in, `mocap/state` out: the body map and one filter per agent.

use brswarm_msgs::{MAX_AGENTS, MAX_UNCONTROLLED, MocapState};

use crate::{BodyFilter, BodyMap, FilterParams, Frame, Update};

/// Counters of a [`Tracker`] since it started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TrackerStats {
    /// Frames processed.
    pub frames: u64,
    /// Measurements rejected as outliers.
    pub outliers: u64,
    /// Agent-frames without a measurement (dropouts, out of view, no body).
    pub untracked: u64,
    /// Measurements older than the track (ignored).
    pub out_of_order: u64,
    /// Bodies in frames that map to no agent (or an index past the source's names).
    pub unknown_bodies: u64,
    /// Measurements of a frozen stream (bit-identical for `mocap.frozen_frames` frames).
    pub frozen: u64,
    /// Re-acquisitions rejected as out of the braking reach.
    pub jumps: u64,
}

/// Turns a source's frames into `mocap/state`: maps bodies to agents
/// ([`BodyMap`]) and runs one [`BodyFilter`] per agent.
///
/// # Example
/// ```
/// use brswarm_mocap::{BodySample, FilterParams, Frame, Tracker};
/// use brswarm_msgs::MocapState;
/// use nalgebra::Vector3;
/// let mut tracker = Tracker::new(vec!["cf1".into(), "cf2".into()], FilterParams::new(100.0));
/// tracker.set_body_names(&["cf2".into()]); // only cf2 is in view of the mocap
/// let frame = Frame {
///     number: 7,
///     capture_mono_ns: 1_000,
///     bodies: vec![BodySample { body: 0, position_m: Vector3::new(1.0, 2.0, 0.3), tracked: true }],
/// };
/// let mut state = MocapState::ZERO;
/// tracker.process(&frame, &mut state);
/// assert_eq!((state.frame, state.n_agents), (7, 2));
/// assert!(state.valid[1] && !state.stale[1]);
/// assert_eq!(state.position_m[1], [1.0, 2.0, 0.3]);
/// assert!(!state.valid[0] && state.stale[0]);
/// ```
///
/// Uncontrolled bodies ([`Tracker::with_uncontrolled`]) are tracked the same way, by name,
/// and written to the state's `uncontrolled_*` arrays.
#[derive(Debug, Clone)]
pub struct Tracker {
    /// The agents' names, then the uncontrolled bodies' (the tracks, in that order).
    agent_names: Vec<String>,
    /// How many of the tracks are agents.
    agents: usize,
    /// Every track's filter parameters.
    params: FilterParams,
    body_names: Vec<String>,
    map: BodyMap,
    filters: Vec<BodyFilter>,
    seen: Vec<bool>,
    stats: TrackerStats,
}

impl Tracker {
    /// A tracker for `agent_names` (scenario order; at most [`MAX_AGENTS`] are used),
    /// every track filtered with `params`. No body is mapped until
    /// [`Tracker::set_body_names`].
    pub fn new(mut agent_names: Vec<String>, params: FilterParams) -> Self {
        agent_names.truncate(MAX_AGENTS);
        let n = agent_names.len();
        Self {
            map: BodyMap::new(&agent_names, &[]),
            agents: n,
            params,
            agent_names,
            body_names: Vec::new(),
            filters: vec![BodyFilter::new(params); n],
            seen: vec![false; n],
            stats: TrackerStats::default(),
        }
    }

    /// The same tracker also following the uncontrolled bodies `names` (config order; at
    /// most [`MAX_UNCONTROLLED`] are used), by name like the agents.
    ///
    /// # Example
    /// ```
    /// use brswarm_mocap::{BodySample, FilterParams, Frame, Tracker};
    /// use brswarm_msgs::MocapState;
    /// use nalgebra::Vector3;
    /// let mut tracker =
    ///     Tracker::new(vec!["cf1".into()], FilterParams::new(100.0)).with_uncontrolled(vec!["person".into()]);
    /// tracker.set_body_names(&["person".into(), "cf1".into()]);
    /// let p = |body, x| BodySample { body, position_m: Vector3::new(x, 0.0, 0.3), tracked: true };
    /// let mut state = MocapState::ZERO;
    /// tracker.process(&Frame { number: 1, capture_mono_ns: 1_000, bodies: vec![p(0, 2.0), p(1, 1.0)] }, &mut state);
    /// assert_eq!((state.n_agents, state.n_uncontrolled), (1, 1));
    /// assert_eq!(state.position_m[0], [1.0, 0.0, 0.3]);
    /// assert_eq!(state.uncontrolled_position_m[0], [2.0, 0.0, 0.3]);
    /// assert!(state.uncontrolled_valid[0]);
    /// assert_eq!(tracker.agent_count(), 1);
    /// ```
    ///
    /// The bodies are not flown by the bridge, so their tracks have no re-acquisition
    /// gate (a person may move faster than `bridge.max_speed_mps`); frozen detection
    /// applies to them as to the agents.
    pub fn with_uncontrolled(mut self, mut names: Vec<String>) -> Self {
        names.truncate(MAX_UNCONTROLLED);
        self.agent_names.truncate(self.agents);
        self.agent_names.extend(names);
        let n = self.agent_names.len();
        let body = FilterParams {
            reacquire_max_speed_mps: f64::INFINITY,
            reacquire_max_accel_mps2: f64::INFINITY,
            ..self.params
        };
        self.filters = (0..n).map(|i| BodyFilter::new(if i < self.agents { self.params } else { body })).collect();
        self.seen = vec![false; n];
        self.map = BodyMap::new(&self.agent_names, &self.body_names);
        self
    }

    /// Maps the source's bodies (by name) to agents; a no-op when the names did not change.
    pub fn set_body_names(&mut self, body_names: &[String]) {
        if body_names != self.body_names.as_slice() {
            self.body_names = body_names.to_vec();
            self.map = BodyMap::new(&self.agent_names, &self.body_names);
        }
    }

    /// The body map.
    pub fn map(&self) -> &BodyMap {
        &self.map
    }

    /// Agent `agent`'s filter.
    pub fn filter(&self, agent: usize) -> Option<&BodyFilter> {
        self.filters.get(agent)
    }

    /// Counters so far.
    pub fn stats(&self) -> TrackerStats {
        self.stats
    }

    /// Number of agents.
    pub fn agent_count(&self) -> usize {
        self.agents
    }

    /// Updates every track with `frame` and writes the result into `state` (all but
    /// `header`): agents without a measurement in the frame are updated as not seen.
    pub fn process(&mut self, frame: &Frame, state: &mut MocapState) {
        self.stats.frames += 1;
        self.seen.iter_mut().for_each(|s| *s = false);
        for sample in &frame.bodies {
            let Some(agent) = self.map.agent_of(sample.body) else {
                self.stats.unknown_bodies += 1;
                continue;
            };
            if self.seen[agent] {
                continue; // a body listed twice: the first counts
            }
            self.seen[agent] = true;
            let z = sample.tracked.then_some(sample.position_m);
            let outcome = self.filters[agent].update(frame.capture_mono_ns, z);
            self.count(outcome);
        }
        for agent in 0..self.filters.len() {
            if !self.seen[agent] {
                let outcome = self.filters[agent].update(frame.capture_mono_ns, None);
                self.count(outcome);
            }
        }
        self.write(frame.number, frame.capture_mono_ns, state);
    }

    /// Writes the tracks as of `now_ns` without a new frame (a stalled source: tracks go
    /// stale, nothing is valid).
    pub fn refresh(&mut self, frame_number: u64, now_ns: u64, state: &mut MocapState) {
        for f in &mut self.filters {
            f.update(now_ns, None);
        }
        self.write(frame_number, now_ns, state);
    }

    fn count(&mut self, outcome: Update) {
        match outcome {
            Update::Outlier => self.stats.outliers += 1,
            Update::Untracked => self.stats.untracked += 1,
            Update::OutOfOrder => self.stats.out_of_order += 1,
            Update::Frozen => self.stats.frozen += 1,
            Update::Jump => self.stats.jumps += 1,
            Update::Initialised | Update::Accepted => {}
        }
    }

    fn write(&self, frame_number: u64, now_ns: u64, state: &mut MocapState) {
        let header = state.header;
        let bodies = self.filters.len() - self.agents;
        *state = MocapState {
            header,
            frame: frame_number,
            n_agents: self.agents as u32,
            n_uncontrolled: bodies as u32,
            ..MocapState::ZERO
        };
        for (i, f) in self.filters.iter().enumerate() {
            let s = f.state(now_ns);
            if let Some(b) = i.checked_sub(self.agents) {
                state.uncontrolled_position_m[b] = s.position_m.into();
                state.uncontrolled_velocity_m_s[b] = s.velocity_m_s.into();
                state.uncontrolled_valid[b] = s.valid && !s.stale;
                continue;
            }
            state.position_m[i] = s.position_m.into();
            state.velocity_m_s[i] = s.velocity_m_s.into();
            state.stamp_mono_ns[i] = s.stamp_mono_ns;
            state.valid[i] = s.valid;
            state.stale[i] = s.stale;
            if !s.valid {
                state.integrity[i] = if s.frozen { MocapState::INTEGRITY_FROZEN } else { 0 }
                    | if s.jumped { MocapState::INTEGRITY_JUMP } else { 0 };
            }
        }
    }

    /// Agents valid and not stale in the last processed frame.
    pub fn tracked_count(&self, now_ns: u64) -> usize {
        self.filters[..self.agents].iter().filter(|f| f.state(now_ns).valid).count()
    }

    /// Agents whose stream is frozen (bit-identical poses, [`Update::Frozen`]).
    pub fn frozen_count(&self) -> usize {
        self.filters[..self.agents].iter().filter(|f| f.state(0).frozen).count()
    }

    /// Agents stale at `now_ns`.
    pub fn stale_count(&self, now_ns: u64) -> usize {
        self.filters[..self.agents].iter().filter(|f| f.is_stale(now_ns)).count()
    }
}

#[cfg(test)]
mod tests;
