//! The bytes of an embedded schema: postcard-schema's `OwnedNamedType` as JSON.
//!
//! The schema record of every raw channel has encoding
//! [`SCHEMA_ENCODING`](crate::SCHEMA_ENCODING) (`"postcard-schema"`) and holds the UTF-8 JSON
//! serialisation (serde) of postcard-schema 0.2's
//! [`OwnedNamedType`]: `{"name": "brswarm::Header", "ty": {"Struct": [{"name": "run_id",
//! "ty": {"name": "u64", "ty": "U64"}}, ...]}}`. JSON so that any language can read it (and
//! because serde_json bounds the nesting it parses: a crafted file cannot overflow the stack).

use postcard_schema::schema::owned::OwnedNamedType;

use crate::RecordError;

/// The schema record data of `schema` (JSON, see the module docs).
///
/// ```
/// use postcard_schema::{Schema, schema::owned::OwnedNamedType};
/// let schema = OwnedNamedType::from(<[f64; 3]>::SCHEMA);
/// let data = brswarm_record::encode_schema(&schema);
/// assert!(data.starts_with(b"{\"name\":\"[T; N]\""));
/// assert_eq!(brswarm_record::decode_schema(&data, "x").unwrap(), schema);
/// ```
pub fn encode_schema(schema: &OwnedNamedType) -> Vec<u8> {
    serde_json::to_vec(schema).expect("an OwnedNamedType has string keys only and always serialises")
}

/// Parses schema record data written by [`encode_schema`]; `schema_name` names the schema in
/// the error.
pub fn decode_schema(data: &[u8], schema_name: &str) -> Result<OwnedNamedType, RecordError> {
    serde_json::from_slice(data).map_err(|e| RecordError::SchemaData {
        schema: schema_name.to_owned(),
        reason: format!("not postcard-schema JSON: {e}"),
    })
}
