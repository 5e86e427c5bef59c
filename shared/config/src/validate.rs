//! Validation: every range and every cross-key rule, each error naming key, value and why.

use std::collections::BTreeMap;

use brswarm_game::{MAX_AGENTS, MAX_HORIZON};
use nalgebra::Vector3;

use crate::{ConfigError, RunConfig, ScenarioKind};

/// A number as TOML writes it (`1.0`, `1e300`, `NaN`).
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// `[x, y, z]` as TOML writes it.
fn vec3(v: &[f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

/// Checks that `value` is finite and passes `ok`, else names `key` with `why`.
fn check(key: &str, value: f64, ok: bool, why: &str) -> Result<(), ConfigError> {
    if value.is_finite() && ok { Ok(()) } else { Err(ConfigError::invalid(key, num(value), why)) }
}

fn positive(key: &str, value: f64) -> Result<(), ConfigError> {
    check(key, value, value > 0.0, "must be finite and > 0")
}

fn non_negative(key: &str, value: f64) -> Result<(), ConfigError> {
    check(key, value, value >= 0.0, "must be finite and >= 0")
}

fn finite3(key: &str, v: &[f64; 3]) -> Result<(), ConfigError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(ConfigError::invalid(key, vec3(v), "every coordinate must be finite"))
    }
}

/// Checks `min <= max` per axis, naming `max_key`.
fn ordered(max_key: &str, min_key: &str, min: &[f64; 3], max: &[f64; 3]) -> Result<(), ConfigError> {
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        if min[axis] > max[axis] {
            return Err(ConfigError::invalid(
                max_key,
                vec3(max),
                format!(
                    "must be >= {min_key} = {} on every axis ({name}: {:?} < {:?})",
                    vec3(min),
                    max[axis],
                    min[axis]
                ),
            ));
        }
    }
    Ok(())
}

fn beta(key: &str, value: f64) -> Result<(), ConfigError> {
    check(key, value, value >= 0.0, "the rationality level must be finite and >= 0 (0 plays the prior)")
}

fn samples(key: &str, value: usize) -> Result<(), ConfigError> {
    if value == 0 {
        Err(ConfigError::invalid(key, 0, "a best response needs at least 1 sample"))
    } else if value > brswarm_game::MAX_SAMPLES {
        Err(ConfigError::invalid(key, value, "must be <= 4294967295 (sample indices are 32-bit)"))
    } else {
        Ok(())
    }
}

fn at_least_one(key: &str, value: usize, what: &str) -> Result<(), ConfigError> {
    if value == 0 { Err(ConfigError::invalid(key, 0, format!("must be >= 1 ({what})"))) } else { Ok(()) }
}

impl RunConfig {
    /// Checks every key's range and every rule between keys; the first violation is
    /// returned, naming the key, its value and why. Loading calls it.
    ///
    /// Rules beyond the ranges documented on each field: explicit agents `0..n` all
    /// give `start_m` and `goal_m`; `[agent.<i>]` indices are below the agent count;
    /// names are unique; no start or goal inside an obstacle inflated by half the agent
    /// size, outside the workspace shrunk by it, or below the floor; starts (and goals)
    /// at least `game.safety_distance_m` apart; `game.speed_max_mps` at most
    /// `bridge.max_speed_mps`; budgets fit the cycle; planner cores are not listed twice.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_scalars()?;
        self.validate_agents()?;
        self.validate_geometry()?;
        self.validate_services()
    }

    fn validate_scalars(&self) -> Result<(), ConfigError> {
        let s = &self.scenario;
        positive("scenario.diameter_m", s.diameter_m)?;
        check("scenario.altitude_m", s.altitude_m, true, "must be finite")?;
        positive("scenario.agent_size_m", s.agent_size_m)?;

        let g = &self.game;
        beta("game.beta", g.beta)?;
        samples("game.samples", g.samples)?;
        if g.horizon == 0 || g.horizon > MAX_HORIZON {
            return Err(ConfigError::invalid("game.horizon", g.horizon, format!("must be in 1..={MAX_HORIZON} steps")));
        }
        positive("game.dt_s", g.dt_s)?;
        at_least_one("game.steps", g.steps, "an episode executes at least one step")?;
        at_least_one("game.ibr_iterations", g.ibr_iterations, "IBR runs at least one iteration")?;
        check("game.ibr_damping", g.ibr_damping, (0.0..1.0).contains(&g.ibr_damping), "must be in [0, 1)")?;
        non_negative("game.convergence_tol_m", g.convergence_tol_m)?;
        positive("game.safety_distance_m", g.safety_distance_m)?;
        positive("game.goal_tolerance_m", g.goal_tolerance_m)?;
        non_negative("game.speed_min_mps", g.speed_min_mps)?;
        positive("game.speed_max_mps", g.speed_max_mps)?;
        if g.speed_min_mps > g.speed_max_mps {
            return Err(ConfigError::invalid(
                "game.speed_min_mps",
                num(g.speed_min_mps),
                format!("must be <= game.speed_max_mps = {:?}", g.speed_max_mps),
            ));
        }
        if i64::try_from(g.seed).is_err() {
            return Err(ConfigError::invalid("game.seed", g.seed, "must be <= 2^63 - 1 (a TOML integer)"));
        }

        let r = &self.reward;
        non_negative("reward.goal_weight", r.goal_weight)?;
        non_negative("reward.collision_penalty", r.collision_penalty)?;
        non_negative("reward.collision_radius_m", r.collision_radius_m)?;
        non_negative("reward.obstacle_penalty", r.obstacle_penalty)?;
        non_negative("reward.bounds_penalty", r.bounds_penalty)?;
        non_negative("reward.floor_penalty", r.floor_penalty)?;

        if self.prior.hold == Some(0) {
            return Err(ConfigError::invalid("prior.hold", 0, "must be >= 1 step (absent = the whole horizon)"));
        }

        let w = &self.workspace;
        match (&w.min_m, &w.max_m) {
            (Some(min), Some(max)) => {
                finite3("workspace.min_m", min)?;
                finite3("workspace.max_m", max)?;
                ordered("workspace.max_m", "workspace.min_m", min, max)?;
            }
            (Some(_), None) => {
                return Err(ConfigError::Missing {
                    key: "workspace.max_m".into(),
                    why: "workspace.min_m is given: give both corners or neither".into(),
                });
            }
            (None, Some(_)) => {
                return Err(ConfigError::Missing {
                    key: "workspace.min_m".into(),
                    why: "workspace.max_m is given: give both corners or neither".into(),
                });
            }
            (None, None) => {}
        }
        check("workspace.floor_z_m", w.floor_z_m, true, "must be finite")?;

        for (n, o) in self.obstacles.iter().enumerate() {
            finite3(&format!("obstacles.{n}.min_m"), &o.min_m)?;
            finite3(&format!("obstacles.{n}.max_m"), &o.max_m)?;
            ordered(&format!("obstacles.{n}.max_m"), &format!("obstacles.{n}.min_m"), &o.min_m, &o.max_m)?;
        }
        Ok(())
    }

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
        let mut names: BTreeMap<String, usize> = BTreeMap::new();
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
            if let Some(b) = a.beta {
                beta(&format!("agent.{i}.beta"), b)?;
            }
            if let Some(s) = a.samples {
                samples(&format!("agent.{i}.samples"), s)?;
            }
            if let Some(start) = &a.start_m {
                finite3(&format!("agent.{i}.start_m"), start)?;
            }
            if let Some(goal) = &a.goal_m {
                finite3(&format!("agent.{i}.goal_m"), goal)?;
            }
        }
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

    fn validate_services(&self) -> Result<(), ConfigError> {
        let c = &self.coordinator;
        positive("coordinator.cycle_hz", c.cycle_hz)?;
        let period_ms = c.period_ms();
        if let Some(budget) = c.cycle_budget_ms {
            positive("coordinator.cycle_budget_ms", budget)?;
            if budget > period_ms {
                return Err(ConfigError::invalid(
                    "coordinator.cycle_budget_ms",
                    num(budget),
                    format!("exceeds the cycle period of {period_ms:?} ms at coordinator.cycle_hz = {:?}", c.cycle_hz),
                ));
            }
        }
        if let Some(deadline) = c.iteration_deadline_ms {
            positive("coordinator.iteration_deadline_ms", deadline)?;
            if deadline > c.budget_ms() {
                let what = match c.cycle_budget_ms {
                    Some(b) => format!("coordinator.cycle_budget_ms = {b:?}"),
                    None => format!(
                        "the cycle budget of {:?} ms (0.9 × the period at coordinator.cycle_hz = {:?})",
                        c.budget_ms(),
                        c.cycle_hz
                    ),
                };
                return Err(ConfigError::invalid(
                    "coordinator.iteration_deadline_ms",
                    num(deadline),
                    format!("exceeds {what}"),
                ));
            }
        }
        at_least_one("coordinator.dead_after", c.dead_after, "cycles")?;

        let b = &self.bridge;
        positive("bridge.setpoint_hz", b.setpoint_hz)?;
        positive("bridge.takeoff_height_m", b.takeoff_height_m)?;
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
        non_negative("bridge.sim_lag_s", b.sim_lag_s)?;
        positive("bridge.sim_max_accel_mps2", b.sim_max_accel_mps2)?;
        non_negative("bridge.sim_noise_m", b.sim_noise_m)?;
        positive("bridge.sim_rate_hz", b.sim_rate_hz)?;
        check(
            "bridge.sim_rate_hz",
            b.sim_rate_hz,
            b.sim_rate_hz >= 200.0,
            "is too slow: the simulated drones integrate at >= 200 Hz",
        )?;
        positive("bridge.max_speed_mps", b.max_speed_mps)?;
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
        positive("bridge.max_accel_mps2", b.max_accel_mps2)?;
        if b.backend == crate::BridgeBackend::Crazyswarm2 {
            check(
                "bridge.setpoint_hz",
                b.setpoint_hz,
                (30.0..=100.0).contains(&b.setpoint_hz),
                "must be in [30, 100] Hz for the crazyswarm2 backend (Crazyswarm2 streams cmd_full_state at 30-100 Hz; the firmware levels out after 1 s without setpoints)",
            )?;
        }
        if !b.dds_interface.is_empty() && b.dds_interface.trim().parse::<std::net::Ipv4Addr>().is_err() {
            return Err(ConfigError::invalid(
                "bridge.dds_interface",
                format!("{:?}", b.dds_interface),
                "is not an IPv4 address (e.g. \"127.0.0.1\" or the lab network's address); \"\" = every interface",
            ));
        }
        positive("bridge.server_timeout_s", b.server_timeout_s)?;
        positive("bridge.service_timeout_s", b.service_timeout_s)?;
        at_least_one("bridge.service_attempts", b.service_attempts as usize, "requests")?;

        let m = &self.mocap;
        non_negative("mocap.noise_m", m.noise_m)?;
        non_negative("mocap.latency_ms", m.latency_ms)?;
        check("mocap.dropout", m.dropout, (0.0..1.0).contains(&m.dropout), "is a probability: must be in [0, 1)")?;
        positive("mocap.rate_hz", m.rate_hz)?;
        positive("mocap.stale_after_ms", m.stale_after_ms)?;
        let frame_ms = 1000.0 / m.rate_hz;
        if m.stale_after_ms < frame_ms {
            return Err(ConfigError::invalid(
                "mocap.stale_after_ms",
                num(m.stale_after_ms),
                format!(
                    "is shorter than one frame ({frame_ms:?} ms at mocap.rate_hz = {:?}): every pose would be stale",
                    m.rate_hz
                ),
            ));
        }

        self.validate_mocap_sources()?;

        self.launch.validate()?;
        self.safety.validate()?;
        let stale_plan_s = 3.0 / c.cycle_hz;
        if self.safety.plan_land_s <= stale_plan_s {
            return Err(ConfigError::invalid(
                "safety.plan_land_s",
                num(self.safety.plan_land_s),
                format!(
                    "must be > 3 cycle periods ({stale_plan_s:?} s at coordinator.cycle_hz = {:?}): drones hold on a stale plan first",
                    c.cycle_hz
                ),
            ));
        }
        Ok(())
    }
}

impl RunConfig {
    /// The keys of the real sources (`natnet`, `poses`, `replay`); checked whatever the
    /// source, except that `replay_file` must be given only for `replay`.
    fn validate_mocap_sources(&self) -> Result<(), ConfigError> {
        let m = &self.mocap;
        let server_ok = m.natnet_server.parse::<std::net::SocketAddrV4>().is_ok_and(|a| a.port() != 0);
        if !server_ok {
            return Err(ConfigError::invalid(
                "mocap.natnet_server",
                format!("{:?}", m.natnet_server),
                "must be an IPv4 address with a port, e.g. \"192.168.1.10:1510\"",
            ));
        }
        if m.natnet_local.parse::<std::net::Ipv4Addr>().is_err() {
            return Err(ConfigError::invalid(
                "mocap.natnet_local",
                format!("{:?}", m.natnet_local),
                "must be an IPv4 address, e.g. \"0.0.0.0\" or \"192.168.1.20\"",
            ));
        }
        if !m.natnet_multicast_group.parse::<std::net::Ipv4Addr>().is_ok_and(|a| a.is_multicast()) {
            return Err(ConfigError::invalid(
                "mocap.natnet_multicast_group",
                format!("{:?}", m.natnet_multicast_group),
                "must be an IPv4 multicast address (224.0.0.0/4), e.g. \"239.255.42.99\"",
            ));
        }
        if !(1..=65535).contains(&m.natnet_data_port) {
            return Err(ConfigError::invalid(
                "mocap.natnet_data_port",
                m.natnet_data_port,
                "must be a UDP port, 1..=65535",
            ));
        }
        if !crate::NATNET_VERSIONS.contains(&m.natnet_version.as_str()) {
            return Err(ConfigError::invalid(
                "mocap.natnet_version",
                format!("{:?}", m.natnet_version),
                format!("must be one of {:?}", crate::NATNET_VERSIONS),
            ));
        }
        positive("mocap.natnet_retry_ms", m.natnet_retry_ms)?;
        let topic_ok = m.poses_topic.len() > 1
            && m.poses_topic.starts_with('/')
            && !m.poses_topic.ends_with('/')
            && !m.poses_topic.contains("//")
            && m.poses_topic.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'/');
        if !topic_ok {
            return Err(ConfigError::invalid(
                "mocap.poses_topic",
                format!("{:?}", m.poses_topic),
                "must be an absolute ROS 2 topic name of letters, digits, '_' and '/', e.g. \"/poses\"",
            ));
        }
        if m.ros_domain_id > 232 {
            return Err(ConfigError::invalid(
                "mocap.ros_domain_id",
                m.ros_domain_id,
                "must be a ROS 2 domain id, 0..=232",
            ));
        }
        if self.mocap.source == crate::MocapSource::Replay && m.replay_file.is_empty() {
            return Err(ConfigError::invalid(
                "mocap.replay_file",
                "\"\"",
                "must name a recorded run.mcap when mocap.source = \"replay\"",
            ));
        }
        positive("mocap.replay_speed", m.replay_speed)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str, sets: &[&str]) -> ConfigError {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        match RunConfig::from_toml_str_with_sets(text, "v.toml", &sets) {
            Ok(c) => panic!("accepted {text:?} {sets:?}: {c:?}"),
            Err(e) => e,
        }
    }

    /// Asserts the error names `key` both as its key and in its message.
    fn names(e: &ConfigError, key: &str) {
        assert_eq!(e.key(), Some(key), "{e}");
        assert!(e.to_string().contains(key), "{e}");
    }

    fn rejects(sets: &[&str], key: &str) -> ConfigError {
        let e = err("", sets);
        names(&e, key);
        e
    }

    #[test]
    fn ranges_of_game_keys() {
        for v in ["-0.1", "nan", "inf"] {
            rejects(&[&format!("game.beta={v}")], "game.beta");
        }
        rejects(&["game.samples=0"], "game.samples");
        rejects(&["game.samples=5000000000"], "game.samples");
        rejects(&["game.sampling=sobol"], "game.sampling");
        rejects(&["game.horizon=0"], "game.horizon");
        let e = rejects(&["game.horizon=65"], "game.horizon");
        assert!(e.to_string().contains("1..=64"), "{e}");
        rejects(&["game.horizon=64", "game.dt_s=0"], "game.dt_s");
        rejects(&["game.dt_s=-0.2"], "game.dt_s");
        rejects(&["game.steps=0"], "game.steps");
        rejects(&["game.ibr_iterations=0"], "game.ibr_iterations");
        rejects(&["game.ibr_damping=1"], "game.ibr_damping");
        rejects(&["game.ibr_damping=-0.1"], "game.ibr_damping");
        rejects(&["game.speed_min_mps=-1"], "game.speed_min_mps");
        rejects(&["game.speed_max_mps=-1"], "game.speed_max_mps");
        let e = rejects(&["game.speed_min_mps=2"], "game.speed_min_mps");
        assert!(e.to_string().contains("game.speed_max_mps = 1"), "{e}");
        rejects(&["game.safety_distance_m=0"], "game.safety_distance_m");
        rejects(&["game.goal_tolerance_m=0"], "game.goal_tolerance_m");
        rejects(&["game.convergence_tol_m=-1"], "game.convergence_tol_m");
        rejects(&["game.seed=-1"], "game.seed"); // wrong type: a count
        rejects(&["reward.collision_radius_m=-1"], "reward.collision_radius_m");
        rejects(&["reward.goal_weight=nan"], "reward.goal_weight");
        rejects(&["prior.hold=0"], "prior.hold");
        assert!(RunConfig::from_toml_str("[game]\nibr_damping = 0.5\n[prior]\nhold = 1\n", "ok").is_ok());
    }

    #[test]
    fn ranges_of_scenario_keys() {
        rejects(&["scenario.agents=0"], "scenario.agents");
        let e = rejects(&["scenario.agents=17"], "scenario.agents");
        assert!(e.to_string().contains("1..=16"), "{e}");
        assert!(RunConfig::from_toml_str("[scenario]\nagents = 16\n", "ok").is_ok());
        rejects(&["scenario.diameter_m=0"], "scenario.diameter_m");
        rejects(&["scenario.diameter_m=-6"], "scenario.diameter_m");
        rejects(&["scenario.agent_size_m=0"], "scenario.agent_size_m");
        rejects(&["scenario.altitude_m=inf"], "scenario.altitude_m");
    }

    #[test]
    fn per_agent_keys() {
        let e = rejects(&["agent.3.beta=-1"], "agent.3.beta");
        assert!(e.to_string().contains("agent.3.beta = -1.0"), "{e}");
        rejects(&["agent.3.beta=nan"], "agent.3.beta");
        rejects(&["agent.1.samples=0"], "agent.1.samples");
        let e = rejects(&["agent.6.beta=0.2"], "agent.6.beta");
        assert!(e.to_string().contains("6 agents"), "{e}");
        rejects(&["scenario.agents=2", "agent.2.samples=5"], "agent.2.samples");
        rejects(&["agent.1.name=cf1"], "agent.1.name");
        rejects(&["agent.0.name="], "agent.0.name");
        let e = err("[agent.01]\nbeta = 0.1\n", &[]);
        names(&e, "agent.01");
        rejects(&["agent.0.start_m=[0, 0, nan]"], "agent.0.start_m");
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
    fn workspace_and_obstacles() {
        names(&err("[workspace]\nmin_m = [0, 0, 0]\n", &[]), "workspace.max_m");
        names(&err("[workspace]\nmax_m = [0, 0, 0]\n", &[]), "workspace.min_m");
        let e = err("[workspace]\nmin_m = [0, 0, 0]\nmax_m = [1, -1, 1]\n", &[]);
        names(&e, "workspace.max_m");
        assert!(e.to_string().contains("y: -1.0 < 0.0"), "{e}");
        let e = err(
            "[[obstacles]]\nmin_m = [0, 0, 0]\nmax_m = [1, 1, 1]\n[[obstacles]]\nmin_m = [0, 0, 2]\nmax_m = [1, 1, 1]\n",
            &[],
        );
        names(&e, "obstacles.1.max_m");
        assert!(e.to_string().contains("z: 1.0 < 2.0"), "{e}");
        names(&err("[[obstacles]]\nmin_m = [0, 0, 0]\n", &[]), "obstacles.0.max_m");
        names(&err("[[obstacles]]\nmin_m = [0, 0, 0]\nmax_m = [1, 1, inf]\n", &[]), "obstacles.0.max_m");
        names(&err("[workspace]\nfloor_z_m = nan\n", &[]), "workspace.floor_z_m");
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
    fn service_keys() {
        for key in [
            "coordinator.cycle_hz",
            "bridge.setpoint_hz",
            "bridge.sim_rate_hz",
            "mocap.rate_hz",
            "coordinator.cycle_budget_ms",
            "coordinator.iteration_deadline_ms",
            "bridge.sim_max_accel_mps2",
            "mocap.stale_after_ms",
            "bridge.takeoff_height_m",
            "bridge.max_speed_mps",
            "bridge.max_accel_mps2",
        ] {
            rejects(&[&format!("{key}=0")], key);
            rejects(&[&format!("{key}=-1")], key);
        }
        for key in ["bridge.sim_lag_s", "bridge.sim_noise_m", "mocap.noise_m", "mocap.latency_ms"] {
            rejects(&[&format!("{key}=-0.1")], key);
        }
        let e = rejects(&["game.speed_max_mps=3"], "game.speed_max_mps");
        assert!(e.to_string().contains("3.0") && e.to_string().contains("bridge.max_speed_mps = 1.5"), "{e}");
        let e = rejects(&["bridge.max_speed_mps=0.8"], "game.speed_max_mps");
        assert!(e.to_string().contains("1.0") && e.to_string().contains("bridge.max_speed_mps = 0.8"), "{e}");
        assert!(RunConfig::from_toml_str("[game]\nspeed_max_mps = 3.0\n[bridge]\nmax_speed_mps = 3.0\n", "ok").is_ok());
        // the budgets follow the rate: 20 Hz alone is a valid config (45 ms, 15 ms)
        let fast = RunConfig::from_toml_str("[coordinator]\ncycle_hz = 20\n", "ok").expect("20 Hz alone");
        assert_eq!((fast.coordinator.budget_ms(), fast.coordinator.deadline_ms()), (45.0, 15.0));
        rejects(&["coordinator.cycle_hz=20", "coordinator.cycle_budget_ms=90"], "coordinator.cycle_budget_ms");
        assert!(RunConfig::from_toml_str("[coordinator]\ncycle_hz = 20\ncycle_budget_ms = 45\n", "ok").is_ok());
        rejects(&["coordinator.iteration_deadline_ms=95"], "coordinator.iteration_deadline_ms");
        rejects(
            &["coordinator.cycle_hz=20", "coordinator.iteration_deadline_ms=50"],
            "coordinator.iteration_deadline_ms",
        );
        rejects(&["coordinator.dead_after=0"], "coordinator.dead_after");
        rejects(&["mocap.dropout=1"], "mocap.dropout");
        rejects(&["mocap.dropout=-0.01"], "mocap.dropout");
        assert!(RunConfig::from_toml_str("[mocap]\ndropout = 0.5\n", "ok").is_ok());
        rejects(&["mocap.stale_after_ms=5"], "mocap.stale_after_ms");
        rejects(&["bridge.sim_rate_hz=150"], "bridge.sim_rate_hz");
        for (set, key) in [
            ("mocap.natnet_server=10.0.0.1", "mocap.natnet_server"),
            ("mocap.natnet_server=motive:1510", "mocap.natnet_server"),
            ("mocap.natnet_server=10.0.0.1:0", "mocap.natnet_server"),
            ("mocap.natnet_local=eth0", "mocap.natnet_local"),
            ("mocap.natnet_multicast_group=10.0.0.1", "mocap.natnet_multicast_group"),
            ("mocap.natnet_data_port=0", "mocap.natnet_data_port"),
            ("mocap.natnet_data_port=70000", "mocap.natnet_data_port"),
            ("mocap.natnet_version=2.9", "mocap.natnet_version"),
            ("mocap.natnet_retry_ms=0", "mocap.natnet_retry_ms"),
            ("mocap.poses_topic=poses", "mocap.poses_topic"),
            ("mocap.poses_topic=/po ses", "mocap.poses_topic"),
            ("mocap.ros_domain_id=233", "mocap.ros_domain_id"),
            ("mocap.replay_speed=0", "mocap.replay_speed"),
            ("mocap.source=replay", "mocap.replay_file"),
        ] {
            rejects(&[set], key);
        }
        let ok = RunConfig::from_toml_str(
            "[mocap]\nsource = \"replay\"\nreplay_file = \"runs/x/run.mcap\"\nreplay_speed = 4\nreplay_loop = true\n\
             natnet_server = \"192.168.1.10:1510\"\nnatnet_connection = \"unicast\"\nnatnet_version = \"3.1\"\n",
            "ok",
        );
        assert!(ok.is_ok(), "{ok:?}");
        rejects(&["bridge.backend=\"crazyswarm2\"", "bridge.setpoint_hz=20"], "bridge.setpoint_hz");
        rejects(&["bridge.backend=\"crazyswarm2\"", "bridge.setpoint_hz=150"], "bridge.setpoint_hz");
        assert!(RunConfig::from_toml_str("[bridge]\nbackend = \"crazyswarm2\"\nsetpoint_hz = 100\n", "ok").is_ok());
        rejects(&["bridge.dds_interface=\"lo\""], "bridge.dds_interface");
        assert!(RunConfig::from_toml_str("[bridge]\ndds_interface = \"127.0.0.1\"\n", "ok").is_ok());
        rejects(&["bridge.service_mapping=\"fast\""], "bridge.service_mapping");
        rejects(&["bridge.server_timeout_s=0"], "bridge.server_timeout_s");
        rejects(&["bridge.service_timeout_s=-1"], "bridge.service_timeout_s");
        rejects(&["bridge.service_attempts=0"], "bridge.service_attempts");
        let e = rejects(&["launch.cores=[0, 1, 0]"], "launch.cores");
        assert!(e.to_string().contains("core 0 is listed twice"), "{e}");
        rejects(&["launch.run_dir="], "launch.run_dir");
        let ws = "[workspace]\nmin_m = [-3.2, -3.2, 0]\nmax_m = [3.2, 3.2, 2]\n";
        rejects_in(ws, &["bridge.takeoff_height_m=1.95"], "bridge.takeoff_height_m");
    }

    fn rejects_in(text: &str, sets: &[&str], key: &str) {
        names(&err(text, sets), key);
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
