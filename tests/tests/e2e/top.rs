//! Issue #12, points 2 and 4, end to end under tmux: `brswarm top` attached to a real
//! `brswarm launch` shows its processes, cycle figures and agents (and `--once` prints
//! the same frame as text); `launch` on a terminal draws one live status line, redrawn
//! in place; `launch --monitor` shows the view in its own terminal, ctrl-c in the view
//! lands the run. The flights are long (30 s at most) and end with a ctrl-c once the
//! views were seen, so no check races the end of a flight on a loaded machine.

use std::time::Duration;

use brswarm_e2e::*;

/// A 4-agent swap: 3 m circle, 2000 samples, at most 30 s of flight (the drones hover at
/// their goals until then: the tests end it).
fn swap4(scratch: &Scratch) -> Vec<String> {
    vec![
        scratch.run_dir_set(),
        "scenario.diameter_m=3.0".into(),
        "game.samples=2000".into(),
        "game.steps=150".into(),
        "game.goal_tolerance_m=1e-9".into(),
    ]
}

fn launch_command(sets: &[String], run_id: &str, extra: &str) -> String {
    let mut cmd = format!("{} launch configs/swap4.toml --run-id {run_id} {extra}", brswarm().display());
    for s in sets {
        cmd += &format!(" --set {s}");
    }
    cmd
}

/// The words of each row of a screen, table borders removed.
fn rows(screen: &str) -> Vec<Vec<String>> {
    screen.lines().map(|l| l.replace('│', " ").split_whitespace().map(String::from).collect()).collect()
}

/// Whether the view on `screen` shows every process of a swap4 stack beating, cycles
/// against the budget, and the four agents with their best responses.
fn shows_the_stack(screen: &str) -> bool {
    let rows = rows(screen);
    let process_ok = |name: &str| rows.iter().any(|w| w.len() > 3 && w[0] == name && w[2] == "ok");
    let processes = ["coordinator", "planner-0", "planner-1", "planner-2", "planner-3", "mocap", "bridge", "recorder"]
        .iter()
        .all(|p| process_ok(p));
    // an agent row: "#  name  β  N ..." with β = 0.100 and N = 2000 from a best response
    let agents = (0..4).all(|i| {
        rows.iter().any(|w| w.len() > 4 && w[0] == i.to_string() && w[1] == format!("cf{}", i + 1) && w[2] == "0.100")
    });
    processes && agents && screen.contains("cycle time p50") && screen.contains("budget 90 ms")
}

/// The pid of `brswarm launch … --run-id RUN_ID`.
fn launcher_pid(run_id: &str) -> Option<i32> {
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid = e.file_name().to_string_lossy().parse::<i32>().ok()?;
        let raw = std::fs::read(e.path().join("cmdline")).ok()?;
        let args: Vec<String> = raw.split(|b| *b == 0).map(|a| String::from_utf8_lossy(a).into_owned()).collect();
        let launch = args.get(1).is_some_and(|a| a == "launch");
        (launch && args.windows(2).any(|w| w[0] == "--run-id" && w[1] == run_id)).then_some(pid)
    })
}

#[test]
fn top_and_the_status_line_follow_a_live_launch_under_tmux() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-top";
    let runs = scratch.path("runs");
    let tmux = Tmux::new(200, 50);
    tmux.window("launch", &workspace(), &launch_command(&swap4(&scratch), run_id, ""));
    // the run's folder appears first, then `top` finds it as the newest run
    poll_until(Duration::from_secs(20), || runs.join(run_id).join("config.toml").exists().then_some(()))
        .expect("the launch writes its config");
    tmux.window("top", &workspace(), &format!("{} top --runs {}", brswarm().display(), runs.display()));

    let view = tmux.wait_screen("top", Duration::from_secs(30), "the live stack", shows_the_stack);
    assert!(view.contains(&format!("run {run_id}")), "{view}");
    assert!(view.contains("q quits"), "{view}");
    // the launcher, which does not beat, is listed from its node
    assert!(rows(&view).iter().any(|w| w.first().is_some_and(|n| n == "launcher") && w[2] == "up"), "{view}");
    // cycles advance: the cycle number on the status row grows
    let cycle_of = |screen: &str| -> Option<u64> {
        screen.lines().find_map(|l| l.split("cycle ").nth(1)?.split(' ').next()?.parse().ok())
    };
    let first = cycle_of(&view).expect("a cycle number");
    tmux.wait_screen("top", Duration::from_secs(10), "a later cycle", |s| cycle_of(s).is_some_and(|c| c > first + 5));

    // --once prints the same view as text, without a terminal
    let once = std::process::Command::new(brswarm())
        .args(["top", run_id, "--once", "--wait", "1.5", "--runs"])
        .arg(&runs)
        .output()
        .expect("brswarm top --once");
    let text = String::from_utf8_lossy(&once.stdout);
    assert!(once.status.success(), "{text}\n{}", String::from_utf8_lossy(&once.stderr));
    assert!(shows_the_stack(&text), "{text}");

    // the launch's own terminal: one status line, redrawn in place
    let launch = tmux.wait_screen("launch", Duration::from_secs(10), "the status line", |s| s.contains("· at goal"));
    let status: Vec<&str> = launch.lines().filter(|l| l.contains("· at goal")).collect();
    assert_eq!(status.len(), 1, "one status line:\n{launch}");
    assert!(
        status[0].starts_with("cycle ") && status[0].contains("min sep") && status[0].contains("budget p99"),
        "{launch}"
    );

    // q quits top; the run goes on until a ctrl-c in its terminal lands it
    tmux.send_keys("top", "q");
    let code = tmux.wait_exit("top", Duration::from_secs(5));
    assert_eq!(code, 0, "top exit status {code}:\n{}", tmux.screen("top"));
    assert!(tmux.screen("launch").contains("· at goal"), "the run still flies:\n{}", tmux.screen("launch"));
    // (SIGINT to the launcher itself: a terminal's ctrl-c would also echo "^C" into the
    // status line; the terminal's key is the monitor test's below)
    let launcher = launcher_pid(run_id).expect("the launcher runs");
    // SAFETY: kill(2) on the launcher this test started (in its tmux window).
    unsafe { libc::kill(launcher, libc::SIGINT) };
    let code = tmux.wait_exit("launch", Duration::from_secs(90));
    assert_eq!(code, 0, "launch exit status {code}:\n{}", tmux.history("launch"));
    let end = tmux.history("launch");
    assert!(end.contains("recording:") && end.contains("agent"), "the summary is printed:\n{end}");
    assert!(!end.contains("· at goal"), "the status line is cleared at the end:\n{end}");

    // a finished run: --once says nobody is there
    let gone = std::process::Command::new(brswarm())
        .args(["top", "--once", "--wait", "0.5", "--runs"])
        .arg(&runs)
        .output()
        .expect("brswarm top --once");
    assert!(!gone.status.success());
    let err = String::from_utf8_lossy(&gone.stderr);
    assert!(err.contains(&format!("nothing heard from run {run_id}")), "{err}");
}

#[test]
fn launch_monitor_shows_the_view_and_ctrl_c_in_it_lands() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-monitor";
    let tmux = Tmux::new(200, 50);
    tmux.window("launch", &workspace(), &launch_command(&swap4(&scratch), run_id, "--monitor"));
    let view = tmux.wait_screen("launch", Duration::from_secs(30), "the live stack", shows_the_stack);
    assert!(view.contains("ctrl-c lands"), "{view}");

    // ctrl-c in the view (raw mode: no SIGINT from the terminal) is the launcher's: land
    tmux.send_keys("launch", "C-c");
    let code = tmux.wait_exit("launch", Duration::from_secs(60));
    let end = tmux.history("launch");
    assert_eq!(code, 0, "{end}");
    assert!(end.contains("ctrl-c: landing every drone"), "the launcher's messages are printed after the view:\n{end}");
    assert!(end.contains("run interrupted by ctrl-c") && end.contains("recording:"), "{end}");
    let summary = read_json(&scratch.path("runs").join(run_id).join("summary.json"));
    for a in summary["agents"].as_array().expect("agents") {
        assert_eq!(a["safety_state"], "landed", "{summary:#}");
        assert_eq!(a["reason"], "operator", "{summary:#}");
    }
}
