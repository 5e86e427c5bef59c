//! A best response between the game's [`Strategy`] and its `ibr/strategy` message.
//!
//! # Example
//! ```
//! use brswarm_game::Strategy;
//! use brswarm_msgs::Header;
//! use brswarm_wire::strategy_wire::{strategy_actions, strategy_message};
//! use nalgebra::Vector3;
//! let s = Strategy {
//!     actions: vec![Vector3::new(0.5, 0.0, 0.0); 10],
//!     trajectory: (1..=10).map(|k| Vector3::new(0.1 * k as f64, 0.0, 0.3)).collect(),
//!     ess: 120.0, kl_bits: 4.5, beta: 0.1, log_z: -3.0, samples: 20_000,
//! };
//! let header = Header { cycle: 7, ..Header::ZERO };
//! let msg = strategy_message(&s, header, 2, 3, 4_900);
//! assert_eq!((msg.agent, msg.iteration, msg.horizon, msg.compute_us), (3, 2, 10, 4_900));
//! assert_eq!((msg.beta, msg.kl_bits), (0.1, 4.5)); // the β played and the KL reached
//! assert_eq!(strategy_actions(&msg), s.actions);
//! ```

use brswarm_game::Strategy;
use brswarm_msgs::{Header, IbrStrategy};
use nalgebra::Vector3;

use crate::profile_wire::{actions_from, write_actions, write_trajectory};

/// The `ibr/strategy` message of agent `agent`'s best response `strategy` to round
/// (`header.cycle`, `iteration`), computed in `compute_us` µs; the message's `beta` is the β
/// the best response played ([`Strategy::beta`]: the agent's, or its budget's).
pub fn strategy_message(
    strategy: &Strategy,
    header: Header,
    iteration: u32,
    agent: u32,
    compute_us: u32,
) -> IbrStrategy {
    let mut msg = IbrStrategy {
        header,
        iteration,
        agent,
        horizon: u32::try_from(strategy.actions.len()).unwrap_or(u32::MAX),
        compute_us,
        samples: strategy.samples,
        beta: strategy.beta,
        ess: strategy.ess,
        kl_bits: strategy.kl_bits,
        log_z: strategy.log_z,
        ..IbrStrategy::ZERO
    };
    write_actions(&strategy.actions, &mut msg.actions);
    write_trajectory(&strategy.trajectory, &mut msg.trajectory);
    msg
}

/// The expected action sequence of a strategy message, m/s (`horizon` steps, clamped to
/// the message capacity).
pub fn strategy_actions(msg: &IbrStrategy) -> Vec<Vector3<f64>> {
    actions_from(&msg.actions, msg.horizon_steps())
}
