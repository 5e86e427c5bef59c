//! `brswarm sim --mcap FILE`: the offline episode written with the stack's channels.
//!
//! The same [`RunRecording`] as the recorder service, so the file has every raw channel and
//! the Foxglove view. On a synthetic clock: step `t` is logged at `start + t·dt`, its rounds
//! and strategies 1 µs apart before its plan, so the file is the same for the same config
//! and seed (but for the wall-clock metadata). Per step `t`: an `ibr/round` per Jacobi
//! iteration (or per Gauss-Seidel turn) with the profile it answered, an `ibr/strategy` per
//! best response, the `plan` (snapshot `states[t]`, committed profile, iterations, stop
//! reason), and `sim/truth` + `mocap/state` of `states[t]`; after the last step
//! `sim/truth` + `mocap/state` of the final state. Metadata `brswarm.run` has
//! `source = sim`; `brswarm.sim` (written at the end) has `shield_interventions`.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use brswarm_config::RunConfig;
use brswarm_game::{Game, IbrStop, ResponseEvent, StepRecord};
use brswarm_msgs::{AgentStatus, Header, IbrRound, MAX_AGENTS, MocapState, Plan, SimTruth, StopReason, TopicId};
use brswarm_record::{RecordError, RecorderOptions, RunMetadata};
use brswarm_scene::RunRecording;
use brswarm_wire::{profile_wire, strategy_wire};
use nalgebra::Vector3;

/// Name of the metadata record `sim` writes at the end.
pub const SIM_METADATA: &str = "brswarm.sim";

/// The value `source` takes in `brswarm.run` for offline runs.
pub const SIM_SOURCE: &str = "sim";

/// Writes one offline episode to an MCAP file as it is played.
pub struct SimRecording {
    run: RunRecording<std::io::BufWriter<std::fs::File>>,
    game: Game,
    start_ns: u64,
    dt_ns: u64,
    /// Messages written within the current step (for the synthetic 1 µs spacing).
    tick: u64,
    step: usize,
    positions: Vec<Vector3<f64>>,
    error: Option<RecordError>,
}

impl SimRecording {
    /// Creates `path` (never overwritten) for the episode of `config` (label `config_label`,
    /// `--set` overrides `sets`).
    pub fn create(path: &Path, config: &RunConfig, config_label: &str, sets: &[String]) -> anyhow::Result<Self> {
        let game = config.game()?;
        let start_ns = brswarm_msgs::wall_ns();
        let mut metadata =
            RunMetadata::new(&format!("sim-seed{}", config.seed()), config.seed(), &config.to_toml_string()?);
        metadata.started_wall_ns = start_ns;
        metadata.core_assignment = format!("offline: rayon over {} threads", rayon::current_num_threads());
        metadata.versions.insert("brswarm".into(), env!("CARGO_PKG_VERSION").into());
        metadata.extra.insert("source".into(), SIM_SOURCE.into());
        metadata.extra.insert("config_source".into(), config_label.into());
        metadata.extra.insert("config_sets".into(), sets.join(" "));
        metadata.extra.insert("agents".into(), game.scenario.len().to_string());
        let run = RunRecording::create(path, RecorderOptions::default(), config, &metadata, 0.0, start_ns)
            .with_context(|| format!("creating {}", path.display()))?;
        let positions = game.scenario.agents.iter().map(|a| a.start).collect();
        let dt_ns = (game.params.dt_s * 1e9).round() as u64;
        Ok(Self { run, game, start_ns, dt_ns, tick: 0, step: 0, positions, error: None })
    }

    fn time(&mut self) -> u64 {
        self.tick += 1;
        self.start_ns + self.step as u64 * self.dt_ns + self.tick * 1_000
    }

    fn header(&self, t: u64) -> Header {
        Header { run_id: 0, cycle: self.step as u64, mono_ns: t, wall_ns: t }
    }

    fn keep<T>(&mut self, r: Result<T, RecordError>) {
        if let Err(e) = r
            && self.error.is_none()
        {
            self.error = Some(e);
        }
    }

    /// Records one best response (and, with the first reply of a round, the round it
    /// answered).
    pub fn response(&mut self, step: usize, e: &ResponseEvent<'_>) {
        self.step = step;
        let n = self.game.scenario.len();
        let h = self.game.params.horizon;
        if e.first_in_round {
            let t = self.time();
            let mut round = IbrRound {
                header: self.header(t),
                iteration: e.iteration as u32,
                n_agents: n as u32,
                horizon: h as u32,
                ..IbrRound::ZERO
            };
            for i in 0..n.min(MAX_AGENTS) {
                round.set_respond(i, i < 32 && e.round_mask & (1 << i) != 0);
                round.state_valid[i] = true;
            }
            profile_wire::write_positions(&self.positions, &mut round.position_m);
            profile_wire::write_profile(e.input, &mut round.trajectories, &mut round.actions);
            let predicted: Vec<Option<Vec<Vector3<f64>>>> = e.uncontrolled.iter().map(|t| Some(t.to_vec())).collect();
            profile_wire::write_uncontrolled(&predicted, &mut round);
            let r = self.run.write_payload(TopicId::IbrRound, t, &round);
            self.keep(r);
        }
        let t = self.time();
        let msg = strategy_wire::strategy_message(e.strategy, self.header(t), e.iteration as u32, e.agent as u32, 0);
        let r = self.run.write_payload(TopicId::IbrStrategy, t, &msg);
        self.keep(r);
    }

    /// Records the executed step: the plan of the cycle and the state it started from.
    pub fn step(&mut self, s: &StepRecord, last: bool) {
        self.step = s.step;
        let n = self.game.scenario.len();
        let t = self.time();
        let mut plan = Plan {
            header: self.header(t),
            iterations: s.ibr.iterations as u32,
            rounds: s.ibr.rounds as u32,
            n_agents: n as u32,
            horizon: self.game.params.horizon as u32,
            finished: last,
            ..Plan::ZERO
        };
        plan.set_stop_reason(match s.ibr.stop {
            IbrStop::Converged => StopReason::Converged,
            IbrStop::Iterations => StopReason::IterationLimit,
            IbrStop::Budget => StopReason::BudgetExhausted,
            IbrStop::Aborted => StopReason::Aborted,
        });
        for (i, r) in s.ibr.rationality(n.min(MAX_AGENTS)).into_iter().enumerate() {
            plan.set_status(i, AgentStatus::Ok);
            plan.state_valid[i] = true;
            [plan.beta[i], plan.kl_bits[i]] = r;
        }
        profile_wire::write_positions(&s.positions, &mut plan.position_m);
        profile_wire::write_profile(&s.ibr.profile, &mut plan.trajectories, &mut plan.actions);
        plan.max_move_m = s.ibr.history.last().map_or(0.0, |h| h.max_change_m);
        let bodies = s.uncontrolled.len().min(brswarm_msgs::MAX_UNCONTROLLED);
        plan.n_uncontrolled = bodies as u32;
        for (b, p) in s.uncontrolled.iter().take(bodies).enumerate() {
            plan.uncontrolled_valid[b] = true;
            plan.uncontrolled_position_m[b] = (*p).into();
        }
        self.state(&s.positions, s.step as u64, t);
        let r = self.run.write_payload(TopicId::Plan, t, &plan);
        self.keep(r);
        self.positions = s.next_positions.clone();
        self.step = s.step + 1;
        self.tick = 0;
        if last {
            let t = self.time();
            let next = s.next_positions.clone();
            self.state(&next, s.step as u64 + 1, t);
        }
    }

    fn state(&mut self, positions: &[Vector3<f64>], step: u64, t: u64) {
        let n = positions.len().min(MAX_AGENTS);
        let mut truth = SimTruth { header: self.header(t), step, n_agents: n as u32, ..SimTruth::ZERO };
        let mut mocap = MocapState { header: self.header(t), frame: step, n_agents: n as u32, ..MocapState::ZERO };
        profile_wire::write_positions(positions, &mut truth.position_m);
        profile_wire::write_positions(positions, &mut mocap.position_m);
        for i in 0..n {
            truth.valid[i] = true;
            mocap.valid[i] = true;
            mocap.stamp_mono_ns[i] = t;
        }
        let dt = self.game.params.dt_s;
        let bodies = self.game.scenario.uncontrolled.len().min(brswarm_msgs::MAX_UNCONTROLLED);
        mocap.n_uncontrolled = bodies as u32;
        for (b, spec) in self.game.scenario.uncontrolled.iter().take(bodies).enumerate() {
            let seen = spec.observation_at(step as f64 * dt, dt);
            mocap.uncontrolled_position_m[b] = seen.position.into();
            mocap.uncontrolled_velocity_m_s[b] = seen.velocity.unwrap_or_default().into();
            mocap.uncontrolled_valid[b] = true;
        }
        let r = self.run.write_payload(TopicId::SimTruth, t, &truth);
        self.keep(r);
        let r = self.run.write_payload(TopicId::MocapState, t, &mocap);
        self.keep(r);
    }

    /// Finishes the file, with the episode's shield interventions.
    pub fn finish(mut self, shield_interventions: usize) -> anyhow::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e).context("recording the episode");
        }
        let mut m = BTreeMap::new();
        m.insert("shield_interventions".to_string(), shield_interventions.to_string());
        self.run.write_metadata(SIM_METADATA, m)?;
        self.run.stats_extra().insert("stop_reason".into(), "episode-finished".into());
        self.run.finish_file().context("finishing the recording")?;
        Ok(())
    }
}
