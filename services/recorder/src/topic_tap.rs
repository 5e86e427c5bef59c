//! One recorded topic on the receiving thread: its subscriber, channel and loss counters.

use std::cell::RefCell;

use brswarm_msgs::{BusError, Subscriber, TopicId};
use brswarm_record::ChannelId;
use iceoryx2::prelude::{WaitSet, WaitSetGuard, ipc};

use crate::writer_thread::{WriterCommand, WriterThread};
use crate::{LossTracker, ReceiveClock, Recorded, RecorderError, RecorderProgress};

/// Where drained samples go: the writer queue, stamped with the receive clock.
pub(crate) struct Sink<'a> {
    pub(crate) writer: &'a mut WriterThread,
    pub(crate) clock: ReceiveClock,
    pub(crate) progress: &'a RecorderProgress,
    /// Set when a `control` stop command was received.
    pub(crate) stop_requested: bool,
}

/// Counters of one topic.
#[derive(Debug, Default)]
pub(crate) struct TapCounts {
    pub(crate) tracker: LossTracker,
    /// Drains that returned a full subscriber buffer: samples may have been overwritten.
    pub(crate) buffer_full: u64,
    /// Publishers of the topic found dead.
    pub(crate) dead_publishers: u64,
}

/// A topic the receiving loop drains, type-erased so every topic is handled alike.
pub(crate) trait Tap {
    /// The service.
    fn topic(&self) -> TopicId;
    /// The MCAP channel.
    fn channel(&self) -> ChannelId;
    /// Attaches the subscriber to the WaitSet.
    fn attach<'w>(&'w self, waitset: &'w WaitSet<ipc::Service>)
    -> Result<WaitSetGuard<'w, 'w, ipc::Service>, BusError>;
    /// Reads every pending sample into `sink`; returns how many.
    fn drain(&self, sink: &mut Sink<'_>) -> Result<usize, RecorderError>;
    /// The counters so far.
    fn counts(&self) -> std::cell::Ref<'_, TapCounts>;
}

/// The [`Tap`] of payload `T`.
pub(crate) struct TopicTap<T: Recorded> {
    subscriber: Subscriber<T>,
    channel: ChannelId,
    counts: RefCell<TapCounts>,
}

impl<T: Recorded> TopicTap<T> {
    pub(crate) fn new(subscriber: Subscriber<T>, channel: ChannelId) -> Self {
        Self { subscriber, channel, counts: RefCell::new(TapCounts::default()) }
    }
}

impl<T: Recorded> Tap for TopicTap<T> {
    fn topic(&self) -> TopicId {
        self.subscriber.topic().id()
    }

    fn channel(&self) -> ChannelId {
        self.channel
    }

    fn attach<'w>(
        &'w self,
        waitset: &'w WaitSet<ipc::Service>,
    ) -> Result<WaitSetGuard<'w, 'w, ipc::Service>, BusError> {
        self.subscriber.attach(waitset)
    }

    fn drain(&self, sink: &mut Sink<'_>) -> Result<usize, RecorderError> {
        let topic = self.subscriber.topic();
        let mut counts = self.counts.borrow_mut();
        let mut failure = None;
        let n = self.subscriber.drain_with(|sample| {
            if failure.is_some() {
                return; // keep draining (consumes the samples) but stop writing
            }
            let lost = counts.tracker.observe(sample.probe());
            sink.progress.add_lost(lost);
            sink.stop_requested |= sample.requests_stop();
            let log_time_ns = sink.clock.log_time_ns();
            let data = match postcard::to_extend(sample, sink.writer.buffer()) {
                Ok(data) => data,
                Err(source) => {
                    failure = Some(RecorderError::Encode { topic: topic.service_name(), source });
                    return;
                }
            };
            let command = WriterCommand::Message {
                channel: self.channel,
                log_time_ns,
                publish_time_ns: sample.header().wall_ns,
                data,
            };
            if let Err(e) = sink.writer.send(command) {
                failure = Some(e);
            }
        })?;
        sink.progress.add_received(n as u64);
        if n >= topic.limits().subscriber_max_buffer_size {
            counts.buffer_full += 1;
        }
        counts.dead_publishers += self.subscriber.take_dead_publisher_events();
        match failure {
            Some(e) => Err(e),
            None => Ok(n),
        }
    }

    fn counts(&self) -> std::cell::Ref<'_, TapCounts> {
        self.counts.borrow()
    }
}
