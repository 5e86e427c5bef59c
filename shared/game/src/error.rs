//! Errors of the game core.

/// A game that cannot be played as given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GameError {
    /// The scenario has no agents.
    #[error("the scenario has no agents")]
    NoAgents,
    /// More agents than the stack's fixed capacity.
    #[error("{got} agents, at most {max} are supported")]
    TooManyAgents {
        /// Agents given.
        got: usize,
        /// The limit.
        max: usize,
    },
    /// A parameter out of its range.
    #[error("{name} = {value} is invalid: {why}")]
    Invalid {
        /// The parameter's name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What is wrong.
        why: &'static str,
    },
}
