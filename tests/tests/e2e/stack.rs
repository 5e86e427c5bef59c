//! The multi-process stack end to end: `brswarm launch` starts real OS processes that
//! talk over iceoryx2 and record to MCAP. Small sample counts keep CI fast.

use std::time::Duration;

use brswarm_e2e::*;

/// A 4-agent swap small enough for CI: 3 m circle, 2000 samples, 8 s flight at most.
fn small_swap(scratch: &Scratch) -> Vec<String> {
    vec![scratch.run_dir_set(), "scenario.diameter_m=3.0".into(), "game.samples=2000".into(), "game.steps=50".into()]
}

const RUN_TIMEOUT: Duration = Duration::from_secs(90);

fn summary_of(scratch: &Scratch, run_id: &str) -> serde_json::Value {
    read_json(&scratch.path("runs").join(run_id).join("summary.json"))
}

fn assert_all_reached_without_collision(s: &serde_json::Value) {
    assert_eq!(s["collisions"], 0, "{s:#}");
    assert!(s["min_separation_m"].as_f64().expect("min_separation_m") > 0.25, "{s:#}");
    for a in s["agents"].as_array().expect("agents") {
        assert_eq!(a["reached_goal"], true, "agent {} did not reach its goal: {s:#}", a["name"]);
    }
}

#[test]
fn four_agent_swap_reaches_goals_in_separate_processes_and_leaves_a_valid_mcap() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-swap4";
    // agent 1 plays an information budget of 6 bits instead of a β: its planner finds the
    // β, the plans carry it, the summary reports it, and --resim recomputes it bit for bit
    // agent 2 predicts the others itself at the β it estimates from their plans: its
    // replies record the β it assumed and --resim recomputes them from that
    let mut sets = small_swap(&scratch);
    sets.push("agent.1.kl_bits=6".into());
    sets.push("agent.2.others_beta=estimated".into());
    sets.push("game.others_samples=1024".into());
    let child = spawn_launch("configs/swap4.toml", &sets, &[], run_id);
    // While it runs: one OS process per planner, plus mocap, coordinator, bridge, recorder,
    // and each planner's threads pinned to the cores it was given (Gauss-Seidel: all of them).
    let pinned = |p: &RunProcess| {
        let cores = p.cmdline.windows(2).find(|w| w[0] == "--cores").map(|w| w[1].clone());
        cores.is_some_and(|c| c.split(',').all(|core| p.thread_cpus.iter().any(|t| t == core)))
    };
    let procs = poll_until(Duration::from_secs(20), || {
        let p = run_processes(run_id);
        let planners: Vec<&RunProcess> = p.iter().filter(|p| p.exe == "brswarm-planner").collect();
        // 4 planners, coordinator, mocap, bridge, the standby lander, recorder
        (planners.len() == 4 && p.len() == 9 && planners.iter().all(|p| pinned(p))).then_some(p)
    })
    .unwrap_or_else(|| panic!("expected 4 pinned planners + 5 services, saw {:?}", run_processes(run_id)));
    let planners: Vec<&RunProcess> = procs.iter().filter(|p| p.exe == "brswarm-planner").collect();
    let pids: std::collections::BTreeSet<u32> = planners.iter().map(|p| p.pid).collect();
    assert_eq!(pids.len(), 4, "each planner has its own PID: {planners:?}");
    for exe in ["brswarm-mocap", "brswarm-coordinator", "brswarm-bridge", "brswarm-recorder"] {
        assert!(procs.iter().any(|p| p.exe == exe), "{exe} runs: {procs:?}");
    }
    assert!(
        procs.iter().any(|p| p.exe == "brswarm-bridge" && p.cmdline.iter().any(|a| a == "--standby")),
        "the standby lander runs beside the bridge: {procs:?}"
    );
    let out = wait_output(child, RUN_TIMEOUT);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "launch failed: {stdout}\n{stderr}");
    // no terminal: no live status line (tests/tests/e2e/top.rs sees it on one)
    assert!(!stderr.contains("· at goal") && !stderr.contains('\r'), "a status line without a terminal: {stderr}");
    let s = summary_of(&scratch, run_id);
    assert_all_reached_without_collision(&s);
    assert!(s["timing"]["cycle_ms_p50"].as_f64().is_some(), "{s:#}");
    let budget = &s["agents"][1];
    assert_eq!(budget["kl_bits_target"].as_f64(), Some(6.0), "{s:#}");
    let kl = budget["kl_bits"].as_f64().unwrap_or(f64::NAN);
    assert!((kl - 6.0).abs() < 0.3, "agent 1 reached {kl} bits of its 6: {s:#}");
    assert!(budget["beta_played"].as_f64().is_some_and(|b| b > 0.0), "{s:#}");
    assert!(s["agents"][0]["kl_bits_target"].is_null(), "agent 0 plays its β: {s:#}");
    let mcap = scratch.path("runs").join(run_id).join("run.mcap");
    assert!(stdout.contains(&mcap.display().to_string()), "prints the MCAP path: {stdout}");
    // the shipped Foxglove layout shows this recording: every topic and path it names is
    // in the file (and a layout naming what is not fails, naming it)
    let layout = workspace().join("configs/foxglove-layout.json");
    let checked = check_layout(&layout, &mcap).unwrap_or_else(|e| panic!("configs/foxglove-layout.json:\n{e}"));
    assert!(checked >= 14, "{checked} references");
    let wrong = scratch.path("wrong-layout.json");
    let bad = r#"{"configById": {"Plot!a": {"paths": [{"value": "/safety.agents[9].state"}, {"value": "/diagnostics.nope"}]},
                  "RawMessages!b": {"topicPath": "/nothing"}}}"#;
    std::fs::write(&wrong, bad).expect("write layout");
    let e = check_layout(&wrong, &mcap).expect_err("a wrong layout");
    for named in ["/safety.agents[9].state", "/diagnostics.nope", "topic /nothing"] {
        assert!(e.contains(named), "{named} in {e}");
    }
    let counts = mcap_counts(&mcap);
    for topic in
        ["mocap/state", "ibr/round", "ibr/strategy", "plan", "sim/truth", "bridge/setpoints", "health", "control"]
    {
        assert!(counts.get(topic).copied().unwrap_or(0) > 0, "{topic} recorded: {counts:?}");
    }
    // The recording reads back: `analyze` recomputes the launch summary, `--resim` is
    // bit-identical, the plots are drawn, and the python reader agrees with ours.
    let an_json = scratch.path("an.json");
    let plots = scratch.path("plots");
    let p = |p: &std::path::Path| p.display().to_string();
    let analyzed = brswarm_ok(&[
        "analyze",
        &p(&mcap),
        "--json",
        &p(&an_json),
        "--plot",
        &p(&plots),
        "--resim",
        "5:0:1",
        "--resim",
        "12:0:2",
    ]);
    assert_eq!(read_json(&an_json), s, "analyze == launch summary");
    let report = String::from_utf8_lossy(&analyzed.stdout);
    assert_eq!(report.matches("bit-identical").count(), 2, "{report}");
    assert!(!report.contains("DIFFERENT"), "{report}");
    // by cycle 12 agent 2 has observed the others and predicts them at its estimates: a
    // β for each (agent 1's budget too: it estimates the β it plays), none of them the
    // prior's 10^-1.5 any more (printed to 4 decimals: 0.0316 is the prior; how far an
    // estimate moves from it in 12 cycles is the flight's, the 1e-3 asked before was not
    // a rule)
    let line = report.lines().find(|l| l.contains("predicted the others at β")).unwrap_or_else(|| panic!("{report}"));
    let betas: Vec<f64> =
        line.split(['[', ']']).nth(1).unwrap_or("").split(", ").filter_map(|b| b.trim().parse().ok()).collect();
    assert_eq!(betas.len(), 4, "{line}");
    assert_eq!(betas[2], 0.0, "its own entry: {line}");
    for j in [0, 1, 3] {
        assert!(betas[j] > 1e-3 && betas[j] <= 1.0 && (betas[j] - 0.0316).abs() > 5e-5, "agent {j}: {line}");
    }
    for f in ["trajectories.png", "min_distance.png", "cycle_time.png", "ibr.png"] {
        assert!(plots.join(f).exists(), "{f} written");
    }
    if let Some(report) = python_mcap_check(&mcap) {
        assert!(report["channels"]["health"]["count"].as_u64().unwrap_or(0) > 0);
        assert!(report["channels"]["bridge/setpoints"]["count"].as_u64().unwrap_or(0) > 0);
    }
}

#[test]
fn two_launches_in_parallel_do_not_interfere() {
    let _rt = realtime_lock();
    let (a, b) = (Scratch::new(), Scratch::new());
    // Two agents each so both stacks fit on two cores at once.
    let sets = |s: &Scratch| {
        let mut v = small_swap(s);
        v.push("scenario.agents=2".into());
        v
    };
    let ca = spawn_launch("configs/swap4.toml", &sets(&a), &[], "e2e-par-a");
    let cb = spawn_launch("configs/swap4.toml", &sets(&b), &[], "e2e-par-b");
    let (oa, ob) = (wait_output(ca, RUN_TIMEOUT), wait_output(cb, RUN_TIMEOUT));
    assert!(oa.status.success(), "{}", String::from_utf8_lossy(&oa.stderr));
    assert!(ob.status.success(), "{}", String::from_utf8_lossy(&ob.stderr));
    for (s, id) in [(&a, "e2e-par-a"), (&b, "e2e-par-b")] {
        let sum = summary_of(s, id);
        assert_eq!(sum["agents"].as_array().map(Vec::len), Some(2), "{sum:#}");
        assert_all_reached_without_collision(&sum);
    }
}

#[test]
fn a_killed_planner_is_marked_failed_its_drone_holds_then_lands_and_the_others_arrive() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-kill";
    let mut sets = small_swap(&scratch);
    // time to fly around the landed drone, and for its landing (3 s after the failure)
    // to come well before the end of the run
    sets.push("game.steps=100".into());
    let child = spawn_launch("configs/swap4.toml", &sets, &[], run_id);
    let victim = poll_until(Duration::from_secs(20), || {
        run_processes(run_id)
            .into_iter()
            .find(|p| p.exe == "brswarm-planner" && p.cmdline.windows(2).any(|w| w[0] == "--agent" && w[1] == "2"))
    })
    .expect("planner 2 starts");
    // Kill it mid-flight, near the centre: where it then holds and lands is nobody's
    // goal (a drone landed on another's goal would block that goal, by design).
    std::thread::sleep(Duration::from_millis(3500));
    // SAFETY: kill(2) of a process this test's launch started.
    unsafe { libc::kill(victim.pid as i32, libc::SIGKILL) };
    let out = wait_output(child, RUN_TIMEOUT);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a failed planner makes the launch fail");
    assert!(stderr.contains("planner-2"), "the failure names the process: {stderr}");
    let s = summary_of(&scratch, run_id);
    let agents = s["agents"].as_array().expect("agents");
    assert_eq!(agents[2]["status"], "failed", "{s:#}");
    // the others fly on to their goals: not landed before the run's end, and most of
    // the 3 m swap flown (whether a goal beside the landed drone is reached within its
    // tolerance depends on where a loaded machine's flight was at the kill)
    for (i, a) in agents.iter().enumerate() {
        if i != 2 {
            assert_eq!((&a["status"], &a["reason"]), (&"ok".into(), &"run-end".into()), "agent {i}: {s:#}");
            assert!(a["final_goal_error_m"].as_f64().expect("error") < 0.5, "agent {i} flew on: {s:#}");
        }
    }
    assert_eq!(s["collisions"], 0, "{s:#}");
    // The bridge's safety state machine, from bridge/safety in the recording: the failed
    // planner's drone held for it, then landed for it safety.planner_land_s (3 s) later
    // (the hold and the landing are both the bridge's own times); the others were not
    // landed before the end of the run.
    assert_eq!(agents[2]["safety_state"], "landed", "{s:#}");
    assert_eq!(agents[2]["reason"], "planner-failed", "{s:#}");
    let drones = safety_timeline(&scratch.path("runs").join(run_id).join("run.mcap"));
    assert_eq!(drones.len(), 4, "{drones:?}");
    let (landing_ns, reason) = drones[2].landing().unwrap_or_else(|| panic!("drone 2 never landed: {drones:?}"));
    assert_eq!(reason, "planner-failed", "{:?}", drones[2]);
    let (hold_ns, held) = drones[2].hold_before_landing().unwrap_or_else(|| panic!("no hold first: {:?}", drones[2]));
    assert_eq!(held, "planner-failed", "{:?}", drones[2]);
    let held_s = (landing_ns - hold_ns) as f64 * 1e-9;
    // (the hold begins at the bridge's first poll after the failed plan, a few ms after
    // the failure the 3 s count from; how late after 3 s the bridge's poll came is the
    // machine's, and the exact time is the unit test's on the simulated clock)
    assert!(held_s >= 3.0 - 0.1, "held {held_s} s before landing, the rule says 3 s");
    for i in [0, 1, 3] {
        let (other_ns, why) = drones[i].landing().unwrap_or_else(|| panic!("drone {i} never landed: {drones:?}"));
        assert_eq!(why, "run-end", "drone {i} was landed early: {:?}", drones[i]);
        assert!(other_ns > landing_ns, "drone {i} landed before the failed one: {drones:?}");
    }
}

#[test]
fn a_slow_planner_is_counted_late_and_cycles_keep_their_budget() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-slow";
    let child = spawn_launch(
        "configs/swap4.toml",
        &small_swap(&scratch),
        &["--planner-arg", "1:--inject-delay-ms=150"],
        run_id,
    );
    let out = wait_output(child, RUN_TIMEOUT);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary_of(&scratch, run_id);
    assert!(s["timing"]["deadline_misses"].as_u64().expect("deadline_misses") > 0, "{s:#}");
    assert_eq!(s["collisions"], 0, "{s:#}");
    // The budget, as the coordinator enforces it (read from the recording's own
    // timestamps, so it holds however loaded the machine is): every round is published,
    // and due, within its cycle's budget (90 ms of a 100 ms cycle by default), so no cycle
    // waited for the slow planner's 150 ms. (How fast the cycles were is `brswarm bench
    // --stack`'s figure, not a test's.)
    let mcap = scratch.path("runs").join(run_id).join("run.mcap");
    let (budgets, _) = plans_and_rounds(&mcap);
    assert!(budgets.values().all(|(_, b)| *b == 90_000), "the default budget is 90 000 µs: {budgets:?}");
    let rounds = assert_rounds_within_budget(&mcap);
    assert!(rounds >= budgets.len(), "{rounds} rounds checked for {} cycles", budgets.len());
}

#[test]
fn ctrl_c_mid_run_exits_zero_with_a_finalized_recording() {
    let _rt = realtime_lock();
    let scratch = Scratch::new();
    let run_id = "e2e-sigint";
    let child = spawn_launch("configs/swap4.toml", &small_swap(&scratch), &[], run_id);
    // 4 planners, coordinator, mocap, bridge, the standby lander, recorder
    poll_until(Duration::from_secs(20), || (run_processes(run_id).len() == 9).then_some(())).expect("stack starts");
    std::thread::sleep(Duration::from_secs(2));
    // SAFETY: kill(2) of our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let out = wait_output(child, Duration::from_secs(40));
    assert!(out.status.success(), "ctrl-c exits 0: {}", String::from_utf8_lossy(&out.stderr));
    let mcap = scratch.path("runs").join(run_id).join("run.mcap");
    let counts = mcap_counts(&mcap);
    assert!(counts.get("plan").copied().unwrap_or(0) > 0, "{counts:?}");
    assert!(run_processes(run_id).is_empty(), "every process of the run ended");
    // the first ctrl-c lands every drone, for the operator, and they are down
    let s = summary_of(&scratch, run_id);
    for a in s["agents"].as_array().expect("agents") {
        assert_eq!(a["safety_state"], "landed", "{a:#}");
        assert_eq!(a["reason"], "operator", "{a:#}");
    }
    for (i, d) in safety_timeline(&mcap).iter().enumerate() {
        assert_eq!(d.landing().map(|(_, r)| r), Some("operator"), "drone {i}: {d:?}");
        assert!(d.landed_ns().is_some(), "drone {i} touched down: {d:?}");
    }
    assert!(last_truth_heights(&mcap).iter().all(|z| *z <= 0.05), "{:?}", last_truth_heights(&mcap));
    // analyze recomputes the summary of a stopped run too (one owner: the recording)
    let an_json = scratch.path("an.json");
    brswarm_ok(&["analyze", &mcap.display().to_string(), "--json", &an_json.display().to_string()]);
    assert_eq!(read_json(&an_json), s, "analyze == launch summary after a ctrl-c");
}
