//! How an agent's planner behaved in a cycle.

use crate::u8_enum::u8_enum;

u8_enum! {
    /// An agent's planner in a cycle ([`Plan::status`](crate::Plan::status), one `u8` per agent).
    pub enum AgentStatus {
        /// Every requested best response arrived before its deadline.
        Ok = 0 => "ok",
        /// At least one best response missed its deadline; the previous strategy was kept.
        Late = 1 => "late",
        /// The planner missed `dead_after` cycles (or died); its drone is told to hold or land.
        Failed = 2 => "failed",
    }
}
