//! The bridge's safety state of one drone.

use crate::u8_enum::u8_enum;

u8_enum! {
    /// Where a drone is in the bridge's safety state machine
    /// ([`SafetyReport::state`](crate::SafetyReport::state), one `u8` per agent).
    ///
    /// Flying → Hold → Landing → Landed, and Emergency from any state. Hold returns to
    /// Flying when its cause clears (fresh mocap, a fresh plan, a planner back); Landing
    /// and Landed are never undone within a run; Emergency means the motors were cut.
    pub enum SafetyState {
        /// Airborne (or about to take off) under the planners' plans.
        Flying = 0 => "flying",
        /// Hovering at a fixed point on the drone's own estimate, nothing planned is flown.
        Hold = 1 => "hold",
        /// Descending to the floor.
        Landing = 2 => "landing",
        /// On the floor, motors off, staying down.
        Landed = 3 => "landed",
        /// Motors cut by an emergency stop.
        Emergency = 4 => "emergency",
    }
}

impl SafetyState {
    /// True for the states a drone never leaves within a run (`Landed`, `Emergency`).
    pub const fn is_final(self) -> bool {
        matches!(self, Self::Landed | Self::Emergency)
    }

    /// True while the drone may still be in the air (`Flying`, `Hold`, `Landing`).
    pub const fn is_airborne(self) -> bool {
        matches!(self, Self::Flying | Self::Hold | Self::Landing)
    }
}
