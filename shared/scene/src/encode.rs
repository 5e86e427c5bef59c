//! Protobuf encoding of Foxglove messages and time conversion.

use foxglove::Encode;
use foxglove::messages::{Duration, Timestamp};

/// Protobuf bytes of `msg` (encoding into a `Vec` cannot run out of space).
pub(crate) fn protobuf<T: Encode>(msg: &T) -> Vec<u8> {
    let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
    // A Vec grows as needed: the only failure mode of `encode` (insufficient space) cannot occur.
    let _ = msg.encode(&mut buf);
    buf
}

/// Foxglove timestamp of `ns` since the Unix epoch.
pub(crate) fn timestamp(ns: u64) -> Timestamp {
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

/// Foxglove duration of `seconds` (≥ 0; 0 = forever for entity lifetimes).
pub(crate) fn duration(seconds: f64) -> Duration {
    let s = seconds.max(0.0);
    Duration::new(s.trunc() as i32, ((s.fract()) * 1e9) as u32)
}
