//! Which brswarm process sent a [`Health`](crate::Health) message.

use crate::u8_enum::u8_enum;

u8_enum! {
    /// The kind of process ([`Health::kind`](crate::Health::kind), a `u8`).
    pub enum ProcessKind {
        /// `brswarm launch`: starts and supervises the stack.
        Launcher = 0 => "launcher",
        /// `services/recorder`: writes the MCAP file.
        Recorder = 1 => "recorder",
        /// `services/mocap`: publishes `mocap/state`.
        Mocap = 2 => "mocap",
        /// `services/bridge`: sim drones or Crazyswarm2.
        Bridge = 3 => "bridge",
        /// `services/planner --agent I`.
        Planner = 4 => "planner",
        /// `services/coordinator`: owns the cycle clock.
        Coordinator = 5 => "coordinator",
        /// Anything else (tools, tests, benches).
        Other = 6 => "other",
    }
}
