//! The lab's traps and clean failures through the real binary (issue #29, items 4 and 6):
//! the ROS 2 domain `check` prints, paths taken from the config file's folder, host names
//! where an address is, errors without a backtrace whatever `RUST_BACKTRACE` says,
//! `analyze`'s hints and argument errors before any work, `tools/install`. None of these
//! starts the stack.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `brswarm ARGS` from `cwd`, the environment's ROS and backtrace variables replaced by `env`.
fn brswarm(cwd: &Path, env: &[(&str, &str)], args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_brswarm"));
    cmd.current_dir(cwd).args(args);
    for var in ["ROS_DOMAIN_ID", "RUST_BACKTRACE", "RUST_LIB_BACKTRACE"] {
        cmd.env_remove(var);
    }
    cmd.envs(env.iter().copied());
    cmd.output().expect("brswarm runs")
}

fn text(out: &Output) -> (String, String) {
    (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The checklist line of item `what`.
fn item<'a>(stdout: &'a str, what: &str) -> &'a str {
    stdout
        .lines()
        .find(|l| {
            let mut after_mark = l.trim_start().chars();
            after_mark.next();
            after_mark.as_str().trim_start().starts_with(what)
        })
        .unwrap_or_else(|| panic!("no {what:?} item in:\n{stdout}"))
}

#[test]
fn check_prints_the_ros_domain_in_force() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = dir.path().join("swap.toml");
    std::fs::write(&config, "[scenario]\nagents = 2\n").expect("config");
    let cfg = config.to_str().expect("utf-8 path");
    let out = brswarm(dir.path(), &[("ROS_DOMAIN_ID", "7")], &["check", cfg]);
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stdout}{stderr}");
    assert!(item(&stdout, "ROS 2 domain").contains("ROS 2 domain 7 (from ROS_DOMAIN_ID)"), "{stdout}");
    let out = brswarm(dir.path(), &[("ROS_DOMAIN_ID", "7")], &["check", cfg, "--set", "ros2.domain_id=3"]);
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stdout}{stderr}");
    assert!(item(&stdout, "ROS 2 domain").contains("ROS 2 domain 3 (from ros2.domain_id)"), "{stdout}");
    // the poses source joins the same domain (its old key is the same key)
    let out = brswarm(
        dir.path(),
        &[("ROS_DOMAIN_ID", "7")],
        &["check", cfg, "--set", "mocap.ros_domain_id=5", "--set", "mocap.source=poses", "--wait", "0.2"],
    );
    let (stdout, _) = text(&out);
    assert!(item(&stdout, "ROS 2 domain").contains("ROS 2 domain 5 (from ros2.domain_id)"), "{stdout}");
    assert!(item(&stdout, "mocap").contains("in ROS 2 domain 5"), "{stdout}");
}

#[test]
fn a_config_names_its_files_from_its_own_folder() {
    let lab = tempfile::tempdir().expect("temp dir");
    for f in ["lab-6cf-swap.toml", "crazyflies-lab-6cf.yaml"] {
        std::fs::copy(workspace().join("configs").join(f), lab.path().join(f)).expect("copy");
    }
    let elsewhere = tempfile::tempdir().expect("temp dir");
    let cfg = lab.path().join("lab-6cf-swap.toml");
    let out = brswarm(
        elsewhere.path(),
        &[],
        &[
            "check",
            cfg.to_str().expect("utf-8 path"),
            "--set",
            "bridge.backend=crazyswarm2",
            "--set",
            "mocap.source=poses", // real drones fly on real mocap (the config's rule)
            "--set",
            "bridge.server_timeout_s=0.1",
            "--set",
            "ros2.domain_id=231",
            "--wait",
            "0.1",
        ],
    );
    let (stdout, _) = text(&out);
    let line = item(&stdout, "crazyflies.yaml");
    assert!(line.contains('✔'), "crazyflies_yaml = \"crazyflies-lab-6cf.yaml\" is beside the config: {stdout}");
    // a --set path is the working directory's, as typed (there is none there)
    let out = brswarm(
        elsewhere.path(),
        &[],
        &["check", cfg.to_str().expect("utf-8 path"), "--set", "bridge.backend=crazyswarm2", "--set"]
            .into_iter()
            .chain(["bridge.crazyflies_yaml=crazyflies-lab-6cf.yaml", "--set", "bridge.server_timeout_s=0.1"])
            .chain(["--set", "mocap.source=poses"])
            .chain(["--set", "ros2.domain_id=231", "--wait", "0.1"])
            .collect::<Vec<_>>(),
    );
    let (stdout, _) = text(&out);
    let line = item(&stdout, "crazyflies.yaml");
    assert!(line.contains('✘') && line.contains("crazyflies-lab-6cf.yaml: cannot read it"), "{stdout}");
}

#[test]
fn the_live_view_takes_a_host_name() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = dir.path().join("swap.toml");
    std::fs::write(&config, "[scenario]\nagents = 2\n[launch]\nlive = \"localhost:8765\"\n").expect("config");
    let out = brswarm(dir.path(), &[], &["check", config.to_str().expect("utf-8 path")]);
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stdout}{stderr}");
    assert!(item(&stdout, "config").contains('✔'), "{stdout}");
    let out = brswarm(
        dir.path(),
        &[],
        &["check", config.to_str().expect("utf-8 path"), "--set", "launch.live=foxglove.invalid:8765"],
    );
    let (stdout, _) = text(&out);
    let line = item(&stdout, "config");
    assert!(line.contains('✘') && line.contains("launch.live") && line.contains("does not resolve"), "{stdout}");
}

#[test]
fn a_failed_command_names_its_cause_without_a_backtrace() {
    let dir = tempfile::tempdir().expect("temp dir");
    for env in [("RUST_BACKTRACE", "1"), ("RUST_BACKTRACE", "full"), ("RUST_LIB_BACKTRACE", "1")] {
        let out = brswarm(dir.path(), &[env], &["analyze", "missing.mcap"]);
        let (_, stderr) = text(&out);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.starts_with("Error: opening missing.mcap: "), "{env:?}: {stderr}");
        assert!(!stderr.to_lowercase().contains("backtrace"), "{env:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "one line: the cause and its causes: {stderr}");
    }
}

#[test]
fn analyze_hints_recover_only_for_a_recording_cut_short() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("notes.txt"), "not a recording\n").expect("write");
    let out = brswarm(dir.path(), &[], &["analyze", "notes.txt"]);
    let (_, stderr) = text(&out);
    assert!(!out.status.success());
    assert!(stderr.contains("not an MCAP file"), "{stderr}");
    assert!(!stderr.contains("--recover"), "--recover cannot help a file that is no MCAP: {stderr}");
    // the MCAP magic and nothing else: a recording whose recorder was killed at once
    std::fs::write(dir.path().join("cut.mcap"), b"\x89MCAP0\r\n\x01\x02").expect("write");
    let out = brswarm(dir.path(), &[], &["analyze", "cut.mcap"]);
    let (_, stderr) = text(&out);
    assert!(stderr.contains("brswarm analyze --recover cut.mcap"), "{stderr}");
}

#[test]
fn a_bad_resim_is_reported_before_any_work() {
    let dir = tempfile::tempdir().expect("temp dir");
    // the file is missing too: the argument error comes first
    let out = brswarm(dir.path(), &[], &["analyze", "missing.mcap", "--resim", "12:0"]);
    let (stdout, stderr) = text(&out);
    assert!(!out.status.success());
    assert!(stderr.contains("--resim \"12:0\": expected CYCLE:ITER:AGENT"), "{stderr}");
    assert!(!stderr.contains("missing.mcap") && stdout.is_empty(), "{stdout}{stderr}");
}

#[test]
fn tools_install_puts_brswarm_and_its_services_in_one_folder() {
    let built = tempfile::tempdir().expect("temp dir");
    let root = tempfile::tempdir().expect("temp dir");
    let bins =
        ["brswarm", "brswarm-recorder", "brswarm-mocap", "brswarm-bridge", "brswarm-planner", "brswarm-coordinator"];
    for b in &bins[..5] {
        let p = built.path().join(b);
        std::fs::write(&p, format!("#!/bin/sh\necho {b}\n")).expect("write");
        std::fs::set_permissions(&p, std::os::unix::fs::PermissionsExt::from_mode(0o755)).expect("chmod");
    }
    let install = |from: &Path| {
        Command::new(workspace().join("tools/install"))
            .arg("--from")
            .arg(from)
            .arg("--root")
            .arg(root.path())
            .output()
            .expect("tools/install runs")
    };
    let out = install(built.path());
    let (_, stderr) = text(&out);
    assert!(!out.status.success() && stderr.contains("brswarm-coordinator is missing"), "{stderr}");
    assert!(!root.path().join("bin/brswarm").exists(), "nothing is installed when a binary is missing");
    let p = built.path().join("brswarm-coordinator");
    std::fs::write(&p, "#!/bin/sh\necho brswarm-coordinator\n").expect("write");
    std::fs::set_permissions(&p, std::os::unix::fs::PermissionsExt::from_mode(0o755)).expect("chmod");
    let out = install(built.path());
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stdout}{stderr}");
    for b in bins {
        let installed = root.path().join("bin").join(b);
        let run = Command::new(&installed).output().expect("the installed binary runs");
        assert_eq!(String::from_utf8_lossy(&run.stdout).trim(), b, "{}", installed.display());
    }
}
