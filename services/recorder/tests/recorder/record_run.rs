//! The recorder in-process against a real iceoryx2 bus: every sample of every topic ends up
//! in the file, decodable without the types; losses are counted.

use std::sync::Arc;

use crate::common::*;
use brswarm_config::RunConfig;
use brswarm_msgs::{Bus, Command, Control, Payload, Publisher, TopicId, topic};
use brswarm_record::Recording;
use brswarm_recorder::{RecorderArgs, RecorderOutcome, RecorderProgress, StopCause};

/// Starts the recorder of `run` on its own thread (its iceoryx2 ports never leave it) and
/// waits until it subscribed to everything.
fn start(run: &TestRun) -> (std::thread::JoinHandle<RecorderOutcome>, Arc<RecorderProgress>) {
    let args = RecorderArgs::new(&run.id, run.config(), run.output());
    let progress = Arc::new(RecorderProgress::default());
    let shared = progress.clone();
    let thread = std::thread::spawn(move || brswarm_recorder::run_with_progress(&args, shared).expect("recorder runs"));
    wait_for("the recorder to subscribe", || progress.is_ready());
    (thread, progress)
}

/// Sends a stop command. The publisher must outlive the recorder's read: iceoryx2 drops the
/// samples of a publisher that is gone.
fn stop(bus: &Bus, control: &Publisher<Control>, seq: u64) {
    assert_eq!(
        control.publish(&Control::new(bus.header(0), seq, Command::Stop)).expect("stop"),
        2,
        "recorder + its context"
    );
}

/// Publishes `make(i)` for `range` on `publisher`.
fn publish<T: Payload>(publisher: &Publisher<T>, range: std::ops::Range<u64>, make: impl Fn(u64) -> T) {
    for i in range {
        assert_eq!(publisher.publish(&make(i)).expect("publish"), 1, "the recorder subscribed");
    }
}

#[test]
fn every_sample_of_every_topic_is_recorded_and_decodes_without_the_types() {
    const N: u64 = 200;
    const BURST: u64 = 25;
    let run = TestRun::new("all");
    let (recorder, progress) = start(&run);
    let id = run.id.clone();
    let bus = Bus::open(&run.id, "publisher").expect("bus");
    let sim = bus.publisher(topic::SIM_TRUTH).expect("pub");
    let mocap = bus.publisher(topic::MOCAP_STATE).expect("pub");
    let rounds = bus.publisher(topic::IBR_ROUND).expect("pub");
    let strategies = bus.publisher(topic::IBR_STRATEGY).expect("pub");
    let plans = bus.publisher(topic::PLAN).expect("pub");
    let setpoints = bus.publisher(topic::BRIDGE_SETPOINTS).expect("pub");
    let control = bus.publisher(topic::CONTROL).expect("pub");
    control.publish(&Control::new(bus.header(0), 1, Command::Start)).expect("start");

    // Bursts smaller than the 64-sample buffers: nothing may be lost.
    let mut published = 1;
    for burst in 0..N / BURST {
        let range = burst * BURST..(burst + 1) * BURST;
        publish(&sim, range.clone(), |i| sim_truth(&id, i));
        publish(&mocap, range.clone(), |i| mocap_state(&id, i));
        publish(&rounds, range.clone(), |i| ibr_round(&id, i));
        publish(&strategies, range.clone(), |i| ibr_strategy(&id, i));
        publish(&plans, range.clone(), |i| plan(&id, i));
        publish(&setpoints, range, |i| bridge_setpoints(&id, i));
        published += 6 * BURST;
        wait_for("the recorder to catch up", || progress.received() >= published);
    }
    control.publish(&Control::new(bus.header(0), 2, Command::Stop)).expect("stop");
    let outcome = recorder.join().expect("recorder thread");

    assert_eq!(outcome.stop, StopCause::ControlStop);
    assert_eq!(outcome.output, run.output());
    for t in [
        TopicId::SimTruth,
        TopicId::MocapState,
        TopicId::IbrRound,
        TopicId::IbrStrategy,
        TopicId::Plan,
        TopicId::BridgeSetpoints,
    ] {
        let c = outcome.stats.channel(t.service_name()).expect("every topic is a channel");
        assert_eq!((c.messages, c.dropped), (N, 0), "{t}");
    }
    assert_eq!(outcome.stats.channel("control").unwrap().messages, 2);
    assert!(outcome.stats.channel("health").unwrap().messages >= 1, "the recorder's own heartbeat");
    assert_eq!(outcome.stats.dropped_total(), 0);
    assert_eq!(outcome.stats.extra["stop_reason"], "control-stop");

    let recording = Recording::open(run.output()).expect("a finished file");
    assert_eq!(recording.channels().count(), TopicId::ALL.len() + brswarm_scene::SceneTopic::ALL.len());
    for t in brswarm_scene::SceneTopic::ALL {
        let c = recording.channel(t.topic()).expect("Foxglove channel");
        assert!(c.schema_name.starts_with("foxglove.") || c.message_encoding == "json", "{}", c.schema_name);
    }
    for t in TopicId::ALL {
        let c = recording.channel(t.service_name()).expect("channel");
        assert_eq!((c.message_encoding.as_str(), c.schema_encoding.as_str()), ("postcard", "postcard-schema"));
        assert!(c.schema_name.starts_with("brswarm::"), "{}", c.schema_name);
        assert!(c.metadata.contains_key("expected_rate_hz"));
    }
    assert_eq!(recording.message_count("ibr/round"), N);
    assert_eq!(recording.recorder_stats().unwrap().unwrap(), outcome.stats);

    let run_meta = recording.run_metadata().unwrap().expect("run metadata");
    assert_eq!((run_meta.run_id.as_str(), run_meta.seed), (run.id.as_str(), 11));
    let config = RunConfig::from_toml_str(&run_meta.config_toml, "metadata").expect("the recorded config parses");
    assert_eq!(config.agent_count(), 4);
    assert_eq!(run_meta.versions["brswarm-recorder"], env!("CARGO_PKG_VERSION"));
    assert!(run_meta.core_assignment.starts_with("planners on "), "{}", run_meta.core_assignment);

    let mut last_log = 0;
    let (mut rounds_seen, mut strategies_seen) = (0, 0);
    for m in recording.decoded_messages() {
        let m = m.expect("decodes");
        assert!(m.log_time_ns >= last_log, "log-time order");
        last_log = m.log_time_ns;
        match m.topic.as_str() {
            "ibr/round" => {
                let want = ibr_round(&id, rounds_seen);
                assert_eq!(m.value, serde_json::to_value(want).unwrap());
                assert_eq!(m.publish_time_ns, want.header.wall_ns);
                rounds_seen += 1;
            }
            "ibr/strategy" => {
                let want = ibr_strategy(&id, strategies_seen);
                assert_eq!(m.value, serde_json::to_value(want).unwrap());
                assert!(m.value["log_z"].is_null(), "−∞ as serde_json writes it");
                strategies_seen += 1;
            }
            _ => {}
        }
    }
    assert_eq!((rounds_seen, strategies_seen), (N, N));
}

#[test]
fn sequence_gaps_are_counted_as_dropped() {
    let run = TestRun::new("gaps");
    let (recorder, progress) = start(&run);
    let id = run.id.clone();
    let bus = Bus::open(&run.id, "publisher").expect("bus");
    let sim = bus.publisher(topic::SIM_TRUTH).expect("pub");
    let rounds = bus.publisher(topic::IBR_ROUND).expect("pub");
    let control = bus.publisher(topic::CONTROL).expect("pub");
    for step in [0, 1, 2, 5, 6, 10] {
        sim.publish(&sim_truth(&id, step)).expect("publish"); // 3, 4, 7, 8, 9 never sent
    }
    for (cycle, iteration) in [(0, 0), (0, 1), (0, 3), (1, 0), (2, 2)] {
        let mut r = ibr_round(&id, 0);
        r.header.cycle = cycle;
        r.iteration = iteration;
        rounds.publish(&r).expect("publish"); // (0, 2), (2, 0), (2, 1) never sent
    }
    wait_for("the recorder to receive", || progress.received() >= 11);
    assert_eq!(progress.lost(), 8);
    stop(&bus, &control, 1);
    let outcome = recorder.join().expect("recorder thread");
    assert_eq!(outcome.stats.channel("sim/truth").unwrap().dropped, 5);
    assert_eq!(outcome.stats.channel("ibr/round").unwrap().dropped, 3);
    assert_eq!(outcome.stats.channel("sim/truth").unwrap().messages, 6);
    let recording = Recording::open(run.output()).unwrap();
    assert_eq!(recording.recorder_stats().unwrap().unwrap().dropped_total(), 8);
}

#[test]
fn an_existing_recording_is_not_overwritten() {
    let run = TestRun::new("exists");
    std::fs::create_dir_all(run.output().parent().unwrap()).unwrap();
    std::fs::write(run.output(), b"an older run").unwrap();
    let args = RecorderArgs::new(&run.id, run.config(), run.output());
    let err = std::thread::spawn(move || brswarm_recorder::run(&args).map(|_| ()))
        .join()
        .expect("thread")
        .expect_err("refused");
    assert!(err.to_string().contains("creating"), "{err}");
    assert_eq!(std::fs::read(run.output()).unwrap(), b"an older run");
}
