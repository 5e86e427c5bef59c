//! Which run `brswarm top` attaches to: its id, folder and effective config.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use anyhow::{Context, bail};
use brswarm_config::RunConfig;

/// A run to watch: `<runs>/<run-id>/` with the `config.toml` the launcher wrote there.
#[derive(Debug, Clone)]
pub struct RunTarget {
    /// The run id (the folder's name, the iceoryx2 prefix of its bus).
    pub run_id: String,
    /// `<runs>/<run-id>`.
    pub dir: PathBuf,
    /// The run's effective config.
    pub config: RunConfig,
}

impl RunTarget {
    /// Run `run_id` under `runs`, or the newest one (the latest `config.toml` written)
    /// when `run_id` is `None`. Errors name the folder and what is missing.
    pub fn find(runs: &Path, run_id: Option<&str>) -> anyhow::Result<Self> {
        let run_id = match run_id {
            Some(id) => id.to_string(),
            None => newest(runs)?,
        };
        let dir = runs.join(&run_id);
        let config_path = dir.join("config.toml");
        if !config_path.is_file() {
            bail!(
                "no run {run_id:?} in {}: {} is missing (a run's folder is launch.run_dir/<run-id>; \
                 give --runs DIR when it is not ./runs)",
                runs.display(),
                config_path.display()
            );
        }
        let config = RunConfig::load(&config_path, &[])
            .with_context(|| format!("reading the config of run {run_id} ({})", config_path.display()))?;
        Ok(Self { run_id, dir, config })
    }
}

/// The id of the run under `runs` whose `config.toml` was written last.
fn newest(runs: &Path) -> anyhow::Result<String> {
    let entries = std::fs::read_dir(runs)
        .with_context(|| format!("listing {} (no run launched from here? give --runs DIR)", runs.display()))?;
    let mut best: Option<(SystemTime, String)> = None;
    for e in entries.flatten() {
        let Ok(modified) = e.path().join("config.toml").metadata().and_then(|m| m.modified()) else { continue };
        let name = e.file_name().to_string_lossy().into_owned();
        if best.as_ref().is_none_or(|(t, n)| (modified, &name) > (*t, n)) {
            best = Some((modified, name));
        }
    }
    best.map(|(_, n)| n).with_context(|| format!("no run in {} (no <run-id>/config.toml)", runs.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_newest_config_wins_and_errors_name_the_folder() {
        let dir = tempfile::tempdir().expect("temp dir");
        let runs = dir.path();
        let e = RunTarget::find(runs, None).unwrap_err().to_string();
        assert!(e.contains("no run in") && e.contains(&runs.display().to_string()), "{e}");
        for (id, agents) in [("b-old", 3), ("a-new", 4)] {
            std::fs::create_dir_all(runs.join(id)).expect("mkdir");
            std::fs::write(runs.join(id).join("config.toml"), format!("[scenario]\nagents = {agents}\n")).expect("w");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        std::fs::create_dir_all(runs.join("z-no-config")).expect("mkdir");
        let t = RunTarget::find(runs, None).expect("newest");
        assert_eq!((t.run_id.as_str(), t.config.agent_count()), ("a-new", 4));
        assert_eq!(RunTarget::find(runs, Some("b-old")).expect("by id").config.agent_count(), 3);
        let e = RunTarget::find(runs, Some("z-no-config")).unwrap_err().to_string();
        assert!(e.contains("z-no-config") && e.contains("config.toml is missing"), "{e}");
        std::fs::write(runs.join("b-old").join("config.toml"), "[scenario]\nagents = -1\n").expect("w");
        let e = format!("{:#}", RunTarget::find(runs, Some("b-old")).unwrap_err());
        assert!(e.contains("reading the config of run b-old") && e.contains("scenario.agents"), "{e}");
    }
}
