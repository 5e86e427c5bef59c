//! What the coordinator waits for before the first cycle.

use brswarm_msgs::{Health, MocapState, ProcessKind};

/// Who must be up before the first cycle.
///
/// # Example
/// ```
/// let n = brswarm_coordinator::StartupNeeds::full_stack(6);
/// assert_eq!((n.planners, n.bridge, n.mocap, n.recorder), (6, true, true, true));
/// assert_eq!(n.round_subscribers(), 7); // every planner and the recorder
/// assert_eq!(n.plan_subscribers(), 2); // the bridge and the recorder
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StartupNeeds {
    /// Planners 0..planners must have sent a heartbeat.
    pub planners: usize,
    /// The bridge must have sent a heartbeat (and subscribe to `plan`).
    pub bridge: bool,
    /// The mocap service must have sent a heartbeat.
    pub mocap: bool,
    /// The recorder must have sent a heartbeat (and subscribe to `ibr/round` and `plan`).
    pub recorder: bool,
}

impl StartupNeeds {
    /// The whole stack of `planners` agents: planners, bridge, mocap and recorder.
    pub fn full_stack(planners: usize) -> Self {
        Self { planners, bridge: true, mocap: true, recorder: true }
    }

    /// Subscribers `ibr/round` must have: every planner, plus the recorder.
    pub fn round_subscribers(&self) -> usize {
        self.planners + usize::from(self.recorder)
    }

    /// Subscribers `plan` must have: the bridge and the recorder.
    pub fn plan_subscribers(&self) -> usize {
        usize::from(self.bridge) + usize::from(self.recorder)
    }
}

/// What has been seen so far at start-up: heartbeats, valid mocap states, subscribers.
///
/// # Example
/// ```
/// use brswarm_coordinator::{StartupGate, StartupNeeds};
/// use brswarm_msgs::{Health, MocapState, ProcessKind};
/// let mut gate = StartupGate::new(StartupNeeds { planners: 2, bridge: false, mocap: true, recorder: false });
/// let mut planner = Health::new(ProcessKind::Planner);
/// planner.agent = 1;
/// gate.on_health(&planner);
/// gate.on_health(&Health::new(ProcessKind::Mocap));
/// gate.set_subscribers(2, 0);
/// assert_eq!(gate.missing(), vec!["heartbeat of planner-0".to_string(), "valid mocap/state of agents 0, 1".to_string()]);
/// let mut m = MocapState { n_agents: 2, ..MocapState::ZERO };
/// m.valid = [true; 16];
/// gate.on_mocap(&m);
/// let mut p0 = Health::new(ProcessKind::Planner);
/// p0.agent = 0;
/// gate.on_health(&p0);
/// assert!(gate.ready());
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StartupGate {
    needs: StartupNeeds,
    planners: Vec<bool>,
    bridge: bool,
    mocap: bool,
    recorder: bool,
    state_valid: Vec<bool>,
    round_subscribers: usize,
    plan_subscribers: usize,
}

impl StartupGate {
    /// Nothing seen yet.
    pub fn new(needs: StartupNeeds) -> Self {
        Self {
            needs,
            planners: vec![false; needs.planners],
            bridge: false,
            mocap: false,
            recorder: false,
            state_valid: vec![false; needs.planners],
            round_subscribers: 0,
            plan_subscribers: 0,
        }
    }

    /// Notes a heartbeat.
    pub fn on_health(&mut self, h: &Health) {
        match h.kind() {
            Ok(ProcessKind::Planner) => {
                if let Some(seen) = self.planners.get_mut(h.agent as usize) {
                    *seen = true;
                }
            }
            Ok(ProcessKind::Bridge) => self.bridge = true,
            Ok(ProcessKind::Mocap) => self.mocap = true,
            Ok(ProcessKind::Recorder) => self.recorder = true,
            _ => {}
        }
    }

    /// Notes the latest mocap state: which agents are valid (tracked, not stale) in it.
    pub fn on_mocap(&mut self, m: &MocapState) {
        let n = m.agent_count();
        for (i, v) in self.state_valid.iter_mut().enumerate() {
            *v = i < n && m.valid[i] && !m.stale[i] && m.position_m[i].iter().all(|x| x.is_finite());
        }
    }

    /// Notes the current subscriber counts of `ibr/round` and `plan`.
    pub fn set_subscribers(&mut self, round: usize, plan: usize) {
        self.round_subscribers = round;
        self.plan_subscribers = plan;
    }

    /// What is still missing, one human-readable item each (empty: ready).
    pub fn missing(&self) -> Vec<String> {
        let mut out = Vec::new();
        let unseen: Vec<String> =
            self.planners.iter().enumerate().filter(|(_, s)| !**s).map(|(i, _)| format!("planner-{i}")).collect();
        let mut heartbeats = unseen;
        for (need, seen, name) in [
            (self.needs.bridge, self.bridge, "bridge"),
            (self.needs.mocap, self.mocap, "mocap"),
            (self.needs.recorder, self.recorder, "recorder"),
        ] {
            if need && !seen {
                heartbeats.push(name.to_string());
            }
        }
        if !heartbeats.is_empty() {
            out.push(format!("heartbeat of {}", heartbeats.join(", ")));
        }
        let invalid: Vec<String> =
            self.state_valid.iter().enumerate().filter(|(_, v)| !**v).map(|(i, _)| i.to_string()).collect();
        if !invalid.is_empty() {
            out.push(format!("valid mocap/state of agents {}", invalid.join(", ")));
        }
        let (round, plan) = (self.needs.round_subscribers(), self.needs.plan_subscribers());
        if self.round_subscribers < round {
            out.push(format!("ibr/round subscribers ({} of {round})", self.round_subscribers));
        }
        if self.plan_subscribers < plan {
            out.push(format!("plan subscribers ({} of {plan})", self.plan_subscribers));
        }
        out
    }

    /// True when nothing is missing.
    pub fn ready(&self) -> bool {
        self.missing().is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn everything_missing_is_named() {
        let mut gate = StartupGate::new(StartupNeeds::full_stack(3));
        gate.set_subscribers(3, 1);
        assert_eq!(
            gate.missing(),
            vec![
                "heartbeat of planner-0, planner-1, planner-2, bridge, mocap, recorder".to_string(),
                "valid mocap/state of agents 0, 1, 2".to_string(),
                "ibr/round subscribers (3 of 4)".to_string(),
                "plan subscribers (1 of 2)".to_string(),
            ]
        );
        // stale or non-finite states do not count; an out-of-range planner is ignored
        let mut m = MocapState { n_agents: 3, ..MocapState::ZERO };
        m.valid = [true; 16];
        m.stale[1] = true;
        m.position_m[2][0] = f64::NAN;
        gate.on_mocap(&m);
        let mut h = Health::new(ProcessKind::Planner);
        h.agent = 9;
        gate.on_health(&h);
        assert!(gate.missing().contains(&"valid mocap/state of agents 1, 2".to_string()));
        assert!(!gate.ready());
    }
}
