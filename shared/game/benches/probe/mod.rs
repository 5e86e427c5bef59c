//! The best response the kernel benchmarks time (`benches/best_response.rs`,
//! `examples/kernel_throughput.rs`): agent 0 of a swap on a 6 m circle at β = 0.1,
//! against the others flying straight to their goals, on the stream of seed 1, cycle 0.

use brswarm_game::{BestResponseInput, Game, Profile, StreamKey};
use nalgebra::Vector3;

/// Every agent flying straight from its start to its goal over `horizon` steps of 0.2 s
/// at 1 m/s.
pub fn straight_profile(game: &Game, horizon: usize) -> Profile {
    let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
    let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
    Profile::straight_to_goals(&starts, &goals, horizon, 0.2, 1.0)
}

/// Agent 0's best response with `samples` samples against `others` (the other agents'
/// trajectories of [`straight_profile`]).
pub fn input<'a>(game: &Game, others: &'a [&'a [Vector3<f64>]], samples: usize) -> BestResponseInput<'a> {
    let agent = &game.scenario.agents[0];
    BestResponseInput {
        start: agent.start,
        goal: agent.goal,
        beta: 0.1,
        samples,
        others,
        key: StreamKey { seed: 1, agent: 0, cycle: 0, iteration: 0 },
        previous: &[],
        kl_bits: None,
    }
}
