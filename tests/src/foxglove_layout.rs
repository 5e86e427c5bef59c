//! The shipped Foxglove layout (`configs/foxglove-layout.json`) against a recording: every
//! topic a panel shows is a channel of the file, and every message path a panel plots
//! resolves to a value in one of that channel's messages.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

/// What a layout's panels reference: topics (the 3D panel's, Raw Messages') and message
/// paths (`/diagnostics.cycle_ms`, `/safety.agents[0].state`: Plot, State Transitions),
/// each with the panel that names it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LayoutReferences {
    /// (panel id, topic).
    pub topics: Vec<(String, String)>,
    /// (panel id, message path).
    pub paths: Vec<(String, String)>,
}

/// The references of a Foxglove layout (its `configById`); an error names what is not
/// a layout.
pub fn layout_references(layout: &Value) -> Result<LayoutReferences, String> {
    let panels = layout["configById"].as_object().ok_or("no configById object")?;
    let mut refs = LayoutReferences::default();
    for (id, config) in panels {
        if let Some(topics) = config["topics"].as_object() {
            refs.topics.extend(topics.keys().map(|t| (id.clone(), t.clone())));
        }
        if let Some(t) = config["topicPath"].as_str() {
            refs.topics.push((id.clone(), t.to_string()));
        }
        for p in config["paths"].as_array().into_iter().flatten() {
            let value = p["value"].as_str().ok_or_else(|| format!("{id}: a path without a value"))?;
            refs.paths.push((id.clone(), value.to_string()));
        }
    }
    Ok(refs)
}

/// Splits a message path into its topic and its field steps: `/safety.agents[0].state`
/// → (`/safety`, [`agents`, `[0]`, `state`]).
fn split_path(path: &str) -> Result<(&str, Vec<String>), String> {
    let (topic, rest) = path.split_once('.').ok_or_else(|| format!("{path}: no field after the topic"))?;
    let mut steps = Vec::new();
    for part in rest.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, i)) => (n, Some(i.trim_end_matches(']'))),
            None => (part, None),
        };
        if name.is_empty() {
            return Err(format!("{path}: an empty field name"));
        }
        steps.push(name.to_string());
        if let Some(i) = index {
            i.parse::<usize>().map_err(|_| format!("{path}: index [{i}] is not a number"))?;
            steps.push(format!("[{i}]"));
        }
    }
    Ok((topic, steps))
}

/// The value at `steps` in `message`, if it is there.
fn resolve<'a>(message: &'a Value, steps: &[String]) -> Option<&'a Value> {
    steps.iter().try_fold(message, |v, step| match step.strip_prefix('[') {
        Some(i) => v.get(i.trim_end_matches(']').parse::<usize>().ok()?),
        None => v.get(step.as_str()),
    })
}

/// Checks every reference of `layout` against the recording at `mcap`: each topic is a
/// channel, each path's topic a JSON channel whose messages hold a value at that path.
/// Returns how many references were checked; the error lists every one that failed.
pub fn check_layout(layout: &Path, mcap: &Path) -> Result<usize, String> {
    let text = std::fs::read_to_string(layout).map_err(|e| format!("{}: {e}", layout.display()))?;
    let value: Value = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", layout.display()))?;
    let refs = layout_references(&value)?;
    let recording = brswarm_record::Recording::open(mcap).map_err(|e| e.to_string())?;
    // the JSON channels' messages, decoded (the protobuf ones only need to exist)
    let mut json: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for m in recording.messages() {
        let m = m.map_err(|e| e.to_string())?;
        if m.channel.message_encoding == "json" {
            let v = serde_json::from_slice(&m.data).map_err(|e| format!("{}: {e}", m.channel.topic))?;
            json.entry(m.channel.topic.clone()).or_default().push(v);
        }
    }
    let mut failed = Vec::new();
    for (panel, topic) in &refs.topics {
        if recording.message_count(topic) == 0 {
            failed.push(format!("{panel}: topic {topic} has no message in the recording"));
        }
    }
    for (panel, path) in &refs.paths {
        match split_path(path) {
            Err(e) => failed.push(format!("{panel}: {e}")),
            Ok((topic, steps)) => match json.get(topic) {
                None => failed.push(format!("{panel}: {path}: no JSON channel {topic} in the recording")),
                Some(messages) if !messages.iter().any(|m| resolve(m, &steps).is_some_and(|v| !v.is_null())) => {
                    failed.push(format!("{panel}: {path}: no {topic} message has a value there"))
                }
                Some(_) => {}
            },
        }
    }
    if failed.is_empty() { Ok(refs.topics.len() + refs.paths.len()) } else { Err(failed.join("\n")) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_split_and_resolve() {
        let (topic, steps) = split_path("/safety.agents[1].state").expect("path");
        assert_eq!((topic, steps.as_slice()), ("/safety", &["agents".to_string(), "[1]".into(), "state".into()][..]));
        let m = serde_json::json!({"agents": [{"state": "flying"}, {"state": "hold"}]});
        assert_eq!(resolve(&m, &steps), Some(&Value::from("hold")));
        assert_eq!(resolve(&m, &split_path("/safety.agents[2].state").expect("path").1), None);
        assert!(split_path("/safety").is_err() && split_path("/safety.agents[x]").is_err());
    }

    #[test]
    fn the_shipped_layout_names_the_panels_it_needs() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/foxglove-layout.json");
        let layout: Value = serde_json::from_str(&std::fs::read_to_string(path).expect("layout")).expect("json");
        let refs = layout_references(&layout).expect("a layout");
        let topics: Vec<&str> = refs.topics.iter().map(|(_, t)| t.as_str()).collect();
        for t in ["/scene/world", "/scene/drones", "/scene/plan", "/safety"] {
            assert!(topics.contains(&t), "{t} in {topics:?}");
        }
        assert!(refs.paths.iter().any(|(_, p)| p == "/diagnostics.cycle_ms"), "{:?}", refs.paths);
        assert!(refs.paths.iter().any(|(_, p)| p == "/safety.agents[0].state"), "{:?}", refs.paths);
    }
}
