//! Issue #12, point 3: `brswarm check configs/lab-6cf-swap.toml` (the README's lab
//! pre-flight) against the NatNet stand-in (`natnet_standin`, frames from the `natnet`
//! crate's encoder) and the Crazyswarm2 stand-in (`tests/peers/crazyswarm2_server.py`,
//! PyPI `cyclonedds`): all ✔ when everything is there, and each failure named when it
//! is given one — a bad config, a `crazyflies.yaml` that misses an agent, a take-off
//! point outside the fence, two drones too close, mocap unreachable, a body not
//! tracked, no server, a robot's service missing.

use std::net::UdpSocket;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use brswarm_e2e::{Crazyswarm2Peer, KillOnDrop, Scratch, brswarm, peer_python, ros_domain, wait_line, workspace};

const ROBOTS: [&str; 6] = ["cf1", "cf2", "cf3", "cf4", "cf5", "cf6"];
/// Where the lab's drones sit (`configs/crazyflies-lab-6cf.yaml`), m.
const FLOOR: [[f64; 3]; 6] =
    [[-1.0, -1.5, 0.0], [0.0, -1.5, 0.0], [1.0, -1.5, 0.0], [-1.0, 1.5, 0.0], [0.0, 1.5, 0.0], [1.0, 1.5, 0.0]];

/// Rewrites robot `i` (`name`, `initial_position`) of a `crazyflies.yaml`.
type Edit = dyn Fn(usize, &str, [f64; 3]) -> (String, [f64; 3]);

/// A free UDP port on loopback (the stand-in's unicast data port).
fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

/// A NatNet stand-in streaming the six bodies at `positions`, with `extra` arguments;
/// its command address.
fn natnet(scratch: &Scratch, tag: &str, positions: &[[f64; 3]; 6], extra: &[&str]) -> (KillOnDrop, String) {
    let bodies: Vec<String> =
        ROBOTS.iter().zip(positions).map(|(n, p)| format!("{n}={},{},{}", p[0], p[1], p[2])).collect();
    let log = scratch.path(&format!("natnet-{tag}.jsonl"));
    let child = KillOnDrop(
        Command::new(env!("CARGO_BIN_EXE_natnet_standin"))
            .args(["--bodies", &bodies.join(";"), "--rate", "100", "--command-port", "0"])
            .args(["--data-port", &free_port().to_string(), "--timeout", "120"])
            .args(extra)
            .arg("--log")
            .arg(&log)
            .stdin(Stdio::null())
            .spawn()
            .expect("start natnet_standin"),
    );
    let start = wait_line(&log, "event", "start", Duration::from_secs(5));
    (child, start["command_addr"].as_str().expect("command_addr").to_string())
}

/// `brswarm check configs/lab-6cf-swap.toml` on ROS domain `domain` with `sets`.
fn check(domain: u16, natnet_addr: &str, sets: &[String]) -> Output {
    let mut cmd = Command::new(brswarm());
    cmd.current_dir(workspace())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["check", "configs/lab-6cf-swap.toml", "--wait", "3", "--set", "bridge.backend=crazyswarm2"])
        // (a later `--set bridge.backend=sim` wins)
        .args(["--set", "mocap.source=natnet", "--set", "mocap.natnet_local=127.0.0.1"])
        // the stand-in's poses are static, bit for bit (a frozen stream): not what is checked here
        .args(["--set", "mocap.frozen_frames=0"])
        .args(["--set", "bridge.dds_interface=127.0.0.1", "--set", "bridge.server_timeout_s=8"])
        .arg("--set")
        .arg(format!("mocap.natnet_server={natnet_addr}"));
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    cmd.stdin(Stdio::null()).output().expect("run brswarm check")
}

/// The checklist lines marked ✘, by what they check, and the whole output.
fn failures(out: &Output) -> (Vec<String>, String) {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let text = format!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let failed = stdout.lines().filter(|l| l.trim_start().starts_with('✘')).map(|l| l.trim().to_string()).collect();
    (failed, text)
}

/// Checks that `out` failed with exactly one ✘, on `what`, whose line contains `why`.
fn fails_only(out: &Output, what: &str, why: &str) {
    let (failed, text) = failures(out);
    assert!(!out.status.success(), "{what}: the check must fail:\n{text}");
    assert_eq!(failed.len(), 1, "{what}: one failure expected:\n{text}");
    let prefix = format!("✘ {what} ");
    assert!(failed[0].starts_with(&prefix) && failed[0].contains(why), "{what} / {why:?}:\n{text}");
    assert!(text.contains(&format!("pre-flight failed: {what}")), "{text}");
}

#[test]
fn check_passes_on_the_stand_ins_and_names_each_failure() {
    let Some(python) = peer_python("cyclonedds") else { return };
    let scratch = Scratch::new();
    // two servers with the firmware stand-in behind them (each robot's /<name>/status, as
    // over the radio): one with every service and every drone ready (the cases that must
    // pass it), one without cf4's go_to, cf2 at 3.5 V and cf3 silent (off, or out of
    // radio range); no server at all on a third domain
    let complete = ros_domain();
    let partial = ros_domain();
    let nobody = ros_domain();
    let _full = Crazyswarm2Peer::start_firmware(&python, &ROBOTS, complete, 120, &[]);
    let _partial = Crazyswarm2Peer::start_firmware(
        &python,
        &ROBOTS,
        partial,
        120,
        &["--omit", "/cf4/go_to", "--battery", "cf2=3.5", "--status-stop", "cf3=0"],
    );
    // the servers are up before the pre-flight looks for them (as in the lab)
    for peer in [&_full, &_partial] {
        wait_line(peer.log(), "kind", "ready", Duration::from_secs(30));
    }
    let (_ok, ok_addr) = natnet(&scratch, "ok", &FLOOR, &[]);
    let mut close = FLOOR;
    close[1] = [-0.8, -1.5, 0.0]; // cf2 0.2 m from cf1 (game.safety_distance_m = 0.5)
    let (_close, close_addr) = natnet(&scratch, "close", &close, &[]);
    let (_untracked, untracked_addr) = natnet(&scratch, "untracked", &FLOOR, &["--untrack", "cf3@0"]);
    // crazyflies.yaml variants: cf6 missing (cf7 instead), cf5 outside the 4.2 × 5.4 m room
    let yaml = |name: &str, edit: &Edit| {
        let mut text = String::from("robots:\n");
        for (i, (n, p)) in ROBOTS.iter().zip(FLOOR).enumerate() {
            let (n, p) = edit(i, n, p);
            text += &format!("  {n}:\n    enabled: true\n    initial_position: [{}, {}, {}]\n", p[0], p[1], p[2]);
        }
        let path = scratch.path(name);
        std::fs::write(&path, text).expect("write yaml");
        format!("bridge.crazyflies_yaml={}", path.display())
    };
    let no_cf6 = yaml("no-cf6.yaml", &|i, n, p| (if i == 5 { "cf7".into() } else { n.to_string() }, p));
    let outside = yaml("outside.yaml", &|i, n, p| (n.to_string(), if i == 4 { [0.0, 2.6, 0.0] } else { p }));

    // The cases that look for a server on a shared domain run one after the other (RustDDS
    // participants started at the same instant may pick the same participant index and
    // miss the server: in the lab one check runs at a time); the others (the mocap cases
    // with bridge.backend = sim, a bad config, the lone participant of the empty domain)
    // run meanwhile, each on its own thread.
    let unreachable = format!("127.0.0.1:{}", free_port());
    let sim = || vec!["bridge.backend=sim".to_string()];
    let on_server: Vec<(&str, u16, String, Vec<String>)> = vec![
        ("all there", complete, ok_addr.clone(), vec![]),
        ("crazyflies.yaml", complete, ok_addr.clone(), vec![no_cf6]),
        ("outside", complete, ok_addr.clone(), vec![outside]),
        ("service missing", partial, ok_addr.clone(), vec![]),
    ];
    let alone: Vec<(&str, u16, String, Vec<String>)> = vec![
        ("bad config", complete, ok_addr.clone(), vec!["game.beta=-1".into()]),
        ("too close", complete, close_addr, sim()),
        ("unreachable", complete, unreachable, sim()),
        ("untracked", complete, untracked_addr, sim()),
        ("no server", nobody, ok_addr, vec![]),
    ];
    let outs: Vec<(&str, Output)> = std::thread::scope(|s| {
        let sequential =
            s.spawn(|| on_server.iter().map(|(n, d, a, sets)| (*n, check(*d, a, sets))).collect::<Vec<_>>());
        let parallel: Vec<_> =
            alone.iter().map(|(name, d, addr, sets)| (*name, s.spawn(move || check(*d, addr, sets)))).collect();
        let mut outs: Vec<(&str, Output)> =
            parallel.into_iter().map(|(name, h)| (name, h.join().expect("check thread"))).collect();
        outs.extend(sequential.join().expect("check thread"));
        outs
    });
    let out = |name: &str| &outs.iter().find(|(n, _)| *n == name).expect(name).1;

    let all = out("all there");
    let (failed, text) = failures(all);
    assert!(all.status.success() && failed.is_empty(), "everything is there:\n{text}");
    for line in [
        "✔ config",
        "✔ crazyflies.yaml",
        "✔ mocap",
        "✔ take-off points (mocap)",
        "✔ take-off points (crazyflies.yaml)",
        "✔ Crazyswarm2 server",
    ] {
        assert!(text.contains(line), "{line} in\n{text}");
    }
    for r in ROBOTS {
        assert!(text.contains(&format!("✔ body {r} ")) && text.contains(&format!("✔ robot {r} ")), "{r}:\n{text}");
        // the rehearsal: each drone heard over the radio, ready to fly
        let radio = text.lines().find(|l| l.contains(&format!("radio {r} "))).unwrap_or_else(|| panic!("{text}"));
        assert!(radio.contains("✔") && radio.contains("battery 4.") && radio.contains("can fly"), "{radio}");
    }
    // the one domain in force, the server's: the environment's
    assert!(text.contains("✔ ROS 2 domain"), "{text}");
    assert!(text.contains(&format!("ROS 2 domain {complete} (from ROS_DOMAIN_ID)")), "{text}");
    assert!(text.contains("pre-flight: 25 ✔, 0 ✘, 0 skipped"), "{text}");

    let (failed, text) = failures(out("bad config"));
    assert!(!out("bad config").status.success() && failed.len() == 1, "{text}");
    assert!(failed[0].starts_with("✘ config") && failed[0].contains("game.beta = -1.0 is invalid"), "{text}");
    assert!(text.contains("– the rest"), "{text}");
    fails_only(out("crazyflies.yaml"), "crazyflies.yaml", "agent 5 is named \"cf6\" but no enabled robot");
    fails_only(out("outside"), "take-off points (crazyflies.yaml)", "cf5 leaves the geofence");
    fails_only(out("too close"), "take-off points (mocap)", "cf1 and cf2 come within 0.200 m");
    // the sim backend's checks that do not apply are shown skipped, not dropped
    let (_, text) = failures(out("too close"));
    let skipped = |what: &str, why: &str| {
        text.lines().any(|l| l.trim_start().starts_with(&format!("– {what} ")) && l.contains(why))
    };
    assert!(skipped("take-off points (crazyflies.yaml)", "needs bridge.crazyflies_yaml read"), "{text}");
    assert!(text.contains("– Crazyswarm2 "), "{text}");
    let (failed, text) = failures(out("unreachable"));
    assert!(!out("unreachable").status.success() && failed.len() == 1, "{text}");
    assert!(failed[0].starts_with("✘ mocap") && failed[0].contains("no frame in 3.0 s"), "{text}");
    fails_only(out("untracked"), "body cf3", "not tracked");
    let (failed, text) = failures(out("no server"));
    assert!(!out("no server").status.success() && failed.len() == 1, "{text}");
    assert!(failed[0].starts_with("✘ Crazyswarm2 server") && failed[0].contains("no /all/emergency"), "{text}");
    assert!(text.contains("– robots"), "{text}");
    // the partial server: cf4's service, cf2's battery, cf3's silence, and nothing else
    let (failed, text) = failures(out("service missing"));
    assert!(!out("service missing").status.success(), "{text}");
    assert_eq!(failed.len(), 3, "{text}");
    assert!(failed[0].starts_with("✘ robot cf4 ") && failed[0].contains("missing: /cf4/go_to"), "{text}");
    assert!(
        failed[1].starts_with("✘ radio cf2 ") && failed[1].contains("battery 3.50 V < safety.battery_start_v = 3.8 V"),
        "{text}"
    );
    assert!(failed[2].starts_with("✘ radio cf3 ") && failed[2].contains("no /cf3/status in 3.0 s"), "{text}");
    assert!(text.contains("pre-flight failed: robot cf4, radio cf2, radio cf3"), "{text}");
}
