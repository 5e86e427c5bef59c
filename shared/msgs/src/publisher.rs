//! The sending end of a topic: iceoryx2 publisher + the notifier that wakes subscribers.

use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::update_connections::UpdateConnections as _;
use iceoryx2::prelude::ipc;
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use crate::{BusError, Payload, Topic};

/// Publishes `T` on its topic and wakes every subscriber of it.
///
/// Created by [`Bus::publisher`](crate::Bus::publisher). With `S = ipc::Service` (the
/// default) the port is `!Send`: keep it on the thread that created it, or open a
/// [`ThreadsafeBus`](crate::ThreadsafeBus).
pub struct Publisher<T: Payload, S: Service = ipc::Service> {
    topic: Topic<T>,
    service: PubSubFactory<S, T, ()>,
    port: iceoryx2::port::publisher::Publisher<S, T, ()>,
    notifier: Notifier<S>,
    /// One notifier per addressee ([`Bus::addressed_publisher`](crate::Bus::addressed_publisher)).
    addressed: Vec<Notifier<S>>,
}

impl<T: Payload, S: Service> Publisher<T, S> {
    pub(crate) fn new(
        topic: Topic<T>,
        service: PubSubFactory<S, T, ()>,
        port: iceoryx2::port::publisher::Publisher<S, T, ()>,
        notifier: Notifier<S>,
    ) -> Self {
        Self { topic, service, port, notifier, addressed: Vec::new() }
    }

    pub(crate) fn with_addressees(mut self, addressed: Vec<Notifier<S>>) -> Self {
        self.addressed = addressed;
        self
    }

    /// Publishes `value` to every subscriber but wakes only the addressees in `mask` (bit
    /// i: the subscriber made by [`Bus::addressed_subscriber`](crate::Bus::addressed_subscriber)
    /// for addressee i); subscribers of the topic's own event (e.g. the recorder) are not
    /// woken and read it when they next drain. Addressees beyond those the publisher was
    /// made for are ignored. Returns the subscribers the sample was delivered to.
    ///
    /// One planner of a Gauss-Seidel round is woken instead of all of them, so the
    /// others' sleep is not disturbed on every turn.
    pub fn publish_to(&self, value: &T, mask: u32) -> Result<usize, BusError> {
        let service = self.topic.service_name();
        let sample = self.port.loan_uninit().map_err(|source| BusError::Loan { service, source })?;
        let delivered = sample.write_payload(*value).send().map_err(|source| BusError::Send { service, source })?;
        for (i, n) in self.addressed.iter().enumerate().take(32) {
            if mask & (1 << i) != 0 {
                n.notify().map_err(|source| BusError::Notify { service, source })?;
            }
        }
        Ok(delivered)
    }

    /// Publishes a copy of `value`: loan a shared-memory sample, write, send, then notify
    /// the topic's event service so sleeping subscribers wake up.
    ///
    /// Returns the number of subscribers the sample was delivered to (0 is not an error:
    /// nobody listens yet). The header is sent as given; re-stamp it with
    /// [`Header::stamp`](crate::Header::stamp) first if the time of sending matters.
    pub fn publish(&self, value: &T) -> Result<usize, BusError> {
        let service = self.topic.service_name();
        let sample = self.port.loan_uninit().map_err(|source| BusError::Loan { service, source })?;
        let delivered = sample.write_payload(*value).send().map_err(|source| BusError::Send { service, source })?;
        self.notifier.notify().map_err(|source| BusError::Notify { service, source })?;
        Ok(delivered)
    }

    /// Connects subscribers that joined since the last publish and hands them the topic's
    /// history (only `control` keeps one), then wakes them.
    ///
    /// `publish` does this implicitly; call it when a late joiner must learn the last
    /// message before the next one is due (the launcher's supervision loop for `control`).
    pub fn deliver_history(&self) -> Result<(), BusError> {
        let service = self.topic.service_name();
        self.port.update_connections().map_err(|source| BusError::UpdateConnections { service, source })?;
        self.notifier.notify().map_err(|source| BusError::Notify { service, source })?;
        Ok(())
    }

    /// The topic this publisher sends on.
    pub fn topic(&self) -> Topic<T> {
        self.topic
    }

    /// Subscribers currently connected to the service (all processes of the run).
    ///
    /// Use it at start-up to wait until the expected readers exist: without history a
    /// sample published before a subscriber exists is not delivered to it.
    pub fn subscriber_count(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// The underlying iceoryx2 publisher (escape hatch, e.g. for `update_connections`).
    pub fn port(&self) -> &iceoryx2::port::publisher::Publisher<S, T, ()> {
        &self.port
    }
}

impl<T: Payload, S: Service> core::fmt::Debug for Publisher<T, S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Publisher").field("service", &self.topic.service_name()).finish_non_exhaustive()
    }
}
