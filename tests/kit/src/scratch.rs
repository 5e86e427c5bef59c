//! A scratch folder for `brswarm` runs.

use std::path::PathBuf;

/// A scratch run folder with `launch.run_dir` pointing into it.
pub struct Scratch {
    /// The temporary folder (deleted on drop).
    pub dir: tempfile::TempDir,
}

impl Scratch {
    /// A new scratch folder.
    pub fn new() -> Self {
        Self { dir: tempfile::tempdir().expect("temp dir") }
    }

    /// The `--set` argument that puts runs into this folder (`<folder>/runs`).
    pub fn run_dir_set(&self) -> String {
        format!("launch.run_dir={}", self.dir.path().join("runs").display())
    }

    /// Path `p` inside the folder.
    pub fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Self::new()
    }
}
