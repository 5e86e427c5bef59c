//! The bus against real iceoryx2: round trips, isolation, buffer sizing, WaitSet, dead nodes.

use core::time::Duration;
use std::process::Command as Process;

use crate::test_support as s;
use crate::*;

const WAIT: Duration = Duration::from_secs(2);

fn round_trip<T: Payload + PartialEq>(topic: Topic<T>, sample: T) {
    let run_id = s::TestRun::new("round-trip");
    let publishing = Bus::open(&run_id, "publishing-process").expect("bus opens");
    let subscribing = Bus::open(&run_id, "subscribing-process").expect("bus opens");
    let subscriber = subscribing.subscriber(topic).expect("subscriber");
    let publisher = publishing.publisher(topic).expect("publisher");
    assert_eq!(publisher.subscriber_count(), 1);
    assert_eq!(subscriber.publisher_count(), 1);

    assert_eq!(publisher.publish(&sample).expect("publish"), 1);
    let received = subscriber.wait(WAIT).expect("wait");
    assert_eq!(received, vec![sample], "{}", topic.service_name());
    assert!(subscriber.try_receive().expect("receive").is_none());
}

#[test]
fn every_topic_round_trips() {
    round_trip(topic::SIM_TRUTH, s::sim_truth(1));
    round_trip(topic::MOCAP_STATE, s::mocap_state(2));
    round_trip(topic::IBR_ROUND, s::ibr_round(3));
    round_trip(topic::IBR_STRATEGY, s::ibr_strategy(4));
    round_trip(topic::PLAN, s::plan(5));
    round_trip(topic::BRIDGE_SETPOINTS, s::bridge_setpoints(6));
    round_trip(topic::HEALTH, s::health(7));
    round_trip(topic::CONTROL, s::control(8));
}

#[test]
fn header_is_stamped_with_the_run_and_a_shared_clock() {
    let run_id = s::TestRun::new("header");
    let bus = Bus::open(&run_id, "stamper").expect("bus opens");
    let before = monotonic_ns();
    let h = bus.header(42);
    assert_eq!(h.run_id, run_id_hash(&run_id));
    assert_eq!(h.cycle, 42);
    assert!(h.mono_ns >= before && h.mono_ns <= monotonic_ns());
    assert!(h.wall_ns > 1_600_000_000_000_000_000, "wall clock after 2020");
}

#[test]
fn two_runs_do_not_see_each_other() {
    let run_a = s::TestRun::new("isolation-a");
    let run_b = s::TestRun::new("isolation-b");
    let a = Bus::open(&run_a, "process-of-a").expect("bus a");
    let b = Bus::open(&run_b, "process-of-b").expect("bus b");
    let sub_a = a.subscriber(topic::PLAN).expect("sub a");
    let sub_b = b.subscriber(topic::PLAN).expect("sub b");
    let pub_a = a.publisher(topic::PLAN).expect("pub a");

    assert_eq!(pub_a.subscriber_count(), 1, "only run a's subscriber");
    assert_eq!(sub_b.publisher_count(), 0, "run b has no publisher");
    assert_eq!(pub_a.publish(&s::plan(1)).expect("publish"), 1);
    assert_eq!(sub_a.wait(WAIT).expect("wait a").len(), 1);
    assert!(sub_b.wait(Duration::from_millis(100)).expect("wait b").is_empty());

    let names_a: Vec<String> = a.nodes().expect("nodes a").into_iter().map(|n| n.name).collect();
    assert_eq!(names_a, vec!["process-of-a".to_owned()]);
}

fn buffer_holds_64<T: Payload + PartialEq>(topic: Topic<T>, make: fn(u64) -> T) {
    let run_id = s::TestRun::new("buffer");
    let bus = Bus::open(&run_id, "buffer-test").expect("bus opens");
    let subscriber = bus.subscriber(topic).expect("subscriber");
    let publisher = bus.publisher(topic).expect("publisher");
    for cycle in 0..64 {
        assert_eq!(publisher.publish(&make(cycle)).expect("publish"), 1);
    }
    let got = subscriber.drain().expect("drain");
    let cycles: Vec<u64> = got.iter().map(|m| m.header().cycle).collect();
    assert_eq!(cycles, (0..64).collect::<Vec<_>>(), "{}", topic.service_name());
    assert_eq!(got[17], make(17));

    // Safe overflow: the 65th unread sample replaces the oldest, the publisher never blocks.
    for cycle in 100..165 {
        publisher.publish(&make(cycle)).expect("publish");
    }
    let cycles: Vec<u64> = subscriber.drain().expect("drain").iter().map(|m| m.header().cycle).collect();
    assert_eq!(cycles, (101..165).collect::<Vec<_>>());
}

#[test]
fn sixty_four_unread_samples_are_not_lost() {
    buffer_holds_64(topic::IBR_STRATEGY, s::ibr_strategy);
    buffer_holds_64(topic::IBR_ROUND, s::ibr_round);
    buffer_holds_64(topic::MOCAP_STATE, s::mocap_state);
    buffer_holds_64(topic::HEALTH, s::health);
}

#[test]
fn every_planner_can_publish_strategies_to_every_reader() {
    let run_id = s::TestRun::new("fan-in");
    let coordinator = Bus::open(&run_id, "coordinator").expect("bus");
    let recorder = Bus::open(&run_id, "recorder").expect("bus");
    let from_planners = coordinator.subscriber(topic::IBR_STRATEGY).expect("sub");
    let recorded = recorder.subscriber(topic::IBR_STRATEGY).expect("sub");
    let planners: Vec<Bus> =
        (0..MAX_AGENTS).map(|i| Bus::open(&run_id, &format!("planner-{i}")).expect("bus")).collect();
    let publishers: Vec<_> = planners.iter().map(|b| b.publisher(topic::IBR_STRATEGY).expect("pub")).collect();
    for (i, p) in publishers.iter().enumerate() {
        let strategy = IbrStrategy { agent: i as u32, ..s::ibr_strategy(9) };
        assert_eq!(p.publish(&strategy).expect("publish"), 2);
    }
    let mut agents: Vec<u32> = from_planners.drain().expect("drain").iter().map(|m| m.agent).collect();
    agents.sort_unstable();
    assert_eq!(agents, (0..MAX_AGENTS as u32).collect::<Vec<_>>());
    assert_eq!(recorded.drain().expect("drain").len(), MAX_AGENTS);
    assert_eq!(coordinator.nodes().expect("nodes").len(), MAX_AGENTS + 2);
}

#[test]
fn waitset_wakes_for_the_right_subscriber_and_then_sleeps() {
    let run_id = s::TestRun::new("waitset");
    let bus = Bus::open(&run_id, "coordinator").expect("bus");
    let strategies = bus.subscriber(topic::IBR_STRATEGY).expect("sub");
    let health = bus.subscriber(topic::HEALTH).expect("sub");
    let planner = Bus::open(&run_id, "planner-0").expect("bus");
    let publisher = planner.publisher(topic::IBR_STRATEGY).expect("pub");

    let waitset = bus.waitset().expect("waitset");
    let strategy_guard = strategies.attach(&waitset).expect("attach");
    let health_guard = health.attach(&waitset).expect("attach");

    publisher.publish(&s::ibr_strategy(1)).expect("publish");
    let mut got = Vec::new();
    let mut health_woke = false;
    waitset
        .wait_and_process_once_with_timeout(
            |id| {
                if id.has_event_from(&strategy_guard) {
                    strategies.drain_into(&mut got).expect("drain");
                }
                if id.has_event_from(&health_guard) {
                    health_woke = true;
                }
                iceoryx2::prelude::CallbackProgression::Continue
            },
            WAIT,
        )
        .expect("wait");
    assert_eq!(got.len(), 1);
    assert!(!health_woke);

    // Everything was consumed: the next wait sleeps for its whole timeout.
    let mut calls = 0;
    let start = std::time::Instant::now();
    waitset
        .wait_and_process_once_with_timeout(
            |_| {
                calls += 1;
                iceoryx2::prelude::CallbackProgression::Continue
            },
            Duration::from_millis(50),
        )
        .expect("wait");
    assert_eq!(calls, 0);
    assert!(start.elapsed() >= Duration::from_millis(45));
}

#[test]
fn wait_times_out_without_samples() {
    let run_id = s::TestRun::new("timeout");
    let bus = Bus::open(&run_id, "lonely").expect("bus");
    let subscriber = bus.subscriber(topic::PLAN).expect("sub");
    let start = std::time::Instant::now();
    assert!(subscriber.wait(Duration::from_millis(30)).expect("wait").is_empty());
    assert!(start.elapsed() >= Duration::from_millis(29));
}

#[test]
fn control_keeps_its_last_command_for_late_joiners() {
    let run_id = s::TestRun::new("latched");
    let launcher = Bus::open(&run_id, "launcher").expect("bus");
    let publisher = launcher.publisher(topic::CONTROL).expect("pub");
    publisher.publish(&Control::new(launcher.header(0), 1, Command::Start)).expect("publish");
    let late = Bus::open(&run_id, "late-planner").expect("bus");
    let subscriber = late.subscriber(topic::CONTROL).expect("sub");
    // Without a new publish, history reaches the late joiner when the publisher updates
    // its connections.
    assert!(subscriber.wait(Duration::from_millis(20)).expect("wait").is_empty());
    publisher.deliver_history().expect("deliver history");
    let got = subscriber.wait(WAIT).expect("wait");
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].command(), Ok(Command::Start));
}

#[test]
fn threadsafe_ports_cross_threads() {
    let run_id = s::TestRun::new("threadsafe");
    let bus = ThreadsafeBus::open(&run_id, "recorder").expect("bus");
    let subscriber = bus.subscriber(topic::HEALTH).expect("sub");
    let publisher = bus.publisher(topic::HEALTH).expect("pub");
    let reader = std::thread::spawn(move || subscriber.wait(WAIT).expect("wait"));
    std::thread::sleep(Duration::from_millis(20));
    publisher.publish(&s::health(3)).expect("publish");
    let got = reader.join().expect("reader thread");
    assert_eq!(got, vec![s::health(3)]);
}

#[test]
fn bad_names_are_reported() {
    assert!(matches!(Bus::open("", "x"), Err(BusError::EmptyRunId)));
    let long = "p".repeat(200);
    let err = Bus::open(&s::TestRun::new("names"), &long).unwrap_err();
    assert!(matches!(err, BusError::InvalidProcessName { .. }), "{err}");
    assert!(err.to_string().contains("not a valid iceoryx2 node name"));
}

const CHILD_RUN_ENV: &str = "BRSWARM_MSGS_DYING_CHILD_RUN";

/// Child side of `dead_publisher_is_detected_and_cleaned_up`: publish, then die by SIGKILL.
#[test]
#[ignore = "helper: run in a child process by dead_publisher_is_detected_and_cleaned_up"]
fn child_publisher_that_dies() {
    let Ok(run_id) = std::env::var(CHILD_RUN_ENV) else {
        return;
    };
    let bus = Bus::open(&run_id, "dying-planner").expect("bus");
    let publisher = bus.publisher(topic::IBR_STRATEGY).expect("pub");
    publisher.publish(&s::ibr_strategy(1)).expect("publish");
    // SAFETY: kill(2) on our own pid with SIGKILL; nothing after it runs.
    unsafe {
        libc::kill(libc::getpid(), libc::SIGKILL);
    }
    unreachable!("SIGKILL ends the process");
}

#[test]
fn dead_publisher_is_detected_and_cleaned_up() {
    let run_id = s::TestRun::new("dead-node");
    let bus = Bus::open(&run_id, "coordinator").expect("bus");
    let strategies = bus.subscriber(topic::IBR_STRATEGY).expect("sub");

    let status = Process::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", "bus::tests::child_publisher_that_dies", "--ignored", "--nocapture"])
        .env(CHILD_RUN_ENV, &*run_id)
        .status()
        .expect("child runs");
    assert!(!status.success(), "the child kills itself");

    // Its sample is still readable: it lives in shared memory, not in the dead process.
    assert_eq!(strategies.wait(WAIT).expect("wait").len(), 1);

    let nodes = bus.nodes().expect("nodes");
    let dying = nodes.iter().find(|n| n.name == "dying-planner").expect("the dead node is listed");
    assert_eq!(dying.liveness, NodeLiveness::Dead);
    assert!(dying.pid.is_some());
    assert!(nodes.iter().any(|n| n.is_self && n.liveness == NodeLiveness::Alive));

    let dead = bus.cleanup_dead_nodes().expect("cleanup");
    assert_eq!(dead.len(), 1);
    assert_eq!(dead[0].name, "dying-planner");

    // Cleaning up the dead publisher's notifier woke the subscriber with the dead event.
    let start = std::time::Instant::now();
    assert!(strategies.wait(WAIT).expect("wait").is_empty());
    assert!(start.elapsed() < WAIT / 2, "the dead event ends the wait early");
    assert_eq!(strategies.take_dead_publisher_events(), 1);
    assert_eq!(strategies.publisher_count(), 0);
    assert_eq!(bus.nodes().expect("nodes").len(), 1);
}

fn prefix_files_in_dev_shm(run_id: &str) -> usize {
    let prefix = iceoryx_prefix(run_id);
    std::fs::read_dir("/dev/shm")
        .map(|dir| dir.filter_map(Result::ok).filter(|e| e.file_name().to_string_lossy().starts_with(&prefix)).count())
        .unwrap_or(0)
}

#[test]
fn leftovers_are_removed_only_after_the_last_process() {
    let run_id = s::TestRun::new("leftovers");
    {
        let bus = Bus::open(&run_id, "only-process").expect("bus");
        let _publisher = bus.publisher(topic::HEALTH).expect("pub");
        assert!(!Bus::remove_run_leftovers(&run_id).expect("check"));
        assert!(prefix_files_in_dev_shm(&run_id) > 0);
    }
    assert!(Bus::remove_run_leftovers(&run_id).expect("remove"));
    assert_eq!(prefix_files_in_dev_shm(&run_id), 0, "nothing left in /dev/shm");
    // The run can be joined again afterwards.
    let bus = Bus::open(&run_id, "second-life").expect("bus");
    assert_eq!(bus.nodes().expect("nodes").len(), 1);
}

#[test]
fn a_watcher_leaves_dead_nodes_to_the_run() {
    let run_id = s::TestRun::new("watcher-dead-node");
    let status = Process::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", "bus::tests::child_publisher_that_dies", "--ignored", "--nocapture"])
        .env(CHILD_RUN_ENV, &*run_id)
        .status()
        .expect("child runs");
    assert!(!status.success(), "the child kills itself");
    let dead_of =
        |bus: &Bus| bus.nodes().expect("nodes").into_iter().filter(|n| n.liveness == NodeLiveness::Dead).count();

    // A watcher joins and subscribes where the dead planner published: it cleans nothing.
    let top = Bus::observe(&run_id, "top").expect("watcher bus");
    let strategies = top.subscriber(topic::IBR_STRATEGY).expect("sub");
    let _health = top.subscriber(topic::HEALTH).expect("sub");
    assert_eq!(dead_of(&top), 1, "the dead node is still there for the coordinator to find");
    assert_eq!(strategies.publisher_count(), 1, "its publisher too");
    drop((strategies, _health, top));

    // A process of the run joins (the default): it removes the dead node.
    let coordinator = Bus::open(&run_id, "coordinator").expect("bus");
    assert_eq!(dead_of(&coordinator), 0, "a normal node cleans up on creation");
}

#[test]
fn every_process_and_two_watchers_fit_health_and_control_at_max_agents() {
    let run_id = s::TestRun::new("slots");
    // The processes of a run at MAX_AGENTS (docs in TopicLimits): each beats on `health`
    // and reads `control`; the launcher, chaos and two watchers read `health`.
    let mut publishing: Vec<String> = (0..MAX_AGENTS).map(|i| format!("planner-{i}")).collect();
    publishing.extend(["coordinator", "mocap", "bridge", "bridge-lander", "recorder"].map(String::from));
    let services: Vec<Bus> = publishing.iter().map(|n| Bus::open(&run_id, n).expect("bus")).collect();
    let beats: Vec<_> = services.iter().map(|b| b.publisher(topic::HEALTH).expect("health publisher")).collect();
    let controls: Vec<_> = services.iter().map(|b| b.subscriber(topic::CONTROL).expect("control subscriber")).collect();
    let launcher = Bus::open(&run_id, "launcher").expect("bus");
    let chaos = Bus::open(&run_id, "chaos").expect("bus");
    let top = Bus::observe(&run_id, "top").expect("bus");
    let monitor = Bus::observe(&run_id, "monitor").expect("bus");
    let readers: Vec<_> = [&services[MAX_AGENTS], &services[MAX_AGENTS + 4], &launcher, &chaos, &top, &monitor]
        .iter()
        .map(|b| b.subscriber(topic::HEALTH).expect("health subscriber"))
        .collect();
    let command = launcher.publisher(topic::CONTROL).expect("control publisher");
    let _tool = chaos.publisher(topic::CONTROL).expect("a second control publisher");
    for (i, beat) in beats.iter().enumerate() {
        let h = Health { pid: i as u32, ..s::health(1) };
        assert_eq!(beat.publish(&h).expect("publish"), readers.len(), "every reader gets heartbeat {i}");
    }
    for r in &readers {
        assert_eq!(r.drain().expect("drain").len(), publishing.len());
    }
    assert_eq!(command.publish(&Control::new(launcher.header(0), 1, Command::Land)).expect("publish"), controls.len());
    for c in &controls {
        assert_eq!(c.drain().expect("drain").len(), 1);
    }
}
