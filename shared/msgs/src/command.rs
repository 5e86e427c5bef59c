//! Run-level commands sent by the launcher on `control`.

use crate::u8_enum::u8_enum;

u8_enum! {
    /// A run-level command ([`Control::command`](crate::Control::command), a `u8`).
    ///
    /// 0 is deliberately not a command, so a zeroed [`Control`](crate::Control) never starts a run.
    pub enum Command {
        /// Take off and start the scenario (the coordinator starts its cycle clock).
        Start = 1 => "start",
        /// End the run: stop planning, land, flush the recording, exit.
        Stop = 2 => "stop",
        /// Land the addressed drones now and keep them down (the run goes on for the others).
        Land = 3 => "land",
        /// Emergency stop: motors off at once, every drone, wherever it is (they fall).
        /// Crazyswarm2: `/all/emergency`; sim: motors cut (recorded). A second ctrl-c.
        Emergency = 4 => "emergency",
    }
}
