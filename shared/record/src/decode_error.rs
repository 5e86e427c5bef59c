//! Why a postcard message could not be decoded with its embedded schema.

/// A postcard message did not match its schema (or the schema uses a type the dynamic
/// decoder cannot express). Every variant names the byte offset into the message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The message ended inside a value.
    #[error("message ends at byte {offset} but `{type_name}` needs {needed} more byte(s)")]
    UnexpectedEnd {
        /// Byte offset where more data was needed.
        offset: usize,
        /// Bytes still missing (at least).
        needed: usize,
        /// The schema type being decoded.
        type_name: String,
    },
    /// A `bool` byte was neither 0 nor 1.
    #[error("byte {offset}: {byte:#04x} is not a bool (0 or 1)")]
    InvalidBool {
        /// Byte offset of the bad byte.
        offset: usize,
        /// The byte found.
        byte: u8,
    },
    /// An `Option` tag byte was neither 0 nor 1.
    #[error("byte {offset}: {byte:#04x} is not an Option tag (0 or 1)")]
    InvalidOptionTag {
        /// Byte offset of the bad byte.
        offset: usize,
        /// The byte found.
        byte: u8,
    },
    /// A varint was longer than its integer type allows.
    #[error("byte {offset}: varint too long for `{type_name}`")]
    VarintOverflow {
        /// Byte offset where the varint starts.
        offset: usize,
        /// The integer type being decoded.
        type_name: String,
    },
    /// A string or char was not valid UTF-8 (or a char string held more than one char).
    #[error("byte {offset}: invalid UTF-8 in `{type_name}`")]
    InvalidUtf8 {
        /// Byte offset where the string bytes start.
        offset: usize,
        /// The schema type being decoded.
        type_name: String,
    },
    /// A 128-bit integer does not fit JSON's 64-bit numbers.
    #[error("byte {offset}: 128-bit value does not fit a JSON number")]
    NumberOutOfRange {
        /// Byte offset where the value starts.
        offset: usize,
    },
    /// An enum variant index beyond the schema's variants.
    #[error("byte {offset}: variant {index} of `{type_name}` does not exist (it has {variants})")]
    UnknownVariant {
        /// Byte offset where the variant index starts.
        offset: usize,
        /// The index found.
        index: usize,
        /// Number of variants in the schema.
        variants: usize,
        /// The enum type.
        type_name: String,
    },
    /// A map key that JSON cannot hold (only strings, integers, chars and bools can be keys).
    #[error("map `{type_name}`: keys of type `{key_type}` cannot be JSON object keys")]
    UnsupportedMapKey {
        /// The map type.
        type_name: String,
        /// The key type.
        key_type: String,
    },
    /// A schema type the decoder cannot express (a nested `Schema`).
    #[error("schema type `{type_name}` is not supported by the dynamic decoder")]
    UnsupportedType {
        /// The unsupported type.
        type_name: String,
    },
    /// The schema nests deeper than [`MAX_DEPTH`](crate::MAX_DEPTH).
    #[error("schema nests deeper than {max_depth} levels at byte {offset}")]
    TooDeep {
        /// Byte offset when the limit was hit.
        offset: usize,
        /// The limit.
        max_depth: usize,
    },
    /// The schema was fully decoded but bytes were left over: schema and message disagree.
    #[error("{remaining} byte(s) left over after byte {offset}: the schema does not describe this message")]
    TrailingBytes {
        /// Byte offset where the leftover starts.
        offset: usize,
        /// Number of leftover bytes.
        remaining: usize,
    },
}
