//! Why a NatNet packet could not be decoded.

/// A malformed, truncated or unsupported NatNet packet; offsets are bytes from the
/// start of the datagram (its 4-byte header included).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NatnetError {
    /// The datagram ends before a field.
    #[error("NatNet packet truncated: {field} needs {needed} bytes at offset {offset}, {available} left")]
    Truncated {
        /// The field being read.
        field: &'static str,
        /// Its offset.
        offset: usize,
        /// Bytes it needs.
        needed: usize,
        /// Bytes that are left.
        available: usize,
    },
    /// A count is negative or larger than the rest of the packet can hold.
    #[error("NatNet packet: {field} = {count} at offset {offset} is impossible ({available} bytes left)")]
    BadCount {
        /// The count's field.
        field: &'static str,
        /// Its offset.
        offset: usize,
        /// The count as read.
        count: i64,
        /// Bytes left after it.
        available: usize,
    },
    /// A string runs to the end of the packet without its NUL.
    #[error("NatNet packet: {field} at offset {offset} has no terminating NUL")]
    UnterminatedString {
        /// The string's field.
        field: &'static str,
        /// Its offset.
        offset: usize,
    },
    /// A 4.1 section's declared byte size disagrees with its contents.
    #[error("NatNet packet: {field} declares {declared} bytes at offset {offset} but its entries take {used}")]
    SizeMismatch {
        /// The section or entry.
        field: &'static str,
        /// Offset of the size field.
        offset: usize,
        /// The declared size.
        declared: usize,
        /// The bytes its entries took.
        used: usize,
    },
    /// A model definition (before 4.1, where entries carry no size) has a data-set type
    /// we cannot skip.
    #[error("NatNet model definition: unknown data-set type {type_id} at offset {offset} (NatNet {version})")]
    UnknownDataSet {
        /// The type id.
        type_id: i32,
        /// Its offset.
        offset: usize,
        /// The bitstream version.
        version: crate::NatnetVersion,
    },
    /// Frames and model definitions need the server's bitstream version, which is not
    /// known yet (no ServerInfo reply and `mocap.natnet_version = "auto"`).
    #[error("NatNet message {message_id} cannot be decoded before the bitstream version is known")]
    NoVersion {
        /// The message id.
        message_id: u16,
    },
    /// The server speaks a bitstream version we do not decode.
    #[error("NatNet bitstream version {major}.{minor} is not supported (3.0 to 4.1 are)")]
    UnsupportedVersion {
        /// Major version.
        major: u8,
        /// Minor version.
        minor: u8,
    },
}
