//! What a raw channel is: topic, schema name and the schema itself.

use std::collections::BTreeMap;

use postcard_schema::Schema;
use postcard_schema::schema::owned::OwnedNamedType;

use crate::schema_data::encode_schema;
use crate::{MESSAGE_ENCODING, SCHEMA_ENCODING};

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
    /// The schema record's encoding: [`SCHEMA_ENCODING`](crate::SCHEMA_ENCODING) for raw
    /// channels, `"protobuf"` or `"jsonschema"` for [`foreign`](Self::foreign) ones.
    pub schema_encoding: String,
    /// The channel record's message encoding: [`MESSAGE_ENCODING`](crate::MESSAGE_ENCODING) for
    /// raw channels, `"protobuf"` or `"json"` for [`foreign`](Self::foreign) ones.
    pub message_encoding: String,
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
            schema_encoding: SCHEMA_ENCODING.to_owned(),
            message_encoding: MESSAGE_ENCODING.to_owned(),
            metadata: BTreeMap::new(),
        }
    }

    /// A channel in another encoding, e.g. a Foxglove schema: `schema_encoding` `"protobuf"`
    /// (data = a binary `FileDescriptorSet`) with message encoding `"protobuf"`, or
    /// `"jsonschema"` with `"json"`. [`Recording`](crate::Recording) lists such channels but
    /// decodes only raw ones.
    ///
    /// ```
    /// let spec = brswarm_record::ChannelSpec::foreign("/diagnostics", "brswarm.Diagnostics", "jsonschema", b"{}", "json");
    /// assert_eq!((spec.schema_encoding.as_str(), spec.message_encoding.as_str()), ("jsonschema", "json"));
    /// ```
    pub fn foreign(
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema_data: &[u8],
        message_encoding: &str,
    ) -> Self {
        Self {
            topic: topic.to_owned(),
            schema_name: schema_name.to_owned(),
            schema_data: schema_data.to_vec(),
            schema_encoding: schema_encoding.to_owned(),
            message_encoding: message_encoding.to_owned(),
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
