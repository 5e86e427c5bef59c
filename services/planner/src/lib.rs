//! # brswarm-planner
//!
//! One agent's planner of the brswarm stack (`docs/architecture.md`, "Processes and topics"): a process per agent, pinned to
//! a core, that sleeps on `ibr/round` and answers every round whose `respond_mask`
//! includes its agent with its bounded-rational best response (`brswarm-game`) on
//! `ibr/strategy`: expected actions and trajectory, ESS, KL bits, log Z, samples and
//! compute time. It uses its own β_i and N_i from the config (`agent.<i>.*` overrides)
//! and the random stream (run seed, agent, cycle, iteration), so any recorded round can
//! be recomputed bit-identically. It beats `health` every 200 ms and exits on
//! `control` Stop or SIGINT/SIGTERM.
//!
//! - [`Planner`]: the best-response engine, no IPC ([`Planner::respond`] maps a round to
//!   its reply);
//! - [`PlannerService`]: the process loop around it (WaitSet, heartbeat, control);
//! - the message arrays ↔ `brswarm_game` types conversions are `brswarm_wire`'s, the
//!   pinning (`sched_setaffinity`) is `brswarm_service::affinity`.
//!
//! # Example
//! ```
//! use brswarm_config::RunConfig;
//! use brswarm_msgs::IbrRound;
//! use brswarm_planner::{Planner, PlannerOptions};
//! let config = RunConfig::from_toml_str_with_sets("", "inline", &["scenario.agents=2".into(), "game.samples=500".into()])?;
//! let planner = Planner::new(&config, 0, PlannerOptions::default())?;
//! let game = planner.game();
//! let mut round = IbrRound { n_agents: 2, horizon: 10, ..IbrRound::ZERO };
//! round.set_respond(0, true);
//! for (i, a) in game.scenario.agents.iter().enumerate() {
//!     round.position_m[i] = [a.start.x, a.start.y, a.start.z];
//!     round.trajectories[i].points[..10].fill([a.start.x, a.start.y, a.start.z]); // others hover
//! }
//! let reply = planner.respond(&round)?;
//! assert_eq!(reply.samples, 500);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod args;
mod error;
mod planner;
mod service;

pub use args::PlannerArgs;
pub use error::{PlannerError, RoundError};
pub use planner::{Planner, PlannerOptions};
pub use service::{IDLE_WAKE, PlannerReport, PlannerService, run};
