//! Validation of the whole config: each section checks its own keys beside its fields
//! (`ScenarioConfig::validate`, `GameConfig::validate`, …); this file runs them and
//! holds the rules between sections, each error naming key, value and why.

use std::collections::BTreeMap;

use brswarm_game::MAX_AGENTS;
use nalgebra::Vector3;

use crate::check::{num, vec3};
use crate::{ConfigError, RunConfig, ScenarioKind};

impl RunConfig {
    /// Checks every key's range and every rule between keys; the first violation is
    /// returned, naming the key, its value and why. Loading calls it.
    ///
    /// Each section checks its own keys first (its `validate`), then the rules that
    /// join it to the sections before it. Rules beyond the ranges documented on each
    /// field: explicit agents `0..n` all give `start_m` and `goal_m`; `[agent.<i>]`
    /// indices are below the agent count; names are unique; no start or goal inside an
    /// obstacle inflated by half the agent size, outside the workspace shrunk by it, or
    /// below the floor; starts (and goals) at least `game.safety_distance_m` apart;
    /// `game.speed_max_mps` at most `bridge.max_speed_mps`; the take-off height inside
    /// the workspace; `safety.plan_land_s` longer than 3 cycle periods. (A stack flight's
    /// own rule, real drones not on simulated mocap, is [`check_stack_mocap`](Self::check_stack_mocap).)
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.scenario.validate()?;
        self.game.validate()?;
        crate::reward::validate(&self.reward)?;
        self.prior.validate()?;
        self.workspace.validate()?;
        for (n, o) in self.obstacles.iter().enumerate() {
            o.validate(n)?;
        }
        self.validate_agents()?;
        self.validate_uncontrolled()?;
        self.validate_geometry()?;
        self.coordinator.validate()?;
        self.bridge.validate()?;
        self.validate_bridge_limits()?;
        self.mocap.validate()?;
        self.ros2.validate()?;
        self.launch.validate()?;
        self.safety.validate()?;
        self.validate_plan_land()
    }

    /// The agent count, every `[agent.<i>]` table against it, and the agents' names.
    fn validate_agents(&self) -> Result<(), ConfigError> {
        let n = self.agent_count();
        match self.scenario.kind {
            ScenarioKind::Swap => {
                if n == 0 || n > MAX_AGENTS {
                    return Err(ConfigError::invalid("scenario.agents", n, format!("must be in 1..={MAX_AGENTS}")));
                }
            }
            ScenarioKind::Explicit => {
                if n == 0 {
                    return Err(ConfigError::Missing {
                        key: "agent.0.start_m".into(),
                        why:
                            "scenario.kind = \"explicit\" needs [agent.0], [agent.1], … tables with start_m and goal_m"
                                .into(),
                    });
                }
                if n > MAX_AGENTS {
                    let last = n - 1;
                    return Err(ConfigError::invalid(
                        format!("agent.{last}"),
                        format!("{n} agents"),
                        format!("at most {MAX_AGENTS} agents (indices 0..={}) are supported", MAX_AGENTS - 1),
                    ));
                }
                for i in 0..n {
                    let a = self.agent.get(&i);
                    for (field, given) in [
                        ("start_m", a.is_some_and(|a| a.start_m.is_some())),
                        ("goal_m", a.is_some_and(|a| a.goal_m.is_some())),
                    ] {
                        if !given {
                            return Err(ConfigError::Missing {
                                key: format!("agent.{i}.{field}"),
                                why: format!(
                                    "scenario.kind = \"explicit\" with {n} agents (agent.{} gives a position): \
                                     every agent 0..={} needs start_m and goal_m",
                                    n - 1,
                                    n - 1
                                ),
                            });
                        }
                    }
                }
            }
        }
        for (&i, a) in &self.agent {
            if i >= n {
                let (key, value) = match a.given().first() {
                    Some((field, value)) => (format!("agent.{i}.{field}"), value.clone()),
                    None => (format!("agent.{i}"), "{}".to_string()),
                };
                return Err(ConfigError::invalid(
                    key,
                    value,
                    format!("there is no agent {i}: the scenario has {n} agents (indices 0..={})", n - 1),
                ));
            }
            a.validate(i)?;
        }
        let mut names: BTreeMap<String, usize> = BTreeMap::new();
        for (i, spec) in self.scenario().agents.iter().enumerate() {
            let key = format!("agent.{i}.name");
            if spec.name.trim().is_empty() {
                return Err(ConfigError::invalid(key, format!("{:?}", spec.name), "must not be empty"));
            }
            if let Some(j) = names.insert(spec.name.clone(), i) {
                return Err(ConfigError::invalid(
                    key,
                    format!("{:?}", spec.name),
                    format!("agent {j} already has this name (names are the drones' and mocap bodies' names)"),
                ));
            }
        }
        Ok(())
    }

    /// Every `[[uncontrolled]]` body, at most [`crate::MAX_UNCONTROLLED`] of them, each
    /// named apart from every agent and every other body.
    fn validate_uncontrolled(&self) -> Result<(), ConfigError> {
        if self.uncontrolled.len() > crate::MAX_UNCONTROLLED {
            return Err(ConfigError::invalid(
                "uncontrolled",
                format!("{} bodies", self.uncontrolled.len()),
                format!("at most {} uncontrolled bodies are supported", crate::MAX_UNCONTROLLED),
            ));
        }
        let agents: Vec<String> = self.scenario().agents.iter().map(|a| a.name.clone()).collect();
        for (n, b) in self.uncontrolled.iter().enumerate() {
            b.validate(n)?;
            let key = format!("uncontrolled.{n}.name");
            if let Some(i) = agents.iter().position(|a| *a == b.name) {
                return Err(ConfigError::invalid(
                    key,
                    format!("{:?}", b.name),
                    format!("agent {i} has this name (mocap bodies are matched by name)"),
                ));
            }
            if let Some(m) = self.uncontrolled[..n].iter().position(|o| o.name == b.name) {
                return Err(ConfigError::invalid(
                    key,
                    format!("{:?}", b.name),
                    format!("uncontrolled.{m} already has this name (mocap bodies are matched by name)"),
                ));
            }
        }
        Ok(())
    }

    /// Starts and goals against the obstacles, the workspace, the floor and each other.
    fn validate_geometry(&self) -> Result<(), ConfigError> {
        let scenario = self.scenario();
        let half = scenario.agent_size_m / 2.0;
        let safety = self.game.safety_distance_m;
        let pos = |p: &Vector3<f64>| vec3(&[p.x, p.y, p.z]);
        for (i, a) in scenario.agents.iter().enumerate() {
            for (which, p) in [("start", &a.start), ("goal", &a.goal)] {
                let key = format!("agent.{i}.{which}_m");
                if let Some(n) = scenario.penetrated_obstacle(p) {
                    return Err(ConfigError::invalid(
                        key,
                        pos(p),
                        format!(
                            "agent {i} ({})'s {which} is inside {} inflated by half the agent size ({half:?} m)",
                            a.name,
                            self.obstacles[n].label(n)
                        ),
                    ));
                }
                if !scenario.inside_bounds(p) {
                    return Err(ConfigError::invalid(
                        key,
                        pos(p),
                        format!(
                            "agent {i} ({})'s {which} is outside the workspace shrunk by half the agent size ({half:?} m)",
                            a.name
                        ),
                    ));
                }
                if let Some(floor) = scenario.floor_z_m
                    && p.z < floor
                {
                    return Err(ConfigError::invalid(
                        key,
                        pos(p),
                        format!("agent {i} ({})'s {which} is below the floor at z = {floor:?} m", a.name),
                    ));
                }
            }
        }
        for (which, get) in
            [("start", (|a| &a.start) as fn(&brswarm_game::AgentSpec) -> &Vector3<f64>), ("goal", |a| &a.goal)]
        {
            for (j, b) in scenario.agents.iter().enumerate() {
                for (i, a) in scenario.agents[..j].iter().enumerate() {
                    let d = (get(a) - get(b)).norm();
                    if d < safety {
                        return Err(ConfigError::invalid(
                            format!("agent.{j}.{which}_m"),
                            pos(get(b)),
                            format!(
                                "agent {j} ({})'s {which} is {d:.3} m from agent {i} ({})'s, closer than \
                                 game.safety_distance_m = {safety:?}",
                                b.name, a.name
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The bridge's take-off height inside the workspace, and `game.speed_max_mps`
    /// within the bridge's speed limit.
    fn validate_bridge_limits(&self) -> Result<(), ConfigError> {
        let b = &self.bridge;
        if let Some(bounds) = self.workspace.bounds() {
            let inner = bounds.inflated(-self.scenario.agent_size_m / 2.0);
            if !(inner.min.z..=inner.max.z).contains(&b.takeoff_height_m) {
                return Err(ConfigError::invalid(
                    "bridge.takeoff_height_m",
                    num(b.takeoff_height_m),
                    format!(
                        "outside the workspace's z range for agent centres [{:?}, {:?}] m (shrunk by half the agent size)",
                        inner.min.z, inner.max.z
                    ),
                ));
            }
        }
        if self.game.speed_max_mps > b.max_speed_mps {
            return Err(ConfigError::invalid(
                "game.speed_max_mps",
                num(self.game.speed_max_mps),
                format!(
                    "must be <= bridge.max_speed_mps = {:?}: the bridge streams no setpoint faster, so the drones could not fly the plans (raise bridge.max_speed_mps too, if the drones can)",
                    b.max_speed_mps
                ),
            ));
        }
        Ok(())
    }

    /// For a flight of the stack (`brswarm launch`, and its pre-flight `brswarm check`):
    /// real drones fly on real mocap. `bridge.backend = "crazyswarm2"` outside a dry run
    /// with `mocap.source = "sim"` would plan on simulated poses while the real drones fly
    /// (a dry run's closed loop is simulated: `launch --dry-run` sets both keys). Not part
    /// of [`validate`](Self::validate): `brswarm fly` flies uploaded trajectories and reads
    /// no mocap of its own.
    ///
    /// ```
    /// use brswarm_config::RunConfig;
    /// let c = RunConfig::from_toml_str("[bridge]\nbackend = \"crazyswarm2\"\n", "lab").unwrap();
    /// assert!(c.check_stack_mocap().unwrap_err().to_string().contains("mocap.source"));
    /// ```
    pub fn check_stack_mocap(&self) -> Result<(), ConfigError> {
        use crate::{BridgeBackend, MocapSource};
        if self.bridge.backend == BridgeBackend::Crazyswarm2
            && !self.bridge.dry_run
            && self.mocap.source == MocapSource::Sim
        {
            return Err(ConfigError::invalid(
                "mocap.source",
                "\"sim\"".to_string(),
                "simulated mocap with bridge.backend = \"crazyswarm2\": the planners would plan on simulated poses \
                 while the real drones fly; set mocap.source = \"natnet\" or \"poses\" (a dry run, launch --dry-run, \
                 simulates its drones and mocap by itself)",
            ));
        }
        Ok(())
    }

    /// `safety.plan_land_s` longer than the 3 cycle periods after which drones hold.
    fn validate_plan_land(&self) -> Result<(), ConfigError> {
        let cycle_hz = self.coordinator.cycle_hz;
        let stale_plan_s = 3.0 / cycle_hz;
        if self.safety.plan_land_s <= stale_plan_s {
            return Err(ConfigError::invalid(
                "safety.plan_land_s",
                num(self.safety.plan_land_s),
                format!(
                    "must be > 3 cycle periods ({stale_plan_s:?} s at coordinator.cycle_hz = {cycle_hz:?}): drones hold on a stale plan first"
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{err, names, rejects, rejects_in};

    #[test]
    fn agent_count() {
        rejects(&["scenario.agents=0"], "scenario.agents");
        let e = rejects(&["scenario.agents=17"], "scenario.agents");
        assert!(e.to_string().contains("1..=16"), "{e}");
        assert!(RunConfig::from_toml_str("[scenario]\nagents = 16\n", "ok").is_ok());
    }

    #[test]
    fn agent_tables_against_the_scenario() {
        let e = rejects(&["agent.6.beta=0.2"], "agent.6.beta");
        assert!(e.to_string().contains("6 agents"), "{e}");
        rejects(&["scenario.agents=2", "agent.2.samples=5"], "agent.2.samples");
        rejects(&["agent.1.name=cf1"], "agent.1.name");
        rejects(&["agent.0.name="], "agent.0.name");
        let e = err("[agent.01]\nbeta = 0.1\n", &[]);
        names(&e, "agent.01");
    }

    const EXPLICIT: &str = "[scenario]\nkind = \"explicit\"\n\
        [agent.0]\nstart_m = [0, 0, 1]\ngoal_m = [2, 0, 1]\n\
        [agent.1]\nstart_m = [0, 1, 1]\ngoal_m = [2, 1, 1]\n";

    #[test]
    fn explicit_agents() {
        let c = RunConfig::from_toml_str(EXPLICIT, "e").expect("valid");
        assert_eq!(c.agent_count(), 2);
        assert_eq!(c.scenario().agents[1].goal, Vector3::new(2.0, 1.0, 1.0));
        names(&err(EXPLICIT, &["agent.2.beta=0.3"]), "agent.2.beta");
        names(&err(EXPLICIT, &["agent.3.start_m=[1, 3, 1]", "agent.3.goal_m=[1, 4, 1]"]), "agent.2.start_m");
        names(&err(EXPLICIT, &["agent.2.start_m=[1, 3, 1]"]), "agent.2.goal_m");
        names(&err("[scenario]\nkind = \"explicit\"\n", &[]), "agent.0.start_m");
        names(&err(EXPLICIT, &["agent.16.start_m=[0,0,0]"]), "agent.16");
    }

    #[test]
    fn starts_and_goals_against_obstacles_workspace_floor_and_each_other() {
        // agent 0 of the default swap starts at (3, 0, 0.3)
        let e = err("[[obstacles]]\nname = \"pillar\"\nmin_m = [3.05, -0.5, 0]\nmax_m = [3.5, 0.5, 2]\n", &[]);
        names(&e, "agent.0.start_m");
        assert!(e.to_string().contains("agent 0 (cf1)") && e.to_string().contains("obstacle 0 (pillar)"), "{e}");
        // ... and its goal at (-3, 0, 0.3)
        let e = err(
            "[[obstacles]]\nmin_m = [0, -5, 0]\nmax_m = [0.1, -4, 1]\n[[obstacles]]\nmin_m = [-3.5, -0.5, 0]\nmax_m = [-3.05, 0.5, 2]\n",
            &[],
        );
        names(&e, "agent.0.goal_m");
        assert!(e.to_string().contains("obstacle 1") && e.to_string().contains("goal"), "{e}");
        // an obstacle just clear of the inflated start is fine
        assert!(
            RunConfig::from_toml_str("[[obstacles]]\nmin_m = [3.07, -0.5, 0]\nmax_m = [3.5, 0.5, 2]\n", "ok").is_ok()
        );
        let ws = "[workspace]\nmin_m = [-3.2, -3.2, 0]\nmax_m = [3.2, 3.2, 2]\n";
        assert!(RunConfig::from_toml_str(ws, "ok").is_ok());
        let e = err(ws, &["scenario.diameter_m=6.3"]);
        names(&e, "agent.0.start_m");
        assert!(e.to_string().contains("outside the workspace"), "{e}");
        names(&err(ws, &["agent.2.goal_m=[0, 3.19, 1]"]), "agent.2.goal_m");
        let e = err("", &["scenario.altitude_m=-0.1"]);
        names(&e, "agent.0.start_m");
        assert!(e.to_string().contains("below the floor"), "{e}");
        assert!(
            RunConfig::from_toml_str("[scenario]\naltitude_m = -0.1\n[workspace]\nhas_floor = false\n", "ok").is_ok()
        );
        // two starts closer than the safety distance, naming both agents
        let e = err("", &["agent.4.start_m=[3, 0.1, 0.3]"]);
        names(&e, "agent.4.start_m");
        assert!(e.to_string().contains("agent 0 (cf1)") && e.to_string().contains("game.safety_distance_m"), "{e}");
        names(&err("", &["agent.4.goal_m=[-3, 0.1, 0.3]"]), "agent.4.goal_m");
        // 16 agents on a 0.6 m circle are 0.12 m apart
        names(&err("", &["scenario.agents=16", "scenario.diameter_m=0.6"]), "agent.1.start_m");
    }

    #[test]
    fn bridge_limits_against_the_game_and_the_workspace() {
        let e = rejects(&["game.speed_max_mps=3"], "game.speed_max_mps");
        assert!(e.to_string().contains("3.0") && e.to_string().contains("bridge.max_speed_mps = 1.5"), "{e}");
        let e = rejects(&["bridge.max_speed_mps=0.8"], "game.speed_max_mps");
        assert!(e.to_string().contains("1.0") && e.to_string().contains("bridge.max_speed_mps = 0.8"), "{e}");
        assert!(RunConfig::from_toml_str("[game]\nspeed_max_mps = 3.0\n[bridge]\nmax_speed_mps = 3.0\n", "ok").is_ok());
        let ws = "[workspace]\nmin_m = [-3.2, -3.2, 0]\nmax_m = [3.2, 3.2, 2]\n";
        rejects_in(ws, &["bridge.takeoff_height_m=1.95"], "bridge.takeoff_height_m");
    }

    #[test]
    fn real_drones_never_fly_on_simulated_mocap() {
        let stack = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            RunConfig::from_toml_str_with_sets("", "lab", &sets).expect("valid").check_stack_mocap()
        };
        let e = stack(&["bridge.backend=crazyswarm2"]).expect_err("simulated mocap under real drones");
        names(&e, "mocap.source");
        assert!(e.to_string().contains("plan on simulated poses while the real drones fly"), "{e}");
        for ok in [
            &["bridge.backend=crazyswarm2", "mocap.source=natnet"][..],
            &["bridge.backend=crazyswarm2", "mocap.source=poses"],
            &["bridge.backend=crazyswarm2", "bridge.dry_run=true"],
            &["bridge.backend=sim"],
        ] {
            assert!(stack(ok).is_ok(), "{ok:?}");
        }
    }

    #[test]
    fn plan_land_after_the_stale_plan_hold() {
        assert!(RunConfig::from_toml_str("[safety]\nplan_land_s = 0.31\n", "ok").is_ok());
        rejects(&["coordinator.cycle_hz=2"], "safety.plan_land_s");
        let e = rejects(&["safety.plan_land_s=0.2"], "safety.plan_land_s");
        assert!(e.to_string().contains("0.3 s at coordinator.cycle_hz = 10.0"), "{e}");
    }

    #[test]
    fn validate_is_callable_on_a_built_config() {
        let mut c = RunConfig::default();
        assert!(c.validate().is_ok());
        c.game.beta = f64::NAN;
        names(&c.validate().unwrap_err(), "game.beta");
        let mut c = RunConfig::default();
        c.game.seed = u64::MAX;
        names(&c.validate().unwrap_err(), "game.seed");
        let mut c = RunConfig::default();
        c.agent.insert(3, crate::AgentConfig { beta: Some(-1.0), ..Default::default() });
        names(&c.validate().unwrap_err(), "agent.3.beta");
    }
}
