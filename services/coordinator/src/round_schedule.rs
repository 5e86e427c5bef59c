//! Which agents best-respond in which round: the game's schedule
//! ([`brswarm_game::ibr_schedule`]), re-exported for the coordinator's users.

pub use brswarm_game::ibr_schedule::{iteration_rounds, mask_agents, wavefront_rounds};
