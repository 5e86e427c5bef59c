//! `control`: run-level commands from the launcher.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::payload::impl_payload;
use crate::{Command, Header, SafetyReason, UnknownVariant, topic};

/// A run-level command for the whole stack (or, for [`Command::Land`], some agents).
///
/// `control` keeps its last sample as history, so a process that joins late still learns
/// whether the run was started or stopped.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Schema)]
#[type_name("brswarm::Control")]
pub struct Control {
    /// Run, cycle (0 if the launcher does not know it) and publication time.
    pub header: Header,
    /// Command counter, +1 per command the launcher sends (first command = 1).
    pub seq: u64,
    /// Bit i set: the command applies to agent i ([`Control::ALL_AGENTS`] for the swarm).
    pub agents_mask: u32,
    /// A [`Command`] as `u8` (see [`Control::command`]); 0 is no command.
    pub command: u8,
    /// Why: a [`SafetyReason`] as `u8` (see [`Control::reason`]); 0 = none given.
    pub reason: u8,
}

impl Control {
    /// `agents_mask` addressing every agent.
    pub const ALL_AGENTS: u32 = u32::MAX;

    /// All fields zero: no command.
    pub const ZERO: Self = Self { header: Header::ZERO, seq: 0, agents_mask: 0, command: 0, reason: 0 };

    /// A command for every agent.
    pub fn new(header: Header, seq: u64, command: Command) -> Self {
        Self { header, seq, agents_mask: Self::ALL_AGENTS, command: command.into(), reason: 0 }
    }

    /// This command with a reason (what the bridge records as the cause of a landing).
    pub fn because(mut self, reason: SafetyReason) -> Self {
        self.reason = reason.into();
        self
    }

    /// The decoded reason ([`SafetyReason::None`] when none was given).
    pub fn reason(&self) -> Result<SafetyReason, UnknownVariant> {
        SafetyReason::try_from(self.reason)
    }

    /// The decoded command.
    pub fn command(&self) -> Result<Command, UnknownVariant> {
        Command::try_from(self.command)
    }

    /// Whether the command addresses `agent` (false for agents ≥ 32).
    pub fn addresses(&self, agent: usize) -> bool {
        agent < 32 && self.agents_mask & (1 << agent) != 0
    }
}

impl_payload!(Control, topic::CONTROL);
