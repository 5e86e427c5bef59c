//! One process's connection to the bus of a run: an iceoryx2 node with its own prefix.

use iceoryx2::config::Config;
use iceoryx2::node::NodeView as _;
use iceoryx2::prelude::{
    EventId, FileName, Node, NodeBuilder, NodeName, NodeState, SemanticString as _, ServiceName, SignalHandlingMode,
    WaitSet, WaitSetBuilder, ipc, ipc_threadsafe,
};
use iceoryx2::service::Service;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use crate::{
    BusError, Header, NodeInfo, NodeLiveness, Payload, Publisher, Subscriber, Topic, iceoryx_prefix, run_id_hash,
};

/// Event id a publisher emits after every sample.
pub(crate) const SAMPLE_EVENT: EventId = EventId::new(1);
/// Event id iceoryx2 emits to listeners when a notifier (a publisher's) is found dead.
pub(crate) const NOTIFIER_DEAD_EVENT: EventId = EventId::new(2);
/// Largest event id of the paired event services.
const EVENT_ID_MAX: usize = 7;

/// The publish-subscribe service of a topic and its paired event service.
type TopicServices<S, T> = (PubSubFactory<S, T, ()>, EventFactory<S>);

/// The bus over `ipc::Service`: ports are `!Send` (the usual choice, one thread per port).
pub type Bus = BusOn<ipc::Service>;

/// The bus over `ipc_threadsafe::Service`: ports are `Send + Sync` and may cross threads
/// (each call takes a lock; slightly slower).
pub type ThreadsafeBus = BusOn<ipc_threadsafe::Service>;

/// One process's handle on the bus of a run.
///
/// Owns an iceoryx2 node named after the process, created with a private [`Config`] whose
/// `global.prefix` is derived from the run id ([`iceoryx_prefix`]) — runs and tests never
/// see each other — and with signal handling disabled (handle ctrl-c with `ctrlc`, in one
/// place; iceoryx2 would otherwise install its own handler on the first wait).
///
/// Creating the node also cleans up dead nodes of the run (iceoryx2's default).
pub struct BusOn<S: Service> {
    node: Node<S>,
    run_id: String,
    run_id_hash: u64,
    process_name: String,
}

impl<S: Service> BusOn<S> {
    /// Joins the bus of run `run_id` as `process_name` (e.g. `"planner-3"`; it names the
    /// node in [`nodes`](Self::nodes)).
    pub fn open(run_id: &str, process_name: &str) -> Result<Self, BusError> {
        Self::open_with(run_id, process_name, Self::run_config(run_id)?)
    }

    /// Joins the bus of run `run_id` as a watcher named `process_name` (`brswarm top`):
    /// like [`open`](Self::open), but this node never cleans up after dead nodes (not
    /// when it is created, opens a service or goes away), so that the run's own
    /// processes find their dead peers exactly as they would without it (the
    /// coordinator fails a planner whose node it finds dead). A watcher should only
    /// subscribe (see [`TopicLimits`](crate::TopicLimits) for the slots it may take).
    pub fn observe(run_id: &str, process_name: &str) -> Result<Self, BusError> {
        let mut config = Self::run_config(run_id)?;
        config.global.node.cleanup_dead_nodes_on_creation = false;
        config.global.node.cleanup_dead_nodes_on_destruction = false;
        config.global.service.cleanup_dead_nodes_on_open = false;
        Self::open_with(run_id, process_name, config)
    }

    fn open_with(run_id: &str, process_name: &str, config: Config) -> Result<Self, BusError> {
        let name = NodeName::new(process_name)
            .map_err(|source| BusError::InvalidProcessName { process: process_name.to_owned(), source })?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<S>()
            .map_err(|source| BusError::NodeCreate {
                process: process_name.to_owned(),
                run_id: run_id.to_owned(),
                source,
            })?;
        Ok(Self {
            node,
            run_id: run_id.to_owned(),
            run_id_hash: run_id_hash(run_id),
            process_name: process_name.to_owned(),
        })
    }

    /// The iceoryx2 [`Config`] of run `run_id`: defaults (no config file is read) with
    /// `global.prefix` = [`iceoryx_prefix`]`(run_id)`.
    pub fn run_config(run_id: &str) -> Result<Config, BusError> {
        if run_id.is_empty() {
            return Err(BusError::EmptyRunId);
        }
        let prefix = iceoryx_prefix(run_id);
        let mut config = Config::default();
        config.global.prefix = FileName::new(prefix.as_bytes()).map_err(|source| BusError::InvalidPrefix {
            run_id: run_id.to_owned(),
            prefix: prefix.clone(),
            source,
        })?;
        Ok(config)
    }

    /// The run id this bus was opened with.
    pub fn run_id(&self) -> &str {
        &self.run_id
    }

    /// [`run_id_hash`] of the run id: the `run_id` of every header this process sends.
    pub fn run_id_hash(&self) -> u64 {
        self.run_id_hash
    }

    /// The process name this bus was opened with.
    pub fn process_name(&self) -> &str {
        &self.process_name
    }

    /// A header for this run and `cycle`, stamped now.
    pub fn header(&self, cycle: u64) -> Header {
        Header::now(self.run_id_hash, cycle)
    }

    /// The underlying iceoryx2 node (escape hatch).
    pub fn node(&self) -> &Node<S> {
        &self.node
    }

    /// A publisher on `topic` (opening or creating the service and its event service with
    /// the topic's [`limits`](crate::TopicId::limits)).
    pub fn publisher<T: Payload>(&self, topic: Topic<T>) -> Result<Publisher<T, S>, BusError> {
        let (pubsub, event) = self.open_services(topic)?;
        let service = topic.service_name();
        let port = pubsub
            .publisher_builder()
            .max_loaned_samples(topic.limits().publisher_max_loaned_samples)
            .create()
            .map_err(|source| BusError::CreatePublisher { service, source })?;
        let notifier = event
            .notifier_builder()
            .default_event_id(SAMPLE_EVENT)
            .create()
            .map_err(|source| BusError::CreateNotifier { service, source })?;
        Ok(Publisher::new(topic, pubsub, port, notifier))
    }

    /// A subscriber on `topic`, with a buffer of the topic's
    /// [`subscriber_max_buffer_size`](crate::TopicLimits::subscriber_max_buffer_size).
    ///
    /// It receives only samples published after it was created (plus the history of
    /// `control`).
    pub fn subscriber<T: Payload>(&self, topic: Topic<T>) -> Result<Subscriber<T, S>, BusError> {
        let (pubsub, event) = self.open_services(topic)?;
        Self::subscriber_on(topic, pubsub, &event)
    }

    /// A subscriber port on `pubsub` sleeping on a listener of `event`.
    fn subscriber_on<T: Payload>(
        topic: Topic<T>,
        pubsub: PubSubFactory<S, T, ()>,
        event: &EventFactory<S>,
    ) -> Result<Subscriber<T, S>, BusError> {
        let service = topic.service_name();
        let listener =
            event.listener_builder().create().map_err(|source| BusError::CreateListener { service, source })?;
        let port = pubsub
            .subscriber_builder()
            .buffer_size(topic.limits().subscriber_max_buffer_size)
            .create()
            .map_err(|source| BusError::CreateSubscriber { service, source })?;
        Ok(Subscriber::new(topic, pubsub, port, listener))
    }

    /// A WaitSet with signal handling disabled, to sleep on several subscribers at once
    /// (see [`Subscriber::attach`]).
    pub fn waitset(&self) -> Result<WaitSet<S>, BusError> {
        WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<S>()
            .map_err(|source| BusError::WaitSetCreate { process: self.process_name.clone(), source })
    }

    /// Every node (process) of this run, this one included.
    pub fn nodes(&self) -> Result<Vec<NodeInfo>, BusError> {
        let mut nodes = Vec::new();
        self.list_nodes(|state| {
            nodes.push(self.node_info(&state));
        })?;
        Ok(nodes)
    }

    /// Finds the dead nodes of this run (processes that crashed or were killed), removes
    /// their stale resources and returns them.
    ///
    /// Removing a dead publisher emits the notifier-dead event on its topic: subscribers
    /// of that topic wake up and count it in
    /// [`Subscriber::take_dead_publisher_events`]. A node another process is already
    /// cleaning up is still reported.
    pub fn cleanup_dead_nodes(&self) -> Result<Vec<NodeInfo>, BusError> {
        let mut dead = Vec::new();
        let mut failure = None;
        self.list_nodes(|state| {
            if let NodeState::Dead(view) = state {
                let info = self.node_info(&NodeState::Dead(view.clone()));
                match view.try_remove_stale_resources() {
                    Ok(())
                    | Err(iceoryx2::node::NodeCleanupFailure::ResourcesAlreadyCleanedUp)
                    | Err(iceoryx2::node::NodeCleanupFailure::AnotherInstanceIsCleaningUpTheNode) => {}
                    Err(source) => {
                        failure.get_or_insert(BusError::NodeCleanup {
                            run_id: self.run_id.clone(),
                            node: info.name.clone(),
                            pid: info.pid,
                            source,
                        });
                    }
                }
                dead.push(info);
            }
        })?;
        match failure {
            Some(e) => Err(e),
            None => Ok(dead),
        }
    }

    /// Removes what iceoryx2 leaves behind after the last process of run `run_id` exited:
    /// stale resources of dead nodes and the run's 16-byte node-counter segment in
    /// `/dev/shm` (iceoryx2 keeps it per prefix on purpose).
    ///
    /// Call it once the run is over (the launcher after its children exited; tests after
    /// dropping their buses). Returns `Ok(false)` and removes nothing while any node of the
    /// run is alive. A process that *starts* joining the run during the call may fail.
    pub fn remove_run_leftovers(run_id: &str) -> Result<bool, BusError> {
        let config = Self::run_config(run_id)?;
        let mut alive = false;
        let mut failure = None;
        Node::<S>::list(&config, |state| {
            match state {
                NodeState::Dead(view) => {
                    if let Err(source) = view.try_remove_stale_resources() {
                        failure.get_or_insert(source);
                    }
                }
                _ => alive = true,
            }
            iceoryx2::prelude::CallbackProgression::Continue
        })
        .map_err(|source| BusError::NodeList { run_id: run_id.to_owned(), source })?;
        if alive {
            return Ok(false);
        }
        if let Some(source) = failure {
            return Err(BusError::RemoveLeftovers { run_id: run_id.to_owned(), source: Box::new(source) });
        }
        // SAFETY: no node of this prefix is alive (checked above), so no process uses the
        // segment; iceoryx2 recreates it when a node of the prefix is created again.
        unsafe { iceoryx2::testing::remove_global_mgmt_segment::<S>(&config) }
            .map(|_| true)
            .map_err(|source| BusError::RemoveLeftovers { run_id: run_id.to_owned(), source: Box::new(source) })
    }

    fn list_nodes(&self, mut f: impl FnMut(NodeState<S>)) -> Result<(), BusError> {
        Node::<S>::list(self.node.config(), |state| {
            f(state);
            iceoryx2::prelude::CallbackProgression::Continue
        })
        .map_err(|source| BusError::NodeList { run_id: self.run_id.clone(), source })
    }

    fn node_info(&self, state: &NodeState<S>) -> NodeInfo {
        let (details, liveness) = match state {
            NodeState::Alive(view) => (view.details().clone(), NodeLiveness::Alive),
            NodeState::Dead(view) => (view.details().clone(), NodeLiveness::Dead),
            NodeState::Inaccessible(_) => (None, NodeLiveness::Inaccessible),
            NodeState::Undefined(_) => (None, NodeLiveness::Undefined),
        };
        NodeInfo {
            name: details.as_ref().map(|d| d.name().as_str().to_owned()).unwrap_or_default(),
            pid: details.as_ref().map(|d| d.process_id().value() as u32),
            liveness,
            is_self: state.node_id() == self.node.id(),
        }
    }

    /// A publisher on `topic` that can also wake each of `addressees` subscribers on its
    /// own ([`Publisher::publish_to`]); [`publish`](Publisher::publish) still wakes all.
    ///
    /// # Example
    /// ```
    /// use brswarm_msgs::{Bus, topic};
    /// use std::time::Duration;
    /// let bus = Bus::open("doc-addressed", "p").unwrap();
    /// let rounds = bus.addressed_publisher(topic::IBR_ROUND, 2).unwrap();
    /// let to_one = bus.addressed_subscriber(topic::IBR_ROUND, 1).unwrap();
    /// let waitset = bus.waitset().unwrap();
    /// let _guard = to_one.attach(&waitset).unwrap();
    /// rounds.publish_to(&brswarm_msgs::IbrRound::ZERO, 0b10).unwrap();
    /// let mut woke = false;
    /// waitset.wait_and_process_once_with_timeout(|_| { woke = true; iceoryx2::prelude::CallbackProgression::Continue }, Duration::from_secs(1)).unwrap();
    /// assert!(woke);
    /// assert_eq!(to_one.drain().unwrap().len(), 1);
    /// ```
    pub fn addressed_publisher<T: Payload>(
        &self,
        topic: Topic<T>,
        addressees: usize,
    ) -> Result<Publisher<T, S>, BusError> {
        let publisher = self.publisher(topic)?;
        let service = topic.service_name();
        let notifiers = (0..addressees.min(32))
            .map(|i| {
                self.open_addressed_event(topic, i)?
                    .notifier_builder()
                    .default_event_id(SAMPLE_EVENT)
                    .create()
                    .map_err(|source| BusError::CreateNotifier { service, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(publisher.with_addressees(notifiers))
    }

    /// A subscriber on `topic` that sleeps on addressee `addressee`'s own event: woken by
    /// [`Publisher::publish_to`] with its bit set (and by nothing else), it still receives
    /// every sample of the topic.
    pub fn addressed_subscriber<T: Payload>(
        &self,
        topic: Topic<T>,
        addressee: usize,
    ) -> Result<Subscriber<T, S>, BusError> {
        let (pubsub, _) = self.open_services(topic)?;
        Self::subscriber_on(topic, pubsub, &self.open_addressed_event(topic, addressee)?)
    }

    /// The event service `<topic>/to/<addressee>`.
    fn open_addressed_event<T: Payload>(&self, topic: Topic<T>, addressee: usize) -> Result<EventFactory<S>, BusError> {
        let service = topic.service_name();
        let name = ServiceName::new(&format!("{service}/to/{addressee}"))
            .map_err(|source| BusError::ServiceName { service, source })?;
        self.open_event(topic, &name, None)
    }

    /// Opens or creates the event service `name` of `topic` with the topic's limits;
    /// with `dead_event`, the listeners get that event when a notifier's process dies.
    fn open_event<T: Payload>(
        &self,
        topic: Topic<T>,
        name: &ServiceName,
        dead_event: Option<EventId>,
    ) -> Result<EventFactory<S>, BusError> {
        let service = topic.service_name();
        let limits = topic.limits();
        let builder = self
            .node
            .service_builder(name)
            .event()
            .max_notifiers(limits.max_publishers)
            .max_listeners(limits.max_subscribers)
            .max_nodes(limits.max_nodes)
            .event_id_max_value(EVENT_ID_MAX);
        let builder = match dead_event {
            Some(event) => builder.notifier_dead_event(event),
            None => builder,
        };
        builder.open_or_create().map_err(|source| BusError::OpenEvent { service, source })
    }

    fn open_services<T: Payload>(&self, topic: Topic<T>) -> Result<TopicServices<S, T>, BusError> {
        let service = topic.service_name();
        let limits = topic.limits();
        let name = ServiceName::new(service).map_err(|source| BusError::ServiceName { service, source })?;
        let pubsub = self
            .node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .max_publishers(limits.max_publishers)
            .max_subscribers(limits.max_subscribers)
            .max_nodes(limits.max_nodes)
            .subscriber_max_buffer_size(limits.subscriber_max_buffer_size)
            .history_size(limits.history_size)
            .subscriber_max_borrowed_samples(limits.subscriber_max_borrowed_samples)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|source| BusError::OpenPubSub { service, source })?;
        let event = self.open_event(topic, &name, Some(NOTIFIER_DEAD_EVENT))?;
        Ok((pubsub, event))
    }
}

impl<S: Service> core::fmt::Debug for BusOn<S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Bus")
            .field("run_id", &self.run_id)
            .field("process_name", &self.process_name)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests;
