//! The handle of a channel registered with a recorder.

/// A channel of one [`McapRecorder`](crate::McapRecorder), returned by
/// [`add_channel`](crate::McapRecorder::add_channel). Only valid with the recorder that made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChannelId {
    pub(crate) index: usize,
    pub(crate) mcap_id: u16,
}

impl ChannelId {
    /// Position of the channel in the order channels were added (0-based; also its index in
    /// [`RecorderStats::channels`](crate::RecorderStats::channels)).
    pub fn index(self) -> usize {
        self.index
    }

    /// The channel id in the MCAP file.
    pub fn mcap_id(self) -> u16 {
        self.mcap_id
    }
}
