//! The key schema: every config key by its dotted path, with what it takes.
//!
//! Loading checks the parsed TOML against [`KEYS`] before serde sees it, so that an
//! unknown key or a value of the wrong type is reported by its full dotted path (serde
//! alone would name only the field). The serde structs stay the source of the defaults;
//! a test keeps the two in step.
//!
//! # Example
//! ```
//! use brswarm_config::schema::{KEYS, KeyKind, lookup};
//! assert!(KEYS.iter().any(|k| k.key == "agent.<i>.beta"));
//! assert_eq!(lookup(&["agent", "3", "beta"]), Some(KeyKind::Float));
//! assert_eq!(lookup(&["game", "bta"]), None);
//! ```

use toml::{Table, Value};

use crate::ConfigError;
use crate::agent::parse_index;

/// What a key takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyKind {
    /// A number: a TOML float or integer.
    Float,
    /// A non-negative integer. A float with an integral value (`2e4`) is accepted.
    Count,
    /// `true` or `false`.
    Bool,
    /// A string.
    Str,
    /// An array of three numbers `[x, y, z]`.
    Vec3,
    /// An array of `[x, y, z]` arrays (waypoints, candidate goals).
    Vec3List,
    /// An array of non-negative integers.
    CountList,
    /// One of the listed strings.
    Enum(&'static [&'static str]),
}

impl KeyKind {
    /// What the kind takes, for messages.
    pub fn expected(&self) -> String {
        match self {
            Self::Float => "a number".into(),
            Self::Count => "a non-negative integer".into(),
            Self::Bool => "true or false".into(),
            Self::Str => "a string".into(),
            Self::Vec3 => "an array of 3 numbers [x, y, z]".into(),
            Self::Vec3List => "an array of [x, y, z] arrays of 3 numbers".into(),
            Self::CountList => "an array of non-negative integers".into(),
            Self::Enum(allowed) => {
                format!("one of {}", allowed.iter().map(|a| format!("{a:?}")).collect::<Vec<_>>().join(", "))
            }
        }
    }
}

/// One config key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeySpec {
    /// The dotted path; `<i>` stands for an agent index (`[agent.<i>]` tables keyed by
    /// the decimal index from 0), `<n>` for the position in the `[[obstacles]]` array.
    pub key: &'static str,
    /// What it takes.
    pub kind: KeyKind,
    /// True when its table must give it (no default).
    pub required: bool,
}

const fn key(key: &'static str, kind: KeyKind) -> KeySpec {
    KeySpec { key, kind, required: false }
}

const fn required(key: &'static str, kind: KeyKind) -> KeySpec {
    KeySpec { key, kind, required: true }
}

use KeyKind::{Bool, Count, CountList, Enum, Float, Str, Vec3, Vec3List};

/// Allowed `scenario.kind` strings.
pub const SCENARIO_KINDS: &[&str] = &["swap", "explicit"];
/// Allowed `game.ibr_order` strings.
pub const IBR_ORDER_NAMES: &[&str] = &["gauss-seidel", "jacobi", "wavefront"];
/// Allowed `game.ibr_streams` strings.
pub const IBR_STREAM_NAMES: &[&str] = &["common", "per-iteration"];
/// Allowed `game.sampling` strings.
pub const SAMPLING_NAMES: &[&str] = &["iid", "antithetic", "rqmc"];
/// Allowed `game.proposal` strings.
pub const PROPOSAL_NAMES: &[&str] = &["prior", "adaptive"];
/// Allowed `agent.<i>.others_beta` strings.
pub const OTHERS_BETA_NAMES: &[&str] = &["announced", "known", "estimated"];
/// Allowed `game.kernel` strings.
pub const KERNEL_NAMES: &[&str] = &["auto", "scalar", "avx2", "avx512"];
/// Allowed `uncontrolled.<n>.model` strings.
pub const UNCONTROLLED_MODELS: &[&str] = &["ignored", "constant-velocity", "bounded-rational"];
/// Allowed `bridge.backend` strings.
pub const BRIDGE_BACKENDS: &[&str] = &["sim", "crazyswarm2"];
/// Allowed `bridge.service_mapping` strings.
pub const SERVICE_MAPPINGS: &[&str] = &["cyclone", "enhanced", "basic"];
/// Allowed `mocap.source` strings.
pub const MOCAP_SOURCES: &[&str] = &["sim", "natnet", "poses", "replay"];
/// Allowed `mocap.natnet_connection` strings.
pub const NATNET_CONNECTIONS: &[&str] = &["auto", "multicast", "unicast"];
/// `launch.restart` spellings.
pub const RESTART_POLICIES: &[&str] = &["never", "planners"];

/// Every config key. Units and defaults are documented on the struct fields
/// ([`crate::RunConfig`] and its sections).
pub const KEYS: &[KeySpec] = &[
    key("scenario.kind", Enum(SCENARIO_KINDS)),
    key("scenario.agents", Count),
    key("scenario.diameter_m", Float),
    key("scenario.altitude_m", Float),
    key("scenario.agent_size_m", Float),
    key("game.beta", Float),
    key("game.kl_bits", Float),
    key("game.samples", Count),
    key("game.horizon", Count),
    key("game.dt_s", Float),
    key("game.steps", Count),
    key("game.ibr_iterations", Count),
    key("game.ibr_order", Enum(IBR_ORDER_NAMES)),
    key("game.ibr_streams", Enum(IBR_STREAM_NAMES)),
    key("game.ibr_damping", Float),
    key("game.convergence_tol_m", Float),
    key("game.safety_distance_m", Float),
    key("game.goal_tolerance_m", Float),
    key("game.speed_min_mps", Float),
    key("game.speed_max_mps", Float),
    key("game.seed", Count),
    key("game.sampling", Enum(SAMPLING_NAMES)),
    key("game.proposal", Enum(PROPOSAL_NAMES)),
    key("game.proposal_width", Float),
    key("game.proposal_prior_weight", Float),
    key("game.kernel", Enum(KERNEL_NAMES)),
    key("game.others_samples", Count),
    key("game.others_sigma_mps", Float),
    key("reward.goal_weight", Float),
    key("reward.collision_penalty", Float),
    key("reward.collision_radius_m", Float),
    key("reward.obstacle_penalty", Float),
    key("reward.bounds_penalty", Float),
    key("reward.floor_penalty", Float),
    key("prior.hold", Count),
    key("workspace.min_m", Vec3),
    key("workspace.max_m", Vec3),
    key("workspace.has_floor", Bool),
    key("workspace.floor_z_m", Float),
    key("obstacles.<n>.name", Str),
    required("obstacles.<n>.min_m", Vec3),
    required("obstacles.<n>.max_m", Vec3),
    required("uncontrolled.<n>.name", Str),
    key("uncontrolled.<n>.model", Enum(UNCONTROLLED_MODELS)),
    key("uncontrolled.<n>.candidate_goals_m", Vec3List),
    required("uncontrolled.<n>.path_m", Vec3List),
    key("uncontrolled.<n>.speed_mps", Float),
    key("uncontrolled.<n>.start_s", Float),
    key("agent.<i>.name", Str),
    key("agent.<i>.beta", Float),
    key("agent.<i>.kl_bits", Float),
    key("agent.<i>.samples", Count),
    key("agent.<i>.others_beta", Enum(OTHERS_BETA_NAMES)),
    key("agent.<i>.start_m", Vec3),
    key("agent.<i>.goal_m", Vec3),
    key("coordinator.cycle_hz", Float),
    key("coordinator.cycle_budget_ms", Float),
    key("coordinator.iteration_deadline_ms", Float),
    key("coordinator.dead_after", Count),
    key("bridge.backend", Enum(BRIDGE_BACKENDS)),
    key("bridge.setpoint_hz", Float),
    key("bridge.takeoff_height_m", Float),
    key("bridge.sim_lag_s", Float),
    key("bridge.sim_max_accel_mps2", Float),
    key("bridge.sim_noise_m", Float),
    key("bridge.sim_rate_hz", Float),
    key("bridge.max_speed_mps", Float),
    key("bridge.max_accel_mps2", Float),
    key("bridge.crazyflies_yaml", Str),
    key("bridge.service_mapping", Enum(SERVICE_MAPPINGS)),
    key("bridge.dds_interface", Str),
    key("bridge.server_timeout_s", Float),
    key("bridge.service_timeout_s", Float),
    key("bridge.service_attempts", Count),
    key("bridge.dry_run", Bool),
    key("bridge.publish_poses", Bool),
    key("mocap.source", Enum(MOCAP_SOURCES)),
    key("mocap.noise_m", Float),
    key("mocap.latency_ms", Float),
    key("mocap.dropout", Float),
    key("mocap.rate_hz", Float),
    key("mocap.stale_after_ms", Float),
    key("mocap.frozen_frames", Count),
    key("mocap.natnet_server", Str),
    key("mocap.natnet_local", Str),
    key("mocap.natnet_connection", Enum(NATNET_CONNECTIONS)),
    key("mocap.natnet_multicast_group", Str),
    key("mocap.natnet_data_port", Count),
    key("mocap.natnet_version", Str),
    key("mocap.natnet_retry_ms", Float),
    key("mocap.poses_topic", Str),
    key("mocap.ros_domain_id", Count),
    key("mocap.replay_file", Str),
    key("ros2.domain_id", Count),
    key("mocap.replay_speed", Float),
    key("mocap.replay_loop", Bool),
    key("launch.cores", CountList),
    key("launch.run_dir", Str),
    key("launch.watchdog_s", Float),
    key("launch.restart", Enum(RESTART_POLICIES)),
    key("launch.restart_limit", Count),
    key("launch.restart_backoff_s", Float),
    key("launch.live", Str),
    key("safety.mocap_hold_s", Float),
    key("safety.mocap_land_s", Float),
    key("safety.plan_land_s", Float),
    key("safety.planner_land_s", Float),
    key("safety.tracking_error_m", Float),
    key("safety.tracking_error_s", Float),
    key("safety.fence_margin_m", Float),
    key("safety.plan_start_m", Float),
    key("safety.battery_land_v", Float),
    key("safety.battery_start_v", Float),
    key("safety.link_lost_s", Float),
];

/// What sits under a table at one key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Node {
    /// A value.
    Leaf(KeyKind),
    /// A table of named keys.
    Table(&'static str),
    /// A table keyed by agent index (`agent`).
    IndexTable(&'static str),
    /// An array of tables (`obstacles`).
    IndexArray(&'static str),
    /// Nothing: an unknown key.
    Unknown,
}

fn segments(spec: &KeySpec) -> impl Iterator<Item = &'static str> {
    spec.key.split('.')
}

/// What `name` is inside the table whose pattern (path with `<i>`/`<n>`) is `pattern`.
fn child(pattern: &[&'static str], name: &str) -> Node {
    for spec in KEYS {
        let segs: Vec<&'static str> = segments(spec).collect();
        if segs.len() <= pattern.len() || segs[..pattern.len()] != *pattern || segs[pattern.len()] != name {
            continue;
        }
        let seg = segs[pattern.len()];
        return match segs.get(pattern.len() + 1) {
            None => Node::Leaf(spec.kind),
            Some(&"<i>") => Node::IndexTable(seg),
            Some(&"<n>") => Node::IndexArray(seg),
            Some(_) => Node::Table(seg),
        };
    }
    Node::Unknown
}

/// What the key at `path` (dotted path split at the dots) is.
pub(crate) fn node_at(path: &[&str]) -> Node {
    let mut pattern: Vec<&'static str> = Vec::new();
    let mut node = Node::Table("");
    for seg in path {
        node = match node {
            Node::Table(_) => child(&pattern, seg),
            Node::IndexTable(_) if parse_index(seg).is_some() => Node::Table("<i>"),
            Node::IndexArray(_) if parse_index(seg).is_some() => Node::Table("<n>"),
            Node::IndexTable(_) | Node::IndexArray(_) | Node::Leaf(_) | Node::Unknown => Node::Unknown,
        };
        match node {
            Node::Table(s) | Node::IndexTable(s) | Node::IndexArray(s) => pattern.push(s),
            Node::Leaf(_) | Node::Unknown => {}
        }
    }
    node
}

/// What the key at `path` takes, or `None` when `path` is not a key (a table, or
/// unknown).
pub fn lookup(path: &[&str]) -> Option<KeyKind> {
    match node_at(path) {
        Node::Leaf(kind) => Some(kind),
        _ => None,
    }
}

/// Levenshtein distance between two short strings.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// The known key closest to the unknown `name` under `path`/`pattern`: the same name in
/// another section, else a near spelling in this table.
fn suggest(pattern: &[&'static str], path: &[String], name: &str) -> Option<String> {
    if let Some(spec) = KEYS.iter().find(|s| s.key.rsplit('.').next() == Some(name)) {
        return Some(spec.key.to_string());
    }
    let mut best: Option<(usize, &str)> = None;
    for spec in KEYS {
        let segs: Vec<&str> = segments(spec).collect();
        if segs.len() > pattern.len() && segs[..pattern.len()] == *pattern {
            let d = distance(name, segs[pattern.len()]);
            if d <= 2 && d < name.chars().count() && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, segs[pattern.len()]));
            }
        }
    }
    best.map(|(_, seg)| path.iter().map(String::as_str).chain([seg]).collect::<Vec<_>>().join("."))
}

/// A value as it would be written in TOML, abbreviated, for messages (never fails).
pub(crate) fn show(value: &Value) -> String {
    match value {
        Value::String(s) => format!("{s:?}"),
        Value::Integer(i) => i.to_string(),
        Value::Float(f) => format!("{f:?}"),
        Value::Boolean(b) => b.to_string(),
        Value::Datetime(d) => d.to_string(),
        Value::Array(a) if a.len() <= 8 => format!("[{}]", a.iter().map(show).collect::<Vec<_>>().join(", ")),
        Value::Array(a) => format!("[… {} values]", a.len()),
        Value::Table(_) => "{…}".into(),
    }
}

/// Largest integral float accepted for a count (2^53: above it floats skip integers).
const MAX_EXACT_FLOAT: f64 = 9_007_199_254_740_992.0;

/// A count, accepting integral floats.
fn as_count(value: &Value) -> Option<i64> {
    match value {
        Value::Integer(i) if *i >= 0 => Some(*i),
        Value::Float(f) if f.fract() == 0.0 && (0.0..=MAX_EXACT_FLOAT).contains(f) => Some(*f as i64),
        _ => None,
    }
}

/// Checks `table` (a whole config) against [`KEYS`]: every key known, every value of its
/// kind, every required key present. Integral floats given for counts become integers.
/// `origin` names where a key came from (the file or a `--set` argument).
pub(crate) fn check(table: &mut Table, origin: &dyn Fn(&str) -> String) -> Result<(), ConfigError> {
    check_table(table, &mut Vec::new(), &mut Vec::new(), origin)
}

fn check_table(
    table: &mut Table,
    pattern: &mut Vec<&'static str>,
    path: &mut Vec<String>,
    origin: &dyn Fn(&str) -> String,
) -> Result<(), ConfigError> {
    for (name, value) in table.iter_mut() {
        path.push(name.clone());
        let key = path.join(".");
        let wrong = |value: &Value, expected: &str| ConfigError::WrongType {
            key: key.clone(),
            value: show(value),
            expected: expected.to_string(),
            origin: origin(&key),
        };
        match child(pattern, name) {
            Node::Leaf(kind) => check_leaf(value, kind, &key, origin)?,
            Node::Table(seg) => {
                let inner = as_table(value, path, origin)?;
                pattern.push(seg);
                check_table(inner, pattern, path, origin)?;
                pattern.pop();
            }
            Node::IndexTable(seg) => {
                let Value::Table(inner) = value else {
                    return Err(wrong(value, &format!("a table of [{key}.<i>] tables, i from 0")));
                };
                pattern.extend([seg, "<i>"]);
                for (index, entry) in inner.iter_mut() {
                    path.push(index.clone());
                    if parse_index(index).is_none() {
                        return Err(ConfigError::invalid(
                            path.join("."),
                            format!("{index:?}"),
                            format!("[{key}.<i>] tables are keyed by the agent index from 0 (0, 1, 2, …)"),
                        ));
                    }
                    check_table(as_table(entry, path, origin)?, pattern, path, origin)?;
                    path.pop();
                }
                pattern.truncate(pattern.len() - 2);
            }
            Node::IndexArray(seg) => {
                let Value::Array(items) = value else {
                    return Err(wrong(value, &format!("an array of tables ([[{key}]])")));
                };
                pattern.extend([seg, "<n>"]);
                for (n, item) in items.iter_mut().enumerate() {
                    path.push(n.to_string());
                    check_table(as_table(item, path, origin)?, pattern, path, origin)?;
                    path.pop();
                }
                pattern.truncate(pattern.len() - 2);
            }
            Node::Unknown => {
                return Err(ConfigError::UnknownKey {
                    suggestion: suggest(pattern, &path[..path.len() - 1], name),
                    origin: origin(&key),
                    key,
                });
            }
        }
        path.pop();
    }
    for spec in KEYS.iter().filter(|s| s.required) {
        let segs: Vec<&str> = segments(spec).collect();
        if segs.len() == pattern.len() + 1 && segs[..pattern.len()] == *pattern {
            let last = segs[pattern.len()];
            if !table.contains_key(last) {
                let key = path.iter().map(String::as_str).chain([last]).collect::<Vec<_>>().join(".");
                return Err(ConfigError::Missing {
                    key,
                    why: format!("every `{}` table needs it", spec.key.rsplit_once('.').map_or("", |(t, _)| t)),
                });
            }
        }
    }
    Ok(())
}

/// `value` as a table, else the error that the key at `path` takes one.
fn as_table<'v>(
    value: &'v mut Value,
    path: &[String],
    origin: &dyn Fn(&str) -> String,
) -> Result<&'v mut Table, ConfigError> {
    match value {
        Value::Table(table) => Ok(table),
        other => {
            let key = path.join(".");
            Err(ConfigError::WrongType { value: show(other), expected: "a table".into(), origin: origin(&key), key })
        }
    }
}

fn check_leaf(value: &mut Value, kind: KeyKind, key: &str, origin: &dyn Fn(&str) -> String) -> Result<(), ConfigError> {
    let ok = match (kind, &*value) {
        (KeyKind::Float, Value::Float(_) | Value::Integer(_)) => true,
        (KeyKind::Count, v) => match as_count(v) {
            Some(i) => {
                *value = Value::Integer(i);
                true
            }
            None => false,
        },
        (KeyKind::Bool, Value::Boolean(_)) | (KeyKind::Str, Value::String(_)) => true,
        (KeyKind::Vec3, Value::Array(a)) => {
            a.len() == 3 && a.iter().all(|v| matches!(v, Value::Float(_) | Value::Integer(_)))
        }
        (KeyKind::Vec3List, Value::Array(a)) => a.iter().all(|p| {
            matches!(p, Value::Array(p) if p.len() == 3 && p.iter().all(|v| matches!(v, Value::Float(_) | Value::Integer(_))))
        }),
        (KeyKind::CountList, Value::Array(a)) => {
            let counts: Option<Vec<i64>> = a.iter().map(as_count).collect();
            match counts {
                Some(counts) => {
                    *value = Value::Array(counts.into_iter().map(Value::Integer).collect());
                    true
                }
                None => false,
            }
        }
        (KeyKind::Enum(allowed), Value::String(s)) => {
            if allowed.contains(&s.as_str()) {
                true
            } else {
                return Err(ConfigError::UnknownVariant {
                    key: key.to_string(),
                    value: s.clone(),
                    allowed: allowed.to_vec(),
                    origin: origin(key),
                });
            }
        }
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(ConfigError::WrongType {
            key: key.to_string(),
            value: show(value),
            expected: kind.expected(),
            origin: origin(key),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AgentConfig, ObstacleConfig, RunConfig};
    use std::collections::BTreeSet;

    /// Every leaf path of a TOML table, with indices replaced by their placeholders.
    fn leaf_patterns(value: &Value, pattern: &str, out: &mut BTreeSet<String>) {
        match value {
            Value::Table(t) => {
                for (k, v) in t {
                    let key = match pattern {
                        "" => k.clone(),
                        "agent" => "agent.<i>".into(),
                        _ => format!("{pattern}.{k}"),
                    };
                    leaf_patterns(v, &key, out);
                }
            }
            Value::Array(a) if pattern == "obstacles" || pattern == "uncontrolled" => {
                for v in a {
                    leaf_patterns(v, &format!("{pattern}.<n>"), out);
                }
            }
            _ => {
                out.insert(pattern.to_string());
            }
        }
    }

    #[test]
    fn schema_lists_exactly_the_serde_fields() {
        let mut c = RunConfig::default();
        c.prior.hold = Some(1);
        c.game.kl_bits = Some(4.0);
        c.coordinator.cycle_budget_ms = Some(90.0);
        c.ros2.domain_id = Some(7);
        c.coordinator.iteration_deadline_ms = Some(30.0);
        c.workspace.min_m = Some([-1.0; 3]);
        c.workspace.max_m = Some([1.0; 3]);
        c.obstacles.push(ObstacleConfig { name: Some("o".into()), min_m: [0.0; 3], max_m: [0.1; 3] });
        c.uncontrolled.push(crate::UncontrolledConfig {
            name: "u".into(),
            model: brswarm_game::UncontrolledModel::BoundedRational,
            candidate_goals_m: vec![[1.0; 3]],
            path_m: vec![[0.0; 3]],
            speed_mps: 0.5,
            start_s: 0.0,
        });
        c.agent.insert(
            0,
            AgentConfig {
                name: Some("a".into()),
                beta: Some(0.1),
                kl_bits: Some(2.0),
                samples: Some(1),
                others_beta: Some(brswarm_game::OthersBeta::Known),
                start_m: Some([0.0; 3]),
                goal_m: Some([0.0; 3]),
            },
        );
        let table = Value::Table(Table::try_from(&c).expect("a default config serialises"));
        let mut serde_keys = BTreeSet::new();
        leaf_patterns(&table, "", &mut serde_keys);
        // read, never written back: the old spelling of ros2.domain_id
        serde_keys.insert("mocap.ros_domain_id".into());
        let schema_keys: BTreeSet<String> = KEYS.iter().map(|k| k.key.to_string()).collect();
        assert_eq!(serde_keys, schema_keys);
    }

    /// `names` are the spellings of `all` in order, and serde reads each back as the
    /// variant of that name.
    fn spelled<T: serde::de::DeserializeOwned>(names: &[&str], all: &[T], as_str: fn(&T) -> &'static str) {
        assert_eq!(names, all.iter().map(as_str).collect::<Vec<_>>());
        for name in names {
            let v: T = Value::String(name.to_string()).try_into().expect(name);
            assert_eq!(as_str(&v), *name);
        }
    }

    #[test]
    fn enum_names_match_the_types() {
        use crate::{BridgeBackend, MocapSource, NatnetConnection, RestartPolicy, ScenarioKind, game};
        use brswarm_game::{IbrOrder, IbrStreams, Sampling};
        spelled::<ScenarioKind>(SCENARIO_KINDS, &ScenarioKind::ALL, |k| k.as_str());
        spelled::<IbrOrder>(IBR_ORDER_NAMES, &game::IBR_ORDERS, |k| k.as_str());
        spelled::<IbrStreams>(IBR_STREAM_NAMES, &game::IBR_STREAMS, |k| k.as_str());
        spelled::<Sampling>(SAMPLING_NAMES, &game::SAMPLINGS, |k| k.as_str());
        spelled::<brswarm_game::Proposal>(PROPOSAL_NAMES, &game::PROPOSALS, |k| k.as_str());
        spelled::<brswarm_game::OthersBeta>(OTHERS_BETA_NAMES, &brswarm_game::OthersBeta::ALL, |k| k.as_str());
        spelled::<game::KernelChoice>(KERNEL_NAMES, &game::KernelChoice::ALL, |k| k.as_str());
        spelled::<BridgeBackend>(BRIDGE_BACKENDS, &BridgeBackend::ALL, |k| k.as_str());
        spelled::<MocapSource>(MOCAP_SOURCES, &MocapSource::ALL, |k| k.as_str());
        spelled::<RestartPolicy>(RESTART_POLICIES, &RestartPolicy::ALL, |k| k.as_str());
        spelled::<NatnetConnection>(NATNET_CONNECTIONS, &NatnetConnection::ALL, |k| k.as_str());
        use brswarm_game::UncontrolledModel;
        spelled::<UncontrolledModel>(UNCONTROLLED_MODELS, &UncontrolledModel::ALL, |k| k.as_str());
    }

    #[test]
    fn lookup_resolves_placeholders() {
        assert_eq!(lookup(&["game", "beta"]), Some(KeyKind::Float));
        assert_eq!(lookup(&["agent", "0", "name"]), Some(KeyKind::Str));
        assert_eq!(lookup(&["obstacles", "2", "min_m"]), Some(KeyKind::Vec3));
        assert_eq!(lookup(&["uncontrolled", "0", "path_m"]), Some(KeyKind::Vec3List));
        assert_eq!(lookup(&["agent", "x", "name"]), None);
        assert_eq!(lookup(&["agent", "01", "name"]), None);
        assert_eq!(lookup(&["game"]), None);
        assert_eq!(lookup(&["game", "beta", "x"]), None);
        assert_eq!(node_at(&["obstacles"]), Node::IndexArray("obstacles"));
        assert_eq!(node_at(&["agent"]), Node::IndexTable("agent"));
        assert_eq!(node_at(&["agent", "1"]), Node::Table("<i>"));
    }

    #[test]
    fn suggestions() {
        assert_eq!(suggest(&["game"], &["game".into()], "bta").as_deref(), Some("game.beta"));
        assert_eq!(suggest(&["game"], &["game".into()], "agents").as_deref(), Some("scenario.agents"));
        assert_eq!(suggest(&[], &[], "gmae").as_deref(), Some("game"));
        assert_eq!(suggest(&["game"], &["game".into()], "zzzzzzzz"), None);
        assert_eq!(distance("kitten", "sitting"), 3);
    }
}
