//! The firmware-faithful Crazyflie stand-in's python unit tests, run with
//! `BRSWARM_PYTHON -m unittest` from `tests/peers`; each fails when any of them fails:
//!
//! - `test_crazyflie_model.py`: the model itself (`crazyflie_model.py`,
//!   `crazyflie_planner.py`, `firmware_swarm.py`): the watchdog at 0.5 s / 2 s, the
//!   high-level durations, group masks, emergency locks, tracking without teleporting,
//!   the battery;
//! - `test_standin_wire.py`: `crazyswarm2_server.py --firmware` on the DDS wire against
//!   a `cyclonedds` client: `/poses`, `/<name>/status`, a lost call reaching no drone,
//!   `--latency`, `--status-stop`, `--server-down-after`, `--poses-freeze-after`,
//!   `--drift`.

use std::process::Command;

use brswarm_e2e::{peer_python, peer_script, ros_domain};

/// Runs `python -m unittest -v MODULE` in `tests/peers` with `env`; panics with its
/// report unless it passed with at least `min_tests` tests. Returns how many ran.
fn unittest(module: &str, needs: &str, env: &[(&str, String)], min_tests: usize) -> Option<usize> {
    let python = peer_python(needs)?;
    let peers = peer_script(&format!("{module}.py")).parent().expect("tests/peers").to_path_buf();
    let out = Command::new(python)
        .current_dir(&peers)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
        .args(["-m", "unittest", "-v", module])
        .output()
        .expect("run python -m unittest");
    // unittest reports on stderr: one line per test, "Ran N tests" and "OK"
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "python unit tests {module} failed:\n{text}");
    let ran: usize = text
        .lines()
        .find_map(|l| l.strip_prefix("Ran ").and_then(|r| r.split(' ').next()).and_then(|n| n.parse().ok()))
        .unwrap_or_else(|| panic!("no `Ran N tests` line:\n{text}"));
    assert!(ran >= min_tests, "only {ran} tests of {module} ran:\n{text}");
    eprintln!("{module}: {ran} tests passed");
    Some(ran)
}

#[test]
fn the_crazyflie_models_unit_tests_pass() {
    unittest("test_crazyflie_model", "unittest", &[], 20);
}

#[test]
fn the_firmware_standin_speaks_crazyswarm2_on_the_wire_and_its_fault_knobs_work() {
    let domain = ros_domain();
    unittest("test_standin_wire", "cyclonedds", &[("STANDIN_TEST_DOMAIN", domain.to_string())], 5);
}
