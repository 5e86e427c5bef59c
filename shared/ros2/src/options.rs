//! Where a node talks: DDS domain, network interfaces, service mapping.

use std::net::IpAddr;

use ros2_client::ServiceMapping;

use crate::Ros2Error;

/// Largest ROS 2 domain id (the DDS port mapping leaves 0..=232).
pub const MAX_DOMAIN_ID: u16 = 232;

/// How a [`Ros2Node`](crate::Ros2Node) joins the ROS 2 graph.
///
/// # Example
/// ```
/// use brswarm_ros2::DdsOptions;
/// let o = DdsOptions::default();
/// assert_eq!(o.domain_id, 0);
/// assert!(o.only_networks.is_empty()); // every interface
/// let o = DdsOptions::from_values(Some("7"), Some("1")).unwrap();
/// assert_eq!(o.domain_id, 7);
/// assert_eq!(o.only_networks, vec!["127.0.0.1".parse::<std::net::IpAddr>().unwrap()]);
/// assert!(DdsOptions::from_values(Some("300"), None).is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DdsOptions {
    /// DDS domain = ROS 2 `ROS_DOMAIN_ID` (default 0).
    pub domain_id: u16,
    /// Local interface addresses to use for discovery and data; empty (default) = all.
    /// `ROS_LOCALHOST_ONLY=1` makes it `[127.0.0.1]`.
    pub only_networks: Vec<IpAddr>,
    /// Wire format of service requests and replies: `Cyclone` (default: the peer runs
    /// `rmw_cyclonedds_cpp`), `Enhanced` (Fast DDS, ROS 2 Jazzy's default RMW) or `Basic`.
    pub service_mapping: ServiceMapping,
}

impl Default for DdsOptions {
    fn default() -> Self {
        Self { domain_id: 0, only_networks: Vec::new(), service_mapping: ServiceMapping::Cyclone }
    }
}

impl DdsOptions {
    /// Options from the ROS 2 environment: `ROS_DOMAIN_ID` (default 0) and
    /// `ROS_LOCALHOST_ONLY` (`1` = loopback only).
    pub fn from_env() -> Result<Self, Ros2Error> {
        let domain = std::env::var("ROS_DOMAIN_ID").ok();
        let local = std::env::var("ROS_LOCALHOST_ONLY").ok();
        Self::from_values(domain.as_deref(), local.as_deref())
    }

    /// Options from the values of `ROS_DOMAIN_ID` and `ROS_LOCALHOST_ONLY` (None =
    /// unset; an empty `ROS_DOMAIN_ID` counts as unset, as in ROS 2).
    pub fn from_values(domain_id: Option<&str>, localhost_only: Option<&str>) -> Result<Self, Ros2Error> {
        let mut o = Self::default();
        if let Some(d) = domain_id.map(str::trim).filter(|d| !d.is_empty()) {
            o.domain_id = parse_domain_id("ROS_DOMAIN_ID", d)?;
        }
        if localhost_only.map(str::trim) == Some("1") {
            o.only_networks = vec![IpAddr::from([127, 0, 0, 1])];
        }
        Ok(o)
    }
}

/// Parses a domain id, naming `source_name` in the error.
pub fn parse_domain_id(source_name: &str, value: &str) -> Result<u16, Ros2Error> {
    value
        .trim()
        .parse::<u16>()
        .ok()
        .filter(|d| *d <= MAX_DOMAIN_ID)
        .ok_or_else(|| Ros2Error::DomainId { source_name: source_name.to_owned(), value: value.to_owned() })
}

/// Parses an interface address, naming `source_name` in the error.
pub fn parse_interface(source_name: &str, value: &str) -> Result<IpAddr, Ros2Error> {
    value
        .trim()
        .parse()
        .map_err(|_| Ros2Error::Interface { source_name: source_name.to_owned(), value: value.to_owned() })
}
