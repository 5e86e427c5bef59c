//! A ROS 2 node on RustDDS with its discovery spinner running.

use std::time::Duration;

use ros2_client::dds::rustdds::{DomainParticipantBuilder, Topic};
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile, ServiceTypeName, Subscription,
};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::{DdsOptions, Ros2Error, ServiceCaller, qos};

/// A ROS 2 node: one DDS participant (domain, interfaces from [`DdsOptions`]) with its
/// spinner on a background thread (it tracks which readers and writers matched, so
/// [`ServiceCaller::wait_for_service`] works). Dropping it stops the spinner.
pub struct Ros2Node {
    node: Node,
    options: DdsOptions,
}

impl std::fmt::Debug for Ros2Node {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Node").field("options", &self.options).finish_non_exhaustive()
    }
}

fn create_err(what: impl Into<String>, e: impl std::fmt::Display) -> Ros2Error {
    Ros2Error::Create { what: what.into(), why: e.to_string() }
}

/// Parses an absolute ROS 2 name such as `/cf1/cmd_full_state`.
pub fn ros_name(name: &str) -> Result<Name, Ros2Error> {
    Name::parse(name).map_err(|e| Ros2Error::Name { name: name.to_owned(), why: format!("{e:?}") })
}

impl Ros2Node {
    /// Joins the ROS 2 graph as node `/<namespace>/<name>` (no rosout, no parameter
    /// services).
    pub fn open(namespace: &str, name: &str, options: &DdsOptions) -> Result<Self, Ros2Error> {
        let mut builder = DomainParticipantBuilder::new(options.domain_id);
        if !options.only_networks.is_empty() {
            builder = builder.with_only_networks(options.only_networks.iter().copied());
        }
        let participant =
            builder.build().map_err(|e| create_err(format!("DDS participant in domain {}", options.domain_id), e))?;
        let context = Context::from_domain_participant(participant).map_err(|e| create_err("ROS 2 context", e))?;
        let node_name = NodeName::new(namespace, name)
            .map_err(|e| Ros2Error::Name { name: format!("{namespace}/{name}"), why: format!("{e:?}") })?;
        let mut node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(false).start_parameter_services(false))
            .map_err(|e| create_err(format!("ROS 2 node {namespace}/{name}"), e))?;
        let spinner = node.spinner().map_err(|e| create_err("ROS 2 spinner", e))?;
        std::thread::Builder::new()
            .name("ros2-spinner".into())
            .spawn(move || {
                // Ends when the node is dropped.
                let _ = futures::executor::block_on(spinner.spin());
            })
            .map_err(|e| create_err("ROS 2 spinner thread", e))?;
        Ok(Self { node, options: options.clone() })
    }

    /// The options the node was opened with.
    pub fn options(&self) -> &DdsOptions {
        &self.options
    }

    /// The underlying `ros2-client` node.
    pub fn node(&self) -> &Node {
        &self.node
    }

    /// The underlying `ros2-client` node, mutably.
    pub fn node_mut(&mut self) -> &mut Node {
        &mut self.node
    }

    /// The DDS topic `name` (absolute ROS name) of type `type_name`.
    fn topic(&mut self, name: &str, type_name: MessageTypeName, qos: &QosProfile) -> Result<Topic, Ros2Error> {
        self.node.create_topic(&ros_name(name)?, type_name, qos).map_err(|e| create_err(format!("topic {name}"), e))
    }

    /// A publisher of `M` on topic `name` (absolute ROS name, e.g. `/cf1/cmd_full_state`).
    pub fn publisher<M: Serialize>(
        &mut self,
        name: &str,
        type_name: MessageTypeName,
        qos: QosProfile,
    ) -> Result<Publisher<M>, Ros2Error> {
        let topic = self.topic(name, type_name, &qos)?;
        self.node.create_publisher(&topic, Some(qos)).map_err(|e| create_err(format!("publisher {name}"), e))
    }

    /// A subscription to `M` on topic `name`.
    pub fn subscription<M: DeserializeOwned + 'static>(
        &mut self,
        name: &str,
        type_name: MessageTypeName,
        qos: QosProfile,
    ) -> Result<Subscription<M>, Ros2Error> {
        let topic = self.topic(name, type_name, &qos)?;
        self.node.create_subscription(&topic, Some(qos)).map_err(|e| create_err(format!("subscription {name}"), e))
    }

    /// A client of service `name` (e.g. `/cf1/takeoff`) with [`qos::service`] and the
    /// options' service mapping.
    pub fn client<Req, Resp>(
        &mut self,
        name: &str,
        type_name: &ServiceTypeName,
    ) -> Result<ServiceCaller<Req, Resp>, Ros2Error>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        let client = self
            .node
            .create_client(self.options.service_mapping, &ros_name(name)?, type_name, qos::service(), qos::service())
            .map_err(|e| create_err(format!("service client {name}"), e))?;
        Ok(ServiceCaller::new(name, client))
    }

    /// A server of service `name` (tests and simulated peers).
    pub fn server<Req, Resp>(
        &mut self,
        name: &str,
        type_name: &ServiceTypeName,
    ) -> Result<ros2_client::Server<Req, Resp>, Ros2Error>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        self.node
            .create_server(self.options.service_mapping, &ros_name(name)?, type_name, qos::service(), qos::service())
            .map_err(|e| create_err(format!("service server {name}"), e))
    }
}

/// Runs `fut` to completion or until `timeout` passes; `None` on timeout.
pub fn block_on_timeout<F: std::future::Future>(fut: F, timeout: Duration) -> Option<F::Output> {
    let (tx, rx) = futures::channel::oneshot::channel::<()>();
    std::thread::spawn(move || {
        std::thread::sleep(timeout);
        let _ = tx.send(());
    });
    let fut = std::pin::pin!(fut);
    match futures::executor::block_on(futures::future::select(fut, rx)) {
        futures::future::Either::Left((out, _)) => Some(out),
        futures::future::Either::Right(_) => None,
    }
}
