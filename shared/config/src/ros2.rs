//! `[ros2]`: the one ROS 2 domain every part of brswarm joins.
//!
//! The rule, everywhere (the bridge's Crazyswarm2 backend, the `poses` mocap source,
//! `brswarm check`, `brswarm emergency`, `brswarm fly`): the domain is `ros2.domain_id`
//! when the config (or a `--set`) gives it, else the environment variable
//! `ROS_DOMAIN_ID` as for every ROS 2 program, else 0. It is decided once, when the
//! config file is loaded ([`RunConfig::load`](crate::RunConfig::load); the text
//! constructors such as `from_toml_str` read no environment) and pinned: the effective
//! config the launcher writes for its processes (`runs/<id>/config.toml`) names it in
//! `ros2.domain_id`, so every process of a run joins the same domain. The deprecated
//! `mocap.ros_domain_id` is another spelling of `ros2.domain_id`.

use serde::{Deserialize, Serialize};

use crate::ConfigError;

/// The largest ROS 2 domain id (ROS 2's limit for the default port mapping).
pub const MAX_ROS_DOMAIN_ID: u16 = 232;

/// The environment variable a ROS 2 program takes its domain from.
pub const ROS_DOMAIN_ENV: &str = "ROS_DOMAIN_ID";

/// `[ros2]`: the ROS 2 domain.
///
/// # Example
/// ```
/// use brswarm_config::RunConfig;
/// let c = RunConfig::from_toml_str("[ros2]\ndomain_id = 7\n", "inline").unwrap();
/// assert_eq!(c.ros2.domain_id, Some(7));
/// assert_eq!(c.ros_domain().id, 7); // whatever ROS_DOMAIN_ID says
/// assert_eq!(c.mocap.ros_domain_id, 7); // the poses source joins the same domain
/// assert_eq!(brswarm_config::Ros2Config::default().domain_id, None);
/// ```
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ros2Config {
    /// `ros2.domain_id`: the ROS 2 (DDS) domain of the bridge, the `poses` mocap source and
    /// the CLI's ROS 2 clients, `0..=232`. Default unset: the environment's
    /// `ROS_DOMAIN_ID`, or 0 when that is unset or empty. After
    /// [`RunConfig::load`](crate::RunConfig::load) it holds the domain in force when one
    /// was given (key or environment).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub domain_id: Option<u32>,
    /// The domain in force, decided when the config was loaded.
    #[serde(skip)]
    pub(crate) in_force: RosDomain,
}

/// Where the domain in force came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DomainOrigin {
    /// `ros2.domain_id` (or its deprecated spelling `mocap.ros_domain_id`).
    Key,
    /// The environment variable `ROS_DOMAIN_ID`.
    Env,
    /// Neither was given: ROS 2's default domain 0.
    #[default]
    Default,
}

/// The ROS 2 domain in force and where it came from.
///
/// # Example
/// ```
/// use brswarm_config::{DomainOrigin, RosDomain};
/// let d = RosDomain { id: 7, origin: DomainOrigin::Env };
/// assert_eq!(d.to_string(), "ROS 2 domain 7 (from ROS_DOMAIN_ID)");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RosDomain {
    /// The domain id, `0..=232`.
    pub id: u16,
    /// Where it came from.
    pub origin: DomainOrigin,
}

impl std::fmt::Display for RosDomain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let from = match self.origin {
            DomainOrigin::Key => "from ros2.domain_id",
            DomainOrigin::Env => "from ROS_DOMAIN_ID",
            DomainOrigin::Default => "the default: ros2.domain_id and ROS_DOMAIN_ID unset",
        };
        write!(f, "ROS 2 domain {} ({from})", self.id)
    }
}

/// Two sections are equal when they give the same domain (where the domain in force
/// came from does not count: a recorded config names it as a key).
impl PartialEq for Ros2Config {
    fn eq(&self, other: &Self) -> bool {
        self.domain_id == other.domain_id && self.in_force.id == other.in_force.id
    }
}

impl Ros2Config {
    /// Checks `ros2.domain_id`, naming it.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self.domain_id {
            Some(d) if d > u32::from(MAX_ROS_DOMAIN_ID) => Err(ConfigError::invalid(
                "ros2.domain_id",
                d,
                format!("must be a ROS 2 domain id, 0..={MAX_ROS_DOMAIN_ID}"),
            )),
            _ => Ok(()),
        }
    }

    /// The domain in force by the rule: `ros2.domain_id`, else `env` (the value of
    /// `ROS_DOMAIN_ID`; `None`, empty or blank = unset), else 0. A bad `ROS_DOMAIN_ID` is
    /// an error naming it, but only when no key overrides it.
    pub fn resolve(&self, env: Option<&str>) -> Result<RosDomain, ConfigError> {
        self.validate()?;
        if let Some(d) = self.domain_id {
            let id = u16::try_from(d).unwrap_or(MAX_ROS_DOMAIN_ID);
            return Ok(RosDomain { id, origin: DomainOrigin::Key });
        }
        match env.map(str::trim).filter(|v| !v.is_empty()) {
            None => Ok(RosDomain::default()),
            Some(v) => match v.parse::<u16>() {
                Ok(id) if id <= MAX_ROS_DOMAIN_ID => Ok(RosDomain { id, origin: DomainOrigin::Env }),
                _ => Err(ConfigError::invalid(
                    ROS_DOMAIN_ENV,
                    format!("{v:?}"),
                    format!(
                        "the environment variable must be a ROS 2 domain id, 0..={MAX_ROS_DOMAIN_ID} (or set \
                         ros2.domain_id in the config, which overrides it)"
                    ),
                )),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RunConfig;
    use crate::test_support::rejects;

    fn load(text: &str, sets: &[&str], env: Option<&str>) -> Result<RunConfig, ConfigError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        RunConfig::from_toml_str_env(text, "t.toml", &sets, env)
    }

    #[test]
    fn the_environment_decides_unless_a_key_does() {
        let c = load("", &[], Some("7")).expect("env");
        assert_eq!(c.ros_domain(), RosDomain { id: 7, origin: DomainOrigin::Env });
        assert_eq!(c.mocap.ros_domain_id, 7, "the poses source joins the domain in force");
        let c = load("[ros2]\ndomain_id = 3\n", &[], Some("7")).expect("key");
        assert_eq!(c.ros_domain(), RosDomain { id: 3, origin: DomainOrigin::Key });
        assert_eq!(c.mocap.ros_domain_id, 3);
        let c = load("", &["ros2.domain_id=4"], Some("7")).expect("set");
        assert_eq!(c.ros_domain().id, 4);
        for unset in [None, Some(""), Some("  ")] {
            let c = load("", &[], unset).expect("unset");
            assert_eq!(c.ros_domain(), RosDomain::default());
            assert_eq!(c.mocap.ros_domain_id, 0);
        }
    }

    #[test]
    fn the_deprecated_mocap_key_is_the_same_key() {
        let c = load("[mocap]\nros_domain_id = 5\n", &[], Some("7")).expect("alias");
        assert_eq!(c.ros_domain(), RosDomain { id: 5, origin: DomainOrigin::Key });
        assert_eq!(c.ros2.domain_id, Some(5));
        assert_eq!(c.mocap.ros_domain_id, 5);
        assert!(load("[ros2]\ndomain_id = 5\n[mocap]\nros_domain_id = 5\n", &[], None).is_ok());
        let e = load("[ros2]\ndomain_id = 5\n[mocap]\nros_domain_id = 6\n", &[], None).unwrap_err();
        assert_eq!(e.key(), Some("mocap.ros_domain_id"), "{e}");
        assert!(e.to_string().contains("ros2.domain_id = 5"), "{e}");
    }

    #[test]
    fn bad_domains_are_named() {
        rejects(&["ros2.domain_id=233"], "ros2.domain_id");
        rejects(&["mocap.ros_domain_id=233"], "mocap.ros_domain_id");
        let e = load("", &[], Some("seven")).unwrap_err();
        assert_eq!(e.key(), Some(ROS_DOMAIN_ENV), "{e}");
        assert!(e.to_string().contains("\"seven\""), "{e}");
        assert!(load("", &[], Some("233")).is_err());
        assert!(load("[ros2]\ndomain_id = 1\n", &[], Some("seven")).is_ok(), "the key overrides a bad variable");
    }

    #[test]
    fn the_recorded_config_loads_back_to_the_same_domain() {
        let c = load("[mocap]\nros_domain_id = 5\n", &[], None).expect("alias");
        let text = c.to_toml_string().expect("toml");
        assert!(!text.contains("ros_domain_id"), "the alias is not written back: {text}");
        assert_eq!(load(&text, &[], Some("9")).expect("reload"), c);
        let c = load("", &[], Some("7")).expect("env");
        assert_eq!(c.ros2.domain_id, Some(7), "the environment's domain is pinned");
        let text = c.to_toml_string().expect("toml");
        let back = load(&text, &[], Some("9")).expect("reload");
        assert_eq!((back.ros_domain().id, back.mocap.ros_domain_id), (7, 7), "{text}");
        assert_eq!(back, c);
        let c = load("", &[], None).expect("default");
        assert!(!c.to_toml_string().expect("toml").contains("domain_id"));
    }

    #[test]
    fn display_names_the_origin() {
        assert_eq!(RosDomain { id: 3, origin: DomainOrigin::Key }.to_string(), "ROS 2 domain 3 (from ros2.domain_id)");
        assert!(RosDomain::default().to_string().starts_with("ROS 2 domain 0 (the default"));
    }
}
