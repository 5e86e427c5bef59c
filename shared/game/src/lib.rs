//! # brswarm-game
//!
//! The bounded-rational game of the paper, as pure math: no IPC, no I/O.
//!
//! Each agent's strategy is a distribution over action sequences; its bounded-rational
//! best response π*(a) ∝ q(a)·exp(β·U(a)) is computed by self-normalised importance
//! sampling from the uniform default policy q ([`Sampler`]); agents reach a
//! bounded-rational Nash equilibrium by iterated best response ([`Game::ibr`], one
//! [`IbrMachine`] shared with the stack's coordinator); a
//! receding-horizon [episode](Game::run_episode) executes the first action of every
//! committed plan and replans.
//!
//! Units: metres, seconds, metres per second; utilities are unitless.
//!
//! # Example
//! ```
//! use brswarm_game::{Game, GameParams, Scenario};
//! // A 2-agent head-on swap over 2 m, 2000 samples per best response.
//! let mut params = GameParams::default();
//! params.steps = 20;
//! let game = Game::new(Scenario::swap(2, 2.0, 0.3, 0.1, 2000), params).unwrap();
//! let result = game.run_episode(7, |_| {});
//! assert!(result.metrics.min_separation_m > 0.25);
//! ```

pub mod aabb;
pub mod agent;
pub mod best_response;
pub mod beta_estimate;
pub mod body_prediction;
pub mod counter_rng;
pub mod dynamics;
pub mod episode;
pub mod error;
pub mod game;
pub mod ibr;
pub mod ibr_machine;
pub mod ibr_schedule;
pub mod kernel;
pub mod kl_budget;
pub mod metrics;
pub mod others_beta;
pub mod others_tracker;
pub mod params;
pub mod prior;
pub mod profile;
pub mod proposal;
pub mod reward;
pub mod sampling;
pub mod scenario;
pub mod scripted_path;
pub mod shield;
pub mod simd;
pub mod strategy;
pub mod stream;
pub mod uncontrolled;
pub mod uncontrolled_bodies;
pub mod weights;

pub use aabb::Aabb;
pub use agent::AgentSpec;
pub use best_response::{BestResponseInput, CHUNK_SAMPLES, MAX_SAMPLES, Sampler, TiltedMoments};
pub use body_prediction::{BodyObservation, BodyPredictor};
pub use counter_rng::CounterRng;
pub use episode::{EpisodeResult, StepRecord};
pub use error::GameError;
pub use game::Game;
pub use ibr::{Beliefs, IbrOrder, IbrOutcome, IbrParams, IbrStop, IbrStreams, IterationRecord, ResponseEvent};
pub use ibr_machine::{IbrMachine, MachineOutcome, ReplyOutcome, RoundSpec};
pub use ibr_schedule::gauss_seidel_order;
pub use kernel::Kernel;
pub use metrics::{AgentMetrics, EpisodeMetrics};
pub use others_beta::{Assumed, OthersBeta, OthersPrediction};
pub use others_tracker::OthersTracker;
pub use params::{GameParams, MAX_AGENTS, MAX_HORIZON, MAX_UNCONTROLLED};
pub use prior::PriorParams;
pub use profile::Profile;
pub use proposal::{Proposal, ProposalParams};
pub use reward::{RewardModel, RewardParams};
pub use sampling::Sampling;
pub use scenario::Scenario;
pub use scripted_path::ScriptedPath;
pub use strategy::Strategy;
pub use stream::StreamKey;
pub use uncontrolled::{UncontrolledModel, UncontrolledSpec};
pub use uncontrolled_bodies::UncontrolledBodies;
pub use weights::WeightAccumulator;
