//! # brswarm-service
//!
//! The part every brswarm process shares, so each service's `main` stays a dozen lines:
//! [`ServiceArgs`] (`--run-id`, `--config`, `--set`), one process-wide signal handler
//! ([`Shutdown`]: SIGINT apart from SIGTERM/SIGHUP, through `signal-hook`; iceoryx2's own handler is disabled on
//! every node and waitset), and a [`ServiceContext`] holding the run's config, its bus,
//! a `health` heartbeat publisher and a `control` subscriber.
//!
//! # Example
//! ```no_run
//! use brswarm_msgs::ProcessKind;
//! use brswarm_service::{ServiceArgs, ServiceContext};
//! # fn main() -> Result<(), brswarm_service::ServiceError> {
//! let args = ServiceArgs { run_id: "demo".into(), config: "configs/swap4.toml".into(), set: vec![] };
//! let mut ctx = ServiceContext::start(ProcessKind::Mocap, "mocap", None, &args)?;
//! while !ctx.should_stop()? {
//!     ctx.heartbeat()?;
//!     std::thread::sleep(std::time::Duration::from_millis(10));
//! }
//! # Ok(())
//! # }
//! ```

pub mod affinity;
mod args;
mod cli;
mod context;
mod error;
mod flight_watch;
mod shutdown;
mod ticker;

pub use args::ServiceArgs;
pub use cli::{NoArgs, ServiceCli};
pub use context::{EXIT_LINGER, HEARTBEAT_PERIOD, ServiceContext};
pub use error::ServiceError;
pub use flight_watch::{BRIDGE_GONE_AFTER, FlightWatch, OUTLIVE_LIMIT, flight_down};
pub use shutdown::{Shutdown, SignalKind};
pub use ticker::Ticker;
