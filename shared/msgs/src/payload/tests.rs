//! Payload layout and serialisation: sizes, postcard round trips, type names, enums.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;

use crate::test_support as s;
use crate::*;

fn postcard_round_trip<T: Payload + PartialEq>(value: T) {
    let bytes = postcard::to_allocvec(&value).expect("payloads always serialise");
    let back: T = postcard::from_bytes(&bytes).expect("own bytes decode");
    assert_eq!(back, value, "{}", T::TOPIC.service_name());
}

#[test]
fn every_payload_round_trips_through_postcard() {
    postcard_round_trip(s::sim_truth(1));
    postcard_round_trip(s::mocap_state(2));
    postcard_round_trip(s::ibr_round(3));
    postcard_round_trip(s::ibr_strategy(4));
    postcard_round_trip(s::plan(5));
    postcard_round_trip(s::bridge_setpoints(6));
    postcard_round_trip(s::health(7));
    postcard_round_trip(s::control(8));
}

fn size_row<T: Payload>() -> (&'static str, usize, usize) {
    let zero_bytes = postcard::to_allocvec(&T::default()).expect("serialises").len();
    (T::TOPIC.service_name(), size_of::<T>(), zero_bytes)
}

#[test]
fn payload_sizes_stay_reasonable() {
    let rows = [
        size_row::<SimTruth>(),
        size_row::<MocapState>(),
        size_row::<IbrRound>(),
        size_row::<IbrStrategy>(),
        size_row::<Plan>(),
        size_row::<BridgeSetpoints>(),
        size_row::<Health>(),
        size_row::<Control>(),
    ];
    println!("{:<18} {:>10} {:>14}", "service", "shm bytes", "postcard(zero)");
    for (name, size, postcard) in rows {
        println!("{name:<18} {size:>10} {postcard:>14}");
    }
    // Bounds that keep a 64-sample buffer for 20 subscribers affordable.
    assert!(size_of::<IbrRound>() <= 56 * 1024);
    assert!(size_of::<Plan>() <= 56 * 1024);
    assert!(size_of::<IbrStrategy>() <= 4 * 1024);
    assert!(size_of::<SimTruth>() <= 1024);
    assert!(size_of::<MocapState>() <= 1536);
    assert!(size_of::<BridgeSetpoints>() <= 1536);
    assert!(size_of::<Health>() <= 192);
    assert!(size_of::<Control>() <= 64);
    // All payloads are 8-byte aligned (f64/u64 fields), never more.
    assert_eq!(align_of::<IbrRound>(), 8);
    assert_eq!(align_of::<Control>(), 8);
}

#[test]
fn type_names_are_stable_and_prefixed() {
    // SAFETY (of the calls): `type_name` is unsafe only because implementors must keep
    // names consistent across languages; reading it is harmless.
    let names = unsafe {
        [
            <SimTruth as ZeroCopySend>::type_name(),
            <MocapState as ZeroCopySend>::type_name(),
            <IbrRound as ZeroCopySend>::type_name(),
            <IbrStrategy as ZeroCopySend>::type_name(),
            <Plan as ZeroCopySend>::type_name(),
            <BridgeSetpoints as ZeroCopySend>::type_name(),
            <Health as ZeroCopySend>::type_name(),
            <Control as ZeroCopySend>::type_name(),
        ]
    };
    assert_eq!(
        names,
        [
            "brswarm::SimTruth",
            "brswarm::MocapState",
            "brswarm::IbrRound",
            "brswarm::IbrStrategy",
            "brswarm::Plan",
            "brswarm::BridgeSetpoints",
            "brswarm::Health",
            "brswarm::Control",
        ]
    );
}

#[test]
fn schemas_are_available_for_the_recorder() {
    assert_eq!(<IbrRound as Schema>::SCHEMA.name, "IbrRound");
    assert_eq!(<Health as Schema>::SCHEMA.name, "Health");
}

#[test]
fn topics_map_one_to_one_to_service_names() {
    let ids: Vec<TopicId> = TopicId::ALL.to_vec();
    let names: Vec<&str> = ids.iter().map(|t| t.service_name()).collect();
    assert_eq!(names, services::ALL);
    assert_eq!(SimTruth::TOPIC.id(), TopicId::SimTruth);
    assert_eq!(Control::TOPIC, topic::CONTROL);
    for id in TopicId::ALL {
        let l = id.limits();
        assert!(l.max_publishers >= MAX_AGENTS + 2, "{id}");
        assert!(l.max_subscribers >= MAX_AGENTS + 4, "{id}");
        assert!(l.subscriber_max_buffer_size >= 64, "{id}");
        assert!(l.subscriber_max_buffer_size >= l.history_size, "{id}");
    }
}

#[test]
fn u8_enums_round_trip_and_reject_unknown_values() {
    /// Every variant survives `u8` and back; every other `u8` is refused.
    fn round_trips<E>(all: &[E])
    where
        E: Copy + PartialEq + core::fmt::Debug + Into<u8> + TryFrom<u8, Error = UnknownVariant>,
    {
        let values: Vec<u8> = all.iter().map(|&v| v.into()).collect();
        for (&v, &byte) in all.iter().zip(&values) {
            assert_eq!(E::try_from(byte), Ok(v));
        }
        for byte in (0..=u8::MAX).filter(|b| !values.contains(b)) {
            assert_eq!(E::try_from(byte).map_err(|e| e.value), Err(byte));
        }
    }
    round_trips(StopReason::ALL);
    round_trips(AgentStatus::ALL);
    round_trips(ProcessKind::ALL);
    round_trips(Command::ALL);
    round_trips(SafetyState::ALL);
    round_trips(SafetyReason::ALL);
    let err = StopReason::try_from(200).unwrap_err();
    assert_eq!(err.to_string(), "200 is not a valid StopReason (a u8 payload field)");
    assert!(Control::ZERO.command().is_err(), "a zeroed Control is no command");
    assert_eq!(s::plan(0).stop_reason(), Ok(StopReason::BudgetExhausted));
    assert_eq!(s::plan(0).status(7), Ok(AgentStatus::Failed));
    assert_eq!(StopReason::BudgetExhausted.to_string(), "budget-exhausted");
}

#[test]
fn masks_and_messages() {
    let r = s::ibr_round(0);
    assert!(r.should_respond(2) && r.should_respond(MAX_AGENTS - 1));
    assert!(!r.should_respond(0) && !r.should_respond(40));
    let c = s::control(0);
    assert!(c.addresses(1) && c.addresses(3) && !c.addresses(0));
    let mut h = Health::ZERO;
    h.message_len = 200; // a foreign writer's garbage length is clamped
    assert_eq!(h.message(), "\0".repeat(HEALTH_MESSAGE_LEN));
    assert_eq!(s::health(0).kind(), Ok(ProcessKind::Planner));
}
