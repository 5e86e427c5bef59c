//! `--set KEY=VALUE`: overriding any config key by its dotted path.
//!
//! VALUE is parsed as a TOML value (`0.2`, `20_000`, `true`, `[0, 1]`, `"text"`,
//! `{ min_m = [0, 0, 0], max_m = [1, 1, 1] }`); when it is not one, it is taken as a
//! string, so `--set bridge.backend=crazyswarm2` needs no quotes. For keys that take a
//! string (names, paths, enum choices) VALUE is always the string as written, so
//! `--set agent.0.name=1` names the agent `"1"`. Missing tables on the way are created
//! (`agent.2` in `agent.2.beta`); an array (`obstacles`) is indexed by position, and
//! the index one past the end appends an entry.
//!
//! # Example
//! ```
//! use brswarm_config::set::apply_set;
//! let mut table = toml::Table::new();
//! apply_set(&mut table, "agent.2.beta=0.3").unwrap();
//! apply_set(&mut table, "bridge.backend=crazyswarm2").unwrap();
//! assert_eq!(table["agent"]["2"]["beta"].as_float(), Some(0.3));
//! assert_eq!(table["bridge"]["backend"].as_str(), Some("crazyswarm2"));
//! assert!(apply_set(&mut table, "game.beta").is_err()); // no `=`
//! ```

use toml::{Table, Value};

use crate::ConfigError;
use crate::agent::parse_index;
use crate::schema::{KeyKind, Node, node_at};

/// Splits `KEY=VALUE` into the key's segments and the raw value text.
fn split(arg: &str) -> Result<(Vec<&str>, &str), ConfigError> {
    let bad = |why: &str| ConfigError::BadSet { arg: arg.to_string(), why: why.to_string() };
    let (key, raw) =
        arg.split_once('=').ok_or_else(|| bad("expected KEY=VALUE, e.g. game.beta=0.05 (no `=` found)"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(bad("the key before `=` is empty"));
    }
    let segments: Vec<&str> = key.split('.').collect();
    let bare = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
    if !segments.iter().all(|s| bare(s)) {
        return Err(bad(
            "KEY must be a dotted path of bare keys (letters, digits, `_`, `-`), e.g. game.beta or agent.2.samples",
        ));
    }
    Ok((segments, raw.trim()))
}

/// The value `raw` stands for at the key `segments`.
fn parse_value(segments: &[&str], raw: &str) -> Value {
    let parsed = raw.parse::<Value>().ok();
    let wants_text = matches!(node_at(segments), Node::Leaf(KeyKind::Str | KeyKind::Enum(_)));
    match parsed {
        Some(Value::String(s)) => Value::String(s),
        Some(_) if wants_text => Value::String(raw.to_string()),
        Some(v) => v,
        None => Value::String(raw.to_string()),
    }
}

/// An empty table, or an empty array where the schema has an array of tables.
fn empty_container(path: &[&str]) -> Value {
    match node_at(path) {
        Node::IndexArray(_) => Value::Array(Vec::new()),
        _ => Value::Table(Table::new()),
    }
}

/// What kind of TOML value `v` is, for messages.
fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn set_in(cur: &mut Value, segments: &[&str], depth: usize, value: Value, arg: &str) -> Result<(), ConfigError> {
    let bad = |why: String| ConfigError::BadSet { arg: arg.to_string(), why };
    let seg = segments[depth];
    let last = depth + 1 == segments.len();
    let here = segments[..depth].join(".");
    let slot: &mut Value = match cur {
        Value::Table(table) => {
            if last {
                table.insert(seg.to_string(), value);
                return Ok(());
            }
            if !table.contains_key(seg)
                && let Node::Leaf(kind) = node_at(&segments[..=depth])
            {
                let key = segments[..=depth].join(".");
                return Err(bad(format!("`{key}` takes {}, it has no keys under it", kind.expected())));
            }
            table.entry(seg.to_string()).or_insert_with(|| empty_container(&segments[..=depth]))
        }
        Value::Array(items) => {
            let len = items.len();
            let index = parse_index(seg).filter(|i| *i <= len).ok_or_else(|| {
                bad(format!("`{here}` is an array of {len} entries: index it with 0..={len} ({len} appends)"))
            })?;
            if index == len {
                items.push(empty_container(&segments[..=depth]));
            }
            &mut items[index]
        }
        other => return Err(bad(format!("`{here}` is {}, not a table", type_name(other)))),
    };
    if last {
        *slot = value;
        Ok(())
    } else {
        set_in(slot, segments, depth + 1, value, arg)
    }
}

/// Applies one `--set KEY=VALUE` to a parsed config table and returns the dotted key.
///
/// The result is not checked against the schema here: loading does that for the whole
/// table, naming the `--set` argument a bad key came from.
pub fn apply_set(table: &mut Table, arg: &str) -> Result<String, ConfigError> {
    let (segments, raw) = split(arg)?;
    let value = parse_value(&segments, raw);
    let mut root = Value::Table(std::mem::take(table));
    let result = set_in(&mut root, &segments, 0, value, arg);
    if let Value::Table(t) = root {
        *table = t;
    }
    result.map(|()| segments.join("."))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn applied(args: &[&str]) -> Table {
        let mut t = Table::new();
        for a in args {
            apply_set(&mut t, a).unwrap_or_else(|e| panic!("{a}: {e}"));
        }
        t
    }

    #[test]
    fn values_parse_as_toml_else_as_strings() {
        let t = applied(&[
            "game.beta=0.05",
            "game.samples=1e5",
            "launch.cores=[0,1]",
            "mocap.source=natnet",
            "workspace.has_floor = false",
            "agent.0.name=7",
            "launch.run_dir=2024-01-01",
            "game.ibr_order=\"jacobi\"",
        ]);
        assert_eq!(t["game"]["beta"].as_float(), Some(0.05));
        assert_eq!(t["game"]["samples"].as_float(), Some(1e5)); // the schema check makes it 100000
        assert_eq!(t["launch"]["cores"].as_array().map(Vec::len), Some(2));
        assert_eq!(t["mocap"]["source"].as_str(), Some("natnet"));
        assert_eq!(t["workspace"]["has_floor"].as_bool(), Some(false));
        assert_eq!(t["agent"]["0"]["name"].as_str(), Some("7"));
        assert_eq!(t["launch"]["run_dir"].as_str(), Some("2024-01-01"));
        assert_eq!(t["game"]["ibr_order"].as_str(), Some("jacobi"));
    }

    #[test]
    fn arrays_are_indexed_and_appended() {
        let t = applied(&["obstacles.0.min_m=[0,0,0]", "obstacles.0.max_m=[1,1,1]", "obstacles.1.min_m=[2,2,2]"]);
        let obstacles = t["obstacles"].as_array().expect("an array");
        assert_eq!(obstacles.len(), 2);
        assert!(obstacles[0].get("max_m").is_some());
        let mut t = t;
        let err = apply_set(&mut t, "obstacles.5.min_m=[0,0,0]").unwrap_err();
        assert!(err.to_string().contains("obstacles.5.min_m=[0,0,0]"), "{err}");
    }

    #[test]
    fn malformed_arguments_are_named() {
        let mut t = applied(&["game.beta=0.1"]);
        for arg in ["game.beta", "=1", "game..beta=1", "game.be ta=1", "game.beta.x=1", ".x=1"] {
            match apply_set(&mut t, arg) {
                Err(ConfigError::BadSet { arg: named, .. }) => assert_eq!(named, arg),
                other => panic!("{arg}: {other:?}"),
            }
        }
        // the failed sets left the table as it was
        assert_eq!(t["game"]["beta"].as_float(), Some(0.1));
    }
}
