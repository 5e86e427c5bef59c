//! Where things are: the workspace, the built binaries, the python peers.

use std::path::{Path, PathBuf};

/// The workspace root (for `configs/` and `tests/peers/`).
pub fn workspace() -> PathBuf {
    // tests/kit → the workspace
    Path::new(env!("CARGO_MANIFEST_DIR")).ancestors().nth(2).expect("tests/kit is inside the workspace").to_path_buf()
}

/// The folder holding the built binaries (`target/<profile>`, the one of the running test
/// executable), or `BRSWARM_BIN_DIR` when set.
///
/// The binaries must be built first (`cargo build --workspace --bins`, as the README's test
/// command does).
pub fn bin_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("BRSWARM_BIN_DIR") {
        return PathBuf::from(d);
    }
    let exe = std::env::current_exe().expect("the test executable has a path");
    // target/<profile>/deps/<test> → target/<profile>
    let dir = exe.parent().and_then(Path::parent).expect("test executable lives in target/<profile>/deps");
    dir.to_path_buf()
}

/// The python peer `name` (e.g. `crazyswarm2_server.py`) under `tests/peers/`.
pub fn peer_script(name: &str) -> PathBuf {
    workspace().join("tests/peers").join(name)
}
