//! # brswarm-config
//!
//! The run config of brswarm: a TOML file whose every key has a documented unit and
//! default (`docs/architecture.md`, "Defaults"), `--set KEY=VALUE` overrides by dotted path (`docs/architecture.md`, "CLI"), and
//! validation whose errors name the key, the value and why.
//!
//! Sections: `[scenario]` ([`ScenarioConfig`]), `[game]` ([`GameConfig`]), `[reward]`
//! ([`RewardParams`], the game's type), `[prior]` ([`PriorConfig`]), `[workspace]`
//! ([`WorkspaceConfig`]), `[[obstacles]]` ([`ObstacleConfig`]), `[agent.<i>]`
//! ([`AgentConfig`]), `[coordinator]` ([`CoordinatorConfig`]), `[bridge]`
//! ([`BridgeConfig`]), `[mocap]` ([`MocapConfig`]), `[ros2]` ([`Ros2Config`]: the one ROS 2
//! domain), `[safety]` ([`SafetyConfig`]) and `[launch]` ([`LaunchConfig`]), and
//! `[[uncontrolled]]` bodies ([`UncontrolledConfig`]). [`schema::KEYS`] lists every key.
//! Relative paths in a config file are taken from the file's folder ([`paths`]); host
//! names are accepted where an address is, resolved when the config is built
//! ([`RunConfig::load`]).
//!
//! # Example
//! ```
//! use brswarm_config::RunConfig;
//! # let dir = std::env::temp_dir().join(format!("brswarm-config-lib-{}", std::process::id()));
//! # std::fs::create_dir_all(&dir).unwrap();
//! # let path = dir.join("swap4.toml");
//! # std::fs::write(&path, "[scenario]\nagents = 4\n").unwrap();
//! let config = RunConfig::load(&path, &["game.beta=0.05".into(), "agent.0.beta=0.01".into()])?;
//! assert_eq!(config.scenario().agents[0].beta, 0.01);
//! assert_eq!(config.scenario().agents[1].beta, 0.05);
//! let metadata = config.to_toml_string()?; // record the effective config with the run
//! assert_eq!(RunConfig::from_toml_str(&metadata, "metadata")?, config);
//!
//! let err = RunConfig::load(&path, &["agent.3.beta=-1".into()]).unwrap_err();
//! assert_eq!(err.to_string(), "agent.3.beta = -1.0 is invalid: the rationality level must be finite and >= 0 (0 plays the prior)");
//! # std::fs::remove_dir_all(&dir).unwrap();
//! # Ok::<(), brswarm_config::ConfigError>(())
//! ```

#![warn(missing_docs)]

mod address;
pub mod agent;
pub mod bridge;
mod check;
pub mod coordinator;
pub mod error;
pub mod game;
pub mod launch;
pub mod mocap;
pub mod obstacle;
pub mod paths;
pub mod prior;
pub mod reward;
pub mod ros2;
pub mod run_config;
pub mod safety;
pub mod scenario;
pub mod schema;
pub mod set;
#[cfg(test)]
mod test_support;
pub mod uncontrolled;
pub mod validate;
pub mod workspace;

pub use agent::AgentConfig;
pub use bridge::{BridgeBackend, BridgeConfig, ServiceMappingKind};
pub use brswarm_game::RewardParams;
pub use coordinator::CoordinatorConfig;
pub use error::ConfigError;
pub use game::{GameConfig, KernelChoice};
pub use launch::{DEFAULT_LIVE, LIVE_OFF, LaunchConfig, RestartPolicy};
pub use mocap::{MocapConfig, MocapSource, NATNET_VERSIONS, NatnetConnection};
pub use obstacle::ObstacleConfig;
pub use prior::PriorConfig;
pub use ros2::{DomainOrigin, MAX_ROS_DOMAIN_ID, ROS_DOMAIN_ENV, Ros2Config, RosDomain};
pub use run_config::RunConfig;
pub use safety::SafetyConfig;
pub use scenario::{ScenarioConfig, ScenarioKind};
pub use uncontrolled::{MAX_UNCONTROLLED, UncontrolledConfig};
pub use workspace::WorkspaceConfig;
