//! The official python `mcap` reader's view of a recording against ours.

use std::path::Path;
use std::process::Command;

use brswarm_record::Recording;
use brswarm_test_kit::{peer_python, peer_script};

/// Runs `tests/peers/mcap_check.py` on `mcap` and checks its view of the file against ours:
/// every schema and channel, and per channel the messages it counted, the summary's count,
/// our `Recording`'s count and our recorder stats; the Foxglove channels decoded, the
/// diagnostics validated, the config attached. Returns the report, or `None` without the
/// python venv (see [`peer_python`]).
pub fn python_mcap_check(mcap: &Path) -> Option<serde_json::Value> {
    let py = peer_python("mcap")?;
    let out =
        Command::new(&py).arg(peer_script("mcap_check.py")).arg(mcap).output().expect("run the python mcap check");
    assert!(out.status.success(), "python mcap check failed: {}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("report JSON");
    let ours = Recording::open(mcap).expect("our reader opens it");
    let stats = ours.recorder_stats().expect("stats readable").expect("recorder stats written");
    let channels = report["channels"].as_object().expect("channels");
    assert_eq!(channels.len(), ours.channels().count(), "same channels: {channels:?}");
    for c in ours.channels() {
        let theirs = &channels[&c.topic];
        assert_eq!(theirs["schema"], c.schema_name.as_str(), "{}", c.topic);
        assert_eq!(theirs["message_encoding"], c.message_encoding.as_str(), "{}", c.topic);
        assert_eq!(theirs["schema_encoding"], c.schema_encoding.as_str(), "{}", c.topic);
        assert_eq!(theirs["count"], c.message_count, "{}: counted by python vs our summary", c.topic);
        assert_eq!(theirs["summary_count"], c.message_count, "{}", c.topic);
        let recorded = stats.channels.iter().find(|s| s.topic == c.topic).map_or(0, |s| s.messages);
        assert_eq!(theirs["count"], recorded, "{}: python count vs recorder stats", c.topic);
    }
    for (topic, schema) in [
        ("/scene/world", "foxglove.SceneUpdate"),
        ("/scene/drones", "foxglove.SceneUpdate"),
        ("/scene/plan", "foxglove.SceneUpdate"),
        ("/scene/ibr", "foxglove.SceneUpdate"),
        ("/tf", "foxglove.FrameTransforms"),
    ] {
        assert_eq!(channels[topic]["schema"], schema);
        let n = channels[topic]["count"].as_u64().unwrap_or(0);
        assert!(n > 0, "{topic} has messages");
        assert_eq!(report["decoded"][topic], n, "every {topic} message decodes with Foxglove's schema");
    }
    assert!(report["scene_entities"]["/scene/ibr"].as_u64().unwrap_or(0) > 0, "predicted trajectories drawn");
    assert!(report["transforms"].as_u64().unwrap_or(0) > 0);
    assert_eq!(report["validated"]["/diagnostics"], channels["/diagnostics"]["count"], "every diagnostic validates");
    let attachments = report["attachments"].as_array().expect("attachments");
    assert!(attachments.iter().any(|a| a["name"] == "config.toml"), "{attachments:?}");
    let metadata: Vec<&str> =
        report["metadata"].as_array().expect("metadata").iter().filter_map(|m| m.as_str()).collect();
    assert!(metadata.contains(&"brswarm.run") && metadata.contains(&"brswarm.config"), "{metadata:?}");
    Some(report)
}
