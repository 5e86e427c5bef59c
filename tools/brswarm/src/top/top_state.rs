//! [`TopState`]: what `brswarm top` knows of a running stack, folded from the bus
//! messages, the run's node list and `/proc`.
//!
//! Pure data: every method takes the time it needs (`CLOCK_MONOTONIC` ns, the clock of
//! every [`Header`](brswarm_msgs::Header)), so the fold is tested without a bus or a clock.

use std::collections::{BTreeMap, VecDeque};

use brswarm_config::RunConfig;
use brswarm_msgs::{
    AgentStatus, BridgeSetpoints, Health, IbrStrategy, MocapState, NodeInfo, NodeLiveness, Plan, ProcessKind,
    SafetyReport, SafetyState, StopReason,
};

use super::ProcStat;

/// Cycles the cycle-time percentiles and IBR figures are computed over (10 s at 10 Hz).
pub const CYCLE_WINDOW: usize = 100;
/// Window of the mocap and setpoint rates, ns (2 s).
pub const RATE_WINDOW_NS: u64 = 2_000_000_000;
/// A process whose last heartbeat is older than this is shown `silent`, ns (1 s: beats
/// come at 5 Hz).
pub const SILENT_AFTER_NS: u64 = 1_000_000_000;

/// What the run's config says that the view needs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// The run id.
    pub run_id: String,
    /// Agent names, by agent index.
    pub names: Vec<String>,
    /// Agent goals, m.
    pub goals_m: Vec<[f64; 3]>,
    /// `game.goal_tolerance_m`, m.
    pub goal_tolerance_m: f64,
    /// `coordinator.cycle_hz`, Hz.
    pub cycle_hz: f64,
    /// The cycle budget (`coordinator.cycle_budget_ms`, default 0.9 of the period), ms.
    pub budget_ms: f64,
    /// `bridge.setpoint_hz`, Hz.
    pub setpoint_hz: f64,
    /// `mocap.source` as the config spells it.
    pub mocap_source: String,
    /// `bridge.backend` as the config spells it.
    pub backend: String,
}

impl RunInfo {
    /// The view's facts of run `run_id` with the (effective) `config`.
    pub fn from_config(run_id: &str, config: &RunConfig) -> Self {
        let scenario = config.scenario();
        Self {
            run_id: run_id.to_string(),
            names: scenario.agents.iter().map(|a| a.name.clone()).collect(),
            goals_m: scenario.agents.iter().map(|a| a.goal.into()).collect(),
            goal_tolerance_m: config.game.goal_tolerance_m,
            cycle_hz: config.coordinator.cycle_hz,
            budget_ms: config.coordinator.budget_ms(),
            setpoint_hz: config.bridge.setpoint_hz,
            mocap_source: config.mocap.source.as_str().to_string(),
            backend: config.bridge.backend.as_str().to_string(),
        }
    }
}

/// One process of the run: from its node (name, pid, liveness), its heartbeats and
/// `/proc`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ProcessRow {
    /// Its name on the bus (`planner-3`, `coordinator`, `launcher`, ...).
    pub name: String,
    /// OS process id.
    pub pid: u32,
    /// Its kind, from its heartbeats (`None`: no heartbeat yet, e.g. the launcher).
    pub kind: Option<ProcessKind>,
    /// Heartbeats received (the process's own counter).
    pub heartbeat: u64,
    /// When the last heartbeat was published, `CLOCK_MONOTONIC` ns (0: none).
    pub last_beat_mono_ns: u64,
    /// Errors the process counted since it started.
    pub errors: u64,
    /// Deadlines it missed since it started.
    pub deadline_misses: u64,
    /// Its last status line (heartbeat message).
    pub message: String,
    /// iceoryx2's view of its node (`None`: not listed yet).
    pub liveness: Option<NodeLiveness>,
    /// The last `/proc` sample (`None`: not sampled, or the process is gone).
    pub proc: Option<ProcStat>,
    /// `/proc` has no such process any more.
    pub exited: bool,
}

impl ProcessRow {
    /// Age of the last heartbeat at `now_ns`, ns (`None`: none yet).
    pub fn beat_age_ns(&self, now_ns: u64) -> Option<u64> {
        (self.last_beat_mono_ns != 0).then(|| now_ns.saturating_sub(self.last_beat_mono_ns))
    }

    /// One word for the process at `now_ns`: `exited` (gone from `/proc`), `dead` (its
    /// node died), `stopped` (SIGSTOP), `zombie`, `silent` (a heartbeat was heard, none
    /// for [`SILENT_AFTER_NS`]), `ok` (beating), or `up` (alive, it does not beat: the
    /// launcher).
    pub fn state(&self, now_ns: u64) -> &'static str {
        if self.exited {
            return "exited";
        }
        if self.liveness == Some(NodeLiveness::Dead) {
            return "dead";
        }
        match self.proc.as_ref().map(|p| p.state) {
            Some('T' | 't') => return "stopped",
            Some('Z' | 'X') => return "zombie",
            _ => {}
        }
        match self.beat_age_ns(now_ns) {
            Some(age) if age > SILENT_AFTER_NS => "silent",
            Some(_) => "ok",
            None => "up",
        }
    }

    /// Sort key: coordinator, planners by agent, then mocap, bridge, recorder, the
    /// launcher and anything else, by name.
    fn order(&self) -> (u8, String) {
        let rank = match self.kind {
            Some(ProcessKind::Coordinator) => 0,
            Some(ProcessKind::Planner) => 1,
            Some(ProcessKind::Mocap) => 2,
            Some(ProcessKind::Bridge) => 3,
            Some(ProcessKind::Recorder) => 4,
            _ => 5,
        };
        // planner-2 before planner-10
        let name = match self.name.strip_prefix("planner-").and_then(|i| i.parse::<u32>().ok()) {
            Some(i) => format!("planner-{i:05}"),
            None => self.name.clone(),
        };
        (rank, name)
    }
}

/// One agent: its latest best response, its planner's status, its drone's safety state.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AgentRow {
    /// The latest `ibr/strategy` of the agent.
    pub strategy: Option<IbrStrategy>,
    /// Rounds whose reply missed the deadline, summed over the plans seen since attaching.
    pub late_replies: u64,
    /// Its planner's status in the latest plan.
    pub status: Option<AgentStatus>,
    /// Where the latest plan planned it from, m.
    pub position_m: Option<[f64; 3]>,
}

/// One cycle's figures, from its `plan`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSample {
    /// Cycle index.
    pub cycle: u64,
    /// Cycle start to plan publication, ms.
    pub elapsed_ms: f64,
    /// The cycle's budget, ms.
    pub budget_ms: f64,
    /// IBR iterations played.
    pub iterations: u32,
    /// Why IBR stopped (`None`: an unknown code).
    pub stop: Option<StopReason>,
    /// When the cycle started, `CLOCK_MONOTONIC` ns.
    pub start_mono_ns: u64,
    /// Its plan was the run's last.
    pub finished: bool,
}

/// Cycle figures over the last [`CYCLE_WINDOW`] cycles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleStats {
    /// Cycles in the window.
    pub cycles: usize,
    /// Median cycle time (start to plan), ms.
    pub p50_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// The budget of the latest cycle, ms.
    pub budget_ms: f64,
    /// Mean IBR iterations per cycle.
    pub iterations_mean: f64,
    /// Fraction of cycles whose IBR converged.
    pub converged: f64,
    /// Fraction cut by the budget.
    pub cut: f64,
}

/// Publication times of a topic's recent messages: its rate.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rate {
    stamps: VecDeque<u64>,
}

impl Rate {
    /// Notes a message published at `mono_ns`; forgets those older than [`RATE_WINDOW_NS`].
    pub fn push(&mut self, mono_ns: u64) {
        self.stamps.push_back(mono_ns);
        while self.stamps.front().is_some_and(|&t| t + RATE_WINDOW_NS < mono_ns) {
            self.stamps.pop_front();
        }
    }

    /// Messages per second over the window at `now_ns`, Hz: 0 when the last one is
    /// older than the window or fewer than two were seen.
    pub fn hz(&self, now_ns: u64) -> f64 {
        match (self.stamps.front(), self.stamps.back()) {
            (Some(&first), Some(&last)) if last > first && now_ns.saturating_sub(last) <= RATE_WINDOW_NS => {
                (self.stamps.len() - 1) as f64 / ((last - first) as f64 * 1e-9)
            }
            _ => 0.0,
        }
    }

    /// When the newest message was published, `CLOCK_MONOTONIC` ns.
    pub fn last(&self) -> Option<u64> {
        self.stamps.back().copied()
    }
}

/// What `brswarm top` knows of a running stack (see the module docs).
///
/// # Example
/// ```
/// use brswarm::top::{RunInfo, TopState};
/// use brswarm_msgs::{Health, Plan, ProcessKind, StopReason};
/// let info = RunInfo {
///     run_id: "r".into(), names: vec!["cf1".into()], goals_m: vec![[1.0, 0.0, 0.3]],
///     goal_tolerance_m: 0.1, cycle_hz: 10.0, budget_ms: 90.0, setpoint_hz: 50.0,
///     mocap_source: "sim".into(), backend: "sim".into(),
/// };
/// let mut top = TopState::new(info);
/// let mut beat = Health { pid: 42, heartbeat: 3, ..Health::new(ProcessKind::Coordinator) };
/// beat.header.mono_ns = 1_000_000_000;
/// top.on_health(&beat);
/// let mut plan = Plan { n_agents: 1, iterations: 3, cycle_elapsed_us: 7_000, budget_us: 90_000, ..Plan::ZERO };
/// plan.set_stop_reason(StopReason::Converged);
/// plan.position_m[0] = [1.0, 0.05, 0.3];
/// top.on_plan(&plan);
/// assert_eq!(top.processes()[0].state(1_100_000_000), "ok");
/// assert_eq!(top.processes()[0].state(2_500_000_000), "silent");
/// assert_eq!(top.cycle_stats().unwrap().p50_ms, 7.0);
/// assert_eq!(top.agents_at_goal(), 1);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TopState {
    /// The run.
    pub info: RunInfo,
    processes: BTreeMap<u32, ProcessRow>,
    cycles: VecDeque<CycleSample>,
    first_cycle_start_ns: Option<u64>,
    agents: Vec<AgentRow>,
    min_separation_m: Option<f64>,
    mocap_rate: Rate,
    mocap: Option<MocapState>,
    setpoint_rate: Rate,
    setpoints: Option<BridgeSetpoints>,
    safety: Option<SafetyReport>,
    messages: u64,
}

impl TopState {
    /// Nothing heard yet of run `info`.
    pub fn new(info: RunInfo) -> Self {
        let agents = vec![AgentRow::default(); info.names.len()];
        Self {
            info,
            processes: BTreeMap::new(),
            cycles: VecDeque::new(),
            first_cycle_start_ns: None,
            agents,
            min_separation_m: None,
            mocap_rate: Rate::default(),
            mocap: None,
            setpoint_rate: Rate::default(),
            setpoints: None,
            safety: None,
            messages: 0,
        }
    }

    /// Bus messages folded in so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    fn agent(&mut self, i: usize) -> Option<&mut AgentRow> {
        if i >= self.agents.len() && i < brswarm_msgs::MAX_AGENTS {
            // more agents than the config said (a config edited after the launch)
            self.agents.resize(i + 1, AgentRow::default());
        }
        self.agents.get_mut(i)
    }

    /// A heartbeat.
    pub fn on_health(&mut self, h: &Health) {
        self.messages += 1;
        let row = self.processes.entry(h.pid).or_insert_with(|| ProcessRow { pid: h.pid, ..ProcessRow::default() });
        let kind = h.kind().ok();
        if row.name.is_empty() {
            row.name = match (kind, h.agent) {
                (Some(ProcessKind::Planner), a) if a != Health::NO_AGENT => format!("planner-{a}"),
                (Some(k), _) => k.as_str().to_string(),
                (None, _) => format!("pid {}", h.pid),
            };
        }
        row.kind = kind;
        if h.header.mono_ns >= row.last_beat_mono_ns {
            row.heartbeat = h.heartbeat;
            row.last_beat_mono_ns = h.header.mono_ns;
            row.errors = h.errors;
            row.deadline_misses = h.deadline_misses;
            row.message = h.message().to_string();
        }
    }

    /// The run's nodes (from [`Bus::nodes`](brswarm_msgs::Bus::nodes)): names and
    /// liveness; this process's own node is left out.
    pub fn on_nodes(&mut self, nodes: &[NodeInfo]) {
        for n in nodes.iter().filter(|n| !n.is_self) {
            let Some(pid) = n.pid else { continue };
            let row = self.processes.entry(pid).or_insert_with(|| ProcessRow { pid, ..ProcessRow::default() });
            // a process with two nodes (`launcher`, `launcher-clock`): the shorter name;
            // a name from a heartbeat gives way to the node's own
            let from_beat = row.kind.is_some() && row.liveness.is_none();
            if row.name.is_empty() || from_beat || (n.name.len() < row.name.len() && row.name.starts_with(&n.name)) {
                row.name = n.name.clone();
            }
            row.liveness = Some(n.liveness);
        }
    }

    /// A `/proc` sample of `pid` (`None`: the process is gone).
    pub fn on_proc(&mut self, pid: u32, stat: Option<ProcStat>) {
        if let Some(row) = self.processes.get_mut(&pid) {
            row.exited = stat.is_none();
            row.proc = stat;
        }
    }

    /// A committed plan.
    pub fn on_plan(&mut self, p: &Plan) {
        self.messages += 1;
        if self.cycles.back().is_some_and(|c| c.cycle == p.header.cycle && c.finished == p.finished) {
            return;
        }
        let sample = CycleSample {
            cycle: p.header.cycle,
            elapsed_ms: f64::from(p.cycle_elapsed_us) / 1e3,
            budget_ms: f64::from(p.budget_us) / 1e3,
            iterations: p.iterations,
            stop: p.stop_reason().ok(),
            start_mono_ns: p.cycle_start_mono_ns,
            finished: p.finished,
        };
        if !p.finished && p.cycle_start_mono_ns != 0 {
            // the run's first cycle, also when attached later: cycles start on the grid
            // t0 + k / cycle_hz (exact without overruns)
            let period_ns = if self.info.cycle_hz > 0.0 { 1e9 / self.info.cycle_hz } else { 0.0 };
            let t0 = p.cycle_start_mono_ns.saturating_sub((p.header.cycle as f64 * period_ns) as u64);
            let first = self.first_cycle_start_ns.get_or_insert(t0);
            *first = (*first).min(t0);
        }
        self.cycles.push_back(sample);
        while self.cycles.len() > CYCLE_WINDOW {
            self.cycles.pop_front();
        }
        let n = p.agent_count();
        for i in 0..n {
            let position = p.position_m[i];
            let status = p.status(i).ok();
            if let Some(a) = self.agent(i) {
                a.late_replies += u64::from(p.late_rounds[i]);
                a.status = status;
                a.position_m = Some(position);
            }
        }
        let mut min: Option<f64> = None;
        for i in 0..n {
            for j in i + 1..n {
                let d = distance(&p.position_m[i], &p.position_m[j]);
                min = Some(min.map_or(d, |m: f64| m.min(d)));
            }
        }
        if let Some(d) = min {
            self.min_separation_m = Some(self.min_separation_m.map_or(d, |m| m.min(d)));
        }
    }

    /// A best response.
    pub fn on_strategy(&mut self, s: &IbrStrategy) {
        self.messages += 1;
        if let Some(a) = self.agent(s.agent as usize) {
            let newer = a.strategy.is_none_or(|old| {
                (s.header.cycle, s.iteration, s.header.mono_ns) >= (old.header.cycle, old.iteration, old.header.mono_ns)
            });
            if newer {
                a.strategy = Some(*s);
            }
        }
    }

    /// A `mocap/state`.
    pub fn on_mocap(&mut self, m: &MocapState) {
        self.messages += 1;
        self.mocap_rate.push(m.header.mono_ns);
        self.mocap = Some(*m);
    }

    /// A `bridge/setpoints`.
    pub fn on_setpoints(&mut self, s: &BridgeSetpoints) {
        self.messages += 1;
        self.setpoint_rate.push(s.header.mono_ns);
        self.setpoints = Some(*s);
    }

    /// A `bridge/safety` report.
    pub fn on_safety(&mut self, r: &SafetyReport) {
        self.messages += 1;
        if self.safety.is_none_or(|old| r.seq >= old.seq || r.transitions >= old.transitions) {
            self.safety = Some(*r);
        }
    }

    /// The processes, coordinator first, then the planners, mocap, bridge, recorder and
    /// the rest.
    pub fn processes(&self) -> Vec<&ProcessRow> {
        let mut rows: Vec<&ProcessRow> = self.processes.values().collect();
        rows.sort_by_key(|r| r.order());
        rows
    }

    /// The pids to sample in `/proc` (every process not known to have exited).
    pub fn live_pids(&self) -> Vec<u32> {
        self.processes.values().filter(|r| !r.exited).map(|r| r.pid).collect()
    }

    /// The agents, by index.
    pub fn agents(&self) -> &[AgentRow] {
        &self.agents
    }

    /// The latest cycle.
    pub fn last_cycle(&self) -> Option<&CycleSample> {
        self.cycles.back()
    }

    /// Time from the run's first cycle to the latest one's start, s (the first cycle's
    /// start is inferred from the cycle grid when attached later).
    pub fn flight_time_s(&self) -> Option<f64> {
        let first = self.first_cycle_start_ns?;
        let last = self.cycles.iter().filter(|c| !c.finished).map(|c| c.start_mono_ns).max()?;
        Some(last.saturating_sub(first) as f64 * 1e-9)
    }

    /// Cycle time percentiles and IBR figures over the window (`None` before a plan).
    pub fn cycle_stats(&self) -> Option<CycleStats> {
        let window: Vec<&CycleSample> = self.cycles.iter().filter(|c| !c.finished).collect();
        let last = window.last()?;
        let mut ms: Vec<f64> = window.iter().map(|c| c.elapsed_ms).collect();
        ms.sort_by(f64::total_cmp);
        let n = window.len() as f64;
        let share = |stop: StopReason| window.iter().filter(|c| c.stop == Some(stop)).count() as f64 / n;
        Some(CycleStats {
            cycles: window.len(),
            p50_ms: percentile(&ms, 0.5),
            p99_ms: percentile(&ms, 0.99),
            budget_ms: last.budget_ms,
            iterations_mean: window.iter().map(|c| f64::from(c.iterations)).sum::<f64>() / n,
            converged: share(StopReason::Converged),
            cut: share(StopReason::BudgetExhausted),
        })
    }

    /// Late replies of every agent since attaching.
    pub fn late_replies(&self) -> u64 {
        self.agents.iter().map(|a| a.late_replies).sum()
    }

    /// Deadline misses the coordinator counted since it started (`None`: no heartbeat).
    pub fn coordinator_misses(&self) -> Option<u64> {
        self.processes.values().find(|r| r.kind == Some(ProcessKind::Coordinator)).map(|r| r.deadline_misses)
    }

    /// Agents whose latest planned-from position is within `game.goal_tolerance_m` of
    /// their goal.
    pub fn agents_at_goal(&self) -> usize {
        let tol = self.info.goal_tolerance_m;
        self.agents
            .iter()
            .zip(&self.info.goals_m)
            .filter(|(a, g)| a.position_m.is_some_and(|p| distance(&p, g) <= tol))
            .count()
    }

    /// Distance of agent `i` from its goal at its latest planned-from position, m.
    pub fn goal_distance_m(&self, i: usize) -> Option<f64> {
        Some(distance(&self.agents.get(i)?.position_m?, self.info.goals_m.get(i)?))
    }

    /// The smallest distance between two agents in any plan seen since attaching, m.
    pub fn min_separation_m(&self) -> Option<f64> {
        self.min_separation_m
    }

    /// `mocap/state` messages per second at `now_ns`, Hz.
    pub fn mocap_hz(&self, now_ns: u64) -> f64 {
        self.mocap_rate.hz(now_ns)
    }

    /// The latest `mocap/state`.
    pub fn mocap(&self) -> Option<&MocapState> {
        self.mocap.as_ref()
    }

    /// Age of agent `i`'s latest pose at `now_ns`, ns, and whether the tracker marked
    /// it stale (`None`: no mocap state or never tracked).
    pub fn pose_age(&self, i: usize, now_ns: u64) -> Option<(u64, bool)> {
        let m = self.mocap.as_ref()?;
        (i < m.agent_count() && m.stamp_mono_ns[i] != 0)
            .then(|| (now_ns.saturating_sub(m.stamp_mono_ns[i]), m.stale[i] || !m.valid[i]))
    }

    /// Agents whose pose is stale or untracked in the latest `mocap/state`.
    pub fn stale_poses(&self) -> Option<usize> {
        let m = self.mocap.as_ref()?;
        Some((0..m.agent_count()).filter(|&i| m.stale[i] || !m.valid[i]).count())
    }

    /// `bridge/setpoints` messages per second at `now_ns`, Hz.
    pub fn setpoint_hz(&self, now_ns: u64) -> f64 {
        self.setpoint_rate.hz(now_ns)
    }

    /// Drones that got a setpoint in the latest `bridge/setpoints`.
    pub fn setpoints_sent(&self) -> Option<usize> {
        let s = self.setpoints.as_ref()?;
        Some(s.sent[..s.agent_count()].iter().filter(|&&x| x).count())
    }

    /// The latest safety report.
    pub fn safety(&self) -> Option<&SafetyReport> {
        self.safety.as_ref()
    }

    /// Drones per safety state, e.g. `[(Flying, 5), (Hold, 1)]`, in state order.
    pub fn safety_counts(&self) -> Vec<(SafetyState, usize)> {
        let Some(r) = self.safety.as_ref() else { return Vec::new() };
        SafetyState::ALL
            .iter()
            .map(|&s| (s, (0..r.agent_count()).filter(|&i| r.state(i) == Ok(s)).count()))
            .filter(|(_, n)| *n > 0)
            .collect()
    }

    /// One line for the launcher's terminal: cycle, flight time, agents at goal, min
    /// separation, budget use (p99 over the window ÷ budget); `None` before a plan.
    ///
    /// E.g. `cycle 57 · t 5.6 s · at goal 2/6 · min sep 0.912 m · budget p99 21 % (18.9 of 90 ms)`.
    pub fn status_line(&self) -> Option<String> {
        let last = self.last_cycle()?;
        let stats = self.cycle_stats();
        let mut parts = vec![
            format!("cycle {}", last.cycle),
            format!("t {:.1} s", self.flight_time_s().unwrap_or(0.0)),
            format!("at goal {}/{}", self.agents_at_goal(), self.info.names.len()),
        ];
        if let Some(d) = self.min_separation_m {
            parts.push(format!("min sep {d:.3} m"));
        }
        if let Some(s) = stats.filter(|s| s.budget_ms > 0.0) {
            parts.push(format!(
                "budget p99 {:.0} % ({:.1} of {:.0} ms)",
                100.0 * s.p99_ms / s.budget_ms,
                s.p99_ms,
                s.budget_ms
            ));
        }
        if last.finished {
            parts.push("finished".into());
        }
        Some(parts.join(" · "))
    }
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Nearest-rank percentile of sorted `v` (the rule of the run summary's `timing`).
fn percentile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() { 0.0 } else { v[((v.len() - 1) as f64 * q).round() as usize] }
}
