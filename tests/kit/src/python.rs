//! The python that runs the peers we did not write.

use std::path::PathBuf;
use std::process::Command;

/// The python of the venv with the peers' packages (`BRSWARM_PYTHON`, made by `.ci/run`
/// from `tests/requirements.txt`), or `None` for a developer without it (the caller
/// skips; this prints `SKIPPED:` and why).
///
/// Panics when `CI` is set but `BRSWARM_PYTHON` is not, or when `BRSWARM_PYTHON` cannot
/// import `module` (e.g. `cyclonedds`).
pub fn peer_python(module: &str) -> Option<PathBuf> {
    match std::env::var_os("BRSWARM_PYTHON") {
        Some(p) => {
            let ok = Command::new(&p).args(["-c", &format!("import {module}")]).status().is_ok_and(|s| s.success());
            assert!(ok, "BRSWARM_PYTHON={p:?} cannot import {module} (pip install -r tests/requirements.txt)");
            Some(PathBuf::from(p))
        }
        None => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI is set but BRSWARM_PYTHON is not: .ci/run must make the venv"
            );
            eprintln!("SKIPPED: BRSWARM_PYTHON is not set (a python venv with {module}; see tests/requirements.txt)");
            None
        }
    }
}
