//! Counters the recorder publishes while it runs (for heartbeats, tests and benches).

use std::sync::atomic::{AtomicU64, Ordering};

/// Live counters of one recorder, shared between its threads (and whoever started it).
#[derive(Debug, Default)]
pub struct RecorderProgress {
    received: AtomicU64,
    written: AtomicU64,
    lost: AtomicU64,
    ready: AtomicU64,
}

impl RecorderProgress {
    /// Samples taken off the bus.
    pub fn received(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }

    /// Messages written into the MCAP file.
    pub fn written(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }

    /// Samples known lost before they reached the recorder (sequence gaps).
    pub fn lost(&self) -> u64 {
        self.lost.load(Ordering::Relaxed)
    }

    /// True once the recorder subscribed to every topic (samples published from then on are
    /// recorded).
    pub fn is_ready(&self) -> bool {
        self.ready.load(Ordering::Acquire) != 0
    }

    pub(crate) fn add_received(&self, n: u64) {
        self.received.fetch_add(n, Ordering::Relaxed);
    }

    pub(crate) fn add_written(&self, n: u64) {
        self.written.fetch_add(n, Ordering::Relaxed);
    }

    pub(crate) fn add_lost(&self, n: u64) {
        self.lost.fetch_add(n, Ordering::Relaxed);
    }

    pub(crate) fn set_ready(&self) {
        self.ready.store(1, Ordering::Release);
    }
}
