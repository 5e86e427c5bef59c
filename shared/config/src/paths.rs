//! The path keys of a config and where a relative path is taken from.
//!
//! When a config file is loaded ([`RunConfig::load`](crate::RunConfig::load)), a relative
//! path the **file** gives is taken from the file's own folder (`configs/lab.toml` saying
//! `crazyflies_yaml = "crazyflies-lab-6cf.yaml"` means `configs/crazyflies-lab-6cf.yaml`,
//! wherever brswarm is started: the key then holds the absolute path); a relative path
//! given by a **`--set`**, or a key's default (`launch.run_dir = "runs"`), is left as
//! typed: the working directory's, as anything typed on a command line. The launcher
//! records the effective config with every path absolute
//! ([`RunConfig::make_paths_absolute`]), so `runs/<id>/config.toml` means the same files
//! for every process that loads it. The text constructors (`from_toml_str`) leave paths as
//! written.

use std::path::{Path, PathBuf};

use crate::{ConfigError, RunConfig};

/// Every key that holds a path.
pub const PATH_KEYS: [&str; 3] = ["bridge.crazyflies_yaml", "mocap.replay_file", "launch.run_dir"];

/// Where the relative paths of a loaded config are taken from.
pub(crate) struct PathBase<'a> {
    /// The folder relative paths are taken from (absolute).
    pub dir: &'a Path,
    /// Whether `key` is resolved against `dir` (for a file: the file itself gives it and
    /// no `--set` overrides it).
    pub applies: &'a dyn Fn(&str) -> bool,
}

impl PathBase<'_> {
    /// `value` (the value of `key`) taken from `dir` when it is relative and the key applies.
    fn resolve(&self, key: &str, value: &Path) -> PathBuf {
        if value.as_os_str().is_empty() || value.is_absolute() || !(self.applies)(key) {
            return value.to_path_buf();
        }
        self.dir.join(value)
    }

    fn resolve_string(&self, key: &str, value: &mut String) -> Result<(), ConfigError> {
        let resolved = self.resolve(key, Path::new(value.as_str()));
        *value = resolved
            .into_os_string()
            .into_string()
            .map_err(|p| ConfigError::invalid(key, format!("{p:?}"), "the resolved path is not valid UTF-8"))?;
        Ok(())
    }
}

impl RunConfig {
    /// Every relative path key taken from the working directory: what the paths mean here,
    /// written so that a config loaded elsewhere (the launcher's `runs/<id>/config.toml`)
    /// means the same files. An error names the key when the working directory is gone.
    pub fn make_paths_absolute(&mut self) -> Result<(), ConfigError> {
        let cwd = std::env::current_dir()
            .map_err(|e| ConfigError::invalid("launch.run_dir", format!("{:?}", self.launch.run_dir), e.to_string()))?;
        self.resolve_paths(&PathBase { dir: &cwd, applies: &|_| true })
    }

    /// Takes the relative path keys `base` applies to from its folder.
    pub(crate) fn resolve_paths(&mut self, base: &PathBase<'_>) -> Result<(), ConfigError> {
        base.resolve_string("bridge.crazyflies_yaml", &mut self.bridge.crazyflies_yaml)?;
        base.resolve_string("mocap.replay_file", &mut self.mocap.replay_file)?;
        self.launch.run_dir = base.resolve("launch.run_dir", &self.launch.run_dir);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Dir(PathBuf);
    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn scratch(name: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("brswarm-config-paths-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("scratch dir");
        Dir(d)
    }

    #[test]
    fn file_paths_are_taken_from_the_files_folder() {
        let dir = scratch("file");
        let path = dir.0.join("lab.toml");
        std::fs::write(
            &path,
            "[bridge]\ncrazyflies_yaml = \"cf.yaml\"\n[mocap]\nreplay_file = \"../old/run.mcap\"\n\
             [launch]\nrun_dir = \"out\"\n",
        )
        .expect("write");
        let c = RunConfig::load(&path, &[]).expect("load");
        assert_eq!(Path::new(&c.bridge.crazyflies_yaml), dir.0.join("cf.yaml"));
        assert_eq!(Path::new(&c.mocap.replay_file), dir.0.join("../old/run.mcap"));
        assert_eq!(c.launch.run_dir, dir.0.join("out"));
    }

    #[test]
    fn set_paths_and_defaults_are_the_working_directorys() {
        let dir = scratch("set");
        let path = dir.0.join("lab.toml");
        std::fs::write(&path, "[bridge]\ncrazyflies_yaml = \"cf.yaml\"\n").expect("write");
        let c = RunConfig::load(&path, &["bridge.crazyflies_yaml=mine.yaml".into()]).expect("load");
        assert_eq!(c.bridge.crazyflies_yaml, "mine.yaml", "as typed: the working directory's");
        assert_eq!(c.launch.run_dir, PathBuf::from("runs"), "the default run_dir is the working directory's runs");
        assert_eq!(c.mocap.replay_file, "", "an empty path stays empty");
        let mut absolute = c.clone();
        absolute.make_paths_absolute().expect("absolute");
        let cwd = std::env::current_dir().expect("cwd");
        assert_eq!(Path::new(&absolute.bridge.crazyflies_yaml), cwd.join("mine.yaml"));
        assert_eq!(absolute.launch.run_dir, cwd.join("runs"));
        assert_eq!(absolute.mocap.replay_file, "");
        let c = RunConfig::load(&path, &["bridge.crazyflies_yaml=/etc/cf.yaml".into()]).expect("load");
        assert_eq!(c.bridge.crazyflies_yaml, "/etc/cf.yaml");
    }

    #[test]
    fn a_loaded_config_written_elsewhere_loads_back_the_same() {
        let dir = scratch("reload");
        let path = dir.0.join("lab.toml");
        std::fs::write(&path, "[bridge]\ncrazyflies_yaml = \"cf.yaml\"\n").expect("write");
        let mut c = RunConfig::load(&path, &["mocap.replay_file=r.mcap".into()]).expect("load");
        c.make_paths_absolute().expect("absolute");
        let run = dir.0.join("runs").join("r1");
        std::fs::create_dir_all(&run).expect("run dir");
        std::fs::write(run.join("config.toml"), c.to_toml_string().expect("toml")).expect("write");
        assert_eq!(RunConfig::load(run.join("config.toml"), &[]).expect("reload"), c);
    }

    #[test]
    fn text_configs_keep_paths_as_written() {
        let c = RunConfig::from_toml_str("[bridge]\ncrazyflies_yaml = \"cf.yaml\"\n", "inline").expect("text");
        assert_eq!(c.bridge.crazyflies_yaml, "cf.yaml");
        assert_eq!(c.launch.run_dir, PathBuf::from("runs"));
    }
}
