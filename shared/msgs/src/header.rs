//! The stamp every payload starts with.

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

use crate::{monotonic_ns, wall_ns};

/// Run, cycle and timestamps carried by every payload (first field of each).
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, Schema)]
#[type_name("brswarm::Header")]
pub struct Header {
    /// [`run_id_hash`](crate::run_id_hash) of the run id (default 0 = no run).
    pub run_id: u64,
    /// Control cycle the message belongs to (0 = first cycle; processes without cycles use
    /// their own counter, e.g. the mocap frame or the heartbeat).
    pub cycle: u64,
    /// `CLOCK_MONOTONIC` at publication, ns ([`monotonic_ns`]); comparable across processes.
    pub mono_ns: u64,
    /// Wall clock at publication, ns since the Unix epoch ([`wall_ns`]).
    pub wall_ns: u64,
}

impl Header {
    /// A header with all fields zero.
    pub const ZERO: Self = Self { run_id: 0, cycle: 0, mono_ns: 0, wall_ns: 0 };

    /// A header for `run_id` (a [`run_id_hash`](crate::run_id_hash)) and `cycle`, stamped now.
    pub fn now(run_id: u64, cycle: u64) -> Self {
        Self { run_id, cycle, mono_ns: monotonic_ns(), wall_ns: wall_ns() }
    }

    /// Re-stamps `mono_ns` and `wall_ns` with the current time, keeping run and cycle.
    pub fn stamp(&mut self) {
        self.mono_ns = monotonic_ns();
        self.wall_ns = wall_ns();
    }
}
