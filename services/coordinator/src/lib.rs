//! # brswarm-coordinator
//!
//! The coordinator of the brswarm stack (docs/architecture.md): it owns the cycle clock
//! (`coordinator.cycle_hz`), and every cycle snapshots `mocap/state`, plays iterated best
//! responses over the planners through `ibr/round` / `ibr/strategy` within the cycle
//! budget, and publishes the committed `plan`.
//!
//! The logic is plain and testable without IPC, one concept per module:
//! [`CycleClock`] (the grid of cycle starts), [`CycleBudget`] (budget and round
//! deadlines), [`round_schedule`] (the game's Jacobi / Gauss-Seidel / wavefront rounds), [`RoundTiming`]
//! (expected round durations), [`IbrCycle`] (the game's IBR state machine under the cycle's
//! clock — with no deadline missed it equals `Game::ibr`), [`AgentBook`] (late, silent, failed
//! planners, rejoins), [`initial_profile`] (straight line, advanced plan, hold), [`Snapshot`],
//! [`StartupGate`], [`run_end`] and [`messages`] (`ibr/round` and `plan` payloads).
//! [`Coordinator`] is the process around them: its start-up, then the control cycle in
//! four phases (begin cycle, play rounds, close cycle, idle; `cycle_loop.rs`).
//!
//! # Example
//! ```
//! use brswarm_coordinator::{CycleBudget, IbrCycle};
//! use brswarm_game::{Game, GameParams, Profile, Scenario};
//! use brswarm_coordinator::round_schedule::mask_agents;
//! // One Gauss-Seidel cycle of 3 agents with planners answering in 2 ms (simulated clock).
//! let game = Game::new(Scenario::swap(3, 4.0, 0.3, 0.1, 1000), GameParams::default()).unwrap();
//! let positions: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
//! let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
//! let start = Profile::straight_to_goals(&positions, &goals, 10, 0.2, 1.0);
//! let budget = CycleBudget::new(0, 90_000_000, 30_000_000);
//! let mut cycle = IbrCycle::new(&game, 0, 1, budget, positions.clone(), start, vec![true; 3]);
//! let mut now = 0;
//! while let Some(round) = cycle.next_round(now, |_| None) {
//!     now += 2_000_000;
//!     for i in mask_agents(round.mask) {
//!         let br = game.best_response(i, positions[i], cycle.profile(), cycle.stream_key(i, round.iteration));
//!         cycle.on_reply(i, 0, round.iteration, &br.actions, 2_000, now);
//!     }
//! }
//! let outcome = cycle.finish(now);
//! assert!(outcome.iterations >= 1 && outcome.rounds == 3 * outcome.iterations);
//! assert!(now <= 90_000_000);
//! ```

#![warn(missing_docs)]

pub mod agent_book;
mod args;
pub mod cycle_budget;
pub mod cycle_clock;
mod cycle_loop;
mod error;
pub mod ibr_cycle;
pub mod initial_profile;
pub mod messages;
pub mod round_schedule;
pub mod round_timing;
pub mod run_end;
mod service;
pub mod snapshot;
pub mod startup_gate;

pub use agent_book::{AgentBook, AgentRecord, FailReason, Incarnation};
pub use args::CoordinatorArgs;
pub use brswarm_game::ReplyOutcome;
pub use cycle_budget::CycleBudget;
pub use cycle_clock::CycleClock;
pub use error::CoordinatorError;
pub use ibr_cycle::{CycleOutcome, IbrCycle, RoundRequest};
pub use round_timing::RoundTiming;
pub use run_end::RunEnd;
pub use service::{Coordinator, CoordinatorOptions, CoordinatorReport, CycleStats, STARTUP_TIMEOUT, run};
pub use snapshot::Snapshot;
pub use startup_gate::{StartupGate, StartupNeeds};
