//! The receiving end of a topic: iceoryx2 subscriber + the listener it sleeps on.

use core::sync::atomic::{AtomicU64, Ordering};
use core::time::Duration;
use std::time::Instant;

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::prelude::{
    EventActivation, FileDescriptor, FileDescriptorBased, SynchronousMultiplexing, WaitSet, WaitSetGuard, ipc,
};
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use crate::bus::NOTIFIER_DEAD_EVENT;
use crate::{BusError, Payload, Topic};

/// Receives `T` from its topic; sleeps on the topic's event service until data arrives.
///
/// Created by [`Bus::subscriber`](crate::Bus::subscriber). Samples are copied out of shared
/// memory (payloads are `Copy`), or lent to a closure with [`drain_with`](Self::drain_with).
///
/// Two ways to sleep, neither busy-polls:
/// - one topic: [`wait`](Self::wait) / [`wait_into`](Self::wait_into) with a timeout;
/// - several topics, timers, sockets: attach the subscriber to a `WaitSet`
///   ([`Bus::waitset`](crate::Bus::waitset), [`attach`](Self::attach) — it implements
///   `SynchronousMultiplexing`) and call [`drain_into`](Self::drain_into) when it fires.
///
/// Every receiving method first consumes the pending wake-up events, so a WaitSet does not
/// fire again for samples already read. Read until empty ([`drain_into`](Self::drain_into)),
/// or later samples wait for the next wake-up.
pub struct Subscriber<T: Payload, S: Service = ipc::Service> {
    topic: Topic<T>,
    service: PubSubFactory<S, T, ()>,
    port: iceoryx2::port::subscriber::Subscriber<S, T, ()>,
    listener: Listener<S>,
    dead_publishers: AtomicU64,
}

impl<T: Payload, S: Service> Subscriber<T, S> {
    pub(crate) fn new(
        topic: Topic<T>,
        service: PubSubFactory<S, T, ()>,
        port: iceoryx2::port::subscriber::Subscriber<S, T, ()>,
        listener: Listener<S>,
    ) -> Self {
        Self { topic, service, port, listener, dead_publishers: AtomicU64::new(0) }
    }

    /// The topic this subscriber reads.
    pub fn topic(&self) -> Topic<T> {
        self.topic
    }

    /// Publishers currently connected to the service (all processes of the run).
    pub fn publisher_count(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    /// How many times a publisher of this topic was found dead (its process died and
    /// a dead-node cleanup ran, see [`Bus::cleanup_dead_nodes`](crate::Bus::cleanup_dead_nodes))
    /// since the last call; resets the count.
    pub fn take_dead_publisher_events(&self) -> u64 {
        self.dead_publishers.swap(0, Ordering::Relaxed)
    }

    /// The oldest unread sample, if any (consumes pending wake-ups; see the type docs).
    pub fn try_receive(&self) -> Result<Option<T>, BusError> {
        self.consume_events()?;
        self.receive_one()
    }

    /// Hands every unread sample, oldest first, to `f` straight from shared memory (no
    /// copy); returns how many. Consumes pending wake-ups first.
    pub fn drain_with(&self, mut f: impl FnMut(&T)) -> Result<usize, BusError> {
        self.consume_events()?;
        let mut n = 0;
        while let Some(sample) =
            self.port.receive().map_err(|source| BusError::Receive { service: self.topic.service_name(), source })?
        {
            f(sample.payload());
            n += 1;
        }
        Ok(n)
    }

    /// Appends copies of every unread sample, oldest first, to `out`; returns how many.
    pub fn drain_into(&self, out: &mut Vec<T>) -> Result<usize, BusError> {
        self.drain_with(|sample| out.push(*sample))
    }

    /// Copies of every unread sample, oldest first.
    pub fn drain(&self) -> Result<Vec<T>, BusError> {
        let mut out = Vec::new();
        self.drain_into(&mut out)?;
        Ok(out)
    }

    /// The newest unread sample, discarding older ones (for state-like topics such as
    /// `mocap/state`).
    pub fn latest(&self) -> Result<Option<T>, BusError> {
        let mut last = None;
        self.drain_with(|sample| last = Some(*sample))?;
        Ok(last)
    }

    /// Sleeps until samples arrive or `timeout` passes; returns the samples, oldest first.
    ///
    /// Returns at once if samples are already waiting. An empty result means the timeout
    /// passed, a signal interrupted the wait (check your ctrl-c flag), or a publisher of the
    /// topic was found dead ([`take_dead_publisher_events`](Self::take_dead_publisher_events)).
    pub fn wait(&self, timeout: Duration) -> Result<Vec<T>, BusError> {
        let mut out = Vec::new();
        self.wait_into(&mut out, timeout)?;
        Ok(out)
    }

    /// [`wait`](Self::wait) without allocating: appends to `out`, returns how many.
    pub fn wait_into(&self, out: &mut Vec<T>, timeout: Duration) -> Result<usize, BusError> {
        let start = Instant::now();
        let dead_before = self.dead_publishers.load(Ordering::Relaxed);
        let n = self.drain_into(out)?;
        if n > 0 || self.dead_publishers.load(Ordering::Relaxed) != dead_before {
            return Ok(n);
        }
        loop {
            let Some(remaining) = timeout.checked_sub(start.elapsed()) else {
                return Ok(0);
            };
            if remaining.is_zero() {
                return Ok(0);
            }
            match self.listener.timed_wait(|event| self.note_event(event), remaining) {
                Ok(_) => {}
                Err(ListenerWaitError::InterruptSignal) => return self.receive_all(out),
                Err(source) => {
                    return Err(BusError::Wait { service: self.topic.service_name(), source });
                }
            }
            let n = self.receive_all(out)?;
            if n > 0 || self.dead_publishers.load(Ordering::Relaxed) != dead_before {
                return Ok(n);
            }
            // A wake-up for samples already read: sleep again for the rest of the timeout.
        }
    }

    /// Attaches this subscriber to `waitset` as a notification: the WaitSet wakes whenever a
    /// sample is published (or a publisher is found dead). Drop the guard to detach.
    pub fn attach<'w>(&'w self, waitset: &'w WaitSet<S>) -> Result<WaitSetGuard<'w, 'w, S>, BusError>
    where
        Listener<S>: SynchronousMultiplexing,
    {
        waitset
            .attach_notification(self)
            .map_err(|source| BusError::WaitSetAttach { service: self.topic.service_name(), source })
    }

    /// The underlying iceoryx2 subscriber (escape hatch).
    pub fn port(&self) -> &iceoryx2::port::subscriber::Subscriber<S, T, ()> {
        &self.port
    }

    fn note_event(&self, event: EventActivation) {
        if event.id == NOTIFIER_DEAD_EVENT {
            self.dead_publishers.fetch_add(event.count.max(1), Ordering::Relaxed);
        }
    }

    fn consume_events(&self) -> Result<(), BusError> {
        self.listener
            .try_wait(|event| self.note_event(event))
            .map(|_| ())
            .map_err(|source| BusError::Wait { service: self.topic.service_name(), source })
    }

    fn receive_one(&self) -> Result<Option<T>, BusError> {
        self.port
            .receive()
            .map(|sample| sample.map(|s| *s.payload()))
            .map_err(|source| BusError::Receive { service: self.topic.service_name(), source })
    }

    fn receive_all(&self, out: &mut Vec<T>) -> Result<usize, BusError> {
        let mut n = 0;
        while let Some(sample) = self.receive_one()? {
            out.push(sample);
            n += 1;
        }
        Ok(n)
    }
}

impl<T: Payload, S: Service> FileDescriptorBased for Subscriber<T, S>
where
    Listener<S>: FileDescriptorBased,
{
    fn file_descriptor(&self) -> &FileDescriptor {
        self.listener.file_descriptor()
    }
}

impl<T: Payload, S: Service> SynchronousMultiplexing for Subscriber<T, S> where Listener<S>: SynchronousMultiplexing {}

impl<T: Payload, S: Service> core::fmt::Debug for Subscriber<T, S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Subscriber").field("service", &self.topic.service_name()).finish_non_exhaustive()
    }
}
