//! `health`: heartbeats and error counters of every process.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use crate::payload::impl_payload;
use crate::{Header, ProcessKind, UnknownVariant, topic};

/// Capacity of [`Health::message`], bytes of UTF-8.
pub const HEALTH_MESSAGE_LEN: usize = 64;

/// A heartbeat of one process (default 1 Hz), with its error and deadline-miss counters and
/// a short human-readable message (the last error, or a state such as `"waiting for plan"`).
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::Health")]
pub struct Health {
    /// Run, last cycle the process worked on, and publication time.
    pub header: Header,
    /// Heartbeat counter, +1 per heartbeat since the process started.
    pub heartbeat: u64,
    /// Errors since start (failed sends, rejected packets, ...).
    pub errors: u64,
    /// Deadlines missed since start (late strategies, late setpoints, ...).
    pub deadline_misses: u64,
    /// OS process id.
    pub pid: u32,
    /// The agent a planner serves, or [`Health::NO_AGENT`].
    pub agent: u32,
    /// A [`ProcessKind`] as `u8` (see [`Health::kind`]).
    pub kind: u8,
    /// Bytes of `message` in use.
    pub message_len: u8,
    /// UTF-8 message, `message_len` bytes, zero-padded (see [`Health::message`]).
    #[serde(with = "BigArray")]
    pub message: [u8; HEALTH_MESSAGE_LEN],
}

impl Health {
    /// `agent` of a process that serves no single agent.
    pub const NO_AGENT: u32 = u32::MAX;

    /// Kind `Other`, no agent, all counters zero, empty message.
    pub const ZERO: Self = Self {
        header: Header::ZERO,
        heartbeat: 0,
        errors: 0,
        deadline_misses: 0,
        pid: 0,
        agent: Self::NO_AGENT,
        kind: ProcessKind::Other as u8,
        message_len: 0,
        message: [0; HEALTH_MESSAGE_LEN],
    };

    /// A zeroed heartbeat of this process (`pid` = current process id).
    pub fn new(kind: ProcessKind) -> Self {
        Self { kind: kind.into(), pid: std::process::id(), ..Self::ZERO }
    }

    /// The decoded process kind.
    pub fn kind(&self) -> Result<ProcessKind, UnknownVariant> {
        ProcessKind::try_from(self.kind)
    }

    /// Sets the process kind.
    pub fn set_kind(&mut self, kind: ProcessKind) {
        self.kind = kind.into();
    }

    /// The message; invalid UTF-8 (from a foreign writer) is cut at the first bad byte.
    ///
    /// ```
    /// let mut h = brswarm_msgs::Health::ZERO;
    /// h.set_message("planner 3: β=0.05, 100000 samples");
    /// assert_eq!(h.message(), "planner 3: β=0.05, 100000 samples");
    /// ```
    pub fn message(&self) -> &str {
        let len = (self.message_len as usize).min(HEALTH_MESSAGE_LEN);
        let bytes = &self.message[..len];
        match core::str::from_utf8(bytes) {
            Ok(s) => s,
            Err(e) => core::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or_default(),
        }
    }

    /// Sets the message, cut at a character boundary to fit [`HEALTH_MESSAGE_LEN`] bytes.
    /// Returns whether the whole text fitted.
    ///
    /// ```
    /// let mut h = brswarm_msgs::Health::ZERO;
    /// assert!(!h.set_message(&"é".repeat(40)));
    /// assert_eq!(h.message(), "é".repeat(32));
    /// ```
    pub fn set_message(&mut self, text: &str) -> bool {
        let mut len = text.len().min(HEALTH_MESSAGE_LEN);
        while !text.is_char_boundary(len) {
            len -= 1;
        }
        self.message = [0; HEALTH_MESSAGE_LEN];
        self.message[..len].copy_from_slice(&text.as_bytes()[..len]);
        // len ≤ 64 fits a u8.
        self.message_len = len as u8;
        len == text.len()
    }
}

impl_payload!(Health, topic::HEALTH);
