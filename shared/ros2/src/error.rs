//! Errors of the ROS 2 helpers.

/// What went wrong talking ROS 2.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Ros2Error {
    /// `ROS_DOMAIN_ID` (or a configured domain id) is not an integer in `0..=232`.
    #[error("{source_name} = {value:?} is not a ROS 2 domain id (an integer 0..=232)")]
    DomainId {
        /// Where the value came from (`ROS_DOMAIN_ID`, a config key).
        source_name: String,
        /// The value, as given.
        value: String,
    },
    /// A network interface address is not an IP address.
    #[error("{source_name} = {value:?} is not an IP address")]
    Interface {
        /// Where the value came from.
        source_name: String,
        /// The value, as given.
        value: String,
    },
    /// A topic or service name is not a valid ROS 2 name.
    #[error("{name:?} is not a valid ROS 2 name: {why}")]
    Name {
        /// The name.
        name: String,
        /// What is wrong.
        why: String,
    },
    /// Creating the DDS participant, node, topic, reader or writer failed.
    #[error("creating {what} failed: {why}")]
    Create {
        /// What was being created (e.g. `publisher rt/cf1/cmd_full_state`).
        what: String,
        /// The middleware's message.
        why: String,
    },
    /// Publishing or sending a request failed.
    #[error("writing to {topic} failed: {why}")]
    Write {
        /// The topic or service.
        topic: String,
        /// The middleware's message.
        why: String,
    },
    /// Reading a sample or response failed.
    #[error("reading from {topic} failed: {why}")]
    Read {
        /// The topic or service.
        topic: String,
        /// The middleware's message.
        why: String,
    },
    /// No server appeared for a service in time.
    #[error(
        "service {service} did not appear within {waited_s} s (is the Crazyswarm2 server running on ROS_DOMAIN_ID {domain_id}?)"
    )]
    ServiceNotFound {
        /// The service, e.g. `/all/emergency`.
        service: String,
        /// How long we waited, s.
        waited_s: f64,
        /// The DDS domain we looked in.
        domain_id: u16,
    },
    /// A service call got no response.
    #[error("service {service}: no response after {attempts} attempts of {timeout_ms} ms each")]
    ServiceTimeout {
        /// The service.
        service: String,
        /// Requests sent.
        attempts: u32,
        /// Time waited per request, ms.
        timeout_ms: u64,
    },
}
