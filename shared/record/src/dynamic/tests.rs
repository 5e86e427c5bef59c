//! The dynamic decoder against serde_json (what the original type gives) and postcard-dyn.

use std::collections::BTreeMap;

use postcard_schema::Schema;
use postcard_schema::schema::owned::OwnedNamedType;
use proptest::prelude::*;
use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use super::*;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema)]
enum Mode {
    Idle,
    Hold(u32),
    Goto { x_m: f64, y_m: f64 },
    Pair(i16, bool),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema)]
struct Inner {
    id: u8,
    offset: i64,
    points: [[f64; 3]; 4],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema)]
struct Everything {
    flag: bool,
    small: i8,
    medium: i32,
    big: u64,
    huge: u128,
    signed_huge: i128,
    ratio: f32,
    name: String,
    letter: char,
    maybe: Option<u16>,
    nothing: Option<Inner>,
    list: Vec<i32>,
    modes: Vec<Mode>,
    table: BTreeMap<String, u32>,
    numbered: BTreeMap<u8, bool>,
    inner: Inner,
    #[serde(with = "BigArray")]
    long: [u8; 40],
    unit: (),
    pair: (u8, String),
}

fn everything(seed: u64) -> Everything {
    let s = seed as f64;
    Everything {
        flag: seed.is_multiple_of(2),
        small: -((seed % 100) as i8),
        medium: -123_456 + seed as i32,
        big: u64::MAX - seed,
        huge: 1 << 60,
        signed_huge: -(1 << 50),
        ratio: 0.25 + s as f32,
        name: format!("agent-{seed} β"),
        letter: 'β',
        maybe: Some(7),
        nothing: None,
        list: vec![-1, 0, 1, i32::MAX],
        modes: vec![Mode::Idle, Mode::Hold(3), Mode::Goto { x_m: 1.5, y_m: -s }, Mode::Pair(-300, true)],
        table: [("a".to_string(), 1), ("b".to_string(), 2)].into_iter().collect(),
        numbered: [(1, true), (200, false)].into_iter().collect(),
        inner: Inner { id: 9, offset: -5, points: [[s, -s, 0.5]; 4] },
        long: [7; 40],
        unit: (),
        pair: (4, "four".into()),
    }
}

fn schema_of<T: Schema>() -> OwnedNamedType {
    OwnedNamedType::from(T::SCHEMA)
}

#[test]
fn every_data_model_type_decodes_like_serde_json() {
    for seed in 0..5 {
        let value = everything(seed);
        let bytes = postcard::to_allocvec(&value).expect("encodes");
        let decoded = decode_dynamic(&schema_of::<Everything>(), &bytes).expect("decodes");
        assert_eq!(decoded, serde_json::to_value(&value).expect("json"), "seed {seed}");
    }
}

#[test]
fn agrees_with_postcard_dyn_where_postcard_dyn_works() {
    // postcard-dyn has no char and turns one-element tuples into scalars: compare on a type
    // without them.
    let value = Inner { id: 3, offset: -77, points: [[0.125, -2.0, 1e300]; 4] };
    let bytes = postcard::to_allocvec(&value).expect("encodes");
    let schema = schema_of::<Inner>();
    let ours = decode_dynamic(&schema, &bytes).expect("ours");
    let theirs = postcard_dyn::from_slice_dyn(&schema, &bytes).expect("postcard-dyn");
    assert_eq!(ours, theirs);
    let modes = vec![Mode::Idle, Mode::Goto { x_m: 1.0, y_m: 2.0 }, Mode::Hold(9)];
    let bytes = postcard::to_allocvec(&modes).expect("encodes");
    let schema = schema_of::<Vec<Mode>>();
    assert_eq!(decode_dynamic(&schema, &bytes), Ok(postcard_dyn::from_slice_dyn(&schema, &bytes).expect("dyn")));
}

#[test]
fn non_finite_floats_become_null_as_in_serde_json() {
    let value = Inner { id: 1, offset: 0, points: [[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]; 4] };
    let bytes = postcard::to_allocvec(&value).expect("encodes");
    let decoded = decode_dynamic(&schema_of::<Inner>(), &bytes).expect("decodes");
    assert_eq!(decoded, serde_json::to_value(&value).expect("json"));
    assert!(decoded["points"][0][0].is_null());
}

#[test]
fn leftover_bytes_mean_the_schema_does_not_match() {
    let mut bytes = postcard::to_allocvec(&everything(1)).expect("encodes");
    bytes.push(0);
    let err = decode_dynamic(&schema_of::<Everything>(), &bytes).expect_err("trailing byte");
    assert_eq!(err, DecodeError::TrailingBytes { offset: bytes.len() - 1, remaining: 1 });
}

#[test]
fn errors_name_the_offset() {
    let schema = schema_of::<Inner>();
    let bytes = postcard::to_allocvec(&Inner { id: 1, offset: 2, points: [[0.0; 3]; 4] }).expect("encodes");
    match decode_dynamic(&schema, &bytes[..10]) {
        Err(DecodeError::UnexpectedEnd { offset: 10, type_name, .. }) => assert_eq!(type_name, "f64"),
        other => panic!("unexpected {other:?}"),
    }
    assert_eq!(decode_dynamic(&schema_of::<bool>(), &[2]), Err(DecodeError::InvalidBool { offset: 0, byte: 2 }));
    assert!(matches!(
        decode_dynamic(&schema_of::<Mode>(), &[9]),
        Err(DecodeError::UnknownVariant { offset: 0, index: 9, variants: 4, .. })
    ));
    assert!(matches!(
        decode_dynamic(&schema_of::<u16>(), &[0xff, 0xff, 0x04]),
        Err(DecodeError::VarintOverflow { offset: 0, .. })
    ));
    assert_eq!(decode_dynamic(&schema_of::<u16>(), &[0xff, 0xff, 0x03]), Ok(serde_json::json!(65535)));
}

#[test]
fn a_nested_schema_type_is_an_error_not_a_panic() {
    let schema = schema_of::<OwnedNamedType>();
    assert!(matches!(decode_dynamic(&schema, &[0]), Err(DecodeError::UnsupportedType { .. })));
}

#[test]
fn a_huge_sequence_length_fails_fast() {
    // varint of 2^40 elements, then nothing.
    let bytes = [0x80, 0x80, 0x80, 0x80, 0x80, 0x20];
    assert!(matches!(decode_dynamic(&schema_of::<Vec<u64>>(), &bytes), Err(DecodeError::UnexpectedEnd { .. })));
}

proptest! {
    #[test]
    fn truncated_or_garbled_messages_never_panic(seed in 0u64..1000, cut in 0usize..400, flip in 0usize..400, bit in 0u8..8) {
        let mut bytes = postcard::to_allocvec(&everything(seed)).expect("encodes");
        let schema = schema_of::<Everything>();
        let cut = cut.min(bytes.len());
        if cut < bytes.len() {
            prop_assert!(decode_dynamic(&schema, &bytes[..cut]).is_err());
        }
        let flip = flip % bytes.len();
        bytes[flip] ^= 1 << bit;
        let _ = decode_dynamic(&schema, &bytes);
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = decode_dynamic(&schema_of::<Everything>(), &bytes);
    }
}
