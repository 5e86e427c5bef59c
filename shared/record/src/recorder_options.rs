//! How a recording is chunked, compressed, flushed and ordered.

use std::time::Duration;

pub use mcap::Compression;

/// Options of [`McapRecorder`](crate::McapRecorder).
///
/// # Example
/// ```
/// use brswarm_record::{Compression, RecorderOptions};
/// let o = RecorderOptions::default();
/// assert!(matches!(o.compression, Some(Compression::Zstd)));
/// assert_eq!(o.chunk_size_bytes, 1 << 20);
/// assert_eq!(o.flush_interval, Some(std::time::Duration::from_secs(1)));
/// assert_eq!((o.compression_level, o.compression_threads, o.reorder_window_ns), (0, 0, 0));
/// ```
#[derive(Debug, Clone)]
pub struct RecorderOptions {
    /// Chunk compression. Default `Some(Zstd)`: on our payload mix lz4 writes only ≈ 1.1×
    /// faster with 1.2–2.6× bigger files; `None` stores chunks raw.
    pub compression: Option<Compression>,
    /// Compression level; 0 = the codec's default (zstd 3). Default 0.
    pub compression_level: u32,
    /// zstd worker threads; 0 compresses on the writing thread (no extra threads competing
    /// with the planners for our 2 cores). Default 0.
    pub compression_threads: u32,
    /// A chunk is closed and flushed to the OS once its uncompressed records reach this size,
    /// bytes. Default 1 MiB (≈ 0.1 s of a 10-agent run).
    pub chunk_size_bytes: u64,
    /// The open chunk is also closed and flushed when it is this old, so a crash (SIGKILL,
    /// power loss aside) loses at most this much of a quiet run. `None` = only by size.
    /// Default 1 s.
    pub flush_interval: Option<Duration>,
    /// Messages are held back and written in log-time order within this window, ns (for
    /// writers that merge sources whose log times interleave). 0 = write immediately, in call
    /// order (log times that go backwards are counted in
    /// [`RecorderStats::out_of_order`](crate::RecorderStats::out_of_order)). Default 0.
    pub reorder_window_ns: u64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            compression: Some(Compression::Zstd),
            compression_level: 0,
            compression_threads: 0,
            chunk_size_bytes: 1 << 20,
            flush_interval: Some(Duration::from_secs(1)),
            reorder_window_ns: 0,
        }
    }
}

impl RecorderOptions {
    /// The mcap crate's write options for these options: chunked, our chunk closing (the
    /// mcap writer's own size limit is off), every index and the summary on.
    pub fn mcap_write_options(&self) -> mcap::WriteOptions {
        mcap::WriteOptions::new()
            .compression(self.compression)
            .compression_level(self.compression_level)
            .compression_threads(self.compression_threads)
            .use_chunks(true)
            .chunk_size(None)
            .profile("")
            .library(crate::LIBRARY)
    }
}
