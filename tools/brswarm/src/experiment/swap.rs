//! The swap the paper's experiments play: agents evenly spaced on a horizontal circle,
//! each flying to the opposite point, under one set of game parameters.
//!
//! # Example
//! ```
//! use brswarm::experiment::swap::Swap;
//! let swap = Swap::default();
//! assert_eq!(swap.diameter_m, 6.0);
//! let jobs: Vec<_> = swap.jobs(&swap.scenario(4, 0.1, 1000), 3).collect();
//! assert_eq!(jobs.iter().map(|j| j.seed).collect::<Vec<_>>(), [1, 2, 3]);
//! assert_eq!(jobs[0].scenario.len(), 4);
//! ```

use brswarm_game::{GameParams, Scenario};

use super::sweep::{Job, seeded_jobs};

/// The circle and the game parameters of a swap experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Swap {
    /// Swap circle diameter (m). Default 6.
    pub diameter_m: f64,
    /// Swap circle altitude (m). Default [`brswarm_game::scenario::DEFAULT_SWAP_ALTITUDE_M`].
    pub altitude_m: f64,
    /// Game parameters. Default [`GameParams::default`].
    pub params: GameParams,
}

impl Default for Swap {
    fn default() -> Self {
        Self {
            diameter_m: 6.0,
            altitude_m: brswarm_game::scenario::DEFAULT_SWAP_ALTITUDE_M,
            params: GameParams::default(),
        }
    }
}

impl Swap {
    /// `agents` agents on the circle, every one with rationality `beta` and `samples`
    /// samples per best response.
    pub fn scenario(&self, agents: usize, beta: f64, samples: usize) -> Scenario {
        Scenario::swap(agents, self.diameter_m, self.altitude_m, beta, samples)
    }

    /// The episodes of `scenario` under these parameters, one per seed 1..=`seeds`.
    pub fn jobs<'a>(&'a self, scenario: &'a Scenario, seeds: usize) -> impl Iterator<Item = Job> + 'a {
        seeded_jobs(scenario, &self.params, seeds)
    }
}
