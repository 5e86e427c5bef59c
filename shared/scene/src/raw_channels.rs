//! The raw channels of a run's recording: one per service, with its schema and expected rate.

use brswarm_config::{BridgeBackend, RunConfig};
use brswarm_msgs::{
    BridgeSetpoints, Control, Health, IbrRound, IbrStrategy, MocapState, Plan, SafetyReport, SimTruth, TopicId,
};
use brswarm_record::ChannelSpec;

/// Heartbeats per second of one process (`brswarm_service::HEARTBEAT_PERIOD` = 200 ms).
const HEARTBEATS_HZ: f64 = 5.0;

/// Processes besides the planners that beat on `health`: launcher, mocap, bridge,
/// coordinator, recorder.
const OTHER_PROCESSES: usize = 5;

/// The MCAP channel of service `topic`: topic = the iceoryx2 service name, schema = the
/// payload's postcard-schema, named `brswarm::<Type>` (the iceoryx2 type name), channel metadata `expected_rate_hz`
/// ([`expected_rate_hz`]), `publisher` and `loss_detection`.
///
/// ```
/// use brswarm_msgs::TopicId;
/// let spec = brswarm_scene::channel_spec(TopicId::IbrRound, &brswarm_config::RunConfig::default());
/// assert_eq!((spec.topic.as_str(), spec.schema_name.as_str()), ("ibr/round", "brswarm::IbrRound"));
/// assert_eq!(spec.metadata["loss_detection"], "iteration gaps within a cycle");
/// ```
pub fn channel_spec(topic: TopicId, config: &RunConfig) -> ChannelSpec {
    let name = topic.service_name();
    let spec = match topic {
        TopicId::SimTruth => ChannelSpec::of::<SimTruth>(name),
        TopicId::MocapState => ChannelSpec::of::<MocapState>(name),
        TopicId::IbrRound => ChannelSpec::of::<IbrRound>(name),
        TopicId::IbrStrategy => ChannelSpec::of::<IbrStrategy>(name),
        TopicId::Plan => ChannelSpec::of::<Plan>(name),
        TopicId::BridgeSetpoints => ChannelSpec::of::<BridgeSetpoints>(name),
        TopicId::BridgeSafety => ChannelSpec::of::<SafetyReport>(name),
        TopicId::Health => ChannelSpec::of::<Health>(name),
        TopicId::Control => ChannelSpec::of::<Control>(name),
    };
    let (publisher, loss_detection) = describe(topic);
    let schema_name = format!("brswarm::{}", spec.schema_name);
    spec.with_schema_name(&schema_name)
        .with_metadata("expected_rate_hz", &format!("{}", expected_rate_hz(topic, config)))
        .with_metadata("publisher", publisher)
        .with_metadata("loss_detection", loss_detection)
}

/// Who publishes `topic` and how the recorder detects its losses.
fn describe(topic: TopicId) -> (&'static str, &'static str) {
    match topic {
        TopicId::SimTruth => ("bridge (sim backend)", "step gaps"),
        TopicId::MocapState => ("mocap", "none (frames may skip)"),
        TopicId::IbrRound => ("coordinator", "iteration gaps within a cycle"),
        TopicId::IbrStrategy => ("planner i", "none (not every agent answers every round)"),
        TopicId::Plan => ("coordinator", "none"),
        TopicId::BridgeSetpoints => ("bridge", "seq gaps"),
        TopicId::BridgeSafety => ("bridge", "seq gaps"),
        TopicId::Health => ("every process", "heartbeat gaps per pid"),
        TopicId::Control => ("launcher", "seq gaps"),
    }
}

/// Messages per second `topic` should carry with `config` (an estimate for the docs and for
/// post-mortem checks; 0 = event-driven).
///
/// `ibr/round`: one round per IBR iteration (`jacobi`), or one per agent per iteration
/// (`gauss-seidel`, agents answer one at a time); `ibr/strategy`: one per agent per iteration.
///
/// ```
/// use brswarm_msgs::TopicId;
/// use brswarm_scene::expected_rate_hz;
/// // 6 agents, 10 Hz, 10 iterations
/// let c = brswarm_config::RunConfig::from_toml_str("[game]\nibr_order = \"jacobi\"\n", "inline").unwrap();
/// assert_eq!(expected_rate_hz(TopicId::IbrRound, &c), 100.0);
/// assert_eq!(expected_rate_hz(TopicId::IbrStrategy, &c), 600.0);
/// assert_eq!(expected_rate_hz(TopicId::Plan, &c), 10.0);
/// assert_eq!(expected_rate_hz(TopicId::Control, &c), 0.0);
/// ```
pub fn expected_rate_hz(topic: TopicId, config: &RunConfig) -> f64 {
    let agents = config.agent_count() as f64;
    let cycle_hz = config.coordinator.cycle_hz;
    let iterations = config.game.ibr_iterations as f64;
    match topic {
        TopicId::SimTruth => {
            if config.bridge.backend == BridgeBackend::Sim {
                config.bridge.sim_rate_hz
            } else {
                0.0
            }
        }
        TopicId::MocapState => config.mocap.rate_hz,
        TopicId::IbrRound => {
            let per_iteration = if config.game.ibr_order.as_str() == "gauss-seidel" { agents } else { 1.0 };
            cycle_hz * iterations * per_iteration
        }
        TopicId::IbrStrategy => cycle_hz * iterations * agents,
        TopicId::Plan => cycle_hz,
        TopicId::BridgeSetpoints => config.bridge.setpoint_hz,
        TopicId::BridgeSafety => HEARTBEATS_HZ,
        TopicId::Health => HEARTBEATS_HZ * (agents + OTHER_PROCESSES as f64),
        TopicId::Control => 0.0,
    }
}
