//! [`ViewSink`]: a second place the Foxglove view goes as it is written.

use crate::SceneTopic;

/// Receives every Foxglove message [`RunRecording`](crate::RunRecording) writes, right after
/// it is written to the file, with the same bytes and log time: e.g. the recorder's live
/// Foxglove server, whose channels are [`channel_specs`](crate::channel_specs) in
/// [`SceneTopic::ALL`] order (`topic.index()` is the channel).
///
/// It runs on the writing thread: an implementation must not wait (for a network, a client).
///
/// # Example
/// ```
/// use brswarm_scene::{SceneTopic, ViewSink};
/// struct Count(usize);
/// impl ViewSink for Count {
///     fn view_message(&mut self, _topic: SceneTopic, _log_time_ns: u64, _data: &[u8]) {
///         self.0 += 1;
///     }
/// }
/// ```
pub trait ViewSink: Send {
    /// One message of channel `topic` at `log_time_ns` (ns since the Unix epoch), encoded as
    /// its channel says (protobuf or JSON).
    fn view_message(&mut self, topic: SceneTopic, log_time_ns: u64, data: &[u8]);
}
