//! The whole run config: every section, loading with `--set`, and the game it describes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use brswarm_game::beta_estimate::EstimateParams;
use brswarm_game::{AgentSpec, Game, GameParams, IbrParams, MAX_AGENTS, ProposalParams, RewardParams, Scenario};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use toml::Table;

use crate::{
    AgentConfig, BridgeConfig, ConfigError, CoordinatorConfig, GameConfig, LaunchConfig, MocapConfig, MocapSource,
    ObstacleConfig, PriorConfig, Ros2Config, RosDomain, SafetyConfig, ScenarioConfig, ScenarioKind, UncontrolledConfig,
    WorkspaceConfig, address,
    paths::{PATH_KEYS, PathBase},
    ros2::ROS_DOMAIN_ENV,
    schema,
    set::apply_set,
};

/// One run's configuration: the TOML file, after `--set` overrides.
///
/// Every section has the defaults of `docs/architecture.md`, "Defaults"; an empty file is the default config
/// (a 6-agent swap at β = 0.1 with 20000 samples).
///
/// # Example
/// ```
/// use brswarm_config::RunConfig;
/// let c = RunConfig::default();
/// assert_eq!(c.game.dt_s, 0.2);
/// assert_eq!(c.agent_count(), 6);
/// let c = RunConfig::from_toml_str_with_sets(
///     "[scenario]\nagents = 4\n",
///     "inline",
///     &["agent.2.beta=0.01".to_string(), "game.samples=2e3".to_string()],
/// )
/// .unwrap();
/// let s = c.scenario();
/// assert_eq!(s.agents.len(), 4);
/// assert_eq!(s.agents[2].beta, 0.01);
/// assert_eq!(s.agents[1].samples, 2000);
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// `[scenario]`: swap or explicit agents, and the swap's geometry.
    pub scenario: ScenarioConfig,
    /// `[game]`: rationality, sampling, horizon, IBR and limits.
    pub game: GameConfig,
    /// `[reward]`: the one-step reward's weights (the game's own type, which documents
    /// every key and its default).
    pub reward: RewardParams,
    /// `[prior]`: the default policy.
    pub prior: PriorConfig,
    /// `[workspace]`: bounds and floor (also the bridge's geofence).
    pub workspace: WorkspaceConfig,
    /// `[[obstacles]]`: static boxes, `obstacles.<n>` in file order. Default none.
    pub obstacles: Vec<ObstacleConfig>,
    /// `[agent.<i>]`: per-agent overrides keyed by the agent index from 0. Default none.
    #[serde(with = "crate::agent::index_map")]
    pub agent: BTreeMap<usize, AgentConfig>,
    /// `[coordinator]`: the control cycle and its budgets.
    pub coordinator: CoordinatorConfig,
    /// `[bridge]`: where plans go.
    pub bridge: BridgeConfig,
    /// `[mocap]`: where poses come from.
    pub mocap: MocapConfig,
    /// `[ros2]`: the ROS 2 domain of everything brswarm does on ROS 2.
    pub ros2: Ros2Config,
    /// `[safety]`: when the bridge holds and lands drones on its own.
    pub safety: SafetyConfig,
    /// `[launch]`: core pinning, the run directory, the watchdog and restarts.
    pub launch: LaunchConfig,
    /// `[[uncontrolled]]`: bodies nobody plans for but every planner predicts,
    /// `uncontrolled.<n>` in file order. Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub uncontrolled: Vec<UncontrolledConfig>,
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let bytes = &text.as_bytes()[..offset.min(text.len())];
    let line_start = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |p| p + 1);
    let line = bytes.iter().filter(|b| **b == b'\n').count() + 1;
    let column = String::from_utf8_lossy(&bytes[line_start..]).chars().count() + 1;
    (line, column)
}

/// Parses TOML text into a table; syntax errors name `origin`, line and column.
fn parse_table(text: &str, origin: &str) -> Result<Table, ConfigError> {
    text.parse::<Table>().map_err(|e| {
        let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
        ConfigError::Syntax { origin: origin.to_string(), line, column, message: e.message().trim().to_string() }
    })
}

/// Whether the table `table` holds the dotted `key`.
fn has_key(table: &Table, key: &str) -> bool {
    let mut node = Some(table);
    let mut segs = key.split('.').peekable();
    while let (Some(t), Some(seg)) = (node, segs.next()) {
        match t.get(seg) {
            Some(v) if segs.peek().is_none() => return !matches!(v, toml::Value::Table(_)),
            Some(toml::Value::Table(inner)) => node = Some(inner),
            _ => return false,
        }
    }
    false
}

/// How a config is built: its origin, the `--set`s, the environment's `ROS_DOMAIN_ID` and,
/// for a file, where its relative paths are taken from.
struct Build<'a> {
    origin: &'a str,
    sets: &'a [String],
    ros_domain_env: Option<&'a str>,
    /// The file's folder (absolute), for a file.
    file_dir: Option<PathBuf>,
}

impl RunConfig {
    /// Parses and validates a config from TOML text; `origin` names it in errors (a
    /// file path, or e.g. `"inline"`). No environment is read (the ROS 2 domain is
    /// `ros2.domain_id` or 0) and paths stay as written.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        Self::from_toml_str_with_sets(text, origin, &[])
    }

    /// Parses TOML text, applies every `--set KEY=VALUE` in order, checks the result
    /// against the schema and validates it (as [`from_toml_str`](Self::from_toml_str)).
    pub fn from_toml_str_with_sets(text: &str, origin: &str, sets: &[String]) -> Result<Self, ConfigError> {
        Self::from_toml_str_env(text, origin, sets, None)
    }

    /// [`from_toml_str_with_sets`](Self::from_toml_str_with_sets) with `ROS_DOMAIN_ID` =
    /// `ros_domain_env`.
    pub(crate) fn from_toml_str_env(
        text: &str,
        origin: &str,
        sets: &[String],
        ros_domain_env: Option<&str>,
    ) -> Result<Self, ConfigError> {
        let mut table = parse_table(text, origin)?;
        Self::from_table(&mut table, &Build { origin, sets, ros_domain_env, file_dir: None })
    }

    /// Reads the TOML file at `path`, applies every `--set KEY=VALUE` in order (VALUE
    /// parsed as a TOML value, else taken as a string; see [`crate::set`]) and
    /// validates the result.
    ///
    /// What a file on this machine means is decided here, once: relative paths the file
    /// gives are taken from its folder, those of `--set`s and defaults are left as typed
    /// (the working directory's; [`crate::paths`]); the ROS 2 domain
    /// is `ros2.domain_id`, else the environment's `ROS_DOMAIN_ID`, else 0, and is pinned
    /// in `ros2.domain_id` ([`crate::ros2`]); host names in the addresses the run uses are
    /// resolved (`launch.live`, `mocap.natnet_server` for the `natnet` source).
    ///
    /// # Example
    /// ```
    /// # let path = std::env::temp_dir().join(format!("brswarm-config-doc-{}.toml", std::process::id()));
    /// # std::fs::write(&path, "[game]\nbeta = 0.05\n").unwrap();
    /// let c = brswarm_config::RunConfig::load(&path, &["game.samples=1000".into()]).unwrap();
    /// assert_eq!((c.game.beta, c.game.samples), (0.05, 1000));
    /// assert_eq!(c.launch.run_dir, std::path::PathBuf::from("runs")); // a default: the working directory's
    /// # std::fs::remove_file(&path).unwrap();
    /// ```
    pub fn load(path: impl AsRef<Path>, sets: &[String]) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|source| ConfigError::Io { path: path.to_path_buf(), source })?;
        let origin = path.display().to_string();
        let mut table = parse_table(&text, &origin)?;
        let io = |source| ConfigError::Io { path: path.to_path_buf(), source };
        let file_dir = std::path::absolute(path).map_err(io)?.parent().map(Path::to_path_buf);
        let env = std::env::var(ROS_DOMAIN_ENV).ok();
        let build = Build { origin: &origin, sets, ros_domain_env: env.as_deref(), file_dir };
        Self::from_table(&mut table, &build)
    }

    fn from_table(table: &mut Table, build: &Build<'_>) -> Result<Self, ConfigError> {
        let origin = build.origin;
        let in_file: Vec<&str> = PATH_KEYS.iter().copied().filter(|k| has_key(table, k)).collect();
        let mut set_keys: Vec<(String, &str)> = Vec::with_capacity(build.sets.len());
        for arg in build.sets {
            set_keys.push((apply_set(table, arg)?, arg));
        }
        let under = |a: &str, b: &str| a.strip_prefix(b).is_some_and(|rest| rest.starts_with('.'));
        let set_by = |key: &str| set_keys.iter().rev().find(|(k, _)| key == k || under(key, k) || under(k, key));
        let origin_of =
            |key: &str| -> String { set_by(key).map_or_else(|| origin.to_string(), |(_, arg)| format!("--set {arg}")) };
        schema::check(table, &origin_of)?;
        // `mocap.ros_domain_id` is the deprecated spelling of `ros2.domain_id`.
        let alias = table.get_mut("mocap").and_then(toml::Value::as_table_mut).and_then(|m| m.remove("ros_domain_id"));
        let mut config: Self = std::mem::take(table)
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Schema { origin: origin.to_string(), message: e.to_string() })?;
        if let Some(alias) = alias.and_then(|v| v.as_integer()) {
            let alias = u32::try_from(alias).unwrap_or(u32::MAX);
            match config.ros2.domain_id {
                Some(d) if d != alias => {
                    return Err(ConfigError::invalid(
                        "mocap.ros_domain_id",
                        alias,
                        format!("contradicts ros2.domain_id = {d}: mocap.ros_domain_id is its old spelling, give one"),
                    ));
                }
                _ => config.ros2.domain_id = Some(alias),
            }
            config.mocap.ros_domain_id = alias;
        }
        config.validate()?;
        let domain = config.ros2.resolve(build.ros_domain_env)?;
        config.ros2.in_force = domain;
        config.ros2.domain_id = (domain.origin != crate::DomainOrigin::Default).then_some(domain.id.into());
        config.mocap.ros_domain_id = domain.id.into();
        config.resolve_addresses()?;
        if let Some(dir) = &build.file_dir {
            let from_file = |key: &str| in_file.contains(&key) && set_by(key).is_none();
            config.resolve_paths(&PathBase { dir, applies: &from_file })?;
        }
        Ok(config)
    }

    /// Resolves the host names of the addresses the run uses ([`crate::address`]).
    fn resolve_addresses(&mut self) -> Result<(), ConfigError> {
        if self.launch.live.trim() != crate::LIVE_OFF {
            self.launch.live = address::resolve("launch.live", &self.launch.live, false)?.to_string();
        }
        if self.mocap.source == MocapSource::Natnet {
            self.mocap.natnet_server =
                address::resolve("mocap.natnet_server", &self.mocap.natnet_server, true)?.to_string();
        }
        Ok(())
    }

    /// The ROS 2 domain in force and where it came from ([`crate::ros2`]): for a config
    /// [loaded](Self::load) from a file, `ros2.domain_id` else `ROS_DOMAIN_ID` else 0.
    pub fn ros_domain(&self) -> RosDomain {
        self.ros2.in_force
    }

    /// The effective config as TOML text (every key, defaults included), e.g. to
    /// record with a run. Parsing it gives this config back.
    pub fn to_toml_string(&self) -> Result<String, ConfigError> {
        toml::to_string(self).map_err(|e| ConfigError::Serialize { message: e.to_string() })
    }

    /// Number of agents: `scenario.agents` for a swap; for `explicit`, one more than
    /// the largest `[agent.<i>]` index that gives `start_m` or `goal_m`.
    pub fn agent_count(&self) -> usize {
        match self.scenario.kind {
            ScenarioKind::Swap => self.scenario.agents,
            ScenarioKind::Explicit => self
                .agent
                .iter()
                .filter(|(_, a)| a.gives_position())
                .map(|(i, _)| i.saturating_add(1))
                .max()
                .unwrap_or(0),
        }
    }

    /// The run seed (`game.seed`).
    pub fn seed(&self) -> u64 {
        self.game.seed
    }

    /// The scenario: the swap circle or the explicit agents, with per-agent overrides,
    /// obstacles, workspace bounds, floor and agent size.
    ///
    /// Meant for a config that passed [`RunConfig::validate`]; on any other it never
    /// panics but the result is unspecified (at most [`MAX_AGENTS`] agents; missing
    /// positions at the origin).
    pub fn scenario(&self) -> Scenario {
        let n = self.agent_count().min(MAX_AGENTS);
        let s = &self.scenario;
        let mut scenario = match s.kind {
            ScenarioKind::Swap => Scenario::swap(n, s.diameter_m, s.altitude_m, self.game.beta, self.game.samples),
            ScenarioKind::Explicit => Scenario {
                agents: (0..n)
                    .map(|i| AgentSpec {
                        name: format!("cf{}", i + 1),
                        start: Vector3::zeros(),
                        goal: Vector3::zeros(),
                        beta: self.game.beta,
                        samples: self.game.samples,
                        kl_bits: None,
                        others_beta: Default::default(),
                    })
                    .collect(),
                ..Scenario::swap(0, s.diameter_m, s.altitude_m, self.game.beta, self.game.samples)
            },
        };
        for (i, spec) in scenario.agents.iter_mut().enumerate() {
            spec.kl_bits = self.game.kl_bits;
            let Some(a) = self.agent.get(&i) else { continue };
            if let Some(name) = &a.name {
                spec.name.clone_from(name);
            }
            if let Some(beta) = a.beta {
                spec.beta = beta;
                spec.kl_bits = None;
            }
            if a.kl_bits.is_some() {
                spec.kl_bits = a.kl_bits;
            }
            if let Some(samples) = a.samples {
                spec.samples = samples;
            }
            if let Some(mode) = a.others_beta {
                spec.others_beta = mode;
            }
            if let Some(start) = a.start_m {
                spec.start = Vector3::from(start);
            }
            if let Some(goal) = a.goal_m {
                spec.goal = Vector3::from(goal);
            }
        }
        scenario.obstacles = self.obstacles.iter().map(ObstacleConfig::aabb).collect();
        scenario.bounds = self.workspace.bounds();
        scenario.floor_z_m = self.workspace.floor();
        scenario.agent_size_m = s.agent_size_m;
        scenario.uncontrolled = self.uncontrolled.iter().map(UncontrolledConfig::spec).collect();
        scenario
    }

    /// The game core's parameters.
    pub fn game_params(&self) -> GameParams {
        let g = &self.game;
        GameParams {
            dt_s: g.dt_s,
            horizon: g.horizon,
            steps: g.steps,
            speed_min_mps: g.speed_min_mps,
            speed_max_mps: g.speed_max_mps,
            safety_distance_m: g.safety_distance_m,
            goal_tolerance_m: g.goal_tolerance_m,
            reward: self.reward,
            prior: self.prior.params(),
            ibr: IbrParams {
                iterations: g.ibr_iterations,
                order: g.ibr_order,
                damping: g.ibr_damping,
                convergence_tol_m: g.convergence_tol_m,
                streams: g.ibr_streams,
            },
            sampling: g.sampling,
            proposal: ProposalParams {
                kind: g.proposal,
                half_width: g.proposal_width,
                prior_weight: g.proposal_prior_weight,
            },
            kernel: g.kernel.kernel(),
            others: EstimateParams {
                samples: g.others_samples,
                sigma_mps: g.others_sigma_mps,
                grid: EstimateParams::default().grid,
            },
        }
    }

    /// Validates the config and builds the game it describes.
    ///
    /// # Example
    /// ```
    /// let mut c = brswarm_config::RunConfig::default();
    /// c.scenario.agents = 2;
    /// let game = c.game().unwrap();
    /// assert_eq!(game.scenario.len(), 2);
    /// c.game.samples = 0;
    /// assert_eq!(c.game().unwrap_err().key(), Some("game.samples"));
    /// ```
    pub fn game(&self) -> Result<Game, ConfigError> {
        self.validate()?;
        Ok(Game::new(self.scenario(), self.game_params())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BridgeBackend, MocapSource};
    use brswarm_game::IbrOrder;
    use proptest::prelude::*;

    fn sets(args: &[&str]) -> Vec<String> {
        args.iter().map(|s| s.to_string()).collect()
    }

    fn with_sets(text: &str, args: &[&str]) -> Result<RunConfig, ConfigError> {
        RunConfig::from_toml_str_with_sets(text, "test.toml", &sets(args))
    }

    #[test]
    fn empty_text_is_the_default_and_matches_the_game_core() {
        let c = RunConfig::from_toml_str("", "empty").expect("the default config is valid");
        assert_eq!(c, RunConfig::default());
        assert_eq!(c.game_params(), GameParams::default());
        let s = c.scenario();
        let paper = Scenario::swap(6, 6.0, 0.3, 0.1, 20_000);
        assert_eq!(s, paper);
        assert_eq!(c.seed(), 1);
    }

    #[test]
    fn set_overrides_the_contract_keys() {
        let c = with_sets(
            "",
            &[
                "game.beta=0.05",
                "game.samples=100000",
                "scenario.agents=8",
                "agent.2.beta=0.13",
                "agent.2.samples=500",
                "coordinator.cycle_hz=5",
                "bridge.backend=crazyswarm2",
                "mocap.source=natnet",
                "launch.cores=[0,1]",
                "game.ibr_order=jacobi",
                "game.horizon=12",
                "game.dt_s=0.1",
                "game.steps=40",
                "game.ibr_iterations=3",
                "game.safety_distance_m=0.3",
                "scenario.diameter_m=4",
            ],
        )
        .expect("valid overrides");
        assert_eq!(c.game.beta, 0.05);
        assert_eq!(c.game.samples, 100_000);
        assert_eq!(c.scenario.agents, 8);
        assert_eq!(c.coordinator.cycle_hz, 5.0);
        assert_eq!(c.bridge.backend, BridgeBackend::Crazyswarm2);
        assert_eq!(c.mocap.source, MocapSource::Natnet);
        assert_eq!(c.launch.cores, vec![0, 1]);
        assert_eq!(c.game.ibr_order, IbrOrder::Jacobi);
        assert_eq!((c.game.horizon, c.game.dt_s, c.game.steps, c.game.ibr_iterations), (12, 0.1, 40, 3));
        assert_eq!(c.game.safety_distance_m, 0.3);
        assert_eq!(c.scenario.diameter_m, 4.0);
        let s = c.scenario();
        assert_eq!(s.agents.len(), 8);
        assert_eq!((s.agents[2].beta, s.agents[2].samples), (0.13, 500));
        assert_eq!((s.agents[1].beta, s.agents[1].samples), (0.05, 100_000));
        assert!(((s.agents[0].goal - s.agents[0].start).norm() - 4.0).abs() < 1e-9);
    }

    #[test]
    fn sets_apply_in_order_and_override_the_file() {
        let c = with_sets("[game]\nbeta = 0.2\n", &["game.beta=0.3", "game.beta=0.04"]).expect("valid");
        assert_eq!(c.game.beta, 0.04);
    }

    #[test]
    fn agent_overrides_in_a_swap() {
        let text = "[scenario]\nagents = 3\n[agent.1]\nname = \"ego\"\nstart_m = [0, -2, 0.5]\ngoal_m = [0, 2, 0.5]\n";
        let s = RunConfig::from_toml_str(text, "t").expect("valid").scenario();
        assert_eq!(s.agents[1].name, "ego");
        assert_eq!(s.agents[1].start, Vector3::new(0.0, -2.0, 0.5));
        assert_eq!(s.agents[0].name, "cf1");
    }

    #[test]
    fn round_trip_through_toml_text() {
        let mut c = RunConfig::default();
        c.scenario.kind = ScenarioKind::Explicit;
        c.workspace.min_m = Some([-2.1, -2.7, 0.0]);
        c.workspace.max_m = Some([2.1, 2.7, 2.0]);
        c.prior.hold = Some(2);
        c.obstacles.push(ObstacleConfig { name: Some("box".into()), min_m: [0.5, 0.5, 0.0], max_m: [1.1, 1.1, 1.5] });
        c.obstacles.push(ObstacleConfig { name: None, min_m: [-1.1, 0.5, 0.0], max_m: [-0.5, 1.1, 0.3] });
        for i in 0..3 {
            c.agent.insert(
                i,
                AgentConfig {
                    name: (i == 0).then(|| "lead".to_string()),
                    beta: (i == 1).then_some(0.01),
                    kl_bits: (i == 2).then_some(3.5),
                    samples: (i == 2).then_some(123),
                    others_beta: (i == 1).then_some(brswarm_game::OthersBeta::Estimated),
                    start_m: Some([-1.0 + i as f64, -2.0, 0.5]),
                    goal_m: Some([1.0 - i as f64, 2.0, 0.5]),
                },
            );
        }
        c.launch.cores = vec![3, 1];
        c.bridge.backend = BridgeBackend::Crazyswarm2;
        c.mocap.source = MocapSource::Replay;
        c.mocap.replay_file = "runs/r1/run.mcap".into();
        c.mocap.replay_speed = 2.5;
        c.game.beta = 0.1 + 0.2; // not exactly representable: must still round-trip
        c.validate().expect("valid");
        for config in [RunConfig::default(), c] {
            let text = config.to_toml_string().expect("serialises");
            let back = RunConfig::from_toml_str(&text, "round-trip").unwrap_or_else(|e| panic!("{e}\n{text}"));
            assert_eq!(back, config, "{text}");
        }
    }

    #[test]
    fn syntax_errors_name_file_line_and_column() {
        let err = RunConfig::from_toml_str("[game]\nbeta = 0.1\nsamples = = 3\n", "configs/x.toml").unwrap_err();
        match &err {
            ConfigError::Syntax { origin, line, column, .. } => {
                assert_eq!(origin, "configs/x.toml");
                assert_eq!(*line, 3);
                assert!(*column > 1, "{column}");
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().starts_with("configs/x.toml:3:"), "{err}");
        let err = RunConfig::from_toml_str("[game\n", "y.toml").unwrap_err();
        assert!(matches!(err, ConfigError::Syntax { line: 1, .. }), "{err:?}");
    }

    #[test]
    fn unknown_keys_are_named_by_full_path() {
        let cases: &[(&str, &str, Option<&str>)] = &[
            ("[game]\nbta = 0.1\n", "game.bta", Some("game.beta")),
            ("[gmae]\nbeta = 0.1\n", "gmae", Some("game")),
            ("[agent.3]\nbeat = 0.1\n", "agent.3.beat", Some("agent.3.beta")),
            ("[[obstacles]]\nmin_m = [0,0,0]\nmax_m = [1,1,1]\nheight = 2\n", "obstacles.0.height", None),
            ("[game]\nagents = 4\n", "game.agents", Some("scenario.agents")),
            ("[workspace.min_m]\nx = 1\n", "workspace.min_m", None),
            ("top = 1\n", "top", None),
        ];
        for (text, key, suggestion) in cases {
            let err = RunConfig::from_toml_str(text, "u.toml").unwrap_err();
            assert_eq!(err.key(), Some(*key), "{text}: {err}");
            assert!(err.to_string().contains(key), "{err}");
            if let ConfigError::UnknownKey { suggestion: got, origin, .. } = &err {
                assert_eq!(got.as_deref(), *suggestion, "{text}");
                assert_eq!(origin, "u.toml");
            }
        }
        let err = with_sets("", &["game.bta=1"]).unwrap_err();
        assert!(err.to_string().contains("game.bta") && err.to_string().contains("--set game.bta=1"), "{err}");
    }

    #[test]
    fn wrong_types_are_named() {
        let cases = [
            ("[game]\nsamples = \"many\"\n", "game.samples"),
            ("[game]\nsamples = -5\n", "game.samples"),
            ("[game]\nsamples = 2.5\n", "game.samples"),
            ("[game]\nbeta = \"high\"\n", "game.beta"),
            ("game = 3\n", "game"),
            ("[workspace]\nmin_m = [0, 0]\nmax_m = [1, 1, 1]\n", "workspace.min_m"),
            ("[workspace]\nhas_floor = 1\n", "workspace.has_floor"),
            ("[launch]\ncores = [0, -1]\n", "launch.cores"),
            ("[agent.0]\nname = 3\n", "agent.0.name"),
            ("agent = [1]\n", "agent"),
            ("obstacles = 1\n", "obstacles"),
        ];
        for (text, key) in cases {
            let err = RunConfig::from_toml_str(text, "t.toml").unwrap_err();
            assert!(matches!(err, ConfigError::WrongType { .. }), "{text}: {err:?}");
            assert_eq!(err.key(), Some(key), "{text}: {err}");
        }
        let err = with_sets("", &["game.samples=lots"]).unwrap_err();
        assert_eq!(err.key(), Some("game.samples"));
        assert!(err.to_string().contains("--set game.samples=lots"), "{err}");
        // integral floats are counts
        assert_eq!(with_sets("[game]\nsamples = 2e4\n", &[]).expect("valid").game.samples, 20_000);
    }

    #[test]
    fn unknown_enum_strings_list_the_allowed_values() {
        for (arg, key, allowed) in [
            ("game.ibr_order=foo", "game.ibr_order", "\"gauss-seidel\", \"jacobi\", \"wavefront\""),
            ("bridge.backend=crazyflie", "bridge.backend", "\"sim\", \"crazyswarm2\""),
            ("mocap.source=vicon", "mocap.source", "\"sim\", \"natnet\", \"poses\", \"replay\""),
            ("scenario.kind=circle", "scenario.kind", "\"swap\", \"explicit\""),
        ] {
            let err = with_sets("", &[arg]).unwrap_err();
            assert!(matches!(err, ConfigError::UnknownVariant { .. }), "{err:?}");
            assert_eq!(err.key(), Some(key));
            assert!(err.to_string().contains(allowed), "{err}");
        }
        let err = RunConfig::from_toml_str("[game]\nibr_order = \"foo\"\n", "f.toml").unwrap_err();
        assert_eq!(
            err.to_string(),
            "game.ibr_order = \"foo\" (in f.toml) is not allowed: expected one of \"gauss-seidel\", \"jacobi\", \"wavefront\""
        );
    }

    #[test]
    fn malformed_set_arguments_are_named() {
        for arg in ["game.beta", "game beta=1", "=1", "game.beta.x=1"] {
            match with_sets("", &[arg]).unwrap_err() {
                ConfigError::BadSet { arg: named, why } => {
                    assert_eq!(named, arg);
                    assert!(!why.is_empty());
                }
                other => panic!("{arg}: {other:?}"),
            }
        }
        let err = with_sets("", &["game.beta"]).unwrap_err();
        assert!(err.to_string().contains("`game.beta`") && err.to_string().contains('='), "{err}");
    }

    #[test]
    fn missing_file_is_named() {
        let err = RunConfig::load("/nonexistent/brswarm.toml", &[]).unwrap_err();
        assert!(matches!(err, ConfigError::Io { .. }));
        assert!(err.to_string().contains("/nonexistent/brswarm.toml"), "{err}");
    }

    #[test]
    fn game_builds_from_a_valid_config() {
        let c = with_sets("", &["scenario.agents=3", "game.samples=100"]).expect("valid");
        let game = c.game().expect("a game");
        assert_eq!(game.scenario.len(), 3);
        assert_eq!(game.params, c.game_params());
    }

    /// Every file under `configs/` loads, validates and builds its game, and the files it
    /// names exist.
    #[test]
    fn every_shipped_config_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let mut paths: Vec<_> = std::fs::read_dir(&dir)
            .expect("configs/ exists")
            .map(|e| e.expect("readable entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        paths.sort();
        assert!(paths.len() >= 6, "{paths:?}");
        for path in &paths {
            let c = RunConfig::load(path, &[]).unwrap_or_else(|e| panic!("{e}"));
            c.game().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            // the lab configs name their crazyflies.yaml beside them, whatever the working directory
            let yaml = Path::new(&c.bridge.crazyflies_yaml);
            assert!(c.bridge.crazyflies_yaml.is_empty() || yaml.is_file(), "{}: {}", path.display(), yaml.display());
            // the ROS 2 domain is left to ROS_DOMAIN_ID, as the Crazyswarm2 server's
            let domain = RunConfig::from_toml_str(&std::fs::read_to_string(path).expect("read"), "shipped")
                .expect("text")
                .ros_domain();
            assert_eq!(domain.origin, crate::DomainOrigin::Default, "{}", path.display());
            let text = c.to_toml_string().expect("serialises");
            assert_eq!(RunConfig::from_toml_str(&text, "re-parsed").expect("round trip"), c, "{}", path.display());
        }
    }

    fn key_strategy() -> impl Strategy<Value = String> {
        let known: Vec<String> = schema::KEYS.iter().map(|k| k.key.to_string()).collect();
        prop_oneof![
            (proptest::sample::select(known), 0usize..20)
                .prop_map(|(k, i)| k.replace("<i>", &i.to_string()).replace("<n>", &(i % 3).to_string())),
            "[a-z_.0-9]{0,24}",
            any::<String>(),
        ]
    }

    fn value_strategy() -> impl Strategy<Value = String> {
        prop_oneof![
            any::<f64>().prop_map(|f| f.to_string()),
            any::<i64>().prop_map(|i| i.to_string()),
            Just("[0,1]".to_string()),
            Just("[0, 1, 2]".to_string()),
            Just("{ min_m = [0, 0, 0], max_m = [1, 1, 1] }".to_string()),
            Just("nan".to_string()),
            Just("-inf".to_string()),
            Just("true".to_string()),
            "[a-z\\-]{0,12}",
            any::<String>(),
        ]
    }

    const LAB: &str = include_str!("../../../configs/lab-4cf-obstacles.toml");

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

        #[test]
        fn random_sets_never_panic(key in key_strategy(), value in value_strategy(), raw in any::<String>(), lab in any::<bool>()) {
            let base = if lab { LAB } else { "" };
            for args in [vec![format!("{key}={value}")], vec![raw.clone()], vec![format!("{key}={value}"), format!("{raw}={value}")]] {
                if let Ok(c) = RunConfig::from_toml_str_with_sets(base, "prop", &args) {
                    let _ = c.scenario();
                    let _ = c.game_params();
                    let text = c.to_toml_string();
                    prop_assert!(text.is_ok());
                } else {
                    // the error renders
                    let e = RunConfig::from_toml_str_with_sets(base, "prop", &args).unwrap_err();
                    prop_assert!(!e.to_string().is_empty());
                }
            }
        }

        #[test]
        fn random_text_never_panics(text in any::<String>(), lines in proptest::collection::vec("[\\[\\]a-z_.=0-9\" ]{0,30}", 0..8)) {
            let _ = RunConfig::from_toml_str(&text, "prop");
            let _ = RunConfig::from_toml_str(&lines.join("\n"), "prop");
        }
    }
}
