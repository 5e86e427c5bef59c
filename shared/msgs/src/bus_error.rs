//! Everything that can go wrong on the bus, naming the service or process involved.

use iceoryx2::node::{NodeCleanupFailure, NodeCreationFailure, NodeListFailure};
use iceoryx2::port::listener::{ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::{NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::update_connections::ConnectionFailure;
use iceoryx2::port::{LoanError, ReceiveError, SendError};
use iceoryx2::prelude::SemanticStringError;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::service_name::ServiceNameError;
use iceoryx2::waitset::{WaitSetAttachmentError, WaitSetCreateError};

/// A failure of [`Bus`](crate::Bus) or one of its ports. Every variant names the run,
/// process or service it happened on, and keeps the iceoryx2 error as its source.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// The run id is empty.
    #[error("run id must not be empty (it selects the iceoryx2 prefix of the run)")]
    EmptyRunId,
    /// The run id yields a prefix iceoryx2 rejects as a file name.
    #[error("run id {run_id:?} gives an invalid iceoryx2 prefix {prefix:?}: {source}")]
    InvalidPrefix {
        /// The run id given to [`Bus::open`](crate::Bus::open).
        run_id: String,
        /// The derived prefix.
        prefix: String,
        /// What iceoryx2 objected to.
        #[source]
        source: SemanticStringError,
    },
    /// The process name is not a valid iceoryx2 node name (too long, > 128 bytes).
    #[error("process name {process:?} is not a valid iceoryx2 node name: {source}")]
    InvalidProcessName {
        /// The process name given to [`Bus::open`](crate::Bus::open).
        process: String,
        /// What iceoryx2 objected to.
        #[source]
        source: SemanticStringError,
    },
    /// The iceoryx2 node could not be created.
    #[error("cannot create the iceoryx2 node of process {process:?} in run {run_id:?}: {source}")]
    NodeCreate {
        /// The process name.
        process: String,
        /// The run id.
        run_id: String,
        /// The iceoryx2 failure.
        #[source]
        source: NodeCreationFailure,
    },
    /// A service name was rejected by iceoryx2 (a bug in [`services`](crate::services)).
    #[error("invalid iceoryx2 service name {service:?}: {source}")]
    ServiceName {
        /// The service name.
        service: &'static str,
        /// What iceoryx2 objected to.
        #[source]
        source: ServiceNameError,
    },
    /// The publish-subscribe service could not be opened or created.
    #[error("cannot open or create publish-subscribe service {service:?}: {source}")]
    OpenPubSub {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure (e.g. `IncompatibleTypes` if another build changed a payload).
        #[source]
        source: PublishSubscribeOpenOrCreateError,
    },
    /// The paired event service could not be opened or created.
    #[error("cannot open or create event service {service:?}: {source}")]
    OpenEvent {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: EventOpenOrCreateError,
    },
    /// A publisher could not be created (e.g. `ExceedsMaxSupportedPublishers`).
    #[error("cannot create a publisher on {service:?}: {source}")]
    CreatePublisher {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: PublisherCreateError,
    },
    /// A subscriber could not be created (e.g. `ExceedsMaxSupportedSubscribers`).
    #[error("cannot create a subscriber on {service:?}: {source}")]
    CreateSubscriber {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: SubscriberCreateError,
    },
    /// The notifier that wakes subscribers could not be created.
    #[error("cannot create a notifier on event service {service:?}: {source}")]
    CreateNotifier {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: NotifierCreateError,
    },
    /// The listener a subscriber sleeps on could not be created.
    #[error("cannot create a listener on event service {service:?}: {source}")]
    CreateListener {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: ListenerCreateError,
    },
    /// No shared-memory sample could be loaned for publishing.
    #[error("cannot loan a sample on {service:?}: {source}")]
    Loan {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: LoanError,
    },
    /// A sample could not be delivered.
    #[error("cannot send a sample on {service:?}: {source}")]
    Send {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: SendError,
    },
    /// The wake-up event after a send could not be emitted.
    #[error("cannot notify the listeners of {service:?}: {source}")]
    Notify {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: NotifierNotifyError,
    },
    /// Connecting to new subscribers (to deliver history) failed.
    #[error("cannot update the connections of the publisher on {service:?}: {source}")]
    UpdateConnections {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: ConnectionFailure,
    },
    /// A sample could not be received.
    #[error("cannot receive from {service:?}: {source}")]
    Receive {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: ReceiveError,
    },
    /// Waiting for the wake-up event failed.
    #[error("cannot wait for events of {service:?}: {source}")]
    Wait {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: ListenerWaitError,
    },
    /// A WaitSet could not be created.
    #[error("cannot create a WaitSet for process {process:?}: {source}")]
    WaitSetCreate {
        /// The process name.
        process: String,
        /// The iceoryx2 failure.
        #[source]
        source: WaitSetCreateError,
    },
    /// A subscriber could not be attached to a WaitSet.
    #[error("cannot attach the subscriber of {service:?} to a WaitSet: {source}")]
    WaitSetAttach {
        /// The service name.
        service: &'static str,
        /// The iceoryx2 failure.
        #[source]
        source: WaitSetAttachmentError,
    },
    /// The nodes of the run could not be listed.
    #[error("cannot list the iceoryx2 nodes of run {run_id:?}: {source}")]
    NodeList {
        /// The run id.
        run_id: String,
        /// The iceoryx2 failure.
        #[source]
        source: NodeListFailure,
    },
    /// The resources of a dead node could not be removed.
    #[error("cannot clean up dead node {node:?} (pid {pid:?}) of run {run_id:?}: {source}")]
    NodeCleanup {
        /// The run id.
        run_id: String,
        /// The dead node's name (its process name).
        node: String,
        /// The dead process id, if known.
        pid: Option<u32>,
        /// The iceoryx2 failure.
        #[source]
        source: NodeCleanupFailure,
    },
    /// The leftover shared memory of a finished run could not be removed.
    #[error("cannot remove the iceoryx2 leftovers of run {run_id:?}: {source}")]
    RemoveLeftovers {
        /// The run id.
        run_id: String,
        /// The iceoryx2 failure.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}
