//! What a raw channel is: topic, schema name and the schema itself.

use std::collections::BTreeMap;

use postcard_schema::Schema;
use postcard_schema::schema::owned::OwnedNamedType;

use crate::schema_data::encode_schema;

/// A raw channel to register with [`McapRecorder::add_channel`](crate::McapRecorder::add_channel):
/// messages are postcard bytes ([`MESSAGE_ENCODING`](crate::MESSAGE_ENCODING)) described by
/// an embedded postcard-schema schema ([`SCHEMA_ENCODING`](crate::SCHEMA_ENCODING)).
///
/// # Example
/// ```
/// use brswarm_record::ChannelSpec;
///
/// #[derive(serde::Serialize, postcard_schema::Schema)]
/// struct Pose { position_m: [f64; 3] }
///
/// let spec = ChannelSpec::of::<Pose>("mocap/pose").with_metadata("expected_rate_hz", "100");
/// assert_eq!(spec.topic, "mocap/pose");
/// assert_eq!(spec.schema_name, "Pose");
/// assert_eq!(spec.metadata["expected_rate_hz"], "100");
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    /// The MCAP topic, e.g. `"ibr/round"` (our iceoryx2 service names).
    pub topic: String,
    /// The schema record's name: postcard-schema's type name (`"IbrRound"`) unless set with
    /// [`with_schema_name`](Self::with_schema_name).
    pub schema_name: String,
    /// The schema record's data: the schema as written by [`encode_schema`].
    pub schema_data: Vec<u8>,
    /// The channel record's metadata (e.g. `expected_rate_hz`). Default empty.
    pub metadata: BTreeMap<String, String>,
}

impl ChannelSpec {
    /// The channel of `topic` carrying postcard-encoded `T`, with `T::SCHEMA` embedded.
    pub fn of<T: Schema + ?Sized>(topic: &str) -> Self {
        Self::from_schema(topic, &OwnedNamedType::from(T::SCHEMA))
    }

    /// The channel of `topic` described by `schema` (named after it).
    pub fn from_schema(topic: &str, schema: &OwnedNamedType) -> Self {
        Self {
            topic: topic.to_owned(),
            schema_name: schema.name.clone(),
            schema_data: encode_schema(schema),
            metadata: BTreeMap::new(),
        }
    }

    /// Names the schema record `name` (e.g. `"brswarm::IbrRound"`; by default the Rust type
    /// name postcard-schema gives, `"IbrRound"`). The embedded schema is unchanged.
    pub fn with_schema_name(mut self, name: &str) -> Self {
        self.schema_name = name.to_owned();
        self
    }

    /// Adds one entry to the channel record's metadata.
    pub fn with_metadata(mut self, key: &str, value: &str) -> Self {
        self.metadata.insert(key.to_owned(), value.to_owned());
        self
    }
}
