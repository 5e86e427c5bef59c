//! The error of decoding a `u8` enum field from a payload.

/// A `u8` field held a value that is not a variant of the enum it encodes.
///
/// Payload enums travel as `u8` (a `#[repr(C)]` Rust enum read from shared memory with an
/// unknown discriminant would be undefined behaviour); their `TryFrom<u8>` returns this.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{value} is not a valid {enum_name} (a u8 payload field)")]
pub struct UnknownVariant {
    /// Name of the enum, e.g. `"StopReason"`.
    pub enum_name: &'static str,
    /// The value found in the payload.
    pub value: u8,
}
